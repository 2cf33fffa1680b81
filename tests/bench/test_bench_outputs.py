"""What a run writes into --out: every output for any number of trials, data before
figures, no stale files, file modes."""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hvff_gym
from hvff_gym.bench import outputs
from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import Episode, EpisodeRun
from hvff_gym.bench.registry import WorkspaceSpec, resolve_workspaces

DATA_FILES = ("episodes.csv", "metrics.md", "summary.json", "table.md")
WORKSPACE = "Fig3b-TouchingPair"


def _episode_run(policy: str, trial: int, outcome: str, workspace: str = WORKSPACE) -> EpisodeRun:
    """A synthetic episode of WORKSPACE: a straight drive to the goal, or a stop half-way."""
    ok = outcome == "success"
    end_y = 14.2 if ok else 7.0
    episode = Episode(
        workspace=workspace,
        policy=policy,
        trial=trial,
        seed=trial,
        start_x_m=8.0,
        start_y_m=1.5,
        start_heading_rad=math.pi / 2,
        outcome=outcome,
        steps=300,
        path_length_m=end_y - 1.5,
        reference_length_m=12.4 if ok else None,
        path_efficiency=12.4 / 12.7 if ok else None,
        time_to_goal_s=30.0 if ok else None,
        smoothness_rad_per_m=0.05,
        min_clearance_m=0.3 + 0.01 * trial,
        final_distance_m=14.5 - end_y,
        decision_ms_median=0.1,
        decision_ms_p99=0.2,
    )
    trajectory = (
        np.column_stack([np.full(20, 8.0), np.linspace(1.5, end_y, 20)])
        if trial == 0
        else np.zeros((0, 2))
    )
    return EpisodeRun(
        episode=episode, decision_ms=np.full(300, 0.1, dtype=np.float32), trajectory=trajectory
    )


