"""Run the episodes: one task per (workspace, policy, trial), serially, over processes, or as
Ray tasks (:mod:`hvff_gym.bench.ray_backend`).

Trial k is ``env.reset(seed=S + k)`` with the env's default start jitter and sensor, and
``policy.reset(obs, info, seed=S + k)``. Each process keeps its env and policy per
(workspace, policy) and calls ``policy.reset`` at every episode, so a policy's ``reset``
must forget the previous episode; with that, and the env's determinism, results do not
depend on which process ran which trial, and ``--jobs`` changes nothing but the timings.
Results are returned sorted by (workspace, policy, trial) in the order given.

The worker processes start from a clean interpreter (``forkserver``, else ``spawn``), never
by ``fork``: once torch (or any OpenMP user) has run a parallel region in the parent, a
forked child hangs in OpenMP's barrier. A fresh worker gets what a forked one had
inherited: the parent's ``sys.path`` (so a ``package.module:Class`` plugin found through it
imports), working directory and environment, with ``OMP_NUM_THREADS`` and
``MKL_NUM_THREADS`` set to 1 before torch is imported, since the ``jobs`` workers share the
cores (see :func:`worker_pool`). As with ``spawn``, a script that calls the benchmark needs
an ``if __name__ == "__main__":`` guard: each worker imports the parent's main module.

Nothing ends a run early. An episode that raises is an ``error`` row (:func:`error_run`: its
traceback in the ``error`` column), wherever it ran. A worker that dies breaks the process
pool and the episodes in flight with it: they run again in a fresh pool, and if a worker
dies there too, one at a time, so that only the episode under which a worker keeps dying
becomes an ``error`` row (:func:`_completed`); every other episode finishes exactly once.
Only an interrupt does: the workers ignore Ctrl-C (a terminal sends it to them too), and the
parent, where it raises, terminates them (:func:`_in_pool`) and lets it propagate.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import traceback
from collections import OrderedDict
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.context import BaseContext

import gymnasium as gym
import numpy as np

from hvff_gym.bench.metrics import Episode, EpisodeRun, MovingProximity, measure, plans_of
from hvff_gym.bench.registry import WorkspaceSpec, make_env, make_policy
from hvff_gym.envs import unwrap
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.policies.base import Policy
from hvff_gym.policies.rollout import rollout


@dataclass(frozen=True)
class Task:
    """One episode to run.

    Attributes:
        workspace: The resolved workspace.
        policy: The policy spec.
        trial: Trial index k.
        seed: ``S + k``.
    """

    workspace: WorkspaceSpec
    policy: str
    trial: int
    seed: int


# Per-process caches: building HVFF's Step II or loading a model once per process, not once
# per episode. Keyed by (workspace name, policy spec).
_ENVS: OrderedDict[str, gym.Env] = OrderedDict()
_POLICIES: dict[tuple[str, str], Policy] = {}

CACHED_WORKSPACES = 8
"""Workspaces whose env and policies a process keeps, the least recently used dropped first.
Tasks arrive workspace by workspace (:func:`make_tasks`), so a process rarely returns to a
dropped one; without a bound a run over a thousand maps (``--procedural 200`` at five
``--unknown-fraction`` values) kept a thousand envs and their policies in every process
(about 1.7 MB each with the default policies, before their episodes' caches)."""


def _env_and_policy(task: Task) -> tuple[gym.Env, Policy]:
    key = task.workspace.key
    if key in _ENVS:
        _ENVS.move_to_end(key)
    else:
        _ENVS[key] = make_env(task.workspace)
        while len(_ENVS) > CACHED_WORKSPACES:
            dropped, old = _ENVS.popitem(last=False)
            for pair in [pair for pair in _POLICIES if pair[0] == dropped]:
                del _POLICIES[pair]
            old.close()
    env = _ENVS[key]
    if (key, task.policy) not in _POLICIES:
        _POLICIES[key, task.policy] = make_policy(task.policy, env)
    return env, _POLICIES[key, task.policy]


_REFERENCES: dict[tuple[str, float, float], float | None] = {}


def _reference_length_m(spec: WorkspaceSpec, start_xy: tuple[float, float]) -> float | None:
    """The oracle's shortest feasible length from ``start_xy`` [m], None if it has none."""
    key = (spec.key, *start_xy)
    if key not in _REFERENCES:
        try:
            ws = spec.workspace
            _REFERENCES[key] = shortest_feasible_length_m(
                ws.scene(), start_xy, (ws.goal.x, ws.goal.y)
            )
        except ValueError:
            _REFERENCES[key] = None
    return _REFERENCES[key]


def run_episode(task: Task) -> EpisodeRun:
    """Run one episode (:func:`~hvff_gym.policies.rollout.rollout`, env and policy seeded
    with the trial's seed) and measure it (:func:`~hvff_gym.bench.metrics.measure`); in a
    workspace with moving obstacles also the robot's distance to them after every step
    (:class:`~hvff_gym.bench.metrics.MovingProximity`)."""
    env, policy = _env_and_policy(task)
    unwrapped = unwrap(env)
    # Only where obstacles move: a static workspace's rollout stays as it was.
    proximity = MovingProximity(unwrapped.world) if unwrapped.world.moving is not None else None
    run = rollout(env, policy, seed=task.seed, on_step=proximity)
    full_reference_m = None
    if run.outcome == "success":
        x0, y0 = (float(v) for v in run.poses[0, :2])
        full_reference_m = _reference_length_m(task.workspace, (x0, y0))
    episode = measure(
        run,
        workspace=task.workspace.key,
        policy=task.policy,
        trial=task.trial,
        seed=task.seed,
        goal_radius_m=float(unwrapped.goal_radius_m),
        full_reference_length_m=full_reference_m,
        max_speed_mps=float(unwrapped.drive.max_wheel_speed_mps),
        proximity=proximity,
    )
    decision_ms = run.decision_ms.astype(np.float32)
    if task.trial != 0:  # the figures draw trial 0 only
        return EpisodeRun(episode=episode, decision_ms=decision_ms)
    return EpisodeRun(
        episode=episode,
        decision_ms=decision_ms,
        trajectory=run.poses[:, :2],
        plans=plans_of(run),
        moving_paths=np.zeros((0, 0, 2)) if proximity is None else proximity.paths(),
    )


def name_episode(workspace: str, policy: str, trial: int, seed: int) -> str:
    """``workspace 'X', policy 'Y', trial k, seed s``: an episode as error messages name it."""
    return f"workspace '{workspace}', policy '{policy}', trial {trial}, seed {seed}"


def describe(task: Task) -> str:
    """A task as error messages name it (:func:`name_episode`)."""
    return name_episode(task.workspace.key, task.policy, task.trial, task.seed)


def error_run(task: Task, error: str) -> EpisodeRun:
    """The :class:`EpisodeRun` of a task that raised: an ``error`` row naming it, with
    ``error`` (a traceback or a reason) in the row's ``error`` column."""
    episode = Episode.failed(
        workspace=task.workspace.key,
        policy=task.policy,
        trial=task.trial,
        seed=task.seed,
        error=error,
    )
    return EpisodeRun(episode=episode, decision_ms=np.zeros(0, dtype=np.float32))


def error_summary(error: str) -> str:
    """The last line of an ``error`` column's traceback: ``<ExceptionType>: <message>``."""
    lines = [line.strip() for line in error.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "unknown error"


def _run_task(task: Task) -> EpisodeRun:
    """:func:`run_episode`; an exception in it becomes the task's :func:`error_run`, with
    the traceback as raised (the policy's frames), so that the rest of the run goes on."""
    try:
        return run_episode(task)
    except Exception:
        return error_run(task, traceback.format_exc())


def make_tasks(
    workspaces: list[WorkspaceSpec], policies: list[str], trials: int, seed: int
) -> list[Task]:
    """Every (workspace, policy, trial), in the report's order."""
    return [Task(w, p, k, seed + k) for w in workspaces for p in policies for k in range(trials)]


WORKER_THREAD_VARIABLES: tuple[str, ...] = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 in every worker: torch (a PPO policy) then runs on one thread per worker."""


def pool_context() -> BaseContext:
    """The start method of the worker processes: ``forkserver``, else ``spawn``, never
    ``fork`` (a forked child of a process that has used OpenMP can hang), as SB3's
    ``SubprocVecEnv`` chooses."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _init_worker(environ: dict[str, str]) -> None:
    """Give a fresh worker the parent's environment, with one thread for torch, and have it
    ignore Ctrl-C.

    multiprocessing hands every new worker the parent's ``sys.path`` and working directory
    (so a ``package.module:Class`` plugin found through them imports), but not its
    environment: the forkserver's is the parent's at the time it started, perhaps long
    before this pool. So the parent's (e.g. ``HVFF_GYM_MODELS``) is applied here, before any
    task imports a policy, with :data:`WORKER_THREAD_VARIABLES` set to 1 before torch is
    imported; if something imported torch already, ``torch.set_num_threads(1)`` does it.

    A terminal sends Ctrl-C's SIGINT to the whole process group: the parent decides what it
    means and stops the workers (:func:`_in_pool`); a worker of its own would print a
    traceback, or take the interrupt for the episode's error.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in list(os.environ):
        if name not in environ:
            del os.environ[name]
    os.environ.update(environ)
    for name in WORKER_THREAD_VARIABLES:
        os.environ[name] = "1"
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def worker_pool(jobs: int) -> ProcessPoolExecutor:
    """A pool of ``jobs`` worker processes started by :func:`pool_context`, each with the
    parent's ``sys.path``, working directory and environment (see :func:`_init_worker`)."""
    return ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=pool_context(),
        initializer=_init_worker,
        initargs=(dict(os.environ),),
    )


WORKER_DIED = (
    "a worker process died while running this episode (killed, out of memory, or a crash "
    "in native code), in a fresh pool too and then alone in one"
)
"""The ``error`` of an episode under which the process backend's workers kept dying."""


def _in_pool(
    tasks: list[Task], indices: list[int], jobs: int, unfinished: list[int]
) -> Iterator[tuple[int, EpisodeRun]]:
    """Run ``tasks[i]`` for ``i`` in ``indices`` on a fresh pool of ``jobs`` workers, yielding
    ``(i, run)`` as they finish. If a worker dies, the pool is broken: every episode that had
    finished is still yielded, and the others are appended to ``unfinished`` in the order of
    ``indices`` (with one worker, the first of them is the one that was running).

    If this is interrupted (Ctrl-C, SIGTERM, or the caller stops iterating), the workers are
    terminated at once rather than left to finish their episodes: they ignore Ctrl-C."""
    with worker_pool(jobs) as pool:
        futures = {pool.submit(_run_task, tasks[i]): i for i in indices}
        yielded: set[int] = set()
        try:
            for future in as_completed(futures):
                try:
                    run = future.result()
                except BrokenProcessPool:
                    break
                yielded.add(futures[future])
                yield futures[future], run
            else:
                return
            # Broken: every future is done now, some of them perhaps successfully.
            for future, i in futures.items():
                if i not in yielded and future.exception() is None:
                    yielded.add(i)
                    yield i, future.result()
            unfinished.extend(i for i in indices if i not in yielded)
        except BaseException:
            _terminate_workers(pool)
            raise
        finally:
            for future in futures:
                future.cancel()


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """SIGTERM to every worker of ``pool`` (``ProcessPoolExecutor.terminate_workers`` from
    Python 3.14 on; its private table of processes before)."""
    terminate = getattr(pool, "terminate_workers", None)
    if callable(terminate):
        terminate()
        return
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        if process.is_alive():
            process.terminate()


def _completed(tasks: list[Task], jobs: int) -> Iterator[tuple[int, EpisodeRun]]:
    """Every task's ``(index, run)`` as it finishes (in this process if ``jobs`` is 1).

    A worker that dies breaks its pool and takes the episodes in flight with it, not only
    its own. Those that had not finished run again in a fresh pool; if a worker dies there
    too, the rest run one at a time in a one-worker pool (a fresh one after each death), so
    that the episode under which a worker dies is known: it is recorded as an ``error``
    (:data:`WORKER_DIED`), and no other episode is lost or run to the end twice.
    """
    if jobs == 1:
        for i, task in enumerate(tasks):
            yield i, _run_task(task)
        return
    retry: list[int] = []
    yield from _in_pool(tasks, list(range(len(tasks))), jobs, retry)
    if not retry:
        return
    alone: list[int] = []
    yield from _in_pool(tasks, retry, jobs, alone)
    while alone:
        rest: list[int] = []
        yield from _in_pool(tasks, alone, 1, rest)
        if not rest:
            return
        yield rest[0], error_run(tasks[rest[0]], WORKER_DIED)
        alone = rest[1:]


BACKENDS: tuple[str, ...] = ("process", "ray")
"""Where the episodes run: a local process pool, or Ray tasks (:mod:`.ray_backend`)."""


def run_tasks(
    tasks: list[Task],
    jobs: int,
    progress: Callable[[EpisodeRun], None] | None = None,
    *,
    backend: str = "process",
    address: str | None = None,
) -> list[EpisodeRun]:
    """Run every task; results in task order, one per task, whichever backend ran it.

    An episode that raises is an ``error`` row (outcome ``"error"``, the traceback in its
    ``error`` column; :func:`error_run`) and the run goes on. A worker that dies costs no
    episode: with the process pool see :func:`_completed`; with Ray its task is retried
    (:mod:`hvff_gym.bench.ray_backend`).

    Args:
        tasks: From :func:`make_tasks`.
        jobs: Number of worker processes, >= 1 (the process pool; in this process if 1), or
            the CPUs of the local Ray instance that ``backend="ray"`` starts without
            ``address``.
        progress: Called with each finished episode (e.g. to advance a progress bar).
        backend: One of :data:`BACKENDS`.
        address: With ``backend="ray"``, the cluster to join (``ray.init(address=...)``);
            None starts a local instance (or uses the one this process has initialised).

    Raises:
        ValueError: for ``jobs < 1``, an unknown backend, or an address without Ray.
        ImportError: for ``backend="ray"`` without Ray installed.
    """
    if jobs < 1:
        raise ValueError(f"run_tasks: jobs must be >= 1, got {jobs}")
    if backend not in BACKENDS:
        raise ValueError(f"run_tasks: unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise ValueError(f"run_tasks: address {address!r} is for backend 'ray' only")
    results: list[EpisodeRun | None] = [None] * len(tasks)
    if backend == "ray":
        from hvff_gym.bench import ray_backend

        completed = ray_backend.completed(tasks, jobs, address)
    else:
        completed = _completed(tasks, min(jobs, max(1, len(tasks))))
    for i, run in completed:
        if results[i] is not None:
            raise RuntimeError(f"run_tasks: {describe(tasks[i])} finished twice")
        results[i] = run
        if progress is not None:
            progress(run)
    missing = [describe(tasks[i]) for i, r in enumerate(results) if r is None]
    if missing:
        raise RuntimeError(f"run_tasks: {len(missing)} episodes never finished: {missing[0]}")
    return [r for r in results if r is not None]
