"""The Policies page's tables that ``docs/policy_tables.py`` writes from kept ``hvff-bench`` runs.

The page includes each table from its file; these tests hold each file to what the script
writes from the runs kept beside it, and the script's pooling to a hand-worked example.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
RESULTS = DOCS / "results"
ESCAPE_RUNS = ["escapes-shipped", "escapes-hidden", "escapes-procedural30"]


@pytest.fixture(scope="module")
def tables() -> ModuleType:
    """``docs/policy_tables.py`` as a module (docs/ is no package)."""
    spec = importlib.util.spec_from_file_location("policy_tables", DOCS / "policy_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_escapes_table_is_what_the_script_writes_from_the_kept_runs(
    tables: ModuleType,
) -> None:
    summaries = [tables.load_summary(RESULTS / run) for run in ESCAPE_RUNS]
    table = (RESULTS / "escapes-table.md").read_text(encoding="utf-8")
    assert tables.escapes_table(summaries) == table
    # One row per policy run, each with the run's successes of that policy.
    rows = table.splitlines()[2:]
    assert [r.split(" | ")[0].strip("|` ") for r in rows] == summaries[0]["config"]["policies"]
    assert "results/escapes-table.md" in (DOCS / "policies.md").read_text(encoding="utf-8")


def test_the_families_table_is_what_the_script_writes_from_the_kept_run(
    tables: ModuleType,
) -> None:
    summary = tables.load_summary(RESULTS / "families-procedural90")
    table = (RESULTS / "families-procedural90-table.md").read_text(encoding="utf-8")
    assert tables.families_table(summary) == table
    assert summary["config"]["procedural"] and summary["config"]["trials"] == 15
    assert "results/families-procedural90-table.md" in (DOCS / "policies.md").read_text(
        encoding="utf-8"
    )


def _cell(successes: int, trials: int, **values: Any) -> dict[str, Any]:
    """A ``summary.json`` cell with the keys the script reads."""
    return {
        "trials": trials,
        "successes": successes,
        "success_rate": successes / trials,
        "collision_rate": 0.0,
        "collision_moving_rate": 0.0,
        "path_efficiency": None,
        "barn_score": 0.0,
        "decision_ms_median": 1.0,
        **values,
    }


def test_an_escapes_cell_pools_trials_and_weights_efficiency_by_successes(
    tables: ModuleType,
) -> None:
    summary: dict[str, Any] = {
        "config": {"policies": ["p"], "trials": 3, "hide_map": False},
        "workspaces": {
            "A": {"p": _cell(3, 3, path_efficiency=0.9, barn_score=0.5, decision_ms_median=0.1)},
            "B": {"p": _cell(1, 3, path_efficiency=0.5, barn_score=0.1, decision_ms_median=0.3)},
            "C": {"p": _cell(0, 3, collision_rate=2 / 3, decision_ms_median=0.2)},
        },
    }
    table = tables.escapes_table([summary])
    # 4 of 9, Wilson [19-73] %; 2 collisions; efficiency (3 x 0.9 + 0.5) / 4; BARN
    # (3 x 0.5 + 3 x 0.1) / 9; the median of the cells' medians.
    assert table.splitlines()[2] == (
        "| `p` | 44 % [19-73], 2 coll., eff. 0.80, BARN 0.20, 0.20 ms |"
    )
    other = {**summary, "config": {**summary["config"], "policies": ["q"]}}
    with pytest.raises(ValueError, match="different policies"):
        tables.escapes_table([summary, other])


def test_the_families_table_counts_maps_with_at_most_one_failed_trial(
    tables: ModuleType,
) -> None:
    summary = {
        "config": {"policies": ["p"], "trials": 15, "procedural": True},
        "workspaces": {
            "convex-0": {"p": _cell(15, 15)},
            "convex-9": {"p": _cell(14, 15)},
            "narrow-7": {"p": _cell(13, 15)},
        },
        "procedural": {"policies": {"p": {"success_rate": 0.9556, "cvar10_success_rate": 0.8667}}},
    }
    lines = tables.families_table(summary).splitlines()
    assert lines[2:] == [
        "| convex | 2/2 |",
        "| narrow | 0/1 |",
        "| success over workspaces / CVaR-10 % [%] | 95.6 / 86.7 |",
    ]
