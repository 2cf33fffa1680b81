"""Procedural workspaces: a new solvable field with concave traps and clutter per seed.

:func:`generate_workspace` draws start and goal first, then (with probability
``difficulty``) a U or V trap on their line of sight with its opening toward the start,
then a wall across the field with gaps, then concave traps (U, V, star) and convex clutter
at random places, every obstacle kept ``min_gap_m`` from the others, from the field walls
and (``endpoint_clearance_m``) from start and goal. The draw is kept only if it passes the
solvability check the shipped workspaces pass (``tests/test_workspaces.py``): a grid path
for the robot inflated by ``PASSAGE_MARGIN_M`` on the grid that errs toward blocked
(``approx="under"``), so the path found is certain. Otherwise the same generator draws
again, at most ``max_attempts`` times.

The grid is 0.1 m (the shipped workspaces' tests use 0.05 m): the check is 4x cheaper and,
being conservative, can only reject a few solvable draws, never accept an unsolvable one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from hvff_gym.planning import search
from hvff_gym.workspace import Workspace
from hvff_gym.workspace.procedural_params import (
    BAR_THICKNESS_M,
    PASSAGE_MARGIN_M,
    GenerationError,
    ProceduralParams,
)

__all__ = [
    "BAR_THICKNESS_M",
    "PASSAGE_MARGIN_M",
    "GenerationError",
    "ProceduralParams",
    "generate_workspace",
    "is_solvable",
]

DEFAULT_PARAMS = ProceduralParams()
"""``generate_workspace``'s default settings."""

_PLACEMENT_TRIES = 40
"""Random positions tried per obstacle before that obstacle is skipped."""


# ------------------------------------------------------------------------------ shapes


def _bar_polyline(points: Sequence[tuple[float, float]]) -> Polygon:
    """A polyline thickened to ``BAR_THICKNESS_M`` with square ends and mitred corners."""
    poly = LineString(points).buffer(0.5 * BAR_THICKNESS_M, cap_style="flat", join_style="mitre")
    return Polygon(poly.exterior.coords)


def _u_trap(rng: np.random.Generator, depth_m: float) -> Polygon:
    """A U opening toward local +y, its base on the local origin."""
    width = rng.uniform(2.2, 3.6)
    half = 0.5 * width
    return _bar_polyline([(-half, depth_m), (-half, 0.0), (half, 0.0), (half, depth_m)])


def _v_trap(rng: np.random.Generator, depth_m: float) -> Polygon:
    """A V (two bars meeting at the origin) opening toward local +y."""
    half_angle = math.radians(rng.uniform(22.0, 38.0))
    arm = depth_m / math.cos(half_angle)
    dx, dy = arm * math.sin(half_angle), arm * math.cos(half_angle)
    return _bar_polyline([(-dx, dy), (0.0, 0.0), (dx, dy)])


def _star(rng: np.random.Generator, depth_m: float) -> Polygon:
    """A star with 4-6 points and pockets about ``depth_m / 2`` deep, centred on the origin."""
    n = int(rng.integers(4, 7))
    outer = rng.uniform(1.1, 1.4) * max(1.2, 0.6 * depth_m)
    inner = outer * rng.uniform(0.3, 0.45)
    phase = rng.uniform(0.0, 2.0 * math.pi)
    pts = []
    for k in range(2 * n):
        r = outer if k % 2 == 0 else inner
        a = phase + k * math.pi / n
        pts.append((r * math.cos(a), r * math.sin(a)))
    return Polygon(pts)


