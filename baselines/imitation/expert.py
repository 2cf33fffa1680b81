"""The oracle as DAgger's expert: it labels states that the student, not it, drove into.

:class:`~hvff_gym.policies.oracle.PathFollowerPolicy` plans once per episode and tracks the
plan. When another policy drives, the robot leaves that plan; the tracker's progress point
then lags or lies far off, and its command no longer says what the oracle would do from
here. :class:`OracleLabeller` re-plans from the current pose whenever the robot is more
than ``replan_distance_m`` from the progress point, so every label is the oracle's command
on a plan through the state actually visited.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.oracle import PathFollowerPolicy

DEFAULT_REPLAN_DISTANCE_M = 0.35
"""Distance from the plan beyond which the labeller re-plans [m]: below the oracle's
0.25 m margin plus its 0.4 m lookahead, above the tracker's own cross-track error."""


class OracleLabeller:
    """Oracle labels for the states of any driver, built per episode from the env.

    The oracle reads the env's *full* workspace (``env.unwrapped.workspace``): it is built
    anew at every :meth:`reset`, so on ``HVFF-Random-v0`` it plans on the map of the
    episode's workspace.

    Args:
        env: The navigation env (any wrapper; ``env.unwrapped`` is read).
        replan_distance_m: Re-plan when the robot is farther than this from the plan [m].
    """

    information: ClassVar[Information] = "full-map"
    planner: ClassVar[Planner] = "global"

    def __init__(self, env: gym.Env, replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M) -> None:
        if not (math.isfinite(replan_distance_m) and replan_distance_m > 0):
            raise ValueError(
                f"OracleLabeller: replan_distance_m must be > 0, got {replan_distance_m!r}"
            )
        self.env = env
        self.replan_distance_m = float(replan_distance_m)
        self.replans = 0
        """Re-plans since construction."""
        self.oracle: PathFollowerPolicy | None = None

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Build the oracle on the current workspace and plan from ``info["pose"]``."""
        self.oracle = PathFollowerPolicy.from_env(self.env)
        self.oracle.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The oracle's action at ``info["pose"]``, re-planning first if off the plan.

        Raises:
            RuntimeError: before :meth:`reset`.
        """
        oracle = self.oracle
        if oracle is None:
            raise RuntimeError("OracleLabeller.act called before reset(observation, info)")
        action = oracle.act(observation, info)
        x, y, _ = info["pose"]
        px, py = oracle.tracker.point_at(oracle.tracker.progress_m)
        if math.hypot(x - px, y - py) > self.replan_distance_m:
            try:
                oracle.reset(observation, info)
            except ValueError:  # no plan from here (pressed into an obstacle): keep the old
                return action
            self.replans += 1
            action = oracle.act(observation, info)
        return action

    def state(self) -> dict[str, Any]:
        """Counters for run records."""
        return {"replans": self.replans}
