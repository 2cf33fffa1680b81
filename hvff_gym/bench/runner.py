"""Run the episodes: one task per (workspace, policy, trial), serially or over processes.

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
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.context import BaseContext
from typing import Any

import gymnasium as gym
import numpy as np

from hvff_gym.bench.metrics import EpisodeRun, measure
from hvff_gym.bench.registry import WorkspaceSpec, make_env, make_policy
from hvff_gym.envs import unwrap
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.policies.base import PlanSummary, Policy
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
# per episode. Keyed by (workspace name, policy spec); small, a process sees few pairs.
_ENVS: dict[str, gym.Env] = {}
_POLICIES: dict[tuple[str, str], Policy] = {}


def _env_and_policy(task: Task) -> tuple[gym.Env, Policy]:
    key = task.workspace.key
    if key not in _ENVS:
        _ENVS[key] = make_env(task.workspace)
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
    with the trial's seed) and measure it (:func:`~hvff_gym.bench.metrics.measure`)."""
    env, policy = _env_and_policy(task)
    unwrapped = unwrap(env)
    run = rollout(env, policy, seed=task.seed)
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
    )
    decision_ms = run.decision_ms.astype(np.float32)
    if task.trial != 0:  # the figures draw trial 0 only
        return EpisodeRun(episode=episode, decision_ms=decision_ms)
    plan = run.initial_plan or PlanSummary()
    return EpisodeRun(
        episode=episode,
        decision_ms=decision_ms,
        trajectory=run.poses[:, :2],
        virtual_goals=list(plan.virtual_goals),
        virtual_obstacle=plan.virtual_obstacle_segment,
    )


class EpisodeError(RuntimeError):
    """An episode failed: which one, the original error, and where it was raised.

    Raised by :func:`run_tasks` in the parent process, whichever process ran the episode,
    instead of the pool's own exception (picklable, so it crosses from a worker intact).

    Attributes:
        task: ``workspace 'X', policy 'Y', trial k, seed s``.
        error: ``<ExceptionType>: <message>`` of the original error.
        details: The original traceback as text (the policy's frames), or a note.
    """

    def __init__(self, task: str, error: str, details: str = "") -> None:
        super().__init__(f"episode failed: {task}: {error}")
        self.task = task
        self.error = error
        self.details = details

    def __reduce__(self) -> tuple[Any, ...]:
        return (EpisodeError, (self.task, self.error, self.details))


def describe(task: Task) -> str:
    """``workspace 'X', policy 'Y', trial k, seed s``: a task as error messages name it."""
    return (
        f"workspace '{task.workspace.key}', policy '{task.policy}', trial {task.trial}, "
        f"seed {task.seed}"
    )


def _run_task(task: Task) -> EpisodeRun:
    """:func:`run_episode`, its failure as an :class:`EpisodeError` naming the task."""
    try:
        return run_episode(task)
    except Exception as exc:
        raise EpisodeError(
            describe(task), f"{type(exc).__name__}: {exc}", traceback.format_exc()
        ) from None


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
    """Give a fresh worker the parent's environment, with one thread for torch.

    multiprocessing hands every new worker the parent's ``sys.path`` and working directory
    (so a ``package.module:Class`` plugin found through them imports), but not its
    environment: the forkserver's is the parent's at the time it started, perhaps long
    before this pool. So the parent's (e.g. ``HVFF_GYM_MODELS``) is applied here, before any
    task imports a policy, with :data:`WORKER_THREAD_VARIABLES` set to 1 before torch is
    imported; if something imported torch already, ``torch.set_num_threads(1)`` does it.
    """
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


def _completed(tasks: list[Task], jobs: int) -> Iterator[tuple[int, EpisodeRun]]:
    if jobs == 1:
        for i, task in enumerate(tasks):
            yield i, _run_task(task)
        return
    with worker_pool(jobs) as pool:
        futures = {pool.submit(_run_task, t): i for i, t in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                i = futures[future]
                try:
                    run = future.result()
                except BrokenProcessPool:
                    raise EpisodeError(
                        describe(tasks[i]) + " (or another one running then)",
                        "a worker process died (killed, out of memory, or a crash in native code)",
                    ) from None
                yield i, run
        finally:
            for future in futures:  # on a failure, do not run the rest first
                future.cancel()


def run_tasks(
    tasks: list[Task], jobs: int, progress: Callable[[EpisodeRun], None] | None = None
) -> list[EpisodeRun]:
    """Run every task on ``jobs`` processes (in this process if 1); results in task order.

    Args:
        tasks: From :func:`make_tasks`.
        jobs: Number of worker processes, >= 1.
        progress: Called with each finished episode (e.g. to advance a progress bar).

    Raises:
        EpisodeError: the first episode that raised (the others not yet started are
            cancelled), naming it and the original error.
    """
    if jobs < 1:
        raise ValueError(f"run_tasks: jobs must be >= 1, got {jobs}")
    results: list[EpisodeRun | None] = [None] * len(tasks)
    for i, run in _completed(tasks, min(jobs, max(1, len(tasks)))):
        results[i] = run
        if progress is not None:
            progress(run)
    return [r for r in results if r is not None]
