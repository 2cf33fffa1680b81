"""``HVFF-BARN-v0``: one of the BARN dataset's 300 worlds (:mod:`hvff_gym.workspace.barn`).

    env = gym.make("HVFF-BARN-v0", world=17)

The env is a :class:`~hvff_gym.envs.navigation.NavigationEnv` on ``BARN-<world>`` with BARN's
episode: success within 1 m of the goal (``goal_radius_m``, overridable) and, registered
in the spec, 1,000 control steps (BARN's 100 s at the default 0.1 s step). Every other
argument is NavigationEnv's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.workspace.barn import BARN_GOAL_RADIUS_M, barn_workspace, check_world

if TYPE_CHECKING:
    from hvff_gym.envs.vector import NavigationVectorEnv


def make_barn_env(world: int = 0, **kwargs: Any) -> NavigationEnv:
    """The env of BARN world ``world`` (0..299); ``kwargs`` are NavigationEnv's.

    Raises:
        ValueError: for a world outside 0..299.
        TypeError: for ``workspace=`` (the world is the workspace).
    """
    _refuse_workspace(kwargs)
    kwargs.setdefault("goal_radius_m", BARN_GOAL_RADIUS_M)
    return NavigationEnv(workspace=barn_workspace(check_world(world)), **kwargs)


def make_barn_vector_env(num_envs: int = 1, world: int = 0, **kwargs: Any) -> NavigationVectorEnv:
    """The batched vector env of BARN world ``world`` (``gym.make_vec``)."""
    _refuse_workspace(kwargs)
    from hvff_gym.envs.vector import NavigationVectorEnv  # numba kernels: only when asked

    kwargs.setdefault("goal_radius_m", BARN_GOAL_RADIUS_M)
    return NavigationVectorEnv(num_envs, workspace=barn_workspace(check_world(world)), **kwargs)


def _refuse_workspace(kwargs: dict[str, Any]) -> None:
    if "workspace" in kwargs:
        raise TypeError(
            "HVFF-BARN-v0 takes world= (0..299), not workspace=; for another map use "
            "gym.make('HVFF-Custom-v0', workspace=...)"
        )
