"""Policies grouped by track in every output, the best of each marked, and the policies'
counters in episodes.csv, metrics.md and summary.json."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hvff_gym.bench import figures
from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import EpisodeRun, plans_of
from hvff_gym.bench.registry import BenchInputError, order_by_track, policy_track, validate_policy
from hvff_gym.bench.tracks import best_of_tracks, tracks_of
from hvff_gym.policies.base import COUNTER_KEYS, PlanSummary, Track

# ------------------------------------------------------------------------------ registry


def test_every_kind_of_spec_has_a_track() -> None:
    assert policy_track("vgraph-vff") == Track("known-map", "global")
    assert policy_track("oracle") == Track("full-map", "global")
    for spec in ("ppo", "ppo-general", "ppo:/no/such/model.zip"):
        assert policy_track(spec) == Track("sensors", "none"), spec  # SB3Policy's
    assert policy_track("il-general") == Track("known-map", "global")  # StudentPolicy's
    assert policy_track("il-partial-map") == Track("known-map", "global")
    # RecurrentStudentPolicy's (it was "unknown": policy_class did not know the name)
    assert policy_track("il-sensors") == Track("sensors", "none")
    assert policy_track("bench_plugin:CountingOracle") == Track("known-map", "global")
    for spec in ("bench_plugin:KnownMapPolicy", "no_such_module:X", "not-a-policy"):
        assert policy_track(spec) == Track("unknown", "unknown"), spec


def test_a_plugin_declaring_a_track_outside_the_vocabulary_is_refused() -> None:
    with pytest.raises(BenchInputError, match=r"MisdeclaredPolicy\.information = 'lidar'"):
        validate_policy("bench_plugin:MisdeclaredPolicy")


def test_policies_are_grouped_in_track_order_keeping_their_order_within() -> None:
    given = ["oracle", "bench_plugin:KnownMapPolicy", "hvff", "ppo", "vgraph-vff", "vff"]
    assert order_by_track(given) == [
        "ppo",
        "vff",
        "hvff",
        "vgraph-vff",
        "oracle",
        "bench_plugin:KnownMapPolicy",
    ]


# ------------------------------------------------------------------------------ best


def _cell(rate: float, efficiency: float | None) -> dict[str, Any]:
    return {"success_rate": rate, "path_efficiency": efficiency}


def test_the_best_of_a_track_is_by_success_then_efficiency() -> None:
    tracks = tracks_of(["vff", "bug2", "dwa", "hvff", "vgraph-vff", "hvff-literal", "oracle"])
    cells = {
        "vff": _cell(0.2, 0.9),
        "bug2": _cell(0.4, 0.5),
        "dwa": _cell(0.4, 0.6),  # as many successes as bug2, a shorter path: the best
        "hvff": _cell(1.0, 0.93),
        "vgraph-vff": _cell(1.0, 0.95),
        "hvff-literal": _cell(1.0, 0.95),  # a tie in both: both marked
        "oracle": _cell(1.0, 1.0),  # a reference, never ranked
    }
    assert best_of_tracks(cells, tracks) == {
        "sensors": ["dwa"],
        "known-map": ["vgraph-vff", "hvff-literal"],
    }
    # No success, no best; a track of one is not ranked; an unknown efficiency ranks last.
    cells.update(vff=_cell(0.0, None), bug2=_cell(0.0, None), dwa=_cell(0.0, None))
    cells.update(hvff=_cell(1.0, None))
    assert best_of_tracks(cells, tracks) == {"known-map": ["vgraph-vff", "hvff-literal"]}
    assert best_of_tracks({"vff": _cell(1.0, 1.0)}, tracks_of(["vff"])) == {}


# ------------------------------------------------------------------------------ a run


@pytest.fixture(scope="module")
def run_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Fig3b-TouchingPair, 2 trials: a counting plugin (known-map), an undeclared plugin,
    vff and vgraph-vff, given out of track order."""
    out = tmp_path_factory.mktemp("tracks")
    policies = "bench_plugin:CountingOracle,bench_plugin:KnownMapPolicy,vff,vgraph-vff"
    argv = ["--workspaces", "Fig3b-TouchingPair", "--policies", policies, "--trials", "2"]
    assert main([*argv, "--jobs", "1", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_table_groups_columns_by_track_and_bolds_the_best(run_out: Path) -> None:
    lines = (run_out / "table.md").read_text().splitlines()
    assert "Columns are grouped by what each policy reads" in lines[0]
    assert lines[2] == (
        "| workspace | vff | bench_plugin:CountingOracle | vgraph-vff "
        "| bench_plugin:KnownMapPolicy |"
    )
    assert lines[4] == "| *track* | sensors | known-map | known-map | unknown |"
    assert lines[5] == "| *planner* | none | global | global | unknown |"
    # Both known-map policies succeed; the oracle inside the plugin drives the shorter path.
    assert lines[6] == "| Fig3b-TouchingPair | 0.0 | **100.0** | 100.0 | 0.0 |"


@pytest.mark.slow
def test_episodes_csv_has_the_counters_and_their_shares(run_out: Path) -> None:
    with (run_out / "episodes.csv").open() as f:
        rows = {(r["policy"], r["trial"]): r for r in csv.DictReader(f)}
    counting = rows["bench_plugin:CountingOracle", "1"]
    steps = int(counting["steps"])
    assert (counting["replans"], counting["stalls"], counting["sensed_replans"]) == ("2", "1", "0")
    assert int(counting["fallback_steps"]) == steps and float(counting["fallback_share"]) == 1.0
    assert int(counting["planner_steps"]) == steps // 2
    assert float(counting["planner_share"]) == pytest.approx((steps // 2) / steps)
    assert rows["bench_plugin:CountingOracle", "0"]["fallback_share"] == "0.0"
    vgraph = rows["vgraph-vff", "0"]
    assert 0 < int(vgraph["planner_steps"]) < int(vgraph["steps"])
    assert all(vgraph[k] == "" for k in COUNTER_KEYS if k != "planner_steps")
    for policy in ("vff", "bench_plugin:KnownMapPolicy"):  # report none: every cell empty
        row = rows[policy, "0"]
        assert all(row[k] == "" for k in (*COUNTER_KEYS, "fallback_share", "planner_share"))


@pytest.mark.slow
def test_summary_has_the_tracks_the_best_and_the_counters(run_out: Path) -> None:
    summary = json.loads((run_out / "summary.json").read_text())
    tracks = summary["tracks"]
    assert list(tracks["policies"]) == [
        "vff",
        "bench_plugin:CountingOracle",
        "vgraph-vff",
        "bench_plugin:KnownMapPolicy",
    ]
    assert tracks["policies"]["bench_plugin:KnownMapPolicy"] == {
        "information": "unknown",
        "planner": "unknown",
    }
    assert tracks["best"] == {"Fig3b-TouchingPair": {"known-map": ["bench_plugin:CountingOracle"]}}
    cells = summary["workspaces"]["Fig3b-TouchingPair"]
    counting = cells["bench_plugin:CountingOracle"]
    assert counting["successes"] == 2 and counting["successes_with_fallback"] == 1
    assert counting["counters"]["replans"] == {"episodes": 2, "total": 4, "mean": 2.0, "max": 2}
    assert counting["counters"]["fallback_steps"]["mean_share"] == 0.5  # 1.0 and 0.0
    assert cells["vgraph-vff"]["successes_with_fallback"] is None  # reports no fallback
    assert list(cells["vgraph-vff"]["counters"]) == ["planner_steps"]
    assert cells["vff"]["counters"] == {} and cells["vff"]["successes_with_fallback"] is None


@pytest.mark.slow
def test_metrics_md_says_how_many_successes_needed_the_fallback(run_out: Path) -> None:
    text = (run_out / "metrics.md").read_text()
    main_rows = [line for line in text.splitlines() if line.startswith("| Fig3b")]
    assert [r.split(" | ")[1:4] for r in main_rows[:4]] == [
        ["vff", "sensors", "none"],
        ["**bench_plugin:CountingOracle**", "known-map", "global"],
        ["vgraph-vff", "known-map", "global"],
        ["bench_plugin:KnownMapPolicy", "unknown", "unknown"],
    ]
    counters = text.split("## Policy counters", 1)[1]
    rows = [line for line in counters.splitlines() if line.startswith("| Fig3b")]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    assert [c[1] for c in cells] == ["bench_plugin:CountingOracle", "vgraph-vff"]
    replans, stalls, sensed, holds, refusals, fallback, planner, with_fallback = cells[0][3:]
    assert (replans, stalls, sensed) == ("2.0 (max 2)", "1.0 (max 1)", "0.0 (max 0)")
    assert (holds, refusals) == ("-", "-")  # hvff+'s own: the plugin does not report them
    assert fallback.endswith(", 50.0 % of steps") and planner.endswith("% of steps")
    assert with_fallback == "1 of 2"  # of the two successes, the one seeded 1
    assert cells[1][3:9] + cells[1][-1:] == ["-"] * 7  # vgraph-vff: planner steps only


# ------------------------------------------------------------------------------ figures


def test_plans_of_puts_the_plan_at_the_start_first() -> None:
    from hvff_gym.policies.rollout import Rollout

    a, b = PlanSummary(virtual_goals=((1.0, 1.0),)), PlanSummary(virtual_goals=((2.0, 2.0),))

    def run(initial: PlanSummary | None, plans: tuple[PlanSummary, ...]) -> Rollout:
        empty = np.zeros((0, 2))
        return Rollout(
            np.zeros(1),
            {},
            np.zeros((1, 3)),
            empty,
            np.zeros(0),
            "timeout",
            False,
            True,
            initial,
            {},
            plans,
        )

    assert plans_of(run(a, (a, b, a))) == [a, b, a]  # a history from the start, as it is
    assert plans_of(run(a, (b,))) == [a, b]  # the default history: the last plan only
    assert plans_of(run(a, (a,))) == [a]
    assert plans_of(run(None, ())) == []
    assert plans_of(run(PlanSummary(), (PlanSummary(),))) == []  # nothing to draw


def test_the_trajectory_figure_draws_every_plan() -> None:
    plt = pytest.importorskip("matplotlib.pyplot")
    run = EpisodeRun.__new__(EpisodeRun)
    run.plans = [
        PlanSummary(
            virtual_goals=((1.0, 1.0), (2.0, 1.0)), virtual_obstacle_segment=((0, 0), (1, 0))
        ),
        PlanSummary(virtual_goals=((3.0, 3.0),)),
        PlanSummary(virtual_goals=((4.0, 4.0),), virtual_obstacle_segment=((2, 2), (3, 2))),
    ]
    fig, ax = plt.subplots()
    try:
        figures._draw_plans(ax, run, "hvff", "#0072B2")
        points = [tuple(map(tuple, line.get_xydata())) for line in ax.lines]
        assert points == [
            ((1.0, 1.0), (2.0, 1.0)),
            ((0.0, 0.0), (1.0, 0.0)),
            ((3.0, 3.0),),
            ((4.0, 4.0),),
            ((2.0, 2.0), (3.0, 2.0)),
        ]
        labels = [line.get_label() for line in ax.lines if not line.get_label().startswith("_")]
        assert labels == ["hvff virtual goals", "hvff virtual obstacle", "hvff re-plans (2)"]
    finally:
        plt.close(fig)


@pytest.mark.slow
def test_vgraph_vff_with_the_map_hidden_is_vff_and_runs_procedural(tmp_path: Path) -> None:
    from hvff_gym.bench import TIMING_KEYS

    hidden = tmp_path / "hidden"
    argv = ["--workspaces", "SPSet01", "--hide-map", "--policies", "vff,vgraph-vff"]
    assert main([*argv, "--trials", "2", "--jobs", "1", "--out", str(hidden)]) == 0
    with (hidden / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    own = {"policy", "planner_steps", "planner_share", *TIMING_KEYS}
    vff, vgraph = ([r for r in rows if r["policy"] == p] for p in ("vff", "vgraph-vff"))
    assert [{k: v for k, v in r.items() if k not in own} for r in vgraph] == [
        {k: v for k, v in r.items() if k not in own} for r in vff
    ]
    assert [r["planner_steps"] for r in vgraph] == ["0", "0"]

    out = tmp_path / "procedural"
    argv = ["--procedural", "2", "--policies", "vgraph-vff,vff", "--trials", "1"]
    assert main([*argv, "--jobs", "1", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["procedural"]["policies"]) == ["vgraph-vff", "vff"]
    section = (out / "metrics.md").read_text().split("## Procedural workspaces", 1)[1]
    assert section.index("| vff | sensors | all | all |") < section.index(
        "| vgraph-vff | known-map | all | all |"
    )


def test_the_curve_figures_label_and_style_each_policy_by_its_track() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    entry = {
        "unknown_fraction": 0.0,
        "trials": 2,
        "success_rate": 0.5,
        "success_ci95": [0.1, 0.9],
        "path_efficiency": 0.9,
        "path_efficiency_ci95": [0.8, 1.0],
    }
    table = {"fractions": [0.0], "policies": {p: [entry] for p in ("oracle", "hvff", "vff")}}
    fig = figures.unknown_fraction_plot(table, ["oracle", "hvff", "vff"])
    try:
        left = fig.axes[0]
        handles, labels = left.get_legend_handles_labels()
        assert labels == ["vff [sensors]", "hvff [known-map]", "oracle [full-map]"]
        styles = [h.lines[0].get_linestyle() for h in handles]
        assert styles == ["--", "-", ":"]
    finally:
        plt.close(fig)
