"""Training wrappers for the navigation envs.

:class:`ExploringStarts` starts a share of the episodes at a random free pose instead of
the workspace's start, so that a learner sees the whole workspace early (the "exploring
starts" of Sutton and Barto, the uniform-start end of Florensa et al.'s reverse
curriculum). It is a training aid: benchmarks evaluate from the workspace's own start.
rl-zoo3 can apply it from a hyperparameter file::

    env_wrapper: [{"hvff_gym.envs.wrappers.ExploringStarts": {"probability": 0.5}}]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from hvff_gym._config import is_real
from hvff_gym.envs.unwrap import unwrap
from hvff_gym.planning.distance_field import GoalDistanceField

if TYPE_CHECKING:
    from hvff_gym.envs.navigation import NavigationEnv

_MAX_DRAWS = 10_000


class ExploringStarts(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """With probability ``probability``, begin an episode at a uniformly drawn free pose.

    The pose is drawn from the env's own ``np_random`` (so ``reset(seed=k)`` stays
    deterministic): a position uniform over the field whose clearance to every obstacle and
    wall is at least the robot radius plus ``margin_m``, from which the goal is reachable
    and at least ``min_goal_distance_m`` away along a collision-free path, and a uniform
    heading. Otherwise, and whenever ``reset`` is given ``options``, the env starts as usual.
    ``info["exploring_start"]`` says which happened.

    Args:
        env: A fixed-workspace env (``HVFF-<Name>-v0``, ``HVFF-Custom-v0``); not
            ``HVFF-Random-v0``, whose starts are random already and whose workspace changes
            at every reset.
        probability: Share of episodes with a drawn start, in ``[0, 1]``.
        margin_m: Clearance beyond the robot radius at the drawn start [m], >= 0.
        min_goal_distance_m: Least path length from the drawn start to the goal [m], >= 0.

    Raises:
        ValueError: for a parameter out of range.
        TypeError: for an env that is not a fixed-workspace navigation env.
    """

    def __init__(
        self,
        env: gym.Env,
        probability: float = 0.5,
        margin_m: float = 0.15,
        min_goal_distance_m: float = 1.0,
    ) -> None:
        super().__init__(env)
        from hvff_gym.envs.navigation import NavigationEnv
        from hvff_gym.envs.random_nav import RandomNavigationEnv

        inner = env.unwrapped
        if not isinstance(inner, NavigationEnv) or isinstance(inner, RandomNavigationEnv):
            raise TypeError(
                f"ExploringStarts wraps a fixed-workspace NavigationEnv "
                f"(HVFF-<Name>-v0, HVFF-Custom-v0), got {type(inner).__name__}"
            )
        for name, value, high in (
            ("probability", probability, 1.0),
            ("margin_m", margin_m, math.inf),
            ("min_goal_distance_m", min_goal_distance_m, math.inf),
        ):
            if not (is_real(value) and 0.0 <= value <= high):  # numpy too; bools, NaN never
                raise ValueError(f"ExploringStarts: {name} must be in [0, {high:g}], got {value!r}")
        self.probability = float(probability)
        self.margin_m = float(margin_m)
        self.min_goal_distance_m = float(min_goal_distance_m)
        self._field: GoalDistanceField | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset as usual, then, with probability ``probability``, move the start."""
        obs, info = self.env.reset(seed=seed, options=options)
        inner = unwrap(self.env)
        rng = inner.np_random
        if options or rng.random() >= self.probability:
            info["exploring_start"] = False
            return obs, info
        x, y, heading_deg = self._draw(inner, rng)
        obs, info = self.env.reset(options={"start": (x, y, heading_deg)})
        info["exploring_start"] = True
        return obs, info

    def _draw(self, inner: NavigationEnv, rng: np.random.Generator) -> tuple[float, float, float]:
        ws = inner.workspace
        if self._field is None or self._field.goal_xy != inner.goal_xy:
            self._field = GoalDistanceField(ws.scene(), inner.goal_xy)
        field = self._field
        w, h = ws.size_m
        need = ws.robot_radius_m + self.margin_m
        for _ in range(_MAX_DRAWS):
            x = float(rng.uniform(need, w - need))
            y = float(rng.uniform(need, h - need))
            if inner.world.caster.min_distance(x, y) < need or not inner.is_free(x, y):
                continue
            d = field.distance_m(x, y)
            if math.isfinite(d) and d >= max(self.min_goal_distance_m, inner.goal_radius_m):
                return x, y, float(rng.uniform(-180.0, 180.0))
        raise RuntimeError(
            f"ExploringStarts: no free start found in {_MAX_DRAWS} draws in "
            f"workspace {ws.name!r}; lower margin_m or min_goal_distance_m"
        )
