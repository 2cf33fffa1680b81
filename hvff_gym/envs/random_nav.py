"""RandomNavigationEnv: NavigationEnv on a new procedural workspace every episode."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from hvff_gym._config import coerce_config
from hvff_gym.envs.episode import EPISODE_KEYWORDS, EpisodeConfig, StepOutcome
from hvff_gym.envs.limits import random_max_episode_steps
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.sim.config import DriveConfig
from hvff_gym.workspace import Workspace
from hvff_gym.workspace.moving_procedural import DEFAULT_SPEED_RANGE_MPS, with_moving_obstacles
from hvff_gym.workspace.procedural import GenerationError, ProceduralParams, generate_workspace

_SEED_BOUND = 2**31
"""Workspace seeds are drawn from ``[0, _SEED_BOUND)``."""

MAX_MOVING_OBSTACLES = 20
"""Most ``moving_obstacles`` ``HVFF-Random-v0`` takes (a 16 x 16 m field holds them)."""

MOVING_REDRAWS = 10
"""Workspace seeds a reset tries when the moving obstacles find no place in one."""


def check_moving_arguments(count: Any, speed_mps: Any) -> tuple[int, tuple[float, float]]:
    """Validate ``moving_obstacles`` and ``moving_speed_mps`` of ``HVFF-Random-v0``.

    Returns:
        The count as an int and the speed range as a tuple of floats.

    Raises:
        ValueError: naming the argument, the value and the valid range.
    """
    if not (
        isinstance(count, (int, np.integer))
        and not isinstance(count, bool)
        and 0 <= count <= MAX_MOVING_OBSTACLES
    ):
        raise ValueError(
            f"RandomNavigationEnv(moving_obstacles=...) takes an int in "
            f"[0, {MAX_MOVING_OBSTACLES}] (moving obstacles per workspace; 0: none), "
            f"got {count!r}"
        )
    pair = (
        tuple(speed_mps)
        if isinstance(speed_mps, Sequence) and not isinstance(speed_mps, str)
        else ()
    )
    if not (
        len(pair) == 2
        and all(isinstance(v, (int, float, np.integer, np.floating)) for v in pair)
        and not any(isinstance(v, bool) for v in pair)
        and all(math.isfinite(v) for v in pair)
        and 0.0 < pair[0] <= pair[1] <= 5.0
    ):
        raise ValueError(
            f"RandomNavigationEnv(moving_speed_mps=...) takes (min, max) speeds with "
            f"0 < min <= max <= 5 m/s, e.g. (0.15, 0.5), got {speed_mps!r}"
        )
    return int(count), (float(pair[0]), float(pair[1]))


class RandomNavigationEnv(NavigationEnv):
    """## Description

    :class:`~hvff_gym.envs.navigation.NavigationEnv` on a procedural workspace
    (:func:`hvff_gym.workspace.procedural.generate_workspace`) drawn anew on every
    ``reset``: concave U and V traps, stars, walls with gaps and convex clutter on a
    16 x 16 m field, always solvable through passages at least 1 m wide. For training
    policies that generalise beyond the shipped workspaces.

    ## Action Space, Observation Space, Rewards

    As ``NavigationEnv``; the spaces do not depend on the workspace. The goal-distance
    observation is normalised by the field diagonal, fixed by ``procedural.size_m``.

    ## Starting State

    Each ``reset`` draws a workspace seed from ``np_random`` and generates that workspace
    (``info["workspace_seed"]``; ``generate_workspace(seed, params)`` rebuilds it), then
    jitters its start as ``NavigationEnv`` does. So ``reset(seed=k)`` always gives the same
    workspace and start, and later resets without a seed continue the sequence.
    ``options={"start": ..., "goal": ...}`` apply to the new workspace: to place them in a
    known one, look at ``reset(seed=k)`` first, then pass ``reset(seed=k, options=...)``.
    A reset that raises (an unknown option, a start that does not fit the new workspace)
    leaves the env exactly as it was: the old workspace, episode and ``np_random``.

    ## Episode End

    As ``NavigationEnv``. The step limit is fixed for the field
    (:func:`~hvff_gym.envs.limits.random_max_episode_steps`: 2,800 steps on the default
    16 x 16 m, 6,800 on 40 x 40 m), unless ``gym.make(..., max_episode_steps=N)`` or
    ``max_episode_steps=N`` sets another; ``env.spec.max_episode_steps`` reports it (the
    registered spec cannot, it depends on ``procedural.size_m``).

    ## Arguments

    ```python
    import gymnasium as gym
    import hvff_gym

    env = gym.make("HVFF-Random-v0", procedural={"difficulty": 0.8, "obstacle_count": [4, 8]})
    ```

    - ``procedural``: a :class:`~hvff_gym.workspace.procedural.ProceduralParams` or a dict of
      its fields.
    - every other ``NavigationEnv`` argument except ``workspace``; ``goal_radius_m`` must be
      below ``procedural.min_start_goal_m``.
    - ``unknown_fraction`` marks that share of each new map's obstacles unknown, chosen with
      ``unknown_seed`` if given, else with the map's own seed (``info["workspace_seed"]``),
      so that ``generate_workspace(s, procedural).with_unknown(p, s)`` rebuilds the
      episode's map. The choice draws nothing from ``np_random``: the maps and starts are
      those of ``unknown_fraction=0``, only what the map says differs.
    - ``moving_obstacles``: an int in ``[0, 20]`` (default 0: none, the env as before,
      bitwise). Each new map gets that many moving obstacles
      (:func:`~hvff_gym.workspace.moving_procedural.with_moving_obstacles` with the map's
      seed: lanes across the start-goal line, reflecting velocities and random walks in
      turn, each starting at least 1 m from start and goal, waiting for the robot), so
      ``with_moving_obstacles(generate_workspace(s, procedural), n, s, moving_speed_mps)``
      rebuilds the episode's map (``s = info["workspace_seed"]``); ``info`` then has
      ``collision_moving`` and ``moving_obstacles`` (see ``NavigationEnv``).
      ``gym.make("HVFF-Random-v0", moving_obstacles=3)``.
    - ``moving_speed_mps``: ``(min, max)`` speed of those obstacles [m/s], default
      ``(0.15, 0.5)``, each drawn uniformly.

    ## Version History

    - v0: initial release.

    ## Notes

    - Generating a workspace takes about 20-30 ms (median), so a reset costs as much as a few
      hundred steps; with 2,800-step episodes this is a few percent of training time.
    - Before the first ``reset``, ``workspace`` is the one of seed 0.
    - With ``moving_obstacles``, a map where they find no place (a full field; not met in
      the default 16 x 16 m at 20) is skipped for the next seed drawn from ``np_random``
      (at most 10 times, then ``GenerationError``); adding them costs about 10-15 ms per
      obstacle per reset.
    - ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` does not move moving
      obstacles yet; use ``vectorization_mode="sync"`` with ``moving_obstacles``.
    - The renderer is rebuilt at the first frame in a new workspace (it caches the static
      workspace drawing); in ``human`` mode that reopens the window.
    """

    _WORKSPACE_STATE = (*NavigationEnv._WORKSPACE_STATE, "workspace_seed")

    def __init__(
        self,
        render_mode: Literal["human", "rgb_array"] | None = None,
        *,
        procedural: ProceduralParams | Mapping[str, Any] | None = None,
        drive: DriveConfig | Mapping[str, Any] | None = None,
        episode: EpisodeConfig | Mapping[str, Any] | None = None,
        moving_obstacles: int = 0,
        moving_speed_mps: tuple[float, float] = DEFAULT_SPEED_RANGE_MPS,
        **kwargs: Any,
    ) -> None:
        if "workspace" in kwargs:
            raise ValueError(
                "RandomNavigationEnv draws its own workspaces: drop workspace=..., "
                "or use HVFF-Custom-v0 for a fixed one"
            )
        self.procedural = ProceduralParams.from_mapping(
            dict(procedural) if isinstance(procedural, Mapping) else procedural
        )
        self.moving_obstacles, self.moving_speed_mps = check_moving_arguments(
            moving_obstacles, moving_speed_mps
        )
        """Moving obstacles per workspace and their ``(min, max)`` speed [m/s]."""
        drive_config = coerce_config(drive, DriveConfig, "NavigationEnv(drive=...)")
        config = EpisodeConfig.from_arguments(
            episode, **{k: kwargs.pop(k) for k in EPISODE_KEYWORDS if k in kwargs}
        )
        if config.goal_radius_m >= self.procedural.min_start_goal_m:
            raise ValueError(
                f"RandomNavigationEnv: goal_radius_m ({config.goal_radius_m:g} m) "
                f"must be below procedural.min_start_goal_m "
                f"({self.procedural.min_start_goal_m:g} m), or every start would "
                f"already be at the goal; lower goal_radius_m"
            )
        limit_given = config.max_episode_steps is not None
        if config.max_episode_steps is None:
            # Fixed per field, not per workspace, so that every episode has the same limit.
            config = config.with_max_episode_steps(
                random_max_episode_steps(self.procedural, drive_config)
            )
        self.workspace_seed = 0
        super().__init__(
            self._generate(0),
            render_mode,
            drive=drive,
            episode=config,
            **kwargs,
        )
        self.step_limit_given = limit_given

    def _generate(self, seed: int) -> Workspace:
        """The procedural workspace of ``seed``, with ``moving_obstacles`` added (same seed)."""
        ws = generate_workspace(seed, self.procedural)
        if not self.moving_obstacles:
            return ws
        return with_moving_obstacles(ws, self.moving_obstacles, seed, self.moving_speed_mps)

    def _next_workspace(self) -> Workspace:
        """A new procedural workspace, from a seed drawn from the (seeded) ``np_random``."""
        for _ in range(MOVING_REDRAWS - 1):
            seed = int(self.np_random.integers(_SEED_BOUND))
            try:
                ws = self._generate(seed)
            except GenerationError:
                if not self.moving_obstacles:
                    raise
                continue  # no room for the moving obstacles: the next seed
            break
        else:
            seed = int(self.np_random.integers(_SEED_BOUND))
            ws = self._generate(seed)
        self.workspace_seed = seed
        return self._partial_map(ws, seed)

    def _info(self, outcome: StepOutcome, rewards: dict[str, float]) -> dict[str, Any]:
        """``NavigationEnv``'s info and ``workspace_seed``."""
        info = super()._info(outcome, rewards)
        info["workspace_seed"] = self.workspace_seed
        return info
