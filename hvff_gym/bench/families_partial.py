"""Partial-map trap families: the paper's partially known environment, for ``--procedural``.

The paper's robot has the areas likely to trap it on its a-priori map and meets the other
obstacles through its sensors (its Step V). Two families put that setting, and its reverse,
where a map-reading policy cannot avoid it:

* ``unknown-clutter``: the structure is known (a U trap across the line of sight, the paper's
  Fig. 2), the convex clutter is not, and one or two of the unknown boxes stand on the way the
  known map suggests (its shortest path), so a policy that plans on the map meets them;
* ``unknown-trap``: the reverse, convex boxes on the map and an unknown U trap whose pocket
  the known map's shortest path runs into (Step II cannot see it; only sensing can).

Each draw is certified like every family (:func:`hvff_gym.bench.families.family_workspace`):
solvable at the oracle's margin over every obstacle, and, by :func:`meets_unknown`, the known
map's shortest path passes within a robot radius of an unknown obstacle. Held-out split as
every family: seeds from :data:`~hvff_gym.bench.families.HELD_OUT_SEED_MIN`. They are not in
the default ``--families`` nor in ``mixed`` (those keep the maps they drew before).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from shapely.geometry import LineString, Point, Polygon

from hvff_gym.bench.families import BAR_M, ROBOT_DIAMETER_M, _bar, _u, _uniform
from hvff_gym.planning import DEFAULT_MARGIN_M, plan_path
from hvff_gym.planning.scene import Scene
from hvff_gym.workspace import Workspace

PartialDraw = tuple[list[Polygon], list[bool], tuple[float, float], tuple[float, float], str]
"""Obstacles, their ``known`` flags, start, goal and a one-line note, in the canonical frame
(start low, goal high)."""

_RADIUS_M = 0.5 * ROBOT_DIAMETER_M
"""Robot radius of every family map [m]."""


def _known_path(
    size_m: tuple[float, float],
    polygons: list[Polygon],
    start: tuple[float, float],
    goal: tuple[float, float],
) -> list[tuple[float, float]]:
    """The shortest path over ``polygons`` at the oracle's margin; the straight line if the
    planner finds none (the draw is then likely refused by the certification)."""
    try:
        plan = plan_path(Scene.of(size_m, polygons, _RADIUS_M), start, goal, DEFAULT_MARGIN_M)
    except ValueError:
        return [start, goal]
    return [(float(x), float(y)) for x, y in plan.points]


def _along(path: list[tuple[float, float]], t: float) -> tuple[float, float]:
    """The point at ``t`` (0 to 1) of the path's length."""
    line = LineString(path)
    p = line.interpolate(t * line.length)
    return float(p.x), float(p.y)


def _box(c: tuple[float, float], half_m: float, rng: np.random.Generator) -> Polygon:
    """A box of half size ``half_m`` [m] around ``c``, its sides 0.7-1.3 times as long."""
    hx, hy = half_m * _uniform(rng, 0.7, 1.3), half_m * _uniform(rng, 0.7, 1.3)
    return _bar(c[0] - hx, c[1] - hy, c[0] + hx, c[1] + hy)


def _hull(polygons: list[Polygon]) -> Polygon:
    """The convex hull of ``polygons``: a U with its pocket."""
    hull = polygons[0]
    for p in polygons[1:]:
        hull = hull.union(p)
    return hull.convex_hull


def _away(
    p: Polygon, points: list[tuple[float, float]], others: list[Polygon], gap_m: float
) -> bool:
    """Whether ``p`` is at least ``gap_m`` from every point and from every other polygon."""
    return all(p.distance(Point(q)) >= gap_m for q in points) and all(
        p.distance(o) >= gap_m for o in others
    )


