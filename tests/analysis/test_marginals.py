"""results.md's success by world and by swept value (analysis.marginals)."""

from __future__ import annotations

from typing import Any

from tauframe.analysis.marginals import marginal_lines, success


def _row(world: str, body: str, tex: str, ok: bool, status: str = "ok") -> dict[str, Any]:
    return {"world": world, "status": status, "success": ok, "body": body, "tex": tex}


def test_marginals_per_world_split_by_the_first_small_key_then_per_value() -> None:
    rows = [
        _row("L", "uni", "a", True),
        _row("L", "skid", "a", False),
        _row("L", "uni", "b", True),
        _row("S", "skid", "b", True),
        _row("S", "uni", "a", False),
        _row("S", "skid", "a", True),
    ]
    lines = marginal_lines(rows, ["body", "tex", "unswept"])
    assert "| world | body=uni | body=skid | all |" in lines
    assert "| L | 2/2 (100.0 %) | 0/1 (0.0 %) | 2/3 (66.7 %) |" in lines
    assert "| S | 0/1 (0.0 %) | 2/2 (100.0 %) | 2/3 (66.7 %) |" in lines
    assert "| **all** | 2/3 (66.7 %) | 2/3 (66.7 %) | 4/6 (66.7 %) |" in lines
    assert "| tex | a | 2/4 (50.0 %) |" in lines and "| tex | b | 2/2 (100.0 %) |" in lines
    assert not any("unswept" in line for line in lines)  # one value: nothing to compare


def test_marginals_count_a_failed_or_missing_run_as_no_success() -> None:
    rows = [_row("L", "uni", "a", True), _row("L", "uni", "a", True, status="failed")]
    rows.append({"world": "L", "status": "missing", "body": "uni", "tex": "b"})
    assert success(rows) == (1, 3)
    assert "| tex | b | 0/1 (0.0 %) |" in marginal_lines(rows, ["tex"])


def test_marginals_one_world_and_nothing_swept_is_no_section() -> None:
    assert marginal_lines([_row("L", "uni", "a", True)], ["body", "tex"]) == []
    assert marginal_lines([], ["body"]) == []
