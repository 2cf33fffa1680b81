"""The reference planner: an ORACLE that cheats on knowledge.

:class:`PathFollowerPolicy` reads the whole workspace, known *and unknown* obstacles, plans
the shortest path with a safety margin before the robot moves, and tracks it with
:class:`~hvff_gym.policies.tracking.PurePursuitTracker`. No real robot of the paper's
setting could do this (it knows only its a-priori map and its sensors), so the oracle is not
a competitor: it is the benchmark's upper bound, and :func:`shortest_feasible_length_m`
gives each workspace the path length against which path efficiency is measured.

Planning is a search on the occupancy grid of :func:`hvff_gym.geometry.free_grid` (the same
8-connected octile metric as :func:`hvff_gym.geometry.grid_shortest_path`) whose result is
shortened by :func:`hvff_gym.geometry.smooth_path`. Instead of an A* per episode it runs one
Dijkstra search *from the goal* over the whole grid and caches it, with the grid, per
(workspace, margin, cell size, goal): every start of every trial then reads its path off
the cached search in well under a millisecond, and only the smoothing (tens of ms) is per
episode. The grid path has exactly the A* length (both are optimal on the same graph).
"""

from __future__ import annotations

import functools
import heapq
import math
import time
from dataclasses import dataclass
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np
import shapely
from shapely.geometry import LineString

from hvff_gym import geometry
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, ScriptedPolicy
from hvff_gym.policies.tracking import PurePursuitParams, PurePursuitTracker
from hvff_gym.workspace import Workspace

DEFAULT_MARGIN_M = 0.25
"""Clearance kept beyond the robot's radius when planning [m]. The shipped workspaces are
all solvable at this margin (``tests/test_workspaces.py``), and it is more than the
tracker's worst cross-track error, so the planned path can be driven without contact."""

_SQRT2 = math.sqrt(2.0)
_STEPS_RC = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
_GOAL = -2  # parent marker: from this cell, the next point is the goal itself
_O = TypeVar("_O", bound="PathFollowerPolicy")


@dataclass(frozen=True)
class PlannedPath:
    """A planned path and how it was obtained.

    Attributes:
        points: The smoothed path ``(K, 2)`` [m], from the start to the goal.
        length_m: Its length [m].
        grid_length_m: Length of the grid path before smoothing [m] (the A* length).
        margin_m: The margin actually planned with [m]; below ``requested_margin_m`` only
            if no path exists at the requested one.
        requested_margin_m: The margin asked for [m].
        start_connected: The start lay within the margin of an obstacle, so the path begins
            with a straight leg to the best reachable free cell, clear at half the start's
            clearance (the leg moves away from the obstacle).
        goal_connected: The same for the goal, at the path's end.
    """

    points: np.ndarray
    length_m: float
    grid_length_m: float
    margin_m: float
    requested_margin_m: float
    start_connected: bool
    goal_connected: bool


# ------------------------------------------------------------------------------ planning


@functools.lru_cache(maxsize=32)
def _planning_grid(workspace: Workspace, margin_m: float, cell_m: float) -> np.ndarray:
    """:func:`geometry.free_grid` over all obstacles, cached; read-only."""
    grid = geometry.free_grid(workspace, cell_m, margin_m, known_only=False)
    grid.flags.writeable = False
    return grid


@functools.lru_cache(maxsize=32)
def _region(workspace: Workspace, margin_m: float) -> Any:
    """The prepared C-space obstacle region over all obstacles at ``margin_m``, cached."""
    region = geometry.inflated_obstacles(workspace, margin_m, known_only=False)
    shapely.prepare(region)
    return region


def _clear(workspace: Workspace, margin_m: float, a: geometry.Point2,
           b: geometry.Point2) -> bool:
    return not _region(workspace, margin_m).intersects(LineString([a, b]))


def _connector_margin(workspace: Workspace, point: geometry.Point2, margin_m: float) -> float:
    """Margin for a connector leg from a point that is closer than ``margin_m`` to an edge."""
    spare = geometry.clearance_m(workspace, point) - workspace.robot_radius_m
    return min(margin_m, 0.5 * spare)


