"""``hvff-bench --backend ray``: every episode a Ray task, on a local instance or a cluster.

Each task carries its :class:`~hvff_gym.bench.runner.Task` (the workspace itself, the policy
spec, the trial and its seed) and nothing else: the worker imports :mod:`hvff_gym` (which
registers the envs; a registration made in the driver does not reach a Ray worker), builds
the env and the policy from the task and keeps them for the next task, as a process-pool
worker does (:func:`hvff_gym.bench.runner.run_episode`). So the rows do not depend on the
backend, the worker or the order, and equal the process pool's in every non-timing column.

What the driver's process pool hands its workers reaches Ray's through the task's runtime
environment (:func:`runtime_env`): the driver's ``sys.path`` entries outside the Python
installation (the repository, a plugin's folder) as ``PYTHONPATH``, every ``HVFF_*``
variable, ``HVFF_GYM_MODELS`` set to where the driver finds the shipped models
(:func:`hvff_gym.bench.registry.models_dir`), one thread for torch and OpenMP, and the
driver's working directory (for a relative ``ppo:<model.zip>``). On a cluster of several
machines those paths must exist on every node (the same checkout, or ``HVFF_GYM_MODELS``
pointing at a shared folder) and ``hvff_gym`` must be installed there.

Faults: a task whose worker dies (killed, out of memory) is run again by Ray, up to
:data:`MAX_RETRIES` times; a retried episode starts from its seed, so its row is the one it
would have given. Only the successful attempt's result is ever returned, once per task. An
episode that raises is an ``error`` row already inside the worker
(:func:`hvff_gym.bench.runner.error_run`, not retried: it would raise again); a task that
Ray gives up on (the worker died on every attempt) becomes one too, with Ray's error.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import sysconfig
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hvff_gym.bench.metrics import EpisodeRun
from hvff_gym.bench.registry import MODELS_DIR_ENV, models_dir
from hvff_gym.bench.runner import WORKER_THREAD_VARIABLES, Task, _run_task, error_run

MAX_RETRIES = 3
"""Attempts Ray makes after a task's worker died, before the episode is an ``error`` row."""

INSTALL_HINT = "pip install 'hvff-gym[ray]'"
"""How to get Ray core (not ``ray[rllib]``, which pins another gymnasium)."""


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise ImportError(f"--backend ray needs Ray: {INSTALL_HINT}") from exc
    return ray


def ray_available() -> bool:
    """Whether Ray can be imported here."""
    try:
        _import_ray()
    except ImportError:
        return False
    return True


def _installation_paths() -> set[Path]:
    """The folders of the Python installation (stdlib, site-packages): a worker has them."""
    found = {Path(sys.prefix), Path(sys.base_prefix), Path(sys.exec_prefix)}
    for name in ("stdlib", "platstdlib", "purelib", "platlib"):
        path = sysconfig.get_paths().get(name)
        if path:
            found.add(Path(path))
    return {p.resolve() for p in found}


def _driver_paths() -> list[str]:
    """The driver's ``sys.path`` folders outside the Python installation, in order."""
    installation = _installation_paths()
    out = []
    for entry in sys.path:
        if not entry or not os.path.isdir(entry):
            continue
        path = Path(entry).resolve()
        if any(path == p or p in path.parents for p in installation):
            continue
        if str(path) not in out:
            out.append(str(path))
    return out


def runtime_env() -> dict[str, Any]:
    """The runtime environment of every episode task (see the module docstring)."""
    env_vars = {k: v for k, v in os.environ.items() if k.startswith("HVFF_")}
    env_vars[MODELS_DIR_ENV] = str(models_dir().resolve())
    paths = _driver_paths()
    inherited = os.environ.get("PYTHONPATH")
    if inherited:
        paths += [p for p in inherited.split(os.pathsep) if p and p not in paths]
    if paths:
        env_vars["PYTHONPATH"] = os.pathsep.join(paths)
    for name in WORKER_THREAD_VARIABLES:
        env_vars[name] = "1"
    return {"env_vars": env_vars}


def run_remote(task: Task, cwd: str) -> EpisodeRun:
    """One episode in a Ray worker: :func:`hvff_gym.bench.runner._run_task` (an exception
    in it is the episode's ``error`` row), from the driver's working directory if this
    machine has it."""
    if os.path.isdir(cwd) and os.getcwd() != cwd:
        os.chdir(cwd)
    return _run_task(task)


def _died(task: Task, exc: BaseException) -> EpisodeRun:
    return error_run(
        task,
        f"Ray gave the episode up after {MAX_RETRIES} retries: {type(exc).__name__}: {exc}",
    )


@contextlib.contextmanager
def session(jobs: int | None, address: str | None) -> Iterator[Any]:
    """The ``ray`` module, initialised for the ``with`` block.

    Without ``address``, the Ray instance this process has initialised is used, or else a
    local one with ``jobs`` CPUs (None: all of this machine's) is started and shut down at
    the end; with ``address`` that cluster is joined (``ray.init(address=...)``; ``"auto"``
    finds one started here with ``ray start --head``). The caller's SIGTERM handler
    survives ``ray.init``. ``baselines.sweep`` starts its Ray the same way.

    Raises:
        ImportError: without Ray installed (the message says how to install it).
    """
    ray = _import_ray()
    started_here = not ray.is_initialized()
    if started_here:
        # Workers' own output goes to Ray's session logs (/tmp/ray/session_latest/logs), not
        # to the driver's stderr: Ray's shutdown of idle workers prints noise there, and an
        # episode's error is in its row anyway.
        sigterm = signal.getsignal(signal.SIGTERM)
        if address is None:
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
        # ray.init replaces the driver's SIGTERM handler (a stack dump, then exit 1 or an
        # abort); a caller's own (hvff-bench's: one line, exit 143) is put back, and the
        # finally below still shuts Ray down.
        if callable(sigterm) and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, sigterm)
    try:
        yield ray
    finally:
        if started_here:
            ray.shutdown()


def completed(
    tasks: list[Task], jobs: int, address: str | None
) -> Iterator[tuple[int, EpisodeRun]]:
    """Every task's ``(index, run)`` as its Ray task finishes.

    Ray is started or joined by :func:`session`: without ``address`` a local instance with
    ``jobs`` CPUs (or the one this process has initialised), with ``address`` that cluster,
    whose CPUs decide how many episodes run at once.

    Raises:
        ImportError: without Ray installed (the message says how to install it).
    """
    with session(jobs, address) as ray:
        episode = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(
            run_remote
        ).options(runtime_env=runtime_env())
        cwd = os.getcwd()
        refs = {episode.remote(task, cwd): i for i, task in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                i = refs[ref]
                try:
                    run = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    run = _died(tasks[i], exc)
                yield i, run
