"""What a run writes into --out: every output for any number of trials, data before
figures, no stale files, file modes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hvff_gym.bench import outputs
from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import Episode, EpisodeRun
from hvff_gym.bench.registry import WorkspaceSpec, resolve_workspaces

DATA_FILES = ("episodes.csv", "metrics.md", "summary.json", "table.md")
WORKSPACE = "Fig3b-TouchingPair"


def _episode_run(policy: str, trial: int, outcome: str) -> EpisodeRun:
    """A synthetic episode of WORKSPACE: a straight drive to the goal, or a stop half-way."""
    ok = outcome == "success"
    end_y = 14.2 if ok else 7.0
    episode = Episode(
        workspace=WORKSPACE, policy=policy, trial=trial, seed=trial, start_x_m=8.0,
        start_y_m=1.5, start_heading_rad=math.pi / 2, outcome=outcome, steps=300,
        path_length_m=end_y - 1.5, reference_length_m=12.4 if ok else None,
        path_efficiency=12.4 / 12.7 if ok else None, time_to_goal_s=30.0 if ok else None,
        smoothness_rad_per_m=0.05, min_clearance_m=0.3 + 0.01 * trial,
        final_distance_m=14.5 - end_y, decision_ms_median=0.1, decision_ms_p99=0.2)
    trajectory = (np.column_stack([np.full(20, 8.0), np.linspace(1.5, end_y, 20)])
                  if trial == 0 else np.zeros((0, 2)))
    return EpisodeRun(episode=episode, decision_ms=np.full(300, 0.1, dtype=np.float32),
                      trajectory=trajectory)


def _config(specs: list[WorkspaceSpec], policies: list[str], trials: int) -> dict[str, Any]:
    return {"workspaces": [s.key for s in specs], "policies": policies, "trials": trials,
            "seed": 0, "trial_seed": "reset(seed=seed + k) for trial k", "hide_map": False,
            "env": {}, "jobs": 1, "cpu_count": 2, "wall_time_s": 1.0}


def _assert_every_output(out: Path, workspace: str) -> dict[str, Any]:
    for name in (*DATA_FILES, f"figures/{workspace}.png", "figures/success.png"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.rglob(".*.tmp")), "temporary files left behind"
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return summary


@pytest.mark.slow
def test_every_output_for_every_number_of_trials(tmp_path: Path) -> None:
    # All-success, all-failure and mixed cells: the edge cases of the Wilson interval.
    specs = resolve_workspaces([WORKSPACE])
    policies = ["always", "never", "collides", "half"]
    for n in range(1, 31):
        runs = []
        for k in range(n):
            runs.append(_episode_run("always", k, "success"))
            runs.append(_episode_run("never", k, "timeout"))
            runs.append(_episode_run("collides", k, "collision"))
            runs.append(_episode_run("half", k, "success" if k % 2 == 0 else "timeout"))
        out = tmp_path / f"trials{n}"
        (out / "figures").mkdir(parents=True)
        outputs.write_outputs(out, specs, policies, runs, _config(specs, policies, n))
        cells = _assert_every_output(out, WORKSPACE)["workspaces"][WORKSPACE]
        assert [cells[p]["success_rate"] for p in policies] == [1.0, 0.0, 0.0,
                                                                 ((n + 1) // 2) / n]
        assert cells["always"]["success_ci95"][1] == 1.0
        assert cells["never"]["success_ci95"][0] == 0.0
        assert cells["collides"]["collision_rate"] == 1.0
        assert all(c["trials"] == n for c in cells.values())


def test_a_real_run_with_a_policy_that_never_succeeds(tmp_path: Path) -> None:
    # 0/3 gave a Wilson lower bound of 5.6e-17 and the success figure refused its error bar.
    assert main(["--workspaces", WORKSPACE, "--policies", "oracle,bench_plugin:KnownMapPolicy",
                 "--trials", "3", "--jobs", "1", "--out", str(tmp_path)]) == 0
    cells = _assert_every_output(tmp_path, WORKSPACE)["workspaces"][WORKSPACE]
    assert cells["oracle"]["success_rate"] == 1.0
    assert cells["bench_plugin:KnownMapPolicy"]["success_ci95"][0] == 0.0
