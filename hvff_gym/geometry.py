"""Deprecated: use :mod:`hvff_gym.planning` (``cspace``, ``clusters``, ``grid``, ``search``,
``paths``, ``traps``), which takes a :class:`~hvff_gym.planning.scene.Scene`
(``workspace.scene()``). This module keeps the old workspace-taking functions for one
release and warns on import.
"""

from __future__ import annotations

import warnings

from hvff_gym.planning._compat import (
    DEFAULT_CELL_M,
    Approx,
    BoolGrid,
    LineOfSightTrap,
    Monotone,
    Point2,
    cell_centre,
    cells_connected,
    clearance_m,
    free_grid,
    grid_path_exists,
    grid_shape,
    grid_shortest_path,
    inflated_obstacles,
    line_of_sight_trap,
    obstacle_clusters,
    path_length,
    point_to_cell,
    segment_crosses_obstacle,
    smooth_path,
)

warnings.warn(
    "hvff_gym.geometry is deprecated; use hvff_gym.planning (cspace, clusters, grid, "
    "search, paths, traps) with workspace.scene()",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = [
    "DEFAULT_CELL_M",
    "Approx",
    "BoolGrid",
    "LineOfSightTrap",
    "Monotone",
    "Point2",
    "cell_centre",
    "cells_connected",
    "clearance_m",
    "free_grid",
    "grid_path_exists",
    "grid_shape",
    "grid_shortest_path",
    "inflated_obstacles",
    "line_of_sight_trap",
    "obstacle_clusters",
    "path_length",
    "point_to_cell",
    "segment_crosses_obstacle",
    "smooth_path",
]
