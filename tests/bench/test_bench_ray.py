"""hvff-bench --backend ray on a local Ray instance (one for the module, 2 CPUs): the same
episodes.csv as the process pool, a worker killed mid-run, a policy that raises."""

from __future__ import annotations

import csv
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from hvff_gym.bench import TIMING_KEYS, registry, runner
from hvff_gym.bench.cli import main, procedural_specs
from hvff_gym.bench.metrics import EpisodeRun

ray = pytest.importorskip("ray")

import bench_plugin  # noqa: E402  (tests/bench is on sys.path; the workers get it via PYTHONPATH)
from tiny_bench import TINY  # noqa: E402

# A Ray instance takes seconds to start. Under pytest-xdist (``make test``) every test here
# runs in one worker: one Ray instance, and the tiny_runs fixture shared with test_bench_cli.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("bench-tiny-runs")]


@pytest.fixture(scope="module")
def ray_instance() -> object:
    """One local Ray instance with 2 CPUs for every test here; the backend uses it."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def _csv_without_timing(out: Path) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as f:
        return [{k: v for k, v in row.items() if k not in TIMING_KEYS} for row in csv.DictReader(f)]


def _rows(runs: list[EpisodeRun]) -> list[dict[str, object]]:
    return [{k: v for k, v in r.episode.row().items() if k not in TIMING_KEYS} for r in runs]


def test_ray_gives_the_process_pools_episodes_csv(
    ray_instance: object, tiny_runs: dict[int, Path], tmp_path: Path
) -> None:
    assert main([*TINY, "--backend", "ray", "--out", str(tmp_path)]) == 0
    rows = _csv_without_timing(tmp_path)
    assert len(rows) == 8 and {r["outcome"] for r in rows} == {"success"}
    assert rows == _csv_without_timing(tiny_runs[2])
    assert "--backend ray" in (tmp_path / "table.md").read_text().splitlines()[-1]


def test_ray_runs_the_procedural_grid_as_the_pool_does(ray_instance: object) -> None:
    specs = procedural_specs(2, ["split-u", "dead-end"], 0, 1.0)
    tasks = runner.make_tasks(specs, ["vff", "bench_plugin:FromEnvPolicy"], 1, 3)
    finished: list[str] = []
    on_ray = runner.run_tasks(
        tasks, 2, progress=lambda r: finished.append(r.episode.workspace), backend="ray"
    )
    assert sorted(finished) == sorted(t.workspace.key for t in tasks)  # one call per episode
    assert _rows(on_ray) == _rows(runner.run_tasks(tasks, 2))


def _wait_for_file(folder: Path, timeout_s: float) -> Path:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = sorted(folder.iterdir())
        if found:
            return found[0]
        time.sleep(0.005)
    raise AssertionError(f"no episode started within {timeout_s:g} s")


def test_a_killed_worker_costs_no_episode_and_duplicates_none(
    ray_instance: object, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["bench_plugin:SlowSpinningPolicy"], 4, 0)
    expected = _rows(runner.run_tasks(tasks, 1))  # in this process, not slowed down
    pids = tmp_path / "pids"
    pids.mkdir()
    monkeypatch.setenv(bench_plugin.PID_DIR_VARIABLE, str(pids))
    killed: list[str] = []

    def kill_the_first_worker() -> None:
        started = _wait_for_file(pids, timeout_s=120)
        os.kill(int(started.name.split("-")[0]), signal.SIGKILL)  # 1.6 s before its end
        killed.append(started.name)

    killer = threading.Thread(target=kill_the_first_worker, daemon=True)
    killer.start()
    finished: list[int] = []
    runs = runner.run_tasks(
        tasks, 2, progress=lambda r: finished.append(r.episode.trial), backend="ray"
    )
    killer.join(timeout=5)
    assert killed, "no worker was killed"
    pid, seed = killed[0].split("-")
    again = [p.name for p in pids.iterdir() if p.name.endswith(f"-{seed}") and p.name != killed[0]]
    assert again, f"the killed episode (seed {seed}) was not run again"
    assert all(not name.startswith(f"{pid}-") for name in again)  # elsewhere: pid is dead
    assert sorted(finished) == [0, 1, 2, 3]  # no episode lost, none reported twice
    assert _rows(runs) == expected


def test_a_policy_error_is_an_error_row_on_ray_too(
    ray_instance: object, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = [
        "--workspaces",
        "Fig3b-TouchingPair",
        "--policies",
        "bench_plugin:CrashingPolicy",
        "--trials",
        "3",
        "--out",
    ]
    assert main([*argv, str(tmp_path / "ray"), "--backend", "ray"]) == 1
    err = capsys.readouterr().err
    assert (
        "hvff-bench: error: episode failed: workspace 'Fig3b-TouchingPair', policy "
        "'bench_plugin:CrashingPolicy', trial 1, seed 1: ValueError: sensor fault in the plugin"
    ) in err
    assert main([*argv, str(tmp_path / "process"), "--jobs", "2"]) == 1
    on_ray = _csv_without_timing(tmp_path / "ray")
    assert [r["outcome"] for r in on_ray] == ["timeout", "error", "timeout"]
    assert 'bench_plugin.py", line' in on_ray[1]["error"]
    assert on_ray == _csv_without_timing(tmp_path / "process")  # the traceback too


def test_a_task_whose_worker_always_dies_is_an_error_row(ray_instance: object) -> None:
    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["oracle", "bench_plugin:DyingPolicy"], 1, 0)
    runs = runner.run_tasks(tasks, 2, backend="ray")
    assert [r.episode.outcome for r in runs] == ["success", "error"]
    assert runs[1].episode.error.startswith("Ray gave the episode up after 3 retries")


def test_the_runtime_env_carries_the_models_and_the_plugin_path(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from hvff_gym.bench import ray_backend

    monkeypatch.setenv("HVFF_GYM_MODELS", str(tmp_path))
    monkeypatch.setenv("HVFF_BENCH_SOMETHING", "x")
    env = ray_backend.runtime_env()["env_vars"]
    assert env["HVFF_GYM_MODELS"] == str(tmp_path.resolve())
    assert env["HVFF_BENCH_SOMETHING"] == "x" and env["OMP_NUM_THREADS"] == "1"
    paths = env["PYTHONPATH"].split(os.pathsep)
    assert str(Path(bench_plugin.__file__).resolve().parent) in paths  # a plugin's folder
    assert not any("site-packages" in p for p in paths)  # the workers have their own
