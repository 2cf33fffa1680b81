"""Gymnasium face of the package: the navigation env and its registration."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from hvff_gym.workspace import load_workspace, shipped_workspace_names

ENTRY_POINT = "hvff_gym.envs.navigation:NavigationEnv"
"""String entry point, so registering imports neither pymunk nor pygame."""
CUSTOM_ENV_ID = "HVFF-Custom-v0"
"""Id that takes ``workspace=`` a shipped name, a path or a ``Workspace``."""


def env_id(workspace_name: str) -> str:
    """The registered id of a shipped workspace, e.g. ``HVFF-SPSet08-v0``."""
    return f"HVFF-{workspace_name}-v0"


def register_envs() -> list[str]:
    """Register one id per shipped workspace and ``HVFF-Custom-v0``; idempotent.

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
    return ids