def _config(specs: list[WorkspaceSpec], policies: list[str], trials: int) -> dict[str, Any]:
    return {
        "workspaces": [s.key for s in specs],
        "policies": policies,
        "trials": trials,
        "seed": 0,
        "trial_seed": "reset(seed=seed + k) for trial k",
        "hide_map": False,
        "env": {},
        "jobs": 1,
        "cpu_count": 2,
        "wall_time_s": 1.0,
    }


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
        assert [cells[p]["success_rate"] for p in policies] == [1.0, 0.0, 0.0, ((n + 1) // 2) / n]
        assert cells["always"]["success_ci95"][1] == 1.0
        assert cells["never"]["success_ci95"][0] == 0.0
        assert cells["collides"]["collision_rate"] == 1.0
        assert all(c["trials"] == n for c in cells.values())


def test_a_real_run_with_a_policy_that_never_succeeds(tmp_path: Path) -> None:
    # 0/3 gave a Wilson lower bound of 5.6e-17 and the success figure refused its error bar.
    assert (
        main(
            [
                "--workspaces",
                WORKSPACE,
                "--policies",
                "oracle,bench_plugin:KnownMapPolicy",
                "--trials",
                "3",
                "--jobs",
                "1",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    cells = _assert_every_output(tmp_path, WORKSPACE)["workspaces"][WORKSPACE]
    assert cells["oracle"]["success_rate"] == 1.0
    assert cells["bench_plugin:KnownMapPolicy"]["success_ci95"][0] == 0.0


ONE_TRIAL = ["--policies", "oracle", "--trials", "1", "--jobs", "1"]


def test_a_failing_figure_is_a_warning_and_the_data_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from hvff_gym.bench import figures

    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("no room on the canvas")

    monkeypatch.setattr(figures, "success_figure", boom)
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(tmp_path)]) == 0
    for name in DATA_FILES:
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "figures" / f"{WORKSPACE}.png").stat().st_size > 0  # the others still
    assert not (tmp_path / "figures" / "success.png").exists()
    err = capsys.readouterr().err
    assert "warning: figures/success.png not written: RuntimeError: no room on the canvas" in err
    assert "Traceback" not in err


def test_a_new_run_leaves_no_stale_outputs_under_current_names(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "results"
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    stale_figure = out / "figures" / f"{WORKSPACE}.png"
    assert stale_figure.exists()
    # The user's own files, beside and among the outputs, are never moved or deleted.
    (out / "notes.txt").write_text("mine")
    (out / "figures" / "my_plot.png").write_bytes(b"\x89PNG\r\n\x1a\nnot ours")
    capsys.readouterr()

    assert main(["--workspaces", "SPSet01", *ONE_TRIAL, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"moved the previous run's outputs to {out / 'previous'}" in err
    assert not stale_figure.exists(), "a figure of the earlier run looks current"
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "SPSet01.png",
        "my_plot.png",
        "success.png",
    ]
    assert json.loads((out / "summary.json").read_text())["config"]["workspaces"] == ["SPSet01"]
    assert WORKSPACE not in (out / "table.md").read_text()
    previous = out / "previous"
    assert (previous / "figures" / f"{WORKSPACE}.png").exists()
    assert WORKSPACE in (previous / "table.md").read_text()
    assert sorted(p.name for p in previous.iterdir()) == sorted([*DATA_FILES, "figures"])
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "figures" / "my_plot.png").read_bytes().endswith(b"not ours")

    # A third run replaces the older previous/: only the second run is kept there.
    assert main(["--workspaces", "SPSet01", *ONE_TRIAL, "--out", str(out)]) == 0
    assert not (previous / "figures" / f"{WORKSPACE}.png").exists()
    assert "SPSet01" in (previous / "table.md").read_text()
    assert sorted(p.name for p in (previous / "figures").iterdir()) == [
        "SPSet01.png",
        "success.png",
    ]
    assert (out / "figures" / "my_plot.png").exists() and (out / "notes.txt").exists()


def test_figures_are_recognised_by_their_mark_without_a_summary(tmp_path: Path) -> None:
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(tmp_path)]) == 0
    figure = tmp_path / "figures" / f"{WORKSPACE}.png"
    assert outputs._png_software(figure) == f"hvff-bench (hvff-gym {hvff_gym.__version__})"
    (tmp_path / "summary.json").unlink()
    user_png = tmp_path / "figures" / "my_plot.png"
    user_png.write_bytes(b"\x89PNG\r\n\x1a\n")
    assert outputs.run_files(tmp_path) == [
        tmp_path / n for n in ("episodes.csv", "metrics.md", "table.md")
    ] + [figure, tmp_path / "figures" / "success.png"]


def test_previous_outputs_are_deleted_when_previous_is_not_a_folder(tmp_path: Path) -> None:
    (tmp_path / "figures").mkdir()
    (tmp_path / "table.md").write_text("old")
    (tmp_path / "figures" / "success.png").write_bytes(b"old")
    (tmp_path / "previous").write_text("a user's file called previous")
    retired, moved_to = outputs.retire_previous_run(tmp_path)
    assert moved_to is None
    assert retired == [tmp_path / "table.md", tmp_path / "figures" / "success.png"]
    assert not (tmp_path / "table.md").exists()
    assert not (tmp_path / "figures" / "success.png").exists()
    assert (tmp_path / "previous").read_text() == "a user's file called previous"
    assert outputs.retire_previous_run(tmp_path) == ([], None)


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_outputs_honour_the_umask(tmp_path: Path, umask: int) -> None:
    old = os.umask(umask)
    try:
        assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(tmp_path)]) == 0
        assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(tmp_path)]) == 0
    finally:
        os.umask(old)
    files = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    assert len(files) == 2 * (len(DATA_FILES) + 2)  # this run's and the previous/ one
    for path in files:
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path
    for folder in (tmp_path / "figures", tmp_path / "previous"):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o777 & ~umask, folder


