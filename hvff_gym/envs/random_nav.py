"""RandomNavigationEnv: NavigationEnv on a new procedural workspace every episode."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from hvff_gym._config import coerce_config
from hvff_gym.envs.episode import EPISODE_KEYWORDS, EpisodeConfig, StepOutcome
from hvff_gym.envs.limits import random_max_episode_steps
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.sim.config import DriveConfig
from hvff_gym.workspace import Workspace
from hvff_gym.workspace.procedural import ProceduralParams, generate_workspace

_SEED_BOUND = 2**31
"""Workspace seeds are drawn from ``[0, _SEED_BOUND)``."""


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

    ## Version History

    - v0: initial release.

    ## Notes

    - Generating a workspace takes about 20-30 ms (median), so a reset costs as much as a few
      hundred steps; with 2,800-step episodes this is a few percent of training time.
    - Before the first ``reset``, ``workspace`` is the one of seed 0.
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
            generate_workspace(0, self.procedural),
            render_mode,
            drive=drive,
            episode=config,
            **kwargs,
        )
        self.step_limit_given = limit_given

    def _next_workspace(self) -> Workspace:
        """A new procedural workspace, from a seed drawn from the (seeded) ``np_random``."""
        self.workspace_seed = int(self.np_random.integers(_SEED_BOUND))
        return self._partial_map(
            generate_workspace(self.workspace_seed, self.procedural), self.workspace_seed
        )

    def _info(self, outcome: StepOutcome, rewards: dict[str, float]) -> dict[str, Any]:
        """``NavigationEnv``'s info and ``workspace_seed``."""
        info = super()._info(outcome, rewards)
        info["workspace_seed"] = self.workspace_seed
        return info
