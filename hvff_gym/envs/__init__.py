"""Gymnasium face of the package: the navigation env and its registration."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from gymnasium.envs.registration import register, registry

from hvff_gym.workspace import load_workspace, shipped_workspace_names

if TYPE_CHECKING:
    from hvff_gym.procedural import ProceduralParams
    from hvff_gym.sim.config import DriveConfig

ENTRY_POINT = "hvff_gym.envs.navigation:NavigationEnv"
"""String entry point, so registering imports neither pymunk nor pygame."""
CUSTOM_ENV_ID = "HVFF-Custom-v0"
"""Id that takes ``workspace=`` a shipped name, a path or a ``Workspace``."""
RANDOM_ENV_ID = "HVFF-Random-v0"
"""Id that draws a procedural workspace on every reset (``procedural=`` its parameters)."""
RANDOM_ENTRY_POINT = "hvff_gym.envs.random_nav:RandomNavigationEnv"


def env_id(workspace_name: str) -> str:
    """The registered id of a shipped workspace, e.g. ``HVFF-SPSet08-v0``."""
    return f"HVFF-{workspace_name}-v0"


def random_max_episode_steps(params: ProceduralParams | None = None,
                             drive: DriveConfig | None = None) -> int:
    """Step limit of ``HVFF-Random-v0``: a path 3x the field diagonal at 0.25 m/s.

    Rounded up to a multiple of 100 steps (2,800 for the default 16 x 16 m field). Fixed per
    field size, not per workspace, so that every episode has the same limit. Lives here,
    not in ``random_nav``, so that registering does not import the simulator.
    """
    from hvff_gym.envs.limits import EPISODE_PATH_FACTOR, EPISODE_SPEED_MPS
    from hvff_gym.procedural import ProceduralParams
    from hvff_gym.sim.config import DriveConfig

    params = params if params is not None else ProceduralParams()
    drive = drive if drive is not None else DriveConfig()
    steps = (EPISODE_PATH_FACTOR * math.hypot(*params.size_m)
             / (EPISODE_SPEED_MPS * drive.control_dt_s))
    return int(math.ceil(steps / 100.0) * 100)


def register_envs() -> list[str]:
    """Register one id per shipped workspace, ``HVFF-Custom-v0`` and ``HVFF-Random-v0``.

    Idempotent.

    Returns:
        The ids this package provides.
    """
    from hvff_gym.envs.limits import default_max_episode_steps

    ids = []
    for name in shipped_workspace_names():
        ident = env_id(name)
        ids.append(ident)
        if ident in registry:
            continue
        register(
            id=ident,
            entry_point=ENTRY_POINT,
            kwargs={"workspace": name},
            max_episode_steps=default_max_episode_steps(load_workspace(name)),
        )
    ids.append(CUSTOM_ENV_ID)
    if CUSTOM_ENV_ID not in registry:
        register(id=CUSTOM_ENV_ID, entry_point=ENTRY_POINT)
    ids.append(RANDOM_ENV_ID)
    if RANDOM_ENV_ID not in registry:
        # The step limit is fixed for the default 16 x 16 m field; a larger procedural
        # size_m needs max_episode_steps=... passed to gym.make as well.
        register(id=RANDOM_ENV_ID, entry_point=RANDOM_ENTRY_POINT,
                 max_episode_steps=random_max_episode_steps())
    return ids