def _convex(rng: np.random.Generator) -> Polygon:
    """A convex polygon of 3-7 vertices, 0.3-0.9 m in radius, or a rectangle."""
    if rng.random() < 0.3:
        return box(
            -rng.uniform(0.25, 0.8),
            -rng.uniform(0.25, 0.8),
            rng.uniform(0.25, 0.8),
            rng.uniform(0.25, 0.8),
        )
    n = int(rng.integers(3, 8))
    radius = rng.uniform(0.3, 0.9)
    angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    if n == 3:  # an evenly spread triangle, not a sliver
        angles = rng.uniform(0.0, 2.0 * math.pi) + np.array([0.0, 2.1, 4.2])
    pts = np.column_stack([np.cos(angles), np.sin(angles)]) * radius
    hull = shapely.convex_hull(shapely.multipoints(pts))
    if not isinstance(hull, Polygon) or hull.area < 0.05:
        return box(-0.4, -0.4, 0.4, 0.4)
    return Polygon(hull.exterior.coords)


def _place(shape: Polygon, angle_deg: float, xy: tuple[float, float]) -> Polygon:
    """``shape`` rotated about the origin by ``angle_deg`` and moved to ``xy``."""
    return Polygon(_placed_coords(shapely.get_coordinates(shape.exterior), angle_deg, xy))


def _placed_coords(coords: np.ndarray, angle_deg: float, xy: tuple[float, float]) -> np.ndarray:
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)
    rot = np.array([[c, s], [-s, c]])
    return np.asarray(coords @ rot + np.asarray(xy))


# ------------------------------------------------------------------------------ drawing


class _Draw:
    """One attempt: obstacles placed so far and the constraints new ones must meet."""

    def __init__(
        self,
        rng: np.random.Generator,
        params: ProceduralParams,
        start: tuple[float, float],
        goal: tuple[float, float],
    ) -> None:
        self.rng = rng
        self.p = params
        self.endpoints = shapely.union_all([Point(start), Point(goal)])
        self.polygons: list[Polygon] = []

    def fits(self, poly: Polygon, touches_wall: bool = False) -> bool:
        """Whether ``poly`` keeps every gap and clearance; cheap bounding-box test first."""
        x0, y0, x1, y1 = poly.bounds
        lim = 0.0 if touches_wall else self.p.min_gap_m
        w, h = self.p.size_m
        eps = 1e-9
        if x0 < lim - eps or y0 < lim - eps or x1 > w - lim + eps or y1 > h - lim + eps:
            return False
        if not poly.is_valid or poly.area < 1e-6:
            return False
        if poly.distance(self.endpoints) < self.p.endpoint_clearance_m:
            return False
        if not self.polygons:
            return True
        return bool(np.min(shapely.distance(poly, self.polygons)) >= self.p.min_gap_m)

    def add_anywhere(self, shape: Polygon) -> bool:
        """Place ``shape`` at a random position and angle where it fits; False if none."""
        w, h = self.p.size_m
        coords = shapely.get_coordinates(shape.exterior)
        for _ in range(_PLACEMENT_TRIES):
            xy = (self.rng.uniform(0.0, w), self.rng.uniform(0.0, h))
            placed = _placed_coords(coords, self.rng.uniform(0.0, 360.0), xy)
            lo, hi = placed.min(axis=0), placed.max(axis=0)
            g = self.p.min_gap_m
            if lo[0] < g or lo[1] < g or hi[0] > w - g or hi[1] > h - g:
                continue  # the common rejection, without building a polygon
            poly = Polygon(placed)
            if self.fits(poly):
                self.polygons.append(poly)
                return True
        return False


def _draw_endpoints(
    rng: np.random.Generator, p: ProceduralParams
) -> tuple[tuple[float, float], tuple[float, float]]:
    w, h = p.size_m
    c = p.endpoint_clearance_m
    while True:  # terminates: __post_init__ checks that the distance can be met
        s = (rng.uniform(c, w - c), rng.uniform(c, h - c))
        g = (rng.uniform(c, w - c), rng.uniform(c, h - c))
        if math.dist(s, g) >= p.min_start_goal_m:
            return s, g


