"""Run the episodes: one task per (workspace, policy, trial), serially or over processes.

Trial k is ``env.reset(seed=S + k)`` with the env's default start jitter and sensor. Each
process keeps its env and policy per (workspace, policy) and calls ``policy.reset`` at every
episode, so a policy's ``reset`` must forget the previous episode; with that, and the env's
determinism, results do not depend on which process ran which trial, and ``--jobs`` changes
nothing but the timings. Results are returned sorted by (workspace, policy, trial) in the
order given.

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

import math
import multiprocessing
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.context import BaseContext
from typing import Any

import gymnasium as gym
import numpy as np

from hvff_gym.bench.metrics import Episode, EpisodeRun, smoothness_rad_per_m
from hvff_gym.bench.registry import WorkspaceSpec, make_env, make_policy
from hvff_gym.envs import unwrap
from hvff_gym.policies.base import Policy
from hvff_gym.policies.oracle import shortest_feasible_length_m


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
            _REFERENCES[key] = shortest_feasible_length_m(spec.workspace, start_xy)
        except ValueError:
            _REFERENCES[key] = None
    return _REFERENCES[key]


def _initial_plan(policy: Policy) -> tuple[list[tuple[float, float]],
                                           tuple[tuple[float, float], tuple[float, float]] | None]:
    """HVFF's virtual goals and virtual obstacle as planned at reset (empty for others)."""
    plan = getattr(policy, "plan", None)
    goals = [(float(x), float(y)) for x, y in getattr(plan, "virtual_goals", ())]
    vo = getattr(plan, "virtual_obstacle", None)
    segment = None
    if vo is not None:
        (ax, ay), (bx, by) = vo.segment
        segment = ((float(ax), float(ay)), (float(bx), float(by)))
    return goals, segment


def run_episode(task: Task) -> EpisodeRun:
    """Run one episode and measure it (see :class:`~hvff_gym.bench.metrics.Episode`)."""
    env, policy = _env_and_policy(task)
    obs, info = env.reset(seed=task.seed)
    seed_policy = getattr(policy, "seed", None)
    if callable(seed_policy):
        seed_policy(task.seed)  # a GA's run is seeded by the trial, as the env is
    policy.reset(obs, info)
    x0, y0, h0 = (float(v) for v in info["pose"])
    goals, segment = _initial_plan(policy) if task.trial == 0 else ([], None)
    poses = [(x0, y0, h0)]
    decision_ms: list[float] = []
    terminated = truncated = touched = False
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(obs, info)
        decision_ms.append((time.perf_counter() - t0) * 1e3)
        obs, _, terminated, truncated, info = env.step(action)
        touched = touched or bool(info["collision"])
        x, y, h = info["pose"]
        poses.append((float(x), float(y), float(h)))
    reached = bool(info["is_success"])
    outcome = "collision" if touched else "success" if reached else "timeout"
    path_m = float(info["path_length_m"])
    goal_radius_m = float(unwrap(env).goal_radius_m)
    reference = None
    efficiency = None
    if outcome == "success":
        full = _reference_length_m(task.workspace, (x0, y0))
        if full is not None:
            reference = full - goal_radius_m
            efficiency = reference / path_m if path_m > 0 else None
    track = np.asarray(poses)
    times = np.asarray(decision_ms)
    episode = Episode(
        workspace=task.workspace.key, policy=task.policy, trial=task.trial, seed=task.seed,
        start_x_m=x0, start_y_m=y0, start_heading_rad=h0, outcome=outcome,
        steps=len(decision_ms), path_length_m=path_m, reference_length_m=reference,
        path_efficiency=efficiency,
        time_to_goal_s=float(info["time_s"]) if outcome == "success" else None,
        smoothness_rad_per_m=smoothness_rad_per_m(track[:, 2], path_m),
        min_clearance_m=float(info["min_clearance_m"]),
        final_distance_m=float(info["distance_to_goal"]),
        decision_ms_median=float(np.median(times)) if times.size else math.nan,
        decision_ms_p99=float(np.percentile(times, 99)) if times.size else math.nan,
    )
    trajectory = track[:, :2] if task.trial == 0 else np.zeros((0, 2))
    return EpisodeRun(episode=episode, decision_ms=times.astype(np.float32),
                      trajectory=trajectory, virtual_goals=goals, virtual_obstacle=segment)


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
    return (f"workspace '{task.workspace.key}', policy '{task.policy}', trial {task.trial}, "
            f"seed {task.seed}")


def _run_task(task: Task) -> EpisodeRun:
    """:func:`run_episode`, its failure as an :class:`EpisodeError` naming the task."""
    try:
        return run_episode(task)
    except Exception as exc:
        raise EpisodeError(describe(task), f"{type(exc).__name__}: {exc}",
                           traceback.format_exc()) from None


def make_tasks(workspaces: list[WorkspaceSpec], policies: list[str], trials: int,
               seed: int) -> list[Task]:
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
    return ProcessPoolExecutor(max_workers=jobs, mp_context=pool_context(),
                               initializer=_init_worker, initargs=(dict(os.environ),))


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
                    raise EpisodeError(describe(tasks[i]) + " (or another one running then)",
                                       "a worker process died (killed, out of memory, or a "
                                       "crash in native code)") from None
                yield i, run
        finally:
            for future in futures:  # on a failure, do not run the rest first
                future.cancel()


def run_tasks(tasks: list[Task], jobs: int,
              progress: Callable[[EpisodeRun], None] | None = None) -> list[EpisodeRun]:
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