def _draw_unknown_clutter(rng: np.random.Generator, w: float, h: float, d: float) -> PartialDraw:
    width = _uniform(rng, 2.5, 3.5)
    depth = _uniform(rng, 1.8, 2.5) + 0.8 * d
    cx = 0.5 * w + _uniform(rng, -1.0, 1.0)
    y_mouth = 0.5 * h - 0.5 * depth + _uniform(rng, -0.5, 0.5)
    trap = _u(cx, y_mouth, width, depth)
    hull = _hull(trap)  # no box in the pocket: the trap stays the map's
    start = (cx + _uniform(rng, -0.3, 0.3) * width, _uniform(rng, 1.2, y_mouth - 1.5))
    goal = (cx + _uniform(rng, -0.3, 0.3) * width, _uniform(rng, y_mouth + depth + 1.5, h - 1.2))
    path = _known_path((w, h), trap, start, goal)
    ends = [start, goal]
    boxes: list[Polygon] = []
    on_path = 1 + int(rng.uniform() < 0.5)
    for _ in range(on_path):
        # Where the path runs along the trap a box would close the passage: try a few
        # places along it for one clear of the trap.
        half = _uniform(rng, 0.3, 0.5) + 0.2 * d
        for _ in range(8):
            c = _along(path, _uniform(rng, 0.15, 0.85))
            c = (c[0] + _uniform(rng, -0.15, 0.15), c[1] + _uniform(rng, -0.15, 0.15))
            box = _box(c, half, rng)
            if _away(box, ends, [hull, *boxes], 0.9):
                boxes.append(box)
                break
    for _ in range(int(rng.integers(1, 4))):
        c = (_uniform(rng, 1.0, w - 1.0), _uniform(rng, 1.0, h - 1.0))
        box = _box(c, _uniform(rng, 0.25, 0.6), rng)
        if _away(box, ends, [hull, *boxes], 0.9):
            boxes.append(box)
    note = f"U trap known, {len(boxes)} unknown boxes, {on_path} aimed at the known path"
    return [*trap, *boxes], [True] * len(trap) + [False] * len(boxes), start, goal, note


def _draw_unknown_trap(rng: np.random.Generator, w: float, h: float, d: float) -> PartialDraw:
    start = (_uniform(rng, 0.3 * w, 0.7 * w), _uniform(rng, 1.2, 2.2))
    goal = (_uniform(rng, 0.3 * w, 0.7 * w), h - _uniform(rng, 1.2, 2.2))
    # The pocket opens toward the start across the line of sight, which the known map's
    # shortest path follows between the known boxes (certified by meets_unknown).
    width = _uniform(rng, 2.4, 3.2)
    depth = _uniform(rng, 1.8, 2.4) + 0.8 * d
    c = _along([start, goal], _uniform(rng, 0.4, 0.6))
    y_mouth = min(c[1] - 0.5 * depth, h - 1.2 - depth - BAR_M)
    trap = _u(c[0] + _uniform(rng, -0.15, 0.15) * width, y_mouth, width, depth)
    hull = _hull(trap)
    ends = [start, goal]
    boxes: list[Polygon] = []
    wanted = int(rng.integers(3, 6))
    for _ in range(4 * wanted):
        c = (_uniform(rng, 1.0, w - 1.0), _uniform(rng, 1.0, h - 1.0))
        box = _box(c, _uniform(rng, 0.3, 0.8), rng)
        if _away(box, ends, [hull, *boxes], 0.9):
            boxes.append(box)
            if len(boxes) == wanted:
                break
    note = f"{len(boxes)} known boxes, an unknown U trap {depth:.1f} m deep on the known path"
    return [*boxes, *trap], [True] * len(boxes) + [False] * len(trap), start, goal, note


PARTIAL_DRAWS: dict[str, Callable[[np.random.Generator, float, float, float], PartialDraw]] = {
    "unknown-clutter": _draw_unknown_clutter,
    "unknown-trap": _draw_unknown_trap,
}
"""The partial-map families by name (see the module docstring)."""


def meets_unknown(workspace: Workspace) -> bool:
    """Whether the shortest path over the *known* obstacles (the way the a-priori map
    suggests, at the oracle's margin) passes within a robot radius of an unknown one, so
    that a policy following the map meets it."""
    start, goal = (workspace.start.x, workspace.start.y), (workspace.goal.x, workspace.goal.y)
    try:
        plan = plan_path(workspace.scene(known_only=True), start, goal, DEFAULT_MARGIN_M)
    except ValueError:
        return False
    line = LineString([(float(x), float(y)) for x, y in plan.points])
    reach = workspace.robot_radius_m
    return any(o.polygon.distance(line) < reach for o in workspace.unknown_obstacles)
