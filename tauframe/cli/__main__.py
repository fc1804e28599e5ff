"""``python -m tauframe.cli``: the ``tauframe`` command (benchmarks/sweep_speedup.py)."""

from tauframe.cli import main

raise SystemExit(main())
