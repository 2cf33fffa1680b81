"""Ctrl-C and SIGTERM: a running hvff-bench prints one line and exits 130 / 143, its workers
stop without a word, and the signals wait while a set is being moved into place."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hvff_gym.bench import interrupt

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

pytestmark = pytest.mark.usefixtures("ctrl_c_raises")


def test_sigterm_raises_terminated_and_records_it() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(interrupt.Terminated), interrupt.sigterm_raises() as received:
        signal.raise_signal(signal.SIGTERM)
    assert (received.exit_status, received.verb) == (143, "terminated (SIGTERM)")
    assert signal.getsignal(signal.SIGTERM) is before
    assert interrupt.Received().exit_status == 130  # a KeyboardInterrupt is Ctrl-C


def test_deferred_signals_act_after_the_block() -> None:
    done = []
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt), interrupt.deferred():
        signal.raise_signal(signal.SIGINT)
        done.append("after the signal")
    assert done == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is before
    with pytest.raises(interrupt.Terminated), interrupt.sigterm_raises(), interrupt.deferred():
        signal.raise_signal(signal.SIGTERM)
        done.append("after SIGTERM")
    assert done[-1] == "after SIGTERM"


def _process_state(pid: int) -> str | None:
    """The state letter of process ``pid`` from /proc (``Z`` a zombie), None if gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[0]


def _interrupt_a_run(
    tmp_path: Path, jobs: int, signum: int, *, group: bool, backend: str = "process"
) -> tuple[subprocess.CompletedProcess[str], int, list[int]]:
    """Start a tiny hvff-bench whose episodes are slow, send ``signum`` once ``jobs`` of
    them run (to the process group, as a terminal sends Ctrl-C, if ``group``), and return
    the finished process, its pid and the pids that ran episodes."""
    if not Path("/proc/self/stat").exists():
        pytest.skip("reads worker states from /proc")
    announced = tmp_path / "episodes"
    announced.mkdir()
    env = dict(os.environ, HVFF_BENCH_TEST_PID_DIR=str(announced))
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(HERE)])
    cmd = [
        sys.executable,
        "-c",
        "import sys; from hvff_gym.bench.cli import main; sys.exit(main())",
        "--workspaces",
        "Fig3b-TouchingPair",
        "--policies",
        "bench_plugin:SlowSpinningPolicy",
        "--trials",
        "3",
        "--jobs",
        str(jobs),
        "--backend",
        backend,
        "--out",
        str(tmp_path / "results"),
    ]
    proc = subprocess.Popen(
        cmd,
        cwd=tmp_path,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 180
        while len(list(announced.iterdir())) < jobs:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"no {jobs} episodes running (exit status {proc.poll()})")
            time.sleep(0.05)
        if group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        # Until every holder of its stderr (the workers too) has closed it.
        out, err = proc.communicate(timeout=60)
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"{exc}\n{err[-3000:]}")
    pids = sorted({int(p.name.split("-")[0]) for p in announced.iterdir()})
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err), proc.pid, pids


def _assert_one_line(done: subprocess.CompletedProcess[str], tmp_path: Path, verb: str) -> None:
    out = tmp_path / "results"
    assert done.stderr.splitlines() == [
        f"hvff-bench: {verb}; partial results kept in {out}/incomplete/ (0 of 3 episodes in "
        f"its episodes.csv); {out}/ holds no complete set"
    ], done.stderr[-3000:]
    assert done.stdout == ""
    assert (out / "incomplete" / "episodes.csv").read_text().startswith("workspace,policy,")


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_ctrl_c_in_the_main_process_prints_one_line_and_exits_130(tmp_path: Path) -> None:
    done, pid, ran = _interrupt_a_run(tmp_path, 1, signal.SIGINT, group=False)
    assert done.returncode == 130
    _assert_one_line(done, tmp_path, "interrupted")
    assert ran == [pid]  # the episode ran in hvff-bench itself


@pytest.mark.slow
@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    ("signum", "status", "verb"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)")],
)
def test_a_signal_to_the_process_group_stops_the_pool_in_one_line(
    tmp_path: Path, signum: int, status: int, verb: str
) -> None:
    # As a terminal's Ctrl-C: hvff-bench and its workers all get it. Before, a 19-line
    # traceback, exit status -2, and workers that could print their own.
    done, pid, workers = _interrupt_a_run(tmp_path, 2, signum, group=True)
    assert done.returncode == status
    _assert_one_line(done, tmp_path, verb)
    assert len(workers) == 2 and pid not in workers
    assert [_process_state(pid) in (None, "Z") for pid in workers] == [True, True]


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_ctrl_c_with_ray_prints_one_line_and_exits_130(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    done, _, _ = _interrupt_a_run(tmp_path, 2, signal.SIGINT, group=True, backend="ray")
    assert done.returncode == 130
    lines = done.stderr.splitlines()
    # Ray's own "Started a local Ray instance" line comes first; nothing after ours.
    assert [line for line in lines if line.startswith("hvff-bench")] == [lines[-1]]
    assert lines[-1].startswith("hvff-bench: interrupted; partial results kept in ")
    assert "Traceback" not in done.stderr
