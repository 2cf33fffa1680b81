"""table.md's paper columns (see also test_bench_cli), error rows in the tables and the
CSV, and the success heat map."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

from hvff_gym.bench import figures, report
from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import Episode, EpisodeRun
from hvff_gym.policies.base import COUNTER_KEYS


def _table(tmp_path: Path, *argv: str) -> str:
    assert (
        main(
            [*argv, "--policies", "oracle", "--trials", "1", "--jobs", "1", "--out", str(tmp_path)]
        )
        == 0
    )
    return (tmp_path / "table.md").read_text()


@pytest.mark.parametrize(
    "argv", [["--workspaces", "Fig3b-TouchingPair"], ["--workspaces", "SPSet01", "--hide-map"]]
)
def test_no_paper_columns_when_the_paper_reports_no_workspace_of_the_run(
    tmp_path: Path, argv: list[str]
) -> None:
    table = _table(tmp_path, *argv)
    assert "reported in the paper" not in table and "Table 2 as reported" not in table
    header, rule, track, planner, row = table.splitlines()[2:7]
    assert header == "| workspace | oracle |"
    assert rule == "|---|---:|"
    assert (track, planner) == ("| *track* | full-map |", "| *planner* | global |")
    assert row.endswith("| 100.0 |")  # the oracle competes with no one: never bold


def _cell(rate: float) -> dict[str, float]:
    return {"success_rate": rate}


def test_success_heatmap_writes_each_percentage_in_its_cell() -> None:
    plt = pytest.importorskip("matplotlib.pyplot")
    long = "ppo:/a/very/long/path/to/runs/HVFF-SPSet08-v0/model.zip"
    policies = ["hvff", "vff", long, "ppo:/tmp/tiny.zip", "my_pkg.nav.policies:Smart"]
    summary = {
        "SPSet01": {
            p: _cell(r) for p, r in zip(policies, [1, 0, 14 / 15, 0.5, 1 / 15], strict=True)
        },
        "SPSet08": {p: _cell(r) for p, r in zip(policies, [1, 0, 0, 1, 0], strict=True)},
    }
    fig = figures.success_heatmap(summary, policies)
    try:
        ax = fig.axes[0]
        texts = {
            (round(t.get_position()[0]), round(t.get_position()[1])): t.get_text() for t in ax.texts
        }
        # Rows are workspaces (as in table.md), columns policies grouped by track: vff and
        # the two PPO models read the sensors, hvff the known map, the plugin declares none.
        assert [texts[c, 0] for c in range(5)] == ["0", "93.3", "50", "100", "6.7"]
        assert [texts[c, 1] for c in range(5)] == ["0", "0", "100", "100", "0"]
        assert [t.get_text() for t in ax.get_xticklabels()] == [
            "vff",
            "ppo:HVFF-SPSet08-v0",
            "ppo:tiny.zip",
            "hvff",
            "policies:Smart",
        ]
        top = ax.child_axes[0]  # the tracks, each above its group of columns
        assert [t.get_text() for t in top.get_xticklabels()] == ["sensors", "known-map", "unknown"]
        np.testing.assert_allclose(top.get_xticks(), [1.0, 3.0, 4.0])
        assert [t.get_text() for t in ax.get_yticklabels()] == ["SPSet01", "SPSet08"]
        image = ax.images[0]
        np.testing.assert_allclose(
            image.get_array(), [[0, 100 * 14 / 15, 50, 100, 100 / 15], [0, 0, 100, 100, 0]]
        )
        # The best of the sensors track is bold (hvff is alone in its track: not ranked).
        bold = sorted(
            (round(t.get_position()[0]), round(t.get_position()[1]))
            for t in ax.texts
            if t.get_fontweight() == "bold"
        )
        assert bold == [(1, 0), (2, 1)]
        colours = {t.get_text(): t.get_color() for t in ax.texts}
        assert colours["0"] != colours["100"]  # readable on the dark and on the light end
    finally:
        plt.close(fig)


def test_short_labels_stay_distinct() -> None:
    assert figures.short_labels(["ppo:/x/a/model.zip", "ppo:/y/a/model.zip", "oracle"]) == [
        "ppo:/x/a/model.zip",
        "ppo:/y/a/model.zip",
        "oracle",
    ]
    assert figures.short_labels(["ppo:m.zip", "ppo-general"]) == ["ppo:m.zip", "ppo-general"]


def test_text_colour_contrasts_with_the_cell() -> None:
    assert figures.text_colour((0.0, 0.0, 0.3, 1.0)) == "white"
    assert figures.text_colour((1.0, 1.0, 0.6, 1.0)) == "black"


def _error_and_success_runs() -> list[EpisodeRun]:
    def run(trial: int, error: bool) -> EpisodeRun:
        if error:
            episode = Episode.failed(
                workspace="SPSet01",
                policy="p",
                trial=trial,
                seed=trial,
                error='Traceback (most recent call last):\n  File "x.py", line 3\nE: "bad", now',
            )
            return EpisodeRun(episode=episode, decision_ms=np.zeros(0, dtype=np.float32))
        episode = Episode(
            workspace="SPSet01",
            policy="p",
            trial=trial,
            seed=trial,
            start_x_m=1.0,
            start_y_m=2.0,
            start_heading_rad=0.5,
            outcome="success",
            steps=10,
            path_length_m=12.0,
            reference_length_m=10.0,
            path_efficiency=10.0 / 12.0,
            time_to_goal_s=30.0,
            smoothness_rad_per_m=0.1,
            min_clearance_m=0.2,
            final_distance_m=0.1,
            decision_ms_median=0.1,
            decision_ms_p99=0.2,
            barn_score=0.5,
        )
        return EpisodeRun(episode=episode, decision_ms=np.full(10, 0.1, dtype=np.float32))

    return [run(0, False), run(1, True), run(2, False)]


def test_error_rows_are_counted_in_the_table_and_the_metrics() -> None:
    summary = report.summarise(_error_and_success_runs(), ["SPSet01"], ["p"])
    config = {"trials": 3, "seed": 0, "wall_time_s": 1.0, "cpu_count": 2, "jobs": 1}
    table = report.table_md(summary, ["p"], config)
    assert "| SPSet01 | 66.7 (1 err) | 100 | 93.3 | 93.3 | 100 |" in table
    assert "1 episode(s) raised instead of ending" in table
    header, _, row = report.metrics_md(summary).splitlines()[2:5]
    columns = [c.strip() for c in header.strip("|").split("|")]
    values = dict(zip(columns, [c.strip() for c in row.strip("|").split("|")], strict=True))
    assert values["success [%] (95% Wilson)"].startswith("66.7 (")
    assert values["timeout [%]"] == "0.0" and values["error [%]"] == "33.3"
    assert values["BARN score"] == "0.333"  # (0.5 + 0 + 0.5) / 3: the error scores 0


def test_episodes_csv_keeps_a_traceback_intact() -> None:
    runs = _error_and_success_runs()
    rows = list(csv.DictReader(io.StringIO(report.episodes_csv([r.episode for r in runs]))))
    assert list(rows[0])[-(6 + len(COUNTER_KEYS)) :] == [
        "barn_score",
        *COUNTER_KEYS,
        "fallback_share",
        "planner_share",
        "min_moving_distance_m",
        "moving_danger_share",
        "error",
    ]
    assert all(rows[0][k] == "" for k in COUNTER_KEYS)  # the policy reports no counters
    # A static workspace measures no distance to moving obstacles: empty cells.
    assert rows[0]["min_moving_distance_m"] == rows[0]["moving_danger_share"] == ""
    assert rows[1]["error"] == runs[1].episode.error  # several lines, quotes and commas
    assert rows[1]["outcome"] == "error" and rows[1]["steps"] == "" and rows[1]["start_x_m"] == ""
    assert rows[0]["error"] == "" and rows[0]["barn_score"] == "0.5"
