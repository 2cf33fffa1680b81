"""The runner's process pool: no deadlock after torch, plugins importable in the workers."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import hvff_gym
from hvff_gym.bench import registry, runner
from hvff_gym.bench.metrics import EpisodeRun

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)


def _run_isolated(code: str, timeout_s: float) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter without any thread-count variable; on a timeout
    kill its whole process group (a hung pool's workers too) and fail."""
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    env.pop("PYTHONPATH", None)  # the plugin's folder reaches the workers only via sys.path
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=REPO,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(
            f"run_tasks(jobs=2) hung for {timeout_s:g} s after a torch forward pass "
            f"in the parent (a forked worker deadlocks in OpenMP)\n{err[-2000:]}"
        )
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.slow
def test_pool_after_a_torch_forward_pass_does_not_hang() -> None:
    pytest.importorskip("torch")
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})  # bench_plugin: importable only through sys.path
        import torch
        torch.set_num_threads(2)
        with torch.no_grad():  # an OpenMP parallel region: its thread pool now exists
            torch.nn.Linear(256, 256)(torch.ones(512, 256)).sum()
        from hvff_gym.bench import registry, runner
        specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
        tasks = runner.make_tasks(specs, ["bench_plugin:TorchPolicy"], 4, 0)
        runs = runner.run_tasks(tasks, jobs=2)
        print(",".join(r.episode.outcome for r in runs))
        import bench_plugin
        with runner.worker_pool(2) as pool:
            print(pool.submit(bench_plugin.torch_threads).result(), torch.get_num_threads())
    """)
    done = _run_isolated(code, timeout_s=150)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert lines[0] == "timeout,timeout,timeout,timeout"  # TorchPolicy spins in place
    assert lines[1] == "1 2"  # one torch thread per worker; the parent's are untouched


def _without_timing(runs: list[EpisodeRun]) -> list[dict]:
    return [
        {k: v for k, v in r.episode.row().items() if not k.startswith("decision_ms")} for r in runs
    ]


@pytest.mark.slow
def test_plugin_on_sys_path_runs_in_fresh_workers() -> None:
    # pytest put tests/bench on sys.path (not on PYTHONPATH): a fresh worker imports the
    # plugin only because multiprocessing hands it the parent's sys.path.
    assert "PYTHONPATH" not in os.environ or str(HERE) not in os.environ["PYTHONPATH"]
    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["bench_plugin:FromEnvPolicy"], 2, 0)
    parallel = runner.run_tasks(tasks, jobs=2)
    assert [r.episode.outcome for r in parallel] == ["success", "success"]
    assert _without_timing(parallel) == _without_timing(runner.run_tasks(tasks, jobs=1))


def test_workers_see_the_parent_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    # Set after the forkserver may have started: a forked worker would see it, so must ours.
    monkeypatch.setenv("HVFF_BENCH_TEST_VARIABLE", "seen")
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    import bench_plugin

    with runner.worker_pool(1) as pool:
        assert (
            pool.submit(bench_plugin.environment_variable, "HVFF_BENCH_TEST_VARIABLE").result()
            == "seen"
        )
        assert pool.submit(bench_plugin.environment_variable, "OMP_NUM_THREADS").result() == "1"
    assert runner.pool_context().get_start_method() in ("forkserver", "spawn")


@pytest.mark.slow
def test_a_killed_pool_worker_costs_no_episode_and_duplicates_none(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import threading
    import time

    import bench_plugin

    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["bench_plugin:SlowSpinningPolicy"], 4, 0)
    expected = _without_timing(runner.run_tasks(tasks, jobs=1))  # not slowed down
    pids = tmp_path / "pids"
    pids.mkdir()
    monkeypatch.setenv(bench_plugin.PID_DIR_VARIABLE, str(pids))
    killed: list[str] = []

    def kill_the_first_worker() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            found = sorted(pids.iterdir())
            if found:
                os.kill(int(found[0].name.split("-")[0]), signal.SIGKILL)  # mid-episode
                killed.append(found[0].name)
            time.sleep(0.005)

    killer = threading.Thread(target=kill_the_first_worker, daemon=True)
    killer.start()
    finished: list[int] = []
    runs = runner.run_tasks(tasks, jobs=2, progress=lambda r: finished.append(r.episode.trial))
    killer.join(timeout=5)
    assert killed, "no worker was killed"
    seed = killed[0].split("-")[1]
    assert len([p for p in pids.iterdir() if p.name.endswith(f"-{seed}")]) >= 2, "not re-run"
    assert sorted(finished) == [0, 1, 2, 3]  # none lost, none reported twice
    assert _without_timing(runs) == expected


def test_a_policy_error_in_this_process_is_an_error_row() -> None:
    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["bench_plugin:CrashingPolicy"], 2, 0)
    runs = runner.run_tasks(tasks, jobs=1)
    assert [r.episode.outcome for r in runs] == ["timeout", "error"]
    assert runner.error_summary(runs[1].episode.error) == "ValueError: sensor fault in the plugin"


def test_run_tasks_rejects_a_bad_backend() -> None:
    with pytest.raises(ValueError, match="unknown backend 'dask'; valid: process, ray"):
        runner.run_tasks([], 1, backend="dask")
    with pytest.raises(ValueError, match="address 'auto' is for backend 'ray' only"):
        runner.run_tasks([], 1, address="auto")


def test_a_process_keeps_a_bounded_number_of_workspaces(monkeypatch: pytest.MonkeyPatch) -> None:
    # A thousand-map run must not keep a thousand envs per process; a dropped workspace is
    # rebuilt when it comes back, with the same results.
    specs = registry.resolve_workspaces(["Fig2-UTrap", "Fig3a-Star", "Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["oracle"], 1, 0)
    monkeypatch.setattr(runner, "_ENVS", runner.OrderedDict())
    monkeypatch.setattr(runner, "_POLICIES", {})
    first = runner.run_tasks(tasks, jobs=1)
    monkeypatch.setattr(runner, "CACHED_WORKSPACES", 2)
    monkeypatch.setattr(runner, "_ENVS", runner.OrderedDict())
    monkeypatch.setattr(runner, "_POLICIES", {})
    bounded = runner.run_tasks([*tasks, tasks[0]], jobs=1)
    assert list(runner._ENVS) == ["Fig3b-TouchingPair", "Fig2-UTrap"]
    assert {k for k, _ in runner._POLICIES} == {"Fig3b-TouchingPair", "Fig2-UTrap"}

    def rows(runs: list[EpisodeRun]) -> list[dict[str, object]]:
        skip = ("decision_ms_median", "decision_ms_p99")
        return [{k: v for k, v in r.episode.row().items() if k not in skip} for r in runs]

    assert rows(bounded) == [*rows(first), rows(first)[0]]


def test_a_workspace_name_given_twice_is_refused(tmp_path: Path) -> None:
    # Two files whose "name" is the same would share one row of every output.
    ws = hvff_gym.load_workspace("SPSet01").to_dict()
    ws["name"] = "MyRoom"
    paths = []
    for i in range(2):
        path = tmp_path / f"room{i}.json"
        path.write_text(json.dumps(ws))
        paths.append(str(path))
    with pytest.raises(registry.BenchInputError, match="workspace name\\(s\\) given twice: MyRoom"):
        registry.resolve_workspaces(paths)
    specs = registry.resolve_workspaces([paths[0], "SPSet01", "SPSet02"])
    assert registry.repeated_keys(specs) == []
    assert registry.repeated_keys([*specs, specs[1], specs[0], specs[1]]) == ["MyRoom", "SPSet01"]
