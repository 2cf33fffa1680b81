"""Workspaces: the ``hvff-workspace/1`` model, its validating loader and the shipped files.

- :mod:`~hvff_gym.workspace.model`: the frozen dataclasses (:class:`Workspace`,
  :class:`Obstacle`, :class:`StartPose`, :class:`GoalPoint`), :class:`WorkspaceError` and the
  format's limits; imports neither gymnasium nor pymunk.
- :mod:`~hvff_gym.workspace.io`: :func:`load_workspace` (a shipped name, a path or a
  ``Workspace``), validation, :func:`shipped_workspace_names`.
- :mod:`~hvff_gym.workspace.procedural`: random solvable workspaces (``HVFF-Random-v0``);
  not imported here, import it by its module path.
- :mod:`~hvff_gym.workspace.partial`: partially known maps, the choice rule of
  :meth:`Workspace.with_unknown` (a seeded share of the known obstacles marked unknown).
- :mod:`~hvff_gym.workspace.importers`: BARN/Gazebo worlds, ROS maps and MovingAI grids as
  workspaces (``hvff-workspace import``); :func:`load_workspace` reads them by suffix.
- :mod:`~hvff_gym.workspace.barn`: the BARN dataset's 300 worlds (``HVFF-BARN-v0``).
- ``data/*.json``: the shipped workspaces, one registered env id each; ``data/barn/``: the
  BARN worlds as packed grids, with their licence.
"""

from __future__ import annotations

from hvff_gym.workspace.io import (
    load_workspace,
    moving_workspace_names,
    parse_workspace,
    shipped_workspace_names,
)
from hvff_gym.workspace.model import (
    DEFAULT_ROBOT_DIAMETER_M,
    FORMAT_TAG,
    MAX_FIELD_SIZE_M,
    MAX_HEADING_DEG,
    MAX_NAME_LENGTH,
    MAX_ROBOT_DIAMETER_M,
    MAX_TOTAL_EDGE_LENGTH_M,
    MAX_TOTAL_VERTICES,
    MIN_ROBOT_DIAMETER_M,
    GoalPoint,
    Motion,
    MovingObstacle,
    Obstacle,
    StartPose,
    Workspace,
    WorkspaceError,
)

__all__ = [
    "DEFAULT_ROBOT_DIAMETER_M",
    "FORMAT_TAG",
    "MAX_FIELD_SIZE_M",
    "MAX_HEADING_DEG",
    "MAX_NAME_LENGTH",
    "MAX_ROBOT_DIAMETER_M",
    "MAX_TOTAL_EDGE_LENGTH_M",
    "MAX_TOTAL_VERTICES",
    "MIN_ROBOT_DIAMETER_M",
    "GoalPoint",
    "Motion",
    "MovingObstacle",
    "Obstacle",
    "StartPose",
    "Workspace",
    "WorkspaceError",
    "load_workspace",
    "moving_workspace_names",
    "parse_workspace",
    "shipped_workspace_names",
]
