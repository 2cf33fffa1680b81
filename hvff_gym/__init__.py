"""hvff_gym: a Gymnasium benchmark for mobile-robot navigation after the HVFF paper.

``import hvff_gym`` registers ``HVFF-<Name>-v0`` for every shipped workspace and
``HVFF-Custom-v0``; it imports neither pygame nor torch.
"""

from __future__ import annotations

from hvff_gym.workspace import (
    GoalPoint,
    Obstacle,
    StartPose,
    Workspace,
    WorkspaceError,
    load_workspace,
    shipped_workspace_names,
)

__version__ = "0.1.0"

__all__ = [
    "GoalPoint",
    "Obstacle",
    "StartPose",
    "Workspace",
    "WorkspaceError",
    "__version__",
    "load_workspace",
    "shipped_workspace_names",
]

from hvff_gym.envs import register_envs

register_envs()
