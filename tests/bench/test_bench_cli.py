"""hvff-bench end to end: outputs, the summary.json schema, --jobs identity, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from cli_errors import cli_error  # tests/bench is on sys.path

import hvff_gym
from hvff_gym.bench import RUN_KEYS, TIMING_KEYS
from hvff_gym.bench.cli import main
from hvff_gym.bench.metrics import Episode
from hvff_gym.bench.report import PAPER_COLUMNS, SUMMARY_FORMAT

TINY_RUNS_GROUP = pytest.mark.xdist_group("bench-tiny-runs")
"""The tests that read the session's tiny_runs (conftest.py) and test_bench_ray.py: one
pytest-xdist worker, so the two tiny runs are made once, not once per worker."""

AGGREGATE_KEYS = {
    "trials",
    "successes",
    "success_rate",
    "success_ci95",
    "collision_rate",
    "collision_moving_rate",
    "timeout_rate",
    "errors",
    "error_rate",
    "path_length_m",
    "path_length_std_m",
    "path_efficiency",
    "time_to_goal_s",
    "smoothness_rad_per_m",
    "min_clearance_m",
    "barn_score",
    "decision_ms_median",
    "decision_ms_p99",
    "counters",
    "successes_with_fallback",
}
"""The documented keys of one (workspace, policy) entry of summary.json (docs/benchmark.md;
tests/docs/test_pages.py checks that its schema names each)."""


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def _without_timing(summary: dict) -> dict:
    cells = {
        w: {p: {k: v for k, v in m.items() if k not in TIMING_KEYS} for p, m in by_policy.items()}
        for w, by_policy in summary["workspaces"].items()
    }
    config = {k: v for k, v in summary["config"].items() if k not in RUN_KEYS}
    return {"workspaces": cells, "config": config}


def _csv_without_timing(out: Path) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as f:
        return [{k: v for k, v in row.items() if k not in TIMING_KEYS} for row in csv.DictReader(f)]


@pytest.mark.slow
@TINY_RUNS_GROUP
def test_every_output_exists(tiny_runs: dict[int, Path]) -> None:
    out = tiny_runs[2]
    for name in (
        "table.md",
        "metrics.md",
        "summary.json",
        "episodes.csv",
        "figures/SPSet01.png",
        "figures/Fig3b-TouchingPair.png",
        "figures/success.png",
    ):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*.tmp")), "temporary files left behind"
    assert (out / "figures" / "success.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@TINY_RUNS_GROUP
def test_summary_follows_the_schema(tiny_runs: dict[int, Path]) -> None:
    s = _summary(tiny_runs[2])
    assert s["format"] == SUMMARY_FORMAT
    assert set(s) == {"format", "workspaces", "tracks", "config", "versions"}
    assert list(s["workspaces"]) == ["SPSet01", "Fig3b-TouchingPair"]
    for by_policy in s["workspaces"].values():
        assert list(by_policy) == ["hvff", "oracle"]
        for m in by_policy.values():
            assert set(m) == AGGREGATE_KEYS
            assert m["trials"] == 2
            assert 0.0 <= m["success_rate"] <= 1.0
            rates = (
                "success_rate",
                "collision_rate",
                "collision_moving_rate",
                "timeout_rate",
                "error_rate",
            )
            assert sum(m[r] for r in rates) == pytest.approx(1)
            assert m["errors"] == 0
            lo, hi = m["success_ci95"]
            assert lo <= m["success_rate"] <= hi
            # Both policies solve both workspaces; the oracle's path is the reference.
            assert m["success_rate"] == 1.0
            assert 0.8 < m["path_efficiency"] < 1.1
            # BARN: at most 0.5 (time clipped at twice the optimal); >= 0.125 for a success.
            assert 0.125 <= m["barn_score"] <= 0.5
            assert m["decision_ms_median"] > 0
    c = s["config"]
    assert c["trials"] == 2 and c["seed"] == 0 and c["jobs"] == 2
    assert c["backend"] == "process" and c["address"] is None
    assert c["env"]["SPSet01"]["start_jitter_m"] == 0.25
    assert c["env"]["SPSet01"]["sensor"]["num_rays"] == 24
    assert c["models"] == {}  # scripted policies load no model file
    assert s["versions"]["hvff-gym"] == hvff_gym.__version__
    assert {"stable-baselines3", "torch"} <= set(s["versions"])  # a version or "not installed"


@TINY_RUNS_GROUP
def test_jobs_do_not_change_results(tiny_runs: dict[int, Path]) -> None:
    assert _without_timing(_summary(tiny_runs[1])) == _without_timing(_summary(tiny_runs[2]))
    rows = _csv_without_timing(tiny_runs[1])
    assert rows == _csv_without_timing(tiny_runs[2])
    assert len(rows) == 8
    assert set(rows[0]) | TIMING_KEYS == set(Episode.__dataclass_fields__)
    assert [r["seed"] for r in rows[:2]] == ["0", "1"]


@TINY_RUNS_GROUP
def test_table_has_the_paper_columns(tiny_runs: dict[int, Path]) -> None:
    table = (tiny_runs[1] / "table.md").read_text()
    for method in PAPER_COLUMNS:
        assert f"{method} (reported in the paper)" in table
    assert "| SPSet01 | 100.0 | 100.0 | 100 | 93.3 | 93.3 | 100 |" in table
    assert "| Fig3b-TouchingPair | 100.0 | 100.0 |  |  |  |  |" in table
    assert "cores, --jobs 1." in table.splitlines()[-1]


def test_seed_shifts_the_trials(tmp_path: Path) -> None:
    assert (
        main(
            [
                "--workspaces",
                "SPSet01",
                "--policies",
                "oracle",
                "--trials",
                "1",
                "--seed",
                "7",
                "--jobs",
                "1",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    with (tmp_path / "episodes.csv").open() as f:
        assert [r["seed"] for r in csv.DictReader(f)] == ["7"]


@pytest.mark.slow
def test_custom_workspace_file(tmp_path: Path) -> None:
    data = hvff_gym.load_workspace("Fig3b-TouchingPair").to_dict()
    data["name"] = "MyRoom"
    data["obstacles"][0]["known"] = False
    path = tmp_path / "my_room.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "out"
    # --jobs 2: the loaded workspace travels to fresh worker interpreters by pickling.
    assert (
        main(
            [
                "--workspaces",
                str(path),
                "--policies",
                "oracle,vff",
                "--trials",
                "1",
                "--jobs",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    s = _summary(out)
    assert s["workspaces"]["MyRoom"]["oracle"]["success_rate"] == 1.0
    assert s["config"]["env"]["MyRoom"]["source"] == str(path)
    assert (out / "figures" / "MyRoom.png").exists()


def test_hide_map_takes_the_a_priori_map_away(tmp_path: Path) -> None:
    # Fig2's U unknown: HVFF has no pocket to plan around and is trapped like VFF; hvff+
    # re-plans with what it sensed and gets out.
    assert (
        main(
            [
                "--workspaces",
                "Fig2-UTrap",
                "--policies",
                "hvff,hvff+",
                "--trials",
                "1",
                "--hide-map",
                "--jobs",
                "1",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    s = _summary(tmp_path)
    assert list(s["workspaces"]) == ["Fig2-UTrap-Hidden"] and s["config"]["hide_map"] is True
    cells = s["workspaces"]["Fig2-UTrap-Hidden"]
    assert cells["hvff"]["success_rate"] == 0.0 and cells["hvff"]["timeout_rate"] == 1.0
    assert cells["hvff+"]["success_rate"] == 1.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--trials", "0"], "--trials: must be >= 1, got 0"),
        (["--jobs", "-1"], "--jobs: must be >= 1, got -1"),
        (["--trials", "many"], "expected an integer >= 1, got 'many'"),
        (["--policies", "hvf"], "unknown policy 'hvf'; did you mean 'hvff'?"),
        (["--policies", "Oracle"], "did you mean 'oracle'?"),
        (["--workspaces", "SPSet1"], "unknown workspace 'SPSet1'; did you mean 'SPSet01'?"),
        (["--workspaces", "missing.json"], "missing.json: <file>: no such file"),
        (["--policies", "ppo:nowhere.zip"], "no model file 'nowhere.zip'"),
        (["--policies", "no_such_module:X"], "cannot import module 'no_such_module'"),
        (["--policies", "bench_plugin:Nope"], "has no class 'Nope'"),
        (
            ["--policies", "bench_plugin:NoAct"],
            "needs reset(obs, info, *, seed=None) and act(obs, info)",
        ),
        (["--policies", "hvff,hvff"], "a policy is given twice"),
    ],
)
def test_bad_arguments(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], message: str
) -> None:
    err = cli_error(capsys, [*argv, "--out", str(tmp_path / "out")])
    assert message in err
    assert not (tmp_path / "out").exists(), "nothing is written on bad input"


def test_invalid_workspace_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    data = hvff_gym.load_workspace("SPSet01").to_dict()
    data["obstacles"][0]["vertices"] = [[3, 3], [5, 5], [5, 3], [3, 5]]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    err = cli_error(capsys, ["--workspaces", str(path), "--out", str(tmp_path / "out")])
    assert f"{path}: obstacles[0].vertices: polygon is not simple" in err
    (tmp_path / "junk.json").write_bytes(b"\xff\xfe")
    err = cli_error(capsys, ["--workspaces", str(tmp_path / "junk.json")])
    assert "not UTF-8 text" in err


def test_unwritable_out(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    err = cli_error(capsys, ["--trials", "1", "--out", str(blocker / "out")])
    assert f"--out {blocker / 'out'}: cannot write there" in err


def _workspace_file(tmp_path: Path, name: str, obstacles: list[dict]) -> Path:
    data = hvff_gym.load_workspace("Fig3b-TouchingPair").to_dict()  # start (8, 1.5), goal (8, 14.5)
    data["name"] = name
    data["obstacles"] = obstacles
    path = tmp_path / f"{name.lower()}.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("gap_m", [0.0, 0.4])
def test_unsolvable_workspace_is_refused_before_anything_runs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, gap_m: float
) -> None:
    # A wall across the whole room, or with a gap narrower than the robot (0.5 m): valid,
    # but the start cannot reach the goal.
    wall = [
        {"vertices": [[0, 7.9], [8 - gap_m / 2, 7.9], [8 - gap_m / 2, 8.1], [0, 8.1]]},
        {"vertices": [[8 + gap_m / 2, 7.9], [16, 7.9], [16, 8.1], [8 + gap_m / 2, 8.1]]},
    ]
    path = _workspace_file(tmp_path, "Walled", wall)
    hvff_gym.load_workspace(path)  # valid
    err = cli_error(
        capsys,
        [
            "--workspaces",
            f"SPSet01,{path}",
            "--policies",
            "oracle",
            "--trials",
            "1",
            "--jobs",
            "2",
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert (
        f"{path}: no feasible path from start (8, 1.5) to goal (8, 14.5) for the robot's "
        f"diameter 0.5 m" in err
    )
    assert not (tmp_path / "out").exists()


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
def test_a_policy_error_is_an_error_row_and_the_run_goes_on(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, jobs: int
) -> None:
    code = main(
        [
            "--workspaces",
            "Fig3b-TouchingPair",
            "--policies",
            "oracle,bench_plugin:CrashingPolicy",
            "--trials",
            "3",
            "--jobs",
            str(jobs),
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 1  # an episode raised
    err = capsys.readouterr().err
    failed = [line for line in err.splitlines() if "episode failed" in line]
    assert failed == [
        "hvff-bench: error: episode failed: workspace 'Fig3b-TouchingPair', "
        "policy 'bench_plugin:CrashingPolicy', trial 1, seed 1: ValueError: sensor "
        "fault in the plugin"
    ]
    assert err.strip().splitlines()[-1].startswith("hvff-bench: error: 1 of 6 episodes raised")
    assert "concurrent.futures" not in err and "Traceback" not in err
    rows = _rows(tmp_path)
    assert [(r["policy"], r["trial"], r["outcome"]) for r in rows] == [
        ("oracle", "0", "success"),
        ("oracle", "1", "success"),
        ("oracle", "2", "success"),
        ("bench_plugin:CrashingPolicy", "0", "timeout"),
        ("bench_plugin:CrashingPolicy", "1", "error"),
        ("bench_plugin:CrashingPolicy", "2", "timeout"),
    ]
    error = rows[4]["error"]
    assert error.startswith("Traceback") and 'bench_plugin.py", line' in error  # where
    assert error.rstrip().endswith("ValueError: sensor fault in the plugin")
    assert all(rows[4][k] == "" for k in ("steps", "path_length_m", "barn_score", "start_x_m"))
    assert all(r["error"] == "" for i, r in enumerate(rows) if i != 4)
    cell = _summary(tmp_path)["workspaces"]["Fig3b-TouchingPair"]["bench_plugin:CrashingPolicy"]
    assert (cell["trials"], cell["errors"], cell["successes"]) == (3, 1, 0)
    assert cell["error_rate"] == pytest.approx(1 / 3)
    assert cell["timeout_rate"] == pytest.approx(2 / 3)  # the error is not a timeout
    assert cell["barn_score"] == 0.0
    table = (tmp_path / "table.md").read_text()
    assert "| Fig3b-TouchingPair | 100.0 | 0.0 (1 err) |" in table
    assert "1 episode(s) raised instead of ending" in table
    assert "| 33.3 |" in (tmp_path / "metrics.md").read_text()  # the error [%] column
    assert (tmp_path / "figures" / "Fig3b-TouchingPair.png").stat().st_size > 0


@pytest.mark.slow
def test_a_worker_that_always_dies_gives_error_rows_after_a_retry(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert (
        main(
            [
                "--workspaces",
                "Fig3b-TouchingPair",
                "--policies",
                "oracle,bench_plugin:DyingPolicy",
                "--trials",
                "2",
                "--jobs",
                "2",
                "--out",
                str(tmp_path),
            ]
        )
        == 1
    )
    err = capsys.readouterr().err
    for trial in (0, 1):
        assert (
            "hvff-bench: error: episode failed: workspace 'Fig3b-TouchingPair', policy "
            f"'bench_plugin:DyingPolicy', trial {trial}, seed {trial}: a worker process died "
            "while running this episode" in err
        )
    assert "Traceback" not in err and "concurrent.futures" not in err
    rows = _rows(tmp_path)
    # The oracle's episodes, in flight when the pool broke or not, are there once each.
    assert [(r["policy"], r["outcome"]) for r in rows] == [
        ("oracle", "success"),
        ("oracle", "success"),
        ("bench_plugin:DyingPolicy", "error"),
        ("bench_plugin:DyingPolicy", "error"),
    ]


def test_address_needs_the_ray_backend(capsys: pytest.CaptureFixture[str]) -> None:
    err = cli_error(capsys, ["--address", "auto"])
    assert "--address: only with --backend ray" in err
    err = cli_error(capsys, ["--backend", "ray", "--address", "auto", "--jobs", "2"])
    assert "--jobs: not with --address" in err
    err = cli_error(capsys, ["--backend", "dask"])
    assert "invalid choice: 'dask'" in err


def test_a_different_map_under_a_shipped_name_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # Named SPSet01 but another map: the paper's SPSet01 values and the SPSet01 specialist
    # would be attached to it.
    data = hvff_gym.load_workspace("SPSet01").to_dict()
    data["obstacles"] = data["obstacles"][1:]
    path = tmp_path / "my_room.json"
    path.write_text(json.dumps(data))
    err = cli_error(
        capsys,
        [
            "--workspaces",
            str(path),
            "--policies",
            "oracle",
            "--trials",
            "1",
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert (
        f"{path}: name 'SPSet01' is a shipped workspace's, but this map differs from the "
        f"shipped SPSet01 (obstacles)"
    ) in err
    assert '"name": "my_room"' in err
    assert not (tmp_path / "out").exists()


def test_a_hidden_name_with_another_map_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # "<shipped>-Hidden" would get the specialist of <shipped>: the same check.
    data = hvff_gym.load_workspace("SPSet05").to_dict()
    data["name"] = "SPSet05-Hidden"
    data["start"]["x"] += 1.0
    path = tmp_path / "SPSet05.json"  # the file's name is no way out either
    path.write_text(json.dumps(data))
    err = cli_error(capsys, ["--workspaces", str(path), "--out", str(tmp_path / "out")])
    assert (
        "name 'SPSet05-Hidden' is a shipped workspace's, but this map differs from the "
        "shipped SPSet05 with --hide-map (start, obstacles' known flags)" in err
    )
    assert '"name": "SPSet05-Hidden-custom"' in err


def test_a_copy_of_a_shipped_map_keeps_its_paper_values(tmp_path: Path) -> None:
    data = hvff_gym.load_workspace("SPSet01").to_dict()
    data["description"] = "my copy"  # free text: not part of the map
    path = tmp_path / "copy.json"
    path.write_text(json.dumps(data))
    assert (
        main(
            [
                "--workspaces",
                str(path),
                "--policies",
                "oracle",
                "--trials",
                "1",
                "--jobs",
                "1",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 0
    )
    assert (
        "| SPSet01 | 100.0 | 100 | 93.3 | 93.3 | 100 |"
        in (tmp_path / "out" / "table.md").read_text()
    )


def test_the_default_run_is_table_2_and_all_adds_every_scripted_policy() -> None:
    from hvff_gym.bench.cli import DEFAULT_SCRIPTED, default_policies
    from hvff_gym.policies import SCRIPTED_POLICIES

    default = default_policies()
    assert default[: len(DEFAULT_SCRIPTED)] == list(DEFAULT_SCRIPTED)
    assert "dwa" not in default and "vfh+" not in default
    every = default_policies(every_scripted=True)
    assert every[: len(SCRIPTED_POLICIES)] == list(SCRIPTED_POLICIES)
    assert every[len(SCRIPTED_POLICIES) :] == default[len(DEFAULT_SCRIPTED) :]  # learned ones