def test_every_output_with_an_error_row_in_trial_0(tmp_path: Path) -> None:
    # An error row has no start pose nor trajectory: the figure marks the next run's start.
    specs = resolve_workspaces([WORKSPACE])
    failed = Episode.failed(
        workspace=WORKSPACE, policy="raises", trial=0, seed=0, error="ValueError: x"
    )
    runs = [
        EpisodeRun(episode=failed, decision_ms=np.zeros(0, dtype=np.float32)),
        _episode_run("raises", 1, "success"),
        _episode_run("always", 0, "success"),
        _episode_run("always", 1, "success"),
    ]
    runs[1].trajectory = np.zeros((0, 2))
    (tmp_path / "figures").mkdir()
    warnings = outputs.write_outputs(
        tmp_path, specs, ["raises", "always"], runs, _config(specs, ["raises", "always"], 2)
    )
    assert warnings == []
    cells = _assert_every_output(tmp_path, WORKSPACE)["workspaces"][WORKSPACE]
    assert cells["raises"]["errors"] == 1 and cells["raises"]["success_rate"] == 0.5
    assert cells["always"]["errors"] == 0 and cells["always"]["error_rate"] == 0.0


# ------------------------------------------------------------------------------ interrupted runs


def _main_interrupted(argv: list[str]) -> int | None:
    """main(argv), None if a KeyboardInterrupt escapes it (hvff-bench before it caught
    Ctrl-C): escaping, it would end the whole pytest session instead of failing the test."""
    try:
        return main(argv)
    except KeyboardInterrupt:
        return None


def _set_of(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in outputs.run_files(folder))


COMPLETE_SET = sorted([*DATA_FILES, f"figures/{WORKSPACE}.png", "figures/success.png"])
"""A complete set of a WORKSPACE run."""


