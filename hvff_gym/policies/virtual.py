"""Deprecated: split by paper step into :mod:`hvff_gym.policies.hvff`; import from there.

``survey`` (Step II), ``line_of_sight`` (Step III: ``I_LS``, ``T_nso``), ``voc`` (the
virtual obstacle) and ``vgc`` (the virtual goals). The test-only checks ``is_visible`` and
``clearance`` are gone: use :class:`~hvff_gym.planning.visibility.FreeSpace`.
"""

from __future__ import annotations

import warnings

from hvff_gym.policies.hvff import (
    NARROW_OPENING_MAX_DIAMETERS,
    MouthCrossing,
    NarrowOpening,
    Placement,
    Pocket,
    VirtualGoalChain,
    VirtualObstacle,
    find_narrow_openings,
    find_pockets,
    line_of_sight_index,
    mouth_crossings,
    narrow_opening_crossings,
    narrow_opening_index,
    obstacle_groups,
    place_virtual_obstacle,
    pocket_containing,
    virtual_goal_chain,
)

warnings.warn(
    "hvff_gym.policies.virtual is deprecated: import its names from "
    "hvff_gym.policies.hvff (modules survey, line_of_sight, voc, vgc)",
    DeprecationWarning,
    stacklevel=2,
)

_REMOVED = {
    "is_visible": "FreeSpace.from_scene(known_map.scene()).is_visible(a, b)",
    "clearance": "FreeSpace.from_scene(known_map.scene()).clearance(p, include_walls)",
}


def __getattr__(name: str) -> object:
    """Point the removed test-only checks to their replacement (PEP 562)."""
    if name in _REMOVED:
        raise AttributeError(
            f"hvff_gym.policies.virtual.{name} was removed; use "
            f"{_REMOVED[name]} (FreeSpace from hvff_gym.planning.visibility)"
        )
    raise AttributeError(f"module 'hvff_gym.policies.virtual' has no attribute {name!r}")


__all__ = [
    "NARROW_OPENING_MAX_DIAMETERS",
    "MouthCrossing",
    "NarrowOpening",
    "Placement",
    "Pocket",
    "VirtualGoalChain",
    "VirtualObstacle",
    "find_narrow_openings",
    "find_pockets",
    "line_of_sight_index",
    "mouth_crossings",
    "narrow_opening_crossings",
    "narrow_opening_index",
    "obstacle_groups",
    "place_virtual_obstacle",
    "pocket_containing",
    "virtual_goal_chain",
]
