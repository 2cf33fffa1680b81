"""Third-party policies for the plugin tests (imported by dotted path, ``bench_plugin:...``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies import PathFollowerPolicy


class FromEnvPolicy:
    """Wraps the oracle, built with ``from_env(env)``."""

    def __init__(self, inner: PathFollowerPolicy) -> None:
        self.inner = inner

    @classmethod
    def from_env(cls, env: gym.Env) -> FromEnvPolicy:
        """Build from the env, as the scripted policies do."""
        return cls(PathFollowerPolicy.from_env(env))

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Delegate."""
        self.inner.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Delegate."""
        return self.inner.act(observation, info)


class KnownMapPolicy:
    """Built from the known map alone; spins in place, so every episode times out."""

    def __init__(self, known_map: KnownMap) -> None:
        self.known_map = known_map

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Nothing to forget."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Turn on the spot."""
        return np.array([-1.0, 1.0], dtype=np.float32)


class NoAct:
    """Lacks ``act``: rejected before anything runs."""

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Nothing."""


class TorchPolicy:
    """Runs a torch forward pass big enough for intra-op threads at every reset, then spins
    in place (every episode times out): a policy that uses OpenMP inside a worker."""

    def __init__(self, known_map: KnownMap) -> None:
        import torch  # only this policy needs torch

        self.torch = torch
        self.layer = torch.nn.Linear(256, 256)
        self.batch = torch.ones(512, 256)

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """One forward pass (an OpenMP parallel region when torch has several threads)."""
        with self.torch.no_grad():
            self.last_sum = float(self.layer(self.batch).sum())

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Turn on the spot."""
        return np.array([-1.0, 1.0], dtype=np.float32)


def torch_threads() -> int:
    """``torch.get_num_threads()`` where this runs (a worker of the benchmark's pool)."""
    import torch

    return int(torch.get_num_threads())


def environment_variable(name: str) -> str | None:
    """``os.environ.get(name)`` where this runs (a worker of the benchmark's pool)."""
    import os

    return os.environ.get(name)


class CrashingPolicy(KnownMapPolicy):
    """Spins like :class:`KnownMapPolicy`, but raises at the 5th step of trial 1 (seed 1)."""

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Count the steps of this episode; the runner passes the trial's seed."""
        self.steps = 0
        self.seed_value = seed

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Raise at the 5th step of the episode seeded 1, else spin."""
        self.steps += 1
        if self.steps == 5 and getattr(self, "seed_value", None) == 1:
            raise ValueError("sensor fault in the plugin")
        return super().act(observation, info)


class DyingPolicy(KnownMapPolicy):
    """Ends its process at the first step, as an out-of-memory kill would."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Exit the process without a word."""
        import os

        os._exit(3)


class LegacyResetPolicy:
    """The plugin contract before ``reset(..., seed=)``: ``seed(s)``, then ``reset(obs, info)``.

    Drives straight ahead (``[1, 1]``) in the trial whose seed it was given last and spins in
    place in every other, so the benchmark's outcome shows whether ``seed`` reached it.
    """

    def __init__(self, known_map: KnownMap) -> None:
        self.known_map = known_map
        self.seeds: list[int] = []
        self.resets = 0
        self.drive_on_seed = 0

    def seed(self, seed: int) -> None:
        """Record the trial's seed (the old runner called this before ``reset``)."""
        self.seeds.append(seed)

    def reset(self, observation: np.ndarray, info: dict[str, Any]) -> None:
        """The old signature: no ``seed``."""
        self.resets += 1

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Straight ahead if the last seed was ``drive_on_seed``, else turn on the spot."""
        if self.seeds and self.seeds[-1] == self.drive_on_seed:
            return np.array([1.0, 1.0], dtype=np.float32)
        return np.array([-1.0, 1.0], dtype=np.float32)


PID_DIR_VARIABLE = "HVFF_BENCH_TEST_PID_DIR"
"""Where :class:`SlowSpinningPolicy` says which process runs which episode (if set)."""


class SlowSpinningPolicy(KnownMapPolicy):
    """Spins like :class:`KnownMapPolicy` (every episode times out). With
    ``$HVFF_BENCH_TEST_PID_DIR`` set, each reset creates ``<that folder>/<pid>-<seed>`` and
    each step sleeps 1 ms, so that a test knows which worker runs which episode and has the
    time to kill it in the middle of one."""

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Announce the episode, if asked to."""
        import os
        from pathlib import Path

        folder = os.environ.get(PID_DIR_VARIABLE)
        self.slow = bool(folder)
        if folder:
            Path(folder, f"{os.getpid()}-{seed}").touch()

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Turn on the spot, 1 ms late if announced."""
        if getattr(self, "slow", False):
            import time

            time.sleep(0.001)
        return super().act(observation, info)


class CountingOracle(FromEnvPolicy):
    """The oracle, declaring the known-map track, reporting counters and two plans as the
    HVFF policies will (the contract's keys): in the trial seeded 1 every step counts as a
    fallback step, in the others none; half the steps (rounded down) as planner steps."""

    information = "known-map"
    planner = "global"
    PLANS = ((1.0, 1.0), (2.0, 2.0))

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Count this episode's steps from zero."""
        super().reset(observation, info, seed=seed)
        self.steps = 0
        self.seed_value = seed

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Count, then the oracle's action."""
        self.steps += 1
        return super().act(observation, info)

    def episode_counters(self) -> dict[str, int]:
        """Every key of the contract."""
        fallback = self.steps if self.seed_value == 1 else 0
        return {
            "replans": 2,
            "stalls": 1,
            "sensed_replans": 0,
            "fallback_steps": fallback,
            "planner_steps": self.steps // 2,
        }

    def plan_history(self) -> list[Any]:
        """Two plans of one virtual goal each."""
        from hvff_gym.policies.base import PlanSummary

        return [PlanSummary(virtual_goals=(p,)) for p in self.PLANS]


class MisdeclaredPolicy(KnownMapPolicy):
    """Declares a track outside the vocabulary: refused before anything runs."""

    information = "lidar"


class InterruptedPolicy(FromEnvPolicy):
    """The oracle, until the episode of seed 1 starts: there Ctrl-C arrives (a
    ``KeyboardInterrupt`` raised in the process that runs it; use ``--jobs 1``)."""

    def reset(
        self, observation: np.ndarray, info: dict[str, Any], *, seed: int | None = None
    ) -> None:
        """Raise ``KeyboardInterrupt`` for seed 1."""
        if seed == 1:
            raise KeyboardInterrupt
        super().reset(observation, info, seed=seed)
