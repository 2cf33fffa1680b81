"""Planning on plain geometry: C-space, one grid, one search core, distance field, visibility
graph, line-of-sight traps and the benchmark's reference length.

The layer imports neither gymnasium nor pymunk nor any other ``hvff_gym`` layer: every
function takes a :class:`~hvff_gym.planning.scene.Scene` (``Workspace.scene()``,
``KnownMap.scene()``). The compiled search kernel is imported only when a search runs.

Modules: :mod:`.scene`, :mod:`.cspace`, :mod:`.clusters`, :mod:`.grid`, :mod:`.search`,
:mod:`.paths`, :mod:`.distance_field`, :mod:`.visibility`, :mod:`.traps`,
:mod:`.reference_length`.
"""

from __future__ import annotations

from hvff_gym.planning.reference_length import (
    DEFAULT_MARGIN_M,
    PlannedPath,
    plan_path,
    shortest_feasible_length_m,
)
from hvff_gym.planning.scene import Point2, Scene

__all__ = [
    "DEFAULT_MARGIN_M",
    "PlannedPath",
    "Point2",
    "Scene",
    "plan_path",
    "shortest_feasible_length_m",
]