def _candidates(grid: np.ndarray, point: geometry.Point2, cell_m: float, radius_m: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free cells within ``radius_m`` of ``point``: rows, cols and distances [m]."""
    rows, cols = grid.shape
    r0 = max(math.floor((point[1] - radius_m) / cell_m), 0)
    r1 = min(math.floor((point[1] + radius_m) / cell_m) + 1, rows)
    c0 = max(math.floor((point[0] - radius_m) / cell_m), 0)
    c1 = min(math.floor((point[0] + radius_m) / cell_m) + 1, cols)
    rr, cc = np.nonzero(grid[r0:r1, c0:c1])
    rr, cc = rr + r0, cc + c0
    d = np.hypot((cc + 0.5) * cell_m - point[0], (rr + 0.5) * cell_m - point[1])
    near = d <= radius_m
    return rr[near], cc[near], d[near]


@dataclass(frozen=True)
class _CostToGo:
    """A Dijkstra search from the goal over a padded, flattened grid.

    ``cost[i]`` is the grid path length from cell ``i`` to the goal [cells] (inf where
    unreachable), ``parent[i]`` the next cell toward the goal, or ``_GOAL``. Stored as
    read-only numpy arrays: 1.2 MB per search on a 320 x 320 grid, against ~7 MB as lists.
    """

    cost: np.ndarray
    parent: np.ndarray
    stride: int
    goal_connected: bool


@functools.lru_cache(maxsize=16)
def _cost_to_go(workspace: Workspace, margin_m: float, cell_m: float,
                goal: geometry.Point2) -> _CostToGo | None:
    """Search from ``goal`` over the grid at ``margin_m``; None if the goal cannot be joined."""
    grid = _planning_grid(workspace, margin_m, cell_m)
    rows, cols = grid.shape
    stride = cols + 2
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = grid
    free = padded.ravel().tolist()
    gr, gc = geometry.point_to_cell(goal, cell_m, (rows, cols))
    sources: list[tuple[float, int]] = []
    goal_connected = not grid[gr, gc]
    if not goal_connected:
        sources.append((0.0, (gr + 1) * stride + gc + 1))
    else:
        # The goal is within the margin of an edge: join it to every nearby free cell that a
        # straight leg reaches, at the cost of that leg.
        leg_margin = _connector_margin(workspace, goal, margin_m)
        rr, cc, dd = _candidates(grid, goal, cell_m, 2.0 * (margin_m + 2.0 * cell_m))
        for r, c, d in zip(rr.tolist(), cc.tolist(), dd.tolist(), strict=True):
            if _clear(workspace, leg_margin, geometry.cell_centre(r, c, cell_m), goal):
                sources.append((d / cell_m, (r + 1) * stride + c + 1))
    if not sources:
        return None
    cost = [math.inf] * len(free)
    parent = [-1] * len(free)
    heap: list[tuple[float, int]] = []
    for d, i in sources:
        cost[i] = d
        parent[i] = _GOAL
        heap.append((d, i))
    heapq.heapify(heap)
    steps = [(dr * stride + dc, _SQRT2 if dr and dc else 1.0) for dr, dc in _STEPS_RC]
    while heap:
        d, i = heapq.heappop(heap)
        if d > cost[i]:
            continue
        for o, step in steps:
            j = i + o
            if free[j]:
                nd = d + step
                if nd < cost[j]:
                    cost[j] = nd
                    parent[j] = i
                    heapq.heappush(heap, (nd, j))
    cost_a = np.array(cost, dtype=np.float64)
    parent_a = np.array(parent, dtype=np.int64)
    cost_a.flags.writeable = False
    parent_a.flags.writeable = False
    return _CostToGo(cost_a, parent_a, stride, goal_connected)


def _grid_path(workspace: Workspace, start: geometry.Point2, goal: geometry.Point2,
               margin_m: float, cell_m: float) -> tuple[list[geometry.Point2], bool, bool] | None:
    """``[start, cell centres..., goal]`` at ``margin_m``, or None if there is none."""
    field = _cost_to_go(workspace, margin_m, cell_m, goal)
    if field is None:
        return None
    grid = _planning_grid(workspace, margin_m, cell_m)
    stride, cost, parent = field.stride, field.cost, field.parent
    sr, sc = geometry.point_to_cell(start, cell_m, grid.shape)
    first = (sr + 1) * stride + sc + 1
    start_connected = not grid[sr, sc]
    if start_connected or math.isinf(float(cost[first])):
        # Join the start to the reachable free cell that minimises leg + cost to go.
        leg_margin = _connector_margin(workspace, start, margin_m)
        rr, cc, dd = _candidates(grid, start, cell_m, 2.0 * (margin_m + 2.0 * cell_m))
        flat = (rr + 1) * stride + cc + 1
        total = dd + cost[flat] * cell_m
        first = -1
        for k in np.argsort(total, kind="stable").tolist():
            if math.isinf(total[k]):
                break
            if _clear(workspace, leg_margin, start,
                      geometry.cell_centre(int(rr[k]), int(cc[k]), cell_m)):
                first = int(flat[k])
                start_connected = True
                break
        if first < 0:
            return None
    chain = [first]
    while (nxt := int(parent[chain[-1]])) != _GOAL:
        chain.append(nxt)
    centres = [geometry.cell_centre(i // stride - 1, i % stride - 1, cell_m) for i in chain]
    return [start, *centres, goal], start_connected, field.goal_connected


def plan_path(workspace: Workspace, start_xy: geometry.Point2, goal_xy: geometry.Point2,
              margin_m: float = DEFAULT_MARGIN_M,
              cell_m: float = geometry.DEFAULT_CELL_M) -> PlannedPath:
    """The shortest path the oracle plans, over ALL obstacles (known and unknown).

    An 8-connected grid path at ``margin_m`` beyond the robot radius (cached Dijkstra search
    from the goal; the A* length of :func:`hvff_gym.geometry.grid_shortest_path`), shortened
    by :func:`hvff_gym.geometry.smooth_path` with the same margin. A start or goal closer
    than the margin to an edge is joined by a straight leg (see :class:`PlannedPath`). If
    no path exists at ``margin_m``, half of it and then 0 are tried; ``margin_m`` of the
    result says which was used.

    Args:
        workspace: The workspace, unknown obstacles included.
        start_xy: Start ``(x, y)`` [m].
        goal_xy: Goal ``(x, y)`` [m].
        margin_m: Clearance beyond the robot radius [m], >= 0.
        cell_m: Grid cell [m], in ``(0, 0.25]``.

    Raises:
        ValueError: for a negative margin, or if no path exists even at margin 0.
    """
    if not (math.isfinite(margin_m) and margin_m >= 0.0):
        raise ValueError(f"plan_path: margin_m must be a finite number >= 0, got {margin_m!r}")
    start = (float(start_xy[0]), float(start_xy[1]))
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    margins = [margin_m] + ([0.5 * margin_m, 0.0] if margin_m > 0.0 else [])
    for m in margins:
        found = _grid_path(workspace, start, goal, m, cell_m)
        if found is None:
            continue
        raw, start_connected, goal_connected = found
        smooth = geometry.smooth_path(workspace, raw, m, known_only=False)
        return PlannedPath(points=np.asarray(smooth, dtype=np.float64).reshape(-1, 2),
                           length_m=geometry.path_length(smooth),
                           grid_length_m=geometry.path_length(raw), margin_m=m,
                           requested_margin_m=margin_m, start_connected=start_connected,
                           goal_connected=goal_connected)
    raise ValueError(f"{workspace.source}: no collision-free path from {start} to {goal} for "
                     f"a robot of radius {workspace.robot_radius_m:g} m, even with no margin "
                     f"(grid cell {cell_m:g} m); check the workspace with "
                     f"geometry.grid_path_exists or try a smaller cell_m")


def shortest_feasible_length_m(workspace: Workspace, start_xy: geometry.Point2 | None = None,
                               goal_xy: geometry.Point2 | None = None,
                               margin_m: float = DEFAULT_MARGIN_M,
                               cell_m: float = geometry.DEFAULT_CELL_M) -> float:
    """The benchmark's reference length for path efficiency [m]: the oracle's planned path.

    The path keeps ``margin_m`` (0.25 m by default) of clearance beyond the robot radius
    from every obstacle, known and unknown, and every wall: the clearance at which every
    shipped workspace is solvable, and at which the oracle drives its path without contact.
    It is a grid path smoothed by shortcuts (:func:`plan_path`), so it is an *upper bound*
    of the true shortest length at that margin (a few per cent above it, the smoothing
    keeping the grid's vertices) and a lower bound of nothing: a policy hugging obstacles
    more closely can be shorter, and have an efficiency above 1.

    Args:
        workspace: The workspace.
        start_xy: Start [m]; the workspace's nominal start if None.
        goal_xy: Goal [m]; the workspace's goal if None.
        margin_m: Clearance beyond the robot radius [m].
        cell_m: Grid cell [m].

    Raises:
        ValueError: if no path exists (see :func:`plan_path`), or if no path exists at
            ``margin_m`` itself (a reference length at a smaller margin would be unfair).
    """
    start = start_xy if start_xy is not None else (workspace.start.x, workspace.start.y)
    goal = goal_xy if goal_xy is not None else (workspace.goal.x, workspace.goal.y)
    plan = plan_path(workspace, start, goal, margin_m, cell_m)
    if plan.margin_m != margin_m:
        raise ValueError(f"{workspace.source}: no path from {start} to {goal} keeps "
                         f"margin_m={margin_m:g} m (one exists at {plan.margin_m:g} m); pass "
                         f"a smaller margin_m")
    return plan.length_m


# ------------------------------------------------------------------------------ policy


class PathFollowerPolicy(ScriptedPolicy):
    """ORACLE - CHEATS ON KNOWLEDGE: plans on the full map, unknown obstacles included.

    **This is the only policy that reads** ``env.unwrapped.workspace``. Every other policy is
    built from the a-priori map (``known_map``) and sees unknown obstacles only through its
    sensors, as the paper's robot does; the oracle knows every obstacle before it moves. It
    is the benchmark's upper bound and the source of each workspace's shortest feasible path
    length, never a fair competitor.

    At :meth:`reset` it plans from ``info["pose"]`` to ``info["goal"]`` (so goals set by
    ``reset(options=...)`` are honoured) with :func:`plan_path` at ``margin_m`` beyond the
    robot radius; :meth:`act` tracks the plan with a :class:`PurePursuitTracker`. It ignores
    the observation: the ranges can tell it nothing it does not already know.

    Args:
        known_map: The env's a-priori map (drive limits and robot size come from it).
        workspace: The env's full workspace, unknown obstacles included.
        margin_m: Planning clearance beyond the robot radius [m] (:data:`DEFAULT_MARGIN_M`).
        cell_m: Planning grid cell [m].
        params: Tracker tuning.

    Raises:
        ValueError: if ``workspace`` is not the workspace ``known_map`` was made from.
    """

    name = "oracle"

    def __init__(self, known_map: KnownMap, workspace: Workspace, *,
                 margin_m: float = DEFAULT_MARGIN_M, cell_m: float = geometry.DEFAULT_CELL_M,
                 params: PurePursuitParams | None = None) -> None:
        super().__init__(known_map)
        if (workspace.name != known_map.name or workspace.size_m != known_map.size_m
                or workspace.robot_diameter_m != known_map.robot_diameter_m
                or workspace.known_obstacles != known_map.obstacles):
            raise ValueError(f"PathFollowerPolicy: workspace {workspace.name!r} does not match "
                             f"the known map {known_map.name!r}; pass the env's own "
                             f"workspace (use PathFollowerPolicy.from_env(env))")
        if not (isinstance(margin_m, (int, float)) and math.isfinite(margin_m)
                and margin_m >= 0.0):
            raise ValueError(f"PathFollowerPolicy: margin_m must be a finite number >= 0, got "
                             f"{margin_m!r}")
        self.workspace = workspace
        self.margin_m = float(margin_m)
        self.cell_m = float(cell_m)
        self.tracker = PurePursuitTracker(known_map.drive, known_map.robot_diameter_m, params)
        self._plan: PlannedPath | None = None
        self.planning_time_s = math.nan
        """Wall time of the last :meth:`reset`'s planning [s] (faster once cached)."""

    @classmethod
    def from_env(cls: type[_O], env: gym.Env, **kwargs: Any) -> _O:
        """Build the oracle from ``env.unwrapped.known_map`` AND ``env.unwrapped.workspace``.

        Unlike every other policy, this reads the full workspace: the cheat that makes it an
        oracle.
        """
        unwrapped = env.unwrapped
        known_map = getattr(unwrapped, "known_map", None)
        workspace = getattr(unwrapped, "workspace", None)
        if not isinstance(known_map, KnownMap) or not isinstance(workspace, Workspace):
            raise TypeError(f"{cls.__name__}.from_env needs an hvff_gym NavigationEnv "
                            f"(env.unwrapped.known_map and .workspace), got "
                            f"{type(unwrapped).__name__}")
        return cls(known_map, workspace, **kwargs)

    # ------------------------------------------------------------------ episode

    def reset(self, observation: np.ndarray, info: Info) -> None:
        """Plan from ``info["pose"]`` to ``info["goal"]`` and start tracking the plan."""
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        t0 = time.perf_counter()
        self._plan = plan_path(self.workspace, (x, y), (gx, gy), self.margin_m, self.cell_m)
        self.planning_time_s = time.perf_counter() - t0
        self.tracker.set_path(self._plan.points)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Track the plan: pure pursuit on ``info["pose"]``.

        Raises:
            RuntimeError: if called before :meth:`reset`.
        """
        if self._plan is None:
            raise RuntimeError("PathFollowerPolicy.act called before reset(observation, info)")
        forward, turn = self.tracker.command(info["pose"])
        return self.wheel_command(forward, turn)

    # ------------------------------------------------------------------ plan

    @property
    def plan(self) -> PlannedPath:
        """The current episode's plan (see :class:`PlannedPath`).

        Raises:
            RuntimeError: before the first :meth:`reset`.
        """
        if self._plan is None:
            raise RuntimeError("PathFollowerPolicy: no plan yet; call reset(observation, info)")
        return self._plan

    @property
    def planned_path(self) -> np.ndarray:
        """The planned path ``(K, 2)`` [m], start to goal."""
        return self.plan.points

    @property
    def planned_length_m(self) -> float:
        """Length of the planned path [m]."""
        return self.plan.length_m

    def draw(self, canvas: Any) -> None:
        """Overlay: the planned path (a translucent purple band, so the env's blue trail
        shows through it, vertices as rings) and the segment from the progress point to the
        lookahead point (orange)."""
        if self._plan is None:
            return
        canvas.polyline(self._plan.points, (204, 121, 167, 110), 6)
        for p in self._plan.points[1:-1]:
            canvas.marker(p, (204, 121, 167), 3, "o")
        if self.tracker.lookahead_point is not None:
            canvas.line(self.tracker.point_at(self.tracker.progress_m),
                        self.tracker.lookahead_point, (230, 159, 0), 2)
            canvas.marker(self.tracker.lookahead_point, (230, 159, 0), 5, "+")
        canvas.text((0.2, self.workspace.size_m[1] - 0.2), f"oracle (knows all obstacles): plan "
                    f"{self._plan.length_m:.2f} m", (0, 0, 0), 16)
