"""Step II as a careful surveyor makes it, and the tools of Step III along the way.

* :class:`GridSurvey` (Step II, Section 5): on the occupancy grid of the known map (robot
  radius plus :data:`SURVEY_MARGIN_M`), where does the VFF field toward a target come to
  rest? The field's attraction is the straight-line pull of Models 20-21; its repulsion
  keeps the robot off the obstacles, which the grid's margin stands for. A steepest descent
  of the goal distance over the free cells (:func:`hvff_gym.planning.minima.descent_field`)
  ends either at the target or at a local minimum, whatever forms it: a concave pocket, a
  field-wall corner, separate bars, a flat face met head-on, a gap too narrow for VFF.
  :meth:`GridSurvey.trapped` is our ``I_LS``: the descent from the robot ends away from the
  target.
* :func:`safe_virtual_obstacle` (VOC, Section 4.1.2.2 Step 5): the paper's virtual obstacle
  on the line of sight next to the robot, checked against the free space so that it never
  seals the way to the first virtual goal.
* :func:`opening_crossed` and :func:`opening_goals` (``T_nso``, Section 4.1.4.1): whether the
  way to the goal leads through a narrow opening, on the line of sight or not, and the pair
  of virtual goals that line the robot up with it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from shapely.geometry import LineString

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.grid import free_grid, point_to_cell
from hvff_gym.planning.minima import DescentField, descent_field
from hvff_gym.planning.search import cells_connected
from hvff_gym.planning.visibility import FreeSpace, Point2
from hvff_gym.policies.hvff.survey import NarrowOpening

SURVEY_CELL_M = 0.1
"""Cell of the survey grid [m]: a fifth of the robot diameter; 160 x 160 cells on 16 m."""

SURVEY_MARGIN_M = 0.2
"""Clearance beyond the robot radius of the survey grid [m]. VFF's repulsion keeps the robot
0.4-0.85 m (rim to wall) off a wall it slides along (``VFFParams.repulsion_gain_m2``), so a
gap that leaves less than this margin each side is one VFF does not enter head-on: at 0.2 m
a gap under 0.9 m is closed to the survey, and the descent stops in front of it."""

TRAP_TOLERANCE_M = 0.35
"""A descent that ends this close to the target [m] reaches it (grid and goal-cell error)."""


_NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


def walk_descent(
    free: np.ndarray, cell_m: float, start: Point2, target: Point2
) -> tuple[Point2, float] | None:
    """Where the steepest descent of the distance to ``target`` from ``start`` rests on the
    free grid ``free`` (cell ``cell_m``), and its distance to ``target`` [m], walked cell by
    cell (the rule of :func:`~hvff_gym.planning.minima.descent_field`, without computing the
    whole field); None if no free cell lies within 5 cells of ``start`` (as
    :meth:`~hvff_gym.planning.minima.DescentField.end_of`)."""
    shape = (int(free.shape[0]), int(free.shape[1]))
    flat = free.tobytes()  # flat, row-major: indexing bytes beats numpy scalars
    rows, cols = shape
    c = cell_m
    r0, c0 = point_to_cell(start, c, shape)
    best: tuple[float, int, int] | None = None
    for r in range(max(r0 - 5, 0), min(r0 + 6, rows)):
        for q in range(max(c0 - 5, 0), min(c0 + 6, cols)):
            if flat[r * cols + q]:
                d = math.hypot(r - r0, q - c0)
                if best is None or d < best[0]:
                    best = (d, r, q)
    if best is None:
        return None
    _, r, q = best
    tx, ty = target
    here = math.hypot((q + 0.5) * c - tx, (r + 0.5) * c - ty)
    for _ in range(rows * cols):
        step: tuple[float, int, int] | None = None
        for dr, dc in _NEIGHBOURS:
            nr, nq = r + dr, q + dc
            if 0 <= nr < rows and 0 <= nq < cols and flat[nr * cols + nq]:
                d = math.hypot((nq + 0.5) * c - tx, (nr + 0.5) * c - ty)
                if d < (here if step is None else step[0]) - 1e-9:
                    step = (d, nr, nq)
        if step is None:
            break
        here, r, q = step
    return ((q + 0.5) * c, (r + 0.5) * c), here


class GridSurvey:
    """The known map's survey grid and its descent fields, one per target (cached).

    Args:
        known_map: The a-priori map (known obstacles only).
        cell_m: Grid cell [m].
        margin_m: Clearance beyond the robot radius [m].
    """

    def __init__(
        self, known_map: KnownMap, cell_m: float = SURVEY_CELL_M, margin_m: float = SURVEY_MARGIN_M
    ) -> None:
        self.cell_m = cell_m
        self.free = free_grid(known_map.scene(), cell_m, margin_m)
        self.free.flags.writeable = False
        self._fields: dict[Point2, DescentField] = {}

    def field(self, target: Point2) -> DescentField:
        """The descent field toward ``target`` (computed once per target)."""
        key = (round(target[0], 6), round(target[1], 6))
        if key not in self._fields:
            if len(self._fields) > 32:
                self._fields.clear()
            self._fields[key] = descent_field(self.free, self.cell_m, key)
        return self._fields[key]

    def trapped(self, robot: Point2, target: Point2) -> bool:
        """Our ``I_LS``: the VFF descent from ``robot`` toward ``target`` rests away from it."""
        end = self.field(target).end_of(robot, self.free)
        return end is not None and end[1] > TRAP_TOLERANCE_M

    def connected(self, a: Point2, b: Point2, blocked: np.ndarray | None = None) -> bool:
        """Whether free cells join ``a`` and ``b``, with the cells ``blocked`` ``(K, 2)``
        (``(row, col)``) taken out first."""
        grid = self.free.copy()
        if blocked is not None and len(blocked):
            grid[blocked[:, 0], blocked[:, 1]] = False
        shape = (int(grid.shape[0]), int(grid.shape[1]))
        ca, cb = point_to_cell(a, self.cell_m, shape), point_to_cell(b, self.cell_m, shape)
        if not (grid[ca] and grid[cb]):
            return True  # an end off the grid's free cells: nothing to judge, do not veto
        return cells_connected(grid, ca, cb)

    def cells_near(self, segment: tuple[Point2, Point2], reach_m: float) -> np.ndarray:
        """``(K, 2)`` cells whose centres lie within ``reach_m`` of ``segment``."""
        (ax, ay), (bx, by) = segment
        rows, cols = self.free.shape
        c = self.cell_m
        lo_c = max(int((min(ax, bx) - reach_m) / c), 0)
        hi_c = min(int((max(ax, bx) + reach_m) / c) + 1, cols)
        lo_r = max(int((min(ay, by) - reach_m) / c), 0)
        hi_r = min(int((max(ay, by) + reach_m) / c) + 1, rows)
        rr, cc = np.mgrid[lo_r:hi_r, lo_c:hi_c]
        px, py = (cc + 0.5) * c, (rr + 0.5) * c
        dx, dy = bx - ax, by - ay
        t = np.clip(((px - ax) * dx + (py - ay) * dy) / max(dx * dx + dy * dy, 1e-12), 0, 1)
        near = np.hypot(px - ax - t * dx, py - ay - t * dy) <= reach_m
        return np.stack((rr[near], cc[near]), axis=1)


def safe_virtual_obstacle(
    survey: GridSurvey,
    known_map: KnownMap,
    robot: Point2,
    goal: Point2,
    first_target: Point2,
    descent: bool = False,
    refused: list[tuple[Point2, Point2]] | None = None,
) -> tuple[Point2, Point2] | None:
    """The virtual obstacle (Section 4.1.2.2, Step 5) that cannot seal the way on.

    Size and place: as the paper's Figs. 3a-3b and ``hvff-literal``, a segment across the
    line of sight one robot diameter ahead of the robot (its front plus half a diameter),
    reaching one diameter to either side (the robot's swept width with half a diameter to
    spare), so the robot's first move is away from the trap. Checked against the free space:
    with the segment, inflated by the robot radius, taken out of the survey grid, the robot
    must still reach ``first_target`` (the first virtual goal). If it cannot (a dead-end
    corridor 1.2 m wide, a robot pressed against a wall), the half-width is shrunk to 0.5
    and then 0.25 diameters; if even that seals the way, there is no virtual obstacle.

    ``descent=True`` (``hvff+``, beyond the paper) asks more of each size: with the segment
    grown like an obstacle of the survey (the robot radius plus :data:`SURVEY_MARGIN_M`: it
    repels like a wall), the steepest descent toward ``first_target`` from ``robot`` must
    reach it (:func:`walk_descent`), not just a path exist. A segment that leaves only a gap
    VFF will not enter, or stands across the way to the first virtual goal, is a new trap.

    ``refused``, if given, gets every segment the check turned down, in order (the policy's
    ``vo_refusals`` counter).

    Lifetime (kept by the policy): until the first virtual goal is reached or skipped, or
    Step III re-plans; its job is the first move, and once the robot heads for a virtual
    goal the chain keeps it out of the trap.
    """
    dia = known_map.robot_diameter_m
    length = math.dist(robot, goal)
    if length < 2.0 * dia:
        return None
    ux, uy = (goal[0] - robot[0]) / length, (goal[1] - robot[1]) / length
    cx, cy = robot[0] + dia * ux, robot[1] + dia * uy
    for half in (dia, 0.5 * dia, 0.25 * dia):
        seg = ((cx - half * uy, cy + half * ux), (cx + half * uy, cy - half * ux))
        if descent:
            cells = survey.cells_near(seg, known_map.robot_radius_m + SURVEY_MARGIN_M)
            grid = survey.free.copy()
            grid[cells[:, 0], cells[:, 1]] = False
            end = walk_descent(grid, survey.cell_m, robot, first_target)
            if end is None or end[1] <= TRAP_TOLERANCE_M:
                return seg
        else:
            cells = survey.cells_near(seg, known_map.robot_radius_m)
            if survey.connected(robot, first_target, cells):
                return seg
        if refused is not None:
            refused.append(seg)
    return None


def opening_crossed(
    openings: Sequence[NarrowOpening], path: Sequence[Point2]
) -> tuple[NarrowOpening, int] | None:
    """``T_nso``: the first narrow opening the way ``path`` (robot, virtual goals, goal)
    passes through, and the index of the leg that does; None if it passes none.

    Robot and goal are "at opposite ends of the space in between two narrowly spaced
    obstacles" (Section 4.1.4.1) exactly when the way from one to the other crosses the
    opening, whether or not the straight line of sight does.
    """
    for k, (a, b) in enumerate(itertools.pairwise(path)):
        leg = LineString([a, b])
        for opening in openings:
            hit = leg.intersection(opening.line)
            if hit.is_empty:
                continue
            point = hit.representative_point()
            ends = opening.segment
            if min(math.dist((point.x, point.y), e) for e in ends) > 0.2 * opening.width_m:
                return opening, k
    return None


def opening_goals(
    opening: NarrowOpening, before: Point2, sight: FreeSpace, lead_m: float
) -> tuple[Point2, Point2] | None:
    """Two virtual goals on the opening's centre line, ``lead_m`` before and after it, the
    first on ``before``'s side: VFF then meets the opening square and centred, where the
    pulls of its two jaws cancel. None if either lacks the robot radius of clearance."""
    (ax, ay), (bx, by) = opening.segment
    mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)
    nx, ny = -(by - ay) / opening.width_m, (bx - ax) / opening.width_m
    if nx * (before[0] - mx) + ny * (before[1] - my) > 0.0:
        nx, ny = -nx, -ny
    pre = (mx - lead_m * nx, my - lead_m * ny)
    post = (mx + lead_m * nx, my + lead_m * ny)
    r = sight.robot_radius_m
    if sight.clearance(pre, include_walls=True) < r or sight.clearance(post, True) < r:
        return None
    return pre, post
