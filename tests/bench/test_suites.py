"""``hvff-bench --suite``: versioned suites whose task lists never change under their names."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from cli_errors import cli_error  # tests/bench is on sys.path

from hvff_gym.bench.cli import main
from hvff_gym.bench.registry import partial_maps
from hvff_gym.bench.suites import SUITES, Suite, barn_specs, parse_worlds, task_hash

PINNED = {
    "table2": "2e82940e15b97bc490877a3eea8003b1b4dc147b8fabd6f2fc622d4bf4ccbb84",
    "heldout-v1": "2ba31e457f713c1ac663fb5aaa9999ab697d52be2e2c4af6f11f834e55559449",
    "partial-v1": "ef78f93963aaa34f907665979d203642d49c60776cd0ee4e60e1f8d79917bb51",
    "barn": "7142fc82a76f8e586f95410a1fe643de010023b02379c2fce926693021e525f3",
}
"""Each suite's task hash. A change here is a new suite version (a new name), never an edit:
a paper that cites ``heldout-v1`` must get the same maps, fractions and seeds forever."""


def _hash(suite: Suite) -> str:
    specs = suite.workspaces(None)
    if suite.unknown_fractions is not None:
        specs = partial_maps(specs, list(suite.unknown_fractions), 0)
    return task_hash(specs, suite.trials, suite.seed)


@pytest.mark.parametrize("name", ["table2", "heldout-v1", "partial-v1"])
def test_suite_task_lists_are_frozen(name: str) -> None:
    assert _hash(SUITES[name]) == PINNED[name]


@pytest.mark.slow  # builds all 300 BARN workspaces (about 10-30 s)
def test_barn_task_list_is_frozen() -> None:
    assert _hash(SUITES["barn"]) == PINNED["barn"]


def test_every_suite_is_pinned_and_versioned() -> None:
    assert set(SUITES) == set(PINNED)
    assert all(s.version >= 1 and s.trials >= 1 for s in SUITES.values())


def test_the_hash_sees_a_changed_map_a_seed_and_a_subset() -> None:
    specs = barn_specs([0, 6])
    base = task_hash(specs, 1, 0)
    assert task_hash(specs, 1, 1) != base
    assert task_hash(specs, 2, 0) != base
    assert task_hash(barn_specs([0]), 1, 0) != base
    assert task_hash(barn_specs([0, 6]), 1, 0) == base


def test_parse_worlds() -> None:
    assert parse_worlds("0-299:6") == list(range(0, 300, 6))
    assert len(parse_worlds("0-299:6")) == 50
    assert parse_worlds("3,5-7") == [3, 5, 6, 7]
    for bad, match in (("300", "not within"), ("1-x", "expected i"), ("2,2", "given twice")):
        with pytest.raises(ValueError, match=match):
            parse_worlds(bad)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--suite", "barnn"], "unknown suite 'barnn'; did you mean 'barn'?"),
        (["--suite", "barn", "--trials", "3"], "--trials: not with --suite"),
        (["--suite", "table2", "--workspaces", "SPSet01"], "--workspaces: not with --suite"),
        (["--suite", "heldout-v1", "--unknown-fraction", "0.5"], "--unknown-fraction: not with"),
        (["--suite", "table2", "--worlds", "0"], "--worlds: only with --suite barn"),
        (["--worlds", "0"], "--worlds: only with --suite barn"),
        (["--suite", "barn", "--worlds", "0-400"], "not within 0-299"),
    ],
)
def test_suite_refuses_what_would_change_its_tasks(
    capsys: pytest.CaptureFixture[str], argv: list[str], match: str
) -> None:
    assert match in cli_error(capsys, argv)


@pytest.mark.slow  # one oracle episode on a BARN world
def test_barn_suite_records_name_version_hash_and_barns_metric(tmp_path: Path) -> None:
    argv = ["--suite", "barn", "--worlds", "0", "--policies", "oracle", "--jobs", "1"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    suite = summary["config"]["suite"]
    assert (suite["name"], suite["version"], suite["subset"], suite["worlds"]) == (
        "barn",
        1,
        True,
        [0],
    )
    assert suite["tasks_sha256"] == task_hash(barn_specs([0]), 1, 0)
    # The oracle drives at most 0.5 m/s: BARN's OT is at 2 m/s, so AT >= 4 OT along BARN's
    # path (less only where ours is shorter than BARN's grid path).
    score = suite["barn_metric"]["by_policy"]["oracle"]
    assert 0.125 < score < 0.35 and suite["barn_metric"]["k"] == 2.0
    outcomes = suite["barn_metric"]["outcomes"]["oracle"]
    assert (outcomes["episodes"], outcomes["success"], outcomes["timeout"]) == (1, 1.0, 0.0)
    assert summary["config"]["trials"] == 1
    assert "BARN's metric (k = 2)" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "figures" / "barn_success.png").stat().st_size > 1000
    assert not (tmp_path / "figures" / "BARN-0.png").exists()


def test_barn_summary_reads_episodes_csv_rows() -> None:
    from hvff_gym.bench.suites import barn_markdown, barn_summary
    from hvff_gym.workspace.barn import path_length_m

    ot = path_length_m(5) / 2.0
    rows = [
        {"workspace": "BARN-5", "policy": "a", "outcome": "success", "time_to_goal_s": str(3 * ot)},
        {"workspace": "BARN-5", "policy": "a", "outcome": "timeout", "time_to_goal_s": ""},
        {"workspace": "BARN-5", "policy": "b", "outcome": "success", "time_to_goal_s": str(ot)},
        {"workspace": "SPSet01", "policy": "a", "outcome": "success", "time_to_goal_s": "1"},
    ]
    summary = barn_summary(rows, ["a", "b"])
    assert summary["by_policy"]["a"] == pytest.approx((1 / 3) / 2)  # 3 OT, and a failure
    assert summary["by_policy"]["b"] == pytest.approx(0.5)  # faster than 2 OT: clipped
    assert summary["outcomes"]["a"]["timeout"] == 0.5
    assert "| b | unknown | unknown | 1 | 100.0 % | 0.0 % | 0.0 % | 0.500 |" in barn_markdown(
        summary
    )


def test_barn_table_groups_by_track_and_bolds_the_best_of_each() -> None:
    from hvff_gym.bench.suites import barn_markdown, barn_summary

    row = {"workspace": "BARN-5", "time_to_goal_s": "40"}
    rows = [
        {**row, "policy": "oracle", "outcome": "success"},
        {**row, "policy": "hvff", "outcome": "success"},
        {**row, "policy": "hvff+", "outcome": "timeout"},
        {**row, "policy": "vff", "outcome": "timeout"},
        {**row, "policy": "tangent-bug", "outcome": "success"},
    ]
    text = barn_markdown(barn_summary(rows, ["oracle", "hvff", "hvff+", "vff", "tangent-bug"]))
    order = [line.split(" | ")[0].strip("|* ") for line in text.splitlines() if "| 1 |" in line]
    assert order == ["vff", "tangent-bug", "hvff", "hvff+", "oracle"]
    assert "| **tangent-bug** | sensors | local |" in text and "| **hvff** | known-map |" in text
    assert "| oracle | full-map |" in text  # a reference, never bold


@pytest.mark.slow  # builds and checks the 45 held-out maps
def test_partial_suite_gets_through_to_the_policies(capsys: pytest.CaptureFixture[str]) -> None:
    # Its fractions are applied once (a second time named every map twice), then the
    # policies are checked: the only error left is the policy's.
    err = cli_error(capsys, ["--suite", "partial-v1", "--policies", "nosuch"])
    assert "nosuch" in err and "would stand for two maps" not in err


def _barn_script() -> Any:
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "scripts" / "barn_table.py"
    spec = importlib.util.spec_from_file_location("barn_table", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _episodes_csv(path: Path, rows: list[dict[str, str]]) -> Path:
    import csv

    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=["workspace", "policy", "outcome", "time_to_goal_s"])
        writer.writeheader()
        writer.writerows(rows)
    return path


def test_barn_table_script_puts_split_runs_together_and_draws_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    script = _barn_script()
    row = {"workspace": "BARN-5", "outcome": "success", "time_to_goal_s": "40"}
    a = _episodes_csv(tmp_path / "a.csv", [{**row, "policy": "hvff"}])
    b = _episodes_csv(tmp_path / "b.csv", [{**row, "policy": "vff", "outcome": "timeout"}])
    png = tmp_path / "f.png"
    assert script.main([str(a), str(b), "--figure", str(png)]) == 0
    out = capsys.readouterr().out
    assert (
        "1 BARN worlds: 5" in out
        and "| hvff | known-map | global | 1 | 100.0 % |" in out
        and "| vff | sensors | none | 1 | 0.0 % |" in out
    )
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # A policy in two runs, or runs on other worlds, cannot be put together.
    assert script.main([str(a), str(a)]) == 2
    assert "in both" in capsys.readouterr().err
    # A re-run after a change replaces the policy's episodes with --later-wins.
    again = _episodes_csv(tmp_path / "again.csv", [{**row, "policy": "hvff", "outcome": "timeout"}])
    assert script.main([str(a), str(b), str(again), "--later-wins"]) == 0
    captured = capsys.readouterr()
    assert (
        "'hvff' taken from" in captured.err
        and "| hvff | known-map | global | 1 | 0.0 % |" in captured.out
    )
    c = _episodes_csv(tmp_path / "c.csv", [{**row, "workspace": "BARN-6", "policy": "oracle"}])
    assert script.main([str(a), str(c)]) == 2
    assert "other BARN worlds" in capsys.readouterr().err
