"""The benchmark over moving obstacles: the ``collision_moving`` outcome in every output."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import (
    DANGER_DISTANCE_M,
    MOVING_COLLISION_OUTCOME,
    Episode,
    EpisodeRun,
    MovingProximity,
    aggregate,
)
from hvff_gym.bench.report import has_moving_collisions, metrics_md
from hvff_gym.bench.suites import OUTCOMES, barn_summary
from hvff_gym.workspace import moving_workspace_names

RATES = ("success_rate", "collision_rate", "collision_moving_rate", "timeout_rate", "error_rate")


def _run(outcome: str, trial: int, proximity: tuple[float, float] | None = None) -> EpisodeRun:
    ok = outcome == "success"
    episode = Episode(
        workspace="UTrap-MovingBar",
        policy="hvff",
        trial=trial,
        seed=trial,
        start_x_m=1.0,
        start_y_m=1.0,
        start_heading_rad=0.0,
        outcome=outcome,
        steps=100,
        path_length_m=10.0,
        reference_length_m=9.0 if ok else None,
        path_efficiency=0.9 if ok else None,
        time_to_goal_s=25.0 if ok else None,
        smoothness_rad_per_m=0.1,
        min_clearance_m=0.0 if "collision" in outcome else 0.2,
        final_distance_m=0.0 if ok else 3.0,
        decision_ms_median=0.1,
        decision_ms_p99=0.2,
        barn_score=0.5 if ok else 0.0,
        min_moving_distance_m=None if proximity is None else proximity[0],
        moving_danger_share=None if proximity is None else proximity[1],
    )
    return EpisodeRun(episode=episode, decision_ms=np.full(100, 0.1, dtype=np.float32))


def test_aggregate_counts_moving_collisions_apart_and_the_rates_sum_to_one() -> None:
    outcomes = ["success", "collision", MOVING_COLLISION_OUTCOME, MOVING_COLLISION_OUTCOME]
    m = aggregate([_run(o, k) for k, o in enumerate(outcomes)])
    assert m["collision_rate"] == 0.25  # static contacts only
    assert m["collision_moving_rate"] == 0.5
    assert (m["success_rate"], m["timeout_rate"], m["error_rate"]) == (0.25, 0.0, 0.0)
    assert sum(m[r] for r in RATES) == pytest.approx(1.0)


def test_a_static_cell_has_no_moving_collisions() -> None:
    m = aggregate([_run("success", 0), _run("collision", 1), _run("timeout", 2)])
    assert m["collision_moving_rate"] == 0.0
    assert sum(m[r] for r in RATES) == pytest.approx(1.0)
    assert "min_moving_distance_m" not in m and "moving_danger_share" not in m


def test_aggregate_of_the_distances_to_moving_obstacles() -> None:
    runs = [_run("success", 0, (0.5, 0.0)), _run(MOVING_COLLISION_OUTCOME, 1, (0.0, 0.3))]
    m = aggregate(runs)
    assert m["min_moving_distance_m"] == 0.0
    assert m["moving_danger_share"] == pytest.approx(0.15)


class _Moving:
    def __init__(self) -> None:
        self.square = np.array([[2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, 1.0]])

    def __len__(self) -> int:
        return 1

    def polygons(self) -> list[np.ndarray]:
        return [self.square]

    def poses(self) -> tuple[tuple[float, float], ...]:
        return ((2.5, 0.5),)


class _World:
    radius_m = 0.25
    moving = _Moving()


class _Step:
    def __init__(self, x_m: float) -> None:
        self.info = {"pose": (x_m, 0.5, 0.0)}


def test_moving_proximity_measures_from_the_robots_edge() -> None:
    tracker = MovingProximity(_World())
    assert tracker.summary() == (None, None)  # no step: nothing measured
    for x_m in (0.0, 1.0, 1.6, 1.9):  # edge distances 1.75, 0.75, 0.15, 0 (touching)
        tracker(_Step(x_m))
    assert tracker.distances_m == pytest.approx([1.75, 0.75, 0.15, 0.0])
    assert DANGER_DISTANCE_M == 0.2
    assert tracker.summary() == (0.0, 0.5)
    assert tracker.paths().shape == (1, 4, 2)  # one obstacle's centroid after each step


def test_metrics_md_splits_collisions_only_where_a_moving_one_happened() -> None:
    static = {"W": {"hvff": aggregate([_run("success", 0), _run("collision", 1)])}}
    assert not has_moving_collisions(static)
    text = metrics_md(static)
    assert "| collision [%] | timeout [%] |" in text and "moving" not in text
    assert "| 50.0 | 0.0 |" in text  # collision, then timeout: the static run's columns

    moving = {"W": {"hvff": aggregate([_run("collision", 0), _run(MOVING_COLLISION_OUTCOME, 1)])}}
    assert has_moving_collisions(moving)
    text = metrics_md(moving)
    assert "| collision static [%] | collision moving [%] | timeout [%] |" in text
    table = [line for line in text.splitlines() if line.startswith("|")]
    head, rule, row = table[:3]
    assert head.count("|") == rule.count("|") == row.count("|")
    assert "| 50.0 | 50.0 | 0.0 |" in row


def test_barn_outcomes_include_the_moving_collision() -> None:
    assert MOVING_COLLISION_OUTCOME in OUTCOMES
    episodes = [
        {"workspace": "BARN-0", "policy": "hvff", "outcome": "collision", "time_to_goal_s": ""}
    ]
    outcomes = barn_summary(episodes, ["hvff"])["outcomes"]["hvff"]
    assert outcomes[MOVING_COLLISION_OUTCOME] == 0.0
    assert sum(outcomes[o] for o in OUTCOMES) == pytest.approx(1.0)


@pytest.mark.slow
def test_a_run_on_a_moving_workspace_writes_every_output(tmp_path: Path) -> None:
    name = "UTrap-MovingBar"
    assert name in moving_workspace_names()
    argv = ["--workspaces", name, "--policies", "oracle,vff", "--trials", "2", "--jobs", "1"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    for out in ("table.md", "metrics.md", "summary.json", "episodes.csv", "figures/success.png"):
        assert (tmp_path / out).stat().st_size > 0, out
    cells = json.loads((tmp_path / "summary.json").read_text())["workspaces"][name]
    assert set(cells) == {"oracle", "vff"}
    for m in cells.values():
        assert m["trials"] == 2
        assert sum(m[r] for r in RATES) == pytest.approx(1.0)
    with (tmp_path / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["outcome"] for r in rows} <= set(OUTCOMES)
    moving = sum(r["outcome"] == MOVING_COLLISION_OUTCOME for r in rows)
    for p, m in cells.items():
        n = sum(r["policy"] == p and r["outcome"] == MOVING_COLLISION_OUTCOME for r in rows)
        assert m["collision_moving_rate"] == n / 2
    assert moving == sum(round(2 * m["collision_moving_rate"]) for m in cells.values())
    for m in cells.values():  # the distances are measured where obstacles move
        assert m["min_moving_distance_m"] >= 0.0
        assert 0.0 <= m["moving_danger_share"] <= 1.0
    assert all(r["min_moving_distance_m"] != "" for r in rows)
    text = (tmp_path / "metrics.md").read_text()
    assert "collision moving [%]" in text and "## Moving obstacles" in text


def test_the_workspace_figure_draws_the_moving_obstacles_and_their_paths(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hvff_gym.bench import figures
    from hvff_gym.bench.registry import resolve_workspaces
    from hvff_gym.bench.runner import Task, run_episode

    spec = resolve_workspaces(["UTrap-MovingBar"])[0]
    ws = spec.workspace
    run = run_episode(Task(workspace=spec, policy="vff", trial=0, seed=0))
    k = len(ws.moving_obstacles)
    assert k >= 1 and run.moving_paths.shape == (k, run.trajectory.shape[0] - 1, 2)
    start = np.asarray(ws.moving_obstacles[0].polygon.centroid.coords[0])
    assert np.linalg.norm(run.moving_paths[0] - start, axis=1).max() > 1.0  # the bar moved
    later = run_episode(Task(workspace=spec, policy="vff", trial=1, seed=1))
    assert later.moving_paths.size == 0  # trial 0 only, as the trajectories
    saved: list[object] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: saved.append(fig))
    figures.workspace_figure(tmp_path / "w.png", ws, [run])
    labels = [t.get_text() for t in saved[0].axes[0].get_legend().get_texts()]
    assert "moving obstacle (start)" in labels
    assert "moving obstacles' paths (vff, trial 0)" in labels
