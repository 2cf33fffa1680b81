"""Gymnasium face of the package: the navigation env, its registration, :func:`unwrap`.

Modules: ``navigation`` (the env, ``step`` and ``reset`` as hooks), ``random_nav`` (a new
procedural workspace per episode), ``episode`` (:class:`EpisodeConfig`, starts), ``rewards``,
``actions``, ``known_map`` (what a policy may know), ``limits`` (step limits), ``wrappers``
(``ExploringStarts``), ``observations``, ``heuristic``, ``vector`` (the batched
``VectorEnv`` of ``gym.make_vec``, with ``vector_kernels`` and ``vector_info``) and
``random_vector`` (that of ``HVFF-Random-v0``). Importing this package imports
neither pymunk nor pygame.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from hvff_gym.envs.limits import (
    SYNC_STEP_LIMIT_WRAPPERS,
    default_max_episode_steps,
    random_max_episode_steps,
)
from hvff_gym.envs.unwrap import unwrap
from hvff_gym.workspace import load_workspace, moving_workspace_names, shipped_workspace_names

ENTRY_POINT = "hvff_gym.envs.navigation:NavigationEnv"
"""String entry point, so registering imports neither pymunk nor pygame."""
CUSTOM_ENV_ID = "HVFF-Custom-v0"
"""Id that takes ``workspace=`` a shipped name, a path or a ``Workspace``."""
RANDOM_ENV_ID = "HVFF-Random-v0"
"""Id that draws a procedural workspace on every reset (``procedural=`` its parameters)."""
RANDOM_ENTRY_POINT = "hvff_gym.envs.random_nav:RandomNavigationEnv"
VECTOR_ENTRY_POINT = "hvff_gym.envs.vector:NavigationVectorEnv"
"""The batched vector env of every id but ``HVFF-Random-v0`` (``gym.make_vec``)."""
RANDOM_VECTOR_ENTRY_POINT = "hvff_gym.envs.random_vector:RandomNavigationVectorEnv"
BARN_ENV_ID = "HVFF-BARN-v0"
"""Id of the BARN dataset's worlds, ``world=`` 0..299 (:mod:`hvff_gym.envs.barn`)."""

__all__ = [
    "BARN_ENV_ID",
    "CUSTOM_ENV_ID",
    "ENTRY_POINT",
    "RANDOM_ENTRY_POINT",
    "RANDOM_ENV_ID",
    "RANDOM_VECTOR_ENTRY_POINT",
    "VECTOR_ENTRY_POINT",
    "env_id",
    "random_max_episode_steps",
    "register_envs",
    "unwrap",
]


def env_id(workspace_name: str) -> str:
    """The registered id of a shipped workspace, e.g. ``HVFF-SPSet08-v0``."""
    return f"HVFF-{workspace_name}-v0"


def register_envs() -> list[str]:
    """Register one id per shipped workspace (the static ones and those with moving
    obstacles, :func:`~hvff_gym.workspace.moving_workspace_names`), ``HVFF-Custom-v0``,
    ``HVFF-Random-v0`` and ``HVFF-BARN-v0`` (its spec's limit: BARN's 100 s in 0.1 s steps).

    Idempotent. Step limits (see :mod:`hvff_gym.envs.limits`): a shipped workspace's id
    carries its default in the spec (1,600 for SPSet08); the other two cannot, their default
    depends on the ``workspace=`` or ``procedural=`` passed to ``gym.make``, so the env sets
    it. Every id gets :class:`~hvff_gym.envs.limits.SyncStepLimit`, so that
    ``gym.make(id, max_episode_steps=N)`` truncates at exactly N. Every id also has a
    ``vector_entry_point`` (:mod:`hvff_gym.envs.vector`): ``gym.make_vec(id, num_envs=N,
    vectorization_mode="vector_entry_point")`` is a batched ``VectorEnv``.

    Returns:
        The ids this package provides.
    """
    ids = []
    for name in shipped_workspace_names() + moving_workspace_names():
        ident = env_id(name)
        ids.append(ident)
        if ident in registry:
            continue
        register(
            id=ident,
            entry_point=ENTRY_POINT,
            kwargs={"workspace": name},
            max_episode_steps=default_max_episode_steps(load_workspace(name)),
            additional_wrappers=SYNC_STEP_LIMIT_WRAPPERS,
            vector_entry_point=VECTOR_ENTRY_POINT,
        )
    ids.append(CUSTOM_ENV_ID)
    if CUSTOM_ENV_ID not in registry:
        register(
            id=CUSTOM_ENV_ID,
            entry_point=ENTRY_POINT,
            additional_wrappers=SYNC_STEP_LIMIT_WRAPPERS,
            vector_entry_point=VECTOR_ENTRY_POINT,
        )
    ids.append(RANDOM_ENV_ID)
    if RANDOM_ENV_ID not in registry:
        register(
            id=RANDOM_ENV_ID,
            entry_point=RANDOM_ENTRY_POINT,
            additional_wrappers=SYNC_STEP_LIMIT_WRAPPERS,
            vector_entry_point=RANDOM_VECTOR_ENTRY_POINT,
        )
    ids.append(BARN_ENV_ID)
    if BARN_ENV_ID not in registry:
        register(
            id=BARN_ENV_ID,
            entry_point="hvff_gym.envs.barn:make_barn_env",
            max_episode_steps=1000,
            additional_wrappers=SYNC_STEP_LIMIT_WRAPPERS,
            vector_entry_point="hvff_gym.envs.barn:make_barn_vector_env",
        )
    return ids
