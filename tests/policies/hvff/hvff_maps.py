"""Maps and checks shared by the HVFF tests (imported as ``hvff_maps``, like bench_plugin).

``is_visible`` and ``clearance`` are test-only checks on a known map (they used to live in
``hvff_gym.policies.hvff``); the library itself asks a :class:`FreeSpace`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import hvff_gym
from hvff_gym import Workspace
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.visibility import FreeSpace
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig

TOL = 1e-9
"""Tolerance of :func:`close` [m]."""


def known_map_of(ws: Workspace) -> KnownMap:
    """The known map of ``ws`` with the default sensor and drive, goal radius 0.3 m."""
    return KnownMap.from_workspace(ws, RangeSensorConfig(), DriveConfig(), 0.3)


def shipped(name: str) -> tuple[Workspace, KnownMap]:
    """The shipped workspace ``name`` and its known map."""
    ws = hvff_gym.load_workspace(name)
    return ws, known_map_of(ws)


def make_workspace(
    size: tuple[float, float],
    start: tuple[float, float],
    goal: tuple[float, float],
    obstacles: list[list[list[float]]],
) -> Workspace:
    """A workspace from its size, start, goal and obstacle vertex lists."""
    data: dict[str, Any] = {
        "format": "hvff-workspace/1",
        "name": "T",
        "size_m": list(size),
        "start": {"x": start[0], "y": start[1], "heading_deg": 0.0},
        "goal": {"x": goal[0], "y": goal[1]},
        "obstacles": [{"vertices": v} for v in obstacles],
    }
    return Workspace.from_dict(data)


def rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    """The vertices of the axis-aligned rectangle ``[x0, x1] x [y0, y1]``."""
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def close(p: tuple[float, float], q: tuple[float, float], tol: float = TOL) -> bool:
    """Whether points ``p`` and ``q`` are within ``tol`` of each other."""
    return math.dist(p, q) <= tol


_FREE_SPACE_CACHE: dict[tuple[object, ...], FreeSpace] = {}


def _free_space(known_map: KnownMap) -> FreeSpace:
    key = (known_map.size_m, known_map.obstacles, known_map.robot_diameter_m)
    space = _FREE_SPACE_CACHE.get(key)
    if space is None:
        if len(_FREE_SPACE_CACHE) > 64:  # a benchmark sweeping many maps: bound the memory
            _FREE_SPACE_CACHE.clear()
        space = _FREE_SPACE_CACHE[key] = FreeSpace.from_scene(known_map.scene())
    return space


def is_visible(known_map: KnownMap, a: Sequence[float], b: Sequence[float]) -> bool:
    """Whether the segment ``a-b`` keeps the robot radius from every known obstacle and wall
    (see :meth:`FreeSpace.is_visible`; the free space is built once per map and cached)."""
    return _free_space(known_map).is_visible(a, b)


def clearance(known_map: KnownMap, p: Sequence[float], include_walls: bool = False) -> float:
    """Distance from ``p`` to the nearest known obstacle [m] (``inf`` if there is none); with
    ``include_walls`` also to the walls."""
    return _free_space(known_map).clearance(p, include_walls)
