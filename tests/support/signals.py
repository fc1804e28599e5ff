"""Child processes that get SIGINT as a terminal's Ctrl-C would deliver it.

A shell starts background jobs with SIGINT ignored, and an ignored signal stays
ignored across exec, so Python in the child never installs its KeyboardInterrupt
handler: a test that interrupts a real `tauframe` process would then fail whenever
the suite itself runs in the background (`make test &`, a CI runner's job). The
tests restore the default disposition in the child before it execs."""

from __future__ import annotations

import signal


def default_sigint() -> None:
    """``preexec_fn`` for subprocess: SIGINT back to its default in the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
