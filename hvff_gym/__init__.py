"""hvff_gym: a Gymnasium benchmark for mobile-robot navigation after the HVFF paper.

``import hvff_gym`` registers ``HVFF-<Name>-v0`` for every shipped workspace and
``HVFF-Custom-v0`` and ``HVFF-Random-v0`` (a procedural workspace per episode, see
:func:`generate_workspace`); it imports neither pygame nor torch.
"""

from __future__ import annotations

from hvff_gym.workspace import (
    GoalPoint,
    Obstacle,
    StartPose,
    Workspace,
    WorkspaceError,
    load_workspace,
    moving_workspace_names,
    shipped_workspace_names,
)
from hvff_gym.workspace.procedural import GenerationError, ProceduralParams, generate_workspace

# The one version source: pyproject.toml reads it from here.
__version__ = "0.1.0"

__all__ = [
    "GenerationError",
    "GoalPoint",
    "Obstacle",
    "ProceduralParams",
    "StartPose",
    "Workspace",
    "WorkspaceError",
    "__version__",
    "generate_workspace",
    "load_workspace",
    "moving_workspace_names",
    "shipped_workspace_names",
]

from hvff_gym.envs import register_envs

register_envs()