def _line_of_sight_trap(
    d: _Draw, start: tuple[float, float], goal: tuple[float, float], depth_m: float
) -> None:
    """A U or V across the start-goal segment, its opening toward the start, kept only if
    it is a line-of-sight trap by the one definition (:mod:`hvff_gym.planning.traps`)."""
    from hvff_gym.planning.scene import Scene
    from hvff_gym.planning.traps import line_of_sight_trap

    radius = 0.5 * d.p.robot_diameter_m
    sx, sy = start
    gx, gy = goal
    # Local +y (the opening) must point from the trap toward the start.
    angle = math.degrees(math.atan2(sy - gy, sx - gx)) - 90.0
    for _ in range(_PLACEMENT_TRIES // 2):
        shape = _u_trap(d.rng, depth_m) if d.rng.random() < 0.5 else _v_trap(d.rng, depth_m)
        t = d.rng.uniform(0.45, 0.7)  # the base sits this far along the way to the goal
        base = (sx + t * (gx - sx), sy + t * (gy - sy))
        poly = _place(shape, angle, base)
        if (
            d.fits(poly)
            and line_of_sight_trap(Scene(d.p.size_m, (poly,), radius), start, goal) is not None
        ):
            d.polygons.append(poly)
            return


def _gap_wall(d: _Draw) -> None:
    """A wall from field wall to field wall with 1-2 gaps, horizontal or vertical."""
    w, h = d.p.size_m
    vertical = bool(d.rng.random() < 0.5)
    length, across = (h, w) if vertical else (w, h)
    t = BAR_THICKNESS_M
    for _ in range(_PLACEMENT_TRIES // 4):
        pos = d.rng.uniform(0.3 * across, 0.7 * across)
        n_gaps = int(d.rng.integers(1, 3))
        widths = d.rng.uniform(d.p.min_gap_m, 1.5 * d.p.min_gap_m, n_gaps)
        centres = np.sort(d.rng.uniform(1.5, length - 1.5, n_gaps))
        edges = [0.0]
        for c, gw in zip(centres, widths, strict=True):
            edges += [float(c - 0.5 * gw), float(c + 0.5 * gw)]
        edges.append(length)
        bars = []
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a < 0.3:  # gaps that merged or a stub: not a wall with gaps
                break
            bars.append(
                box(pos - 0.5 * t, a, pos + 0.5 * t, b)
                if vertical
                else box(a, pos - 0.5 * t, b, pos + 0.5 * t)
            )
        else:
            if len(bars) == n_gaps + 1 and all(d.fits(bar, touches_wall=True) for bar in bars):
                d.polygons.extend(bars)
                return


def _draw_once(
    rng: np.random.Generator, p: ProceduralParams
) -> tuple[tuple[float, float], tuple[float, float], list[Polygon]]:
    start, goal = _draw_endpoints(rng, p)
    d = _Draw(rng, p, start, goal)

    def depth() -> float:
        return (1.5 + 2.0 * p.difficulty) * rng.uniform(0.85, 1.15)

    if rng.random() < p.difficulty:
        _line_of_sight_trap(d, start, goal, depth())
    if rng.random() < 0.6 * p.difficulty:
        _gap_wall(d)
    trap_share = 0.15 + 0.6 * p.difficulty
    for _ in range(int(rng.integers(p.obstacle_count[0], p.obstacle_count[1] + 1))):
        if rng.random() < trap_share:
            kind = int(rng.integers(3))
            maker = (_u_trap, _v_trap, _star)[kind]
            d.add_anywhere(maker(rng, depth()))
        else:
            d.add_anywhere(_convex(rng))
    return start, goal, d.polygons


def _vertices(poly: Polygon) -> tuple[tuple[float, float], ...]:
    coords = shapely.get_coordinates(poly.exterior)[:-1]
    # Rounded to the millimetre: files stay readable, and round-trips stay exact.
    out: list[tuple[float, float]] = []
    for x, y in np.round(coords, 3):
        v = (float(x), float(y))
        if not out or v != out[-1]:
            out.append(v)
    if len(out) > 1 and out[0] == out[-1]:
        out.pop()
    return tuple(out)


def is_solvable(workspace: Workspace, cell_m: float = 0.1) -> bool:
    """The shipped workspaces' solvability check (``tests/test_workspaces.py``).

    A grid path for the robot inflated by ``PASSAGE_MARGIN_M``, on the grid that errs toward
    blocked (``approx="under"``): ``True`` certifies a path through passages at least
    ``robot_diameter_m + 2 * PASSAGE_MARGIN_M`` wide.
    """
    try:
        return search.path_exists(
            workspace.scene(),
            (workspace.start.x, workspace.start.y),
            (workspace.goal.x, workspace.goal.y),
            cell_m=cell_m,
            margin_m=PASSAGE_MARGIN_M,
            approx="under",
        )
    except ValueError:  # start or goal in a blocked cell at this margin
        return False


def generate_workspace(
    seed: int | np.random.Generator, params: ProceduralParams = DEFAULT_PARAMS
) -> Workspace:
    """Draw a new solvable workspace.

    Args:
        seed: An int ``>= 0`` (the same int gives the same workspace, named
            ``Procedural-<seed>``) or a ``np.random.Generator`` to draw from (it advances;
            the workspace is named ``Procedural``).
        params: What to draw; see :class:`ProceduralParams`.

    Returns:
        A validated workspace whose description says it is procedural and lists the seed,
        the attempt that succeeded and the parameters.

    Raises:
        GenerationError: if no draw passes the checks within ``params.max_attempts``.
    """
    if isinstance(seed, np.random.Generator):
        rng, name, seed_text = seed, "Procedural", "a caller's np.random.Generator"
    elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        rng, name, seed_text = np.random.default_rng(int(seed)), f"Procedural-{seed}", str(seed)
    else:
        raise TypeError(
            f"generate_workspace(seed=...) takes an int >= 0 or a np.random.Generator, got {seed!r}"
        )
    heading_span = 180.0
    for attempt in range(1, params.max_attempts + 1):
        start, goal, polygons = _draw_once(rng, params)
        # Heading toward the goal, give or take: the robot does not start facing a wall.
        heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
        heading += rng.uniform(-0.5, 0.5) * heading_span
        description = (
            f"Procedural workspace (hvff_gym.workspace.procedural.generate_workspace), seed "
            f"{seed_text}, attempt {attempt}, difficulty {params.difficulty:g}, "
            f"{len(polygons)} obstacles: U and V traps, stars, walls with gaps and convex "
            f"clutter; solvable through passages >= "
            f"{params.robot_diameter_m + 2 * PASSAGE_MARGIN_M:g} m wide."
        )
        try:
            ws = Workspace.from_dict(
                {
                    "format": "hvff-workspace/1",
                    "name": name,
                    "description": description,
                    "size_m": list(params.size_m),
                    "robot_diameter_m": params.robot_diameter_m,
                    "start": {
                        "x": round(start[0], 3),
                        "y": round(start[1], 3),
                        "heading_deg": round(heading, 1),
                    },
                    "goal": {"x": round(goal[0], 3), "y": round(goal[1], 3)},
                    "obstacles": [
                        {"vertices": [list(v) for v in _vertices(p)], "known": True}
                        for p in polygons
                    ],
                },
                source=f"<{name}>",
            )
        except ValueError:  # rounding made a polygon degenerate: draw again
            continue
        if is_solvable(ws, params.cell_m):
            return ws
    raise GenerationError(
        f"generate_workspace(seed={seed_text}): no solvable workspace in "
        f"{params.max_attempts} attempts with {params!r}; lower difficulty "
        f"or obstacle_count, or raise max_attempts"
    )


__all__ = [
    "PASSAGE_MARGIN_M",
    "GenerationError",
    "ProceduralParams",
    "generate_workspace",
    "is_solvable",
]
