"""Installed-distribution records for entry-point tests, without pip."""

from __future__ import annotations

from pathlib import Path

from tauframe.extend.manager import GROUP


def fake_distribution(where: Path, name: str, entry_points: dict[str, str]) -> None:
    """A minimal installed-distribution record on a sys.path folder: what pip leaves
    behind, without building or installing anything."""
    info = where / f"{name.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    eps = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{GROUP}]\n{eps}")
