"""Deprecated: use :mod:`hvff_gym.planning.visibility` (``FreeSpace.from_scene``,
``VisibilityGraph.from_scene`` with ``known_map.scene()``). This module keeps the old names,
``from_known_map`` included, for one release and warns on import.
"""

from __future__ import annotations

import warnings

from hvff_gym.planning._compat import FreeSpace, VisibilityGraph
from hvff_gym.planning.visibility import (
    EPS_M,
    VIRTUAL_GOAL_CLEARANCE_DIAMETERS,
    Point2,
    as_point,
    check_point,
    lines_in,
    polygons_in,
)

warnings.warn(
    "hvff_gym.visibility is deprecated; use hvff_gym.planning.visibility "
    "(FreeSpace.from_scene, VisibilityGraph.from_scene)",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = [
    "EPS_M",
    "VIRTUAL_GOAL_CLEARANCE_DIAMETERS",
    "FreeSpace",
    "Point2",
    "VisibilityGraph",
    "as_point",
    "check_point",
    "lines_in",
    "polygons_in",
]