def test_an_interrupted_run_between_two_complete_ones_loses_no_complete_set(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # The sequence: a complete run, a rerun interrupted while it writes (after
    # episodes.csv and metrics.md), and a third run. Before, previous/ was left with the
    # interrupted run's two files and the first, complete, set was gone.
    from hvff_gym.bench import report

    out = tmp_path / "results"
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    first = {name: (out / name).read_bytes() for name in _set_of(out)}

    def interrupt(*args: object, **kwargs: object) -> str:
        raise KeyboardInterrupt

    with monkeypatch.context() as patch:
        patch.setattr(report, "summary_json", interrupt)
        capsys.readouterr()
        assert _main_interrupted(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert err.splitlines()[-1] == (
        f"hvff-bench: interrupted; partial results kept in {out}/incomplete/ (1 of 1 "
        f"episodes in its episodes.csv); the complete set in {out}/ is unchanged"
    )
    assert "Traceback" not in err
    assert {name: (out / name).read_bytes() for name in _set_of(out)} == first
    assert not (out / "previous").exists()
    assert _set_of(out / "incomplete") == ["episodes.csv", "metrics.md"]

    assert main(["--workspaces", "SPSet01", *ONE_TRIAL, "--out", str(out)]) == 0
    assert _set_of(out / "previous") == COMPLETE_SET
    assert {name: (out / "previous" / name).read_bytes() for name in COMPLETE_SET} == first
    assert "SPSet01" in (out / "table.md").read_text()
    assert not (out / "incomplete").exists()
    assert "deleted an interrupted run's outputs in " in capsys.readouterr().err


def test_an_interrupted_run_never_retires_a_complete_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Interrupted while drawing its figures: its data is all there (table.md too), yet the
    # set is not done, and the two complete sets stay where they are.
    out = tmp_path / "results"
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    assert main(["--workspaces", "SPSet01", *ONE_TRIAL, "--out", str(out)]) == 0
    sets = outputs.run_files(out) + outputs.run_files(out / "previous")
    before = {p: p.read_bytes() for p in sets}
    assert len(before) == 12
    from hvff_gym.bench import figures

    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "success_figure", interrupt)
    capsys.readouterr()
    argv = ["--workspaces", "SPSet02", *ONE_TRIAL, "--out", str(out)]
    assert _main_interrupted(argv) == 130
    assert {p: p.read_bytes() for p in before} == before
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["SPSet01.png", "success.png"]
    assert _set_of(out / "incomplete") == sorted([*DATA_FILES, "figures/SPSet02.png"])
    assert "SPSet02" in (out / "incomplete" / "table.md").read_text()
    err = capsys.readouterr().err
    assert "moved the previous run's outputs" not in err and "Traceback" not in err


def test_an_incomplete_set_in_out_is_replaced_and_previous_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # What an older hvff-bench left when interrupted: a set without table.md in --out.
    out = tmp_path / "results"
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    previous = {p: p.read_bytes() for p in outputs.run_files(out / "previous")}
    assert len(previous) == 6
    for name in ("summary.json", "table.md", f"figures/{WORKSPACE}.png", "figures/success.png"):
        (out / name).unlink()
    capsys.readouterr()
    assert main(["--workspaces", "SPSet01", *ONE_TRIAL, "--out", str(out)]) == 0
    assert {p: p.read_bytes() for p in previous} == previous
    assert _set_of(out / "previous") == COMPLETE_SET
    assert "SPSet01" in (out / "table.md").read_text()
    err = capsys.readouterr().err
    assert (
        f"hvff-bench: deleted an incomplete earlier set in {out} (no table.md; "
        f"{out / 'previous'} kept as it was): episodes.csv, metrics.md" in err
    )
    assert "moved the previous run's outputs" not in err


def test_an_interrupted_run_keeps_the_rows_of_its_finished_episodes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Ctrl-C in trial 1: trial 0's row is in incomplete/episodes.csv, as the finished
    # run's episodes.csv would have it.
    import csv

    out = tmp_path / "results"
    policy = "bench_plugin:InterruptedPolicy"
    argv = ["--workspaces", WORKSPACE, "--policies", policy, "--trials", "2", "--jobs", "1"]
    assert _main_interrupted([*argv, "--out", str(out)]) == 130
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"hvff-bench: interrupted; partial results kept in {out}/incomplete/ (1 of 2 "
        f"episodes in its episodes.csv); {out}/ holds no complete set"
    )
    with (out / "incomplete" / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["policy"], r["trial"], r["seed"], r["outcome"]) for r in rows] == [
        (policy, "0", "0", "success")
    ]
    assert float(rows[0]["path_length_m"]) > 10.0
    assert outputs.run_files(out) == []


def test_ctrl_c_during_the_install_waits_until_the_set_is_in_place(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, ctrl_c_raises: None
) -> None:
    import signal

    out = tmp_path / "results"
    assert main(["--workspaces", WORKSPACE, *ONE_TRIAL, "--out", str(out)]) == 0
    stage = outputs.StagedRun(out, 1)
    stage.begin()
    stage.close()
    specs = resolve_workspaces(["SPSet01"])
    runs = [_episode_run("always", 0, "success", "SPSet01")]
    outputs.write_outputs(stage.staging, specs, ["always"], runs, _config(specs, ["always"], 1))
    real_replace = os.replace
    calls: list[str] = []

    def replace_after_ctrl_c(src: Any, dst: Any) -> None:
        if not calls:
            signal.raise_signal(signal.SIGINT)  # its handler would raise here, mid-swap
        calls.append(str(dst))
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace_after_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        stage.install()
    assert stage.installed
    assert len(calls) == 12  # the earlier set into previous/, then the new one into --out
    assert _set_of(out / "previous") == COMPLETE_SET
    assert _set_of(out) == sorted([*DATA_FILES, "figures/SPSet01.png", "figures/success.png"])
    assert not (out / "incomplete").exists()
