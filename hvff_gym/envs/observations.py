"""The env's observation (:func:`sensor_observation`), and variants: the a-priori map as
part of the observation.

HVFF reads the robot's a-priori map (``env.unwrapped.known_map``); a learned agent that
sees only the range sensor and the goal does not. :class:`KnownMapObservation` offers a
learned agent the same knowledge, as numbers it can act on: an egocentric window of the
known map's geodesic cost-to-go to the goal, and optionally an egocentric raster of the
known obstacles. :class:`KnownMapFeatures` computes them from a ``KnownMap``, a goal and a
pose alone, so a policy can compute them outside the wrapper from ``info`` (as
``hvff-bench`` hands it ``obs`` and ``info``).

Nothing here reads the simulator's full workspace: the cost-to-go is searched over the
*known* obstacles only, the ones HVFF also knows. :class:`SensedMapFeatures` gives the same
windows with no a-priori obstacle at all, on a map the robot builds from its own range
readings and pose (``map_source="sensed"``), for sensors-only learners.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.distance_field import (
    DEFAULT_FIELD_CELL_M,
    GoalDistanceField,
    cost_at_m,
    nearest_free_cell,
)
from hvff_gym.planning.grid import free_grid
from hvff_gym.workspace import GoalPoint, StartPose, Workspace

MapSource = Literal["known", "sensed", "known+sensed"]
"""Where the windows' map comes from: ``known``, the a-priori map's obstacles
(:class:`KnownMapFeatures`); ``sensed``, an occupancy grid built from the robot's own range
readings over the episode, no a-priori obstacle at all (:class:`SensedMapFeatures`);
``known+sensed``, that grid on top of the a-priori map's obstacles (what ``hvff+`` plans on:
a partially known map completed by what the sensors find)."""

MAP_SOURCES: tuple[MapSource, ...] = ("known", "sensed", "known+sensed")

Channel = Literal["cost", "obstacles"]
"""``cost``: relative geodesic cost-to-go; ``obstacles``: known-obstacle occupancy."""

CHANNELS: tuple[Channel, ...] = ("cost", "obstacles")

BLOCKED_COST = 1.0
"""Value of the cost channel where the cost-to-go is unknown: inside the margin of a known
obstacle or wall, behind it, or outside the field."""


def sensor_observation_space(num_rays: int) -> spaces.Box:
    """The env's own observation space for ``num_rays`` rays: ranges, goal distance, goal
    bearing as sine and cosine, forward speed and turn rate, each normalised (the table in
    :class:`~hvff_gym.envs.navigation.NavigationEnv`'s Observation Space)."""
    low = np.concatenate([np.zeros(num_rays), [0.0, -1.0, -1.0, -1.0, -1.0]]).astype(np.float32)
    return spaces.Box(low, np.ones(num_rays + 5, dtype=np.float32), dtype=np.float32)


def sensor_observation(
    ranges: np.ndarray, distance: float, bearing_rad: float, speed: float, turn_rate: float
) -> np.ndarray:
    """One observation of :func:`sensor_observation_space`, ``float32``.

    Args:
        ranges: Every ray's range over the maximum range.
        distance: Goal distance over the field's diagonal (capped at 1).
        bearing_rad: Goal bearing in the robot frame [rad], counter-clockwise positive.
        speed: Forward speed over ``v_max`` (clipped to [-1, 1]).
        turn_rate: Turn rate over the largest one (clipped to [-1, 1]).
    """
    n = ranges.shape[0]
    obs = np.empty(n + 5, dtype=np.float32)
    obs[:n] = ranges
    obs[n] = min(distance, 1.0)
    obs[n + 1] = math.sin(bearing_rad)
    obs[n + 2] = math.cos(bearing_rad)
    obs[n + 3] = min(max(speed, -1.0), 1.0)
    obs[n + 4] = min(max(turn_rate, -1.0), 1.0)
    return obs


@dataclass(frozen=True)
class KnownMapObservationConfig:
    """Layout of the map features.

    Attributes:
        window_cells: Samples per side of the square egocentric window (odd, so that the
            robot sits on the centre sample).
        window_cell_m: Spacing of the samples [m]; the window spans
            ``(window_cells - 1) * window_cell_m`` per side.
        channels: Which windows to append, in this order (see :data:`CHANNELS`).
        margin_m: Clearance beyond the robot radius that the cost-to-go's paths keep [m]
            (the oracle plans at 0.25 m). Where this leaves the goal without a free cell,
            the field falls back to no margin.
        field_cell_m: Grid cell of the cost-to-go search [m].
        cost_scale_m: Cost differences are divided by this [m] and clipped to ``[-1, 1]``;
            default (None): the window's half-diagonal.
        map_source: ``known`` (the a-priori map), ``sensed`` (a grid built from the
            robot's own range readings, :class:`SensedMapFeatures`) or ``known+sensed``
            (that grid on top of the a-priori map); see :data:`MapSource`.
    """

    window_cells: int = 9
    window_cell_m: float = 0.5
    channels: tuple[Channel, ...] = ("cost",)
    margin_m: float = 0.25
    field_cell_m: float = DEFAULT_FIELD_CELL_M
    cost_scale_m: float | None = None
    map_source: MapSource = "known"

    def __post_init__(self) -> None:
        object.__setattr__(self, "channels", tuple(self.channels))
        if self.map_source not in MAP_SOURCES:
            raise ValueError(
                f"KnownMapObservationConfig.map_source must be one of {MAP_SOURCES}, "
                f"got {self.map_source!r}"
            )
        if not (
            isinstance(self.window_cells, int)
            and self.window_cells >= 1
            and self.window_cells % 2 == 1
        ):
            raise ValueError(
                f"KnownMapObservationConfig.window_cells must be an odd int >= 1, "
                f"got {self.window_cells!r}"
            )
        bad = [c for c in self.channels if c not in CHANNELS]
        if bad or not self.channels or len(set(self.channels)) != len(self.channels):
            raise ValueError(
                f"KnownMapObservationConfig.channels must be distinct names from "
                f"{CHANNELS}, got {self.channels!r}"
            )
        for name in ("window_cell_m", "field_cell_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(
                    f"KnownMapObservationConfig.{name} must be a finite number > 0, got {value!r}"
                )
        if not (
            isinstance(self.margin_m, (int, float))
            and math.isfinite(self.margin_m)
            and self.margin_m >= 0
        ):
            raise ValueError(
                f"KnownMapObservationConfig.margin_m must be a finite number "
                f">= 0, got {self.margin_m!r}"
            )
        if self.cost_scale_m is not None and not (
            math.isfinite(self.cost_scale_m) and self.cost_scale_m > 0
        ):
            raise ValueError(
                f"KnownMapObservationConfig.cost_scale_m must be > 0 or None, "
                f"got {self.cost_scale_m!r}"
            )

    @property
    def window_size(self) -> int:
        """Samples per channel, ``window_cells ** 2``."""
        return self.window_cells * self.window_cells

    @property
    def feature_size(self) -> int:
        """Values appended to the observation: one window per channel."""
        return len(self.channels) * self.window_size

    @property
    def scale_m(self) -> float:
        """The cost difference that maps to 1 [m]."""
        if self.cost_scale_m is not None:
            return float(self.cost_scale_m)
        half = 0.5 * (self.window_cells - 1) * self.window_cell_m
        return max(half * math.sqrt(2.0), self.window_cell_m)

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON-ready values (for a model's ``observation.json``).

        ``map_source`` is written only when it is not ``known``, so that the layouts
        written before it existed are written (and hashed) as they were.
        """
        out: dict[str, Any] = {
            "window_cells": self.window_cells,
            "window_cell_m": self.window_cell_m,
            "channels": list(self.channels),
            "margin_m": self.margin_m,
            "field_cell_m": self.field_cell_m,
            "cost_scale_m": self.cost_scale_m,
        }
        if self.map_source != "known":
            out["map_source"] = self.map_source
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> KnownMapObservationConfig:
        """Inverse of :meth:`to_dict`.

        Raises:
            ValueError: naming unknown keys and listing the valid ones.
        """
        valid = set(cls().to_dict()) | {"map_source"}
        unknown = sorted(set(data) - valid)
        if unknown:
            raise ValueError(
                f"KnownMapObservationConfig: unknown key(s) {unknown}; valid "
                f"keys are {sorted(valid)}"
            )
        kwargs: dict[str, Any] = {k: tuple(v) if k == "channels" else v for k, v in data.items()}
        return cls(**kwargs)


def _known_workspace(known_map: KnownMap, goal_xy: tuple[float, float]) -> Workspace:
    """A workspace holding only the known obstacles (the start is unused)."""
    return Workspace(
        name=f"{known_map.name}-known",
        description="a-priori map",
        size_m=known_map.size_m,
        robot_diameter_m=known_map.robot_diameter_m,
        start=StartPose(goal_xy[0], goal_xy[1], 0.0),
        goal=GoalPoint(goal_xy[0], goal_xy[1]),
        obstacles=known_map.obstacles,
    )


class KnownMapFeatures:
    """The map features of :class:`KnownMapObservation` for one known map and goal.

    Building one searches the known map (a Dijkstra search from the goal over a 0.1 m grid,
    about 10-20 ms on 16 x 16 m); each :meth:`features` call is a few tens of microseconds.

    Args:
        known_map: The a-priori map (its known obstacles are the only ones used).
        goal_xy: The goal [m].
        config: The window layout.
    """

    def __init__(
        self,
        known_map: KnownMap,
        goal_xy: Sequence[float],
        config: KnownMapObservationConfig | None = None,
    ) -> None:
        cfg = self._bind(known_map, goal_xy, config)
        ws = _known_workspace(known_map, self.goal_xy)
        try:
            field = GoalDistanceField(
                ws.scene(), self.goal_xy, cell_m=cfg.field_cell_m, margin_m=cfg.margin_m
            )
        except ValueError:  # the goal lies within the margin: plan without it
            field = GoalDistanceField(
                ws.scene(), self.goal_xy, cell_m=cfg.field_cell_m, margin_m=0.0
            )
        self.cost_m: np.ndarray = field.cost_m
        """Cost-to-go [m] per cell ``[row, col]`` of the known map; inf where blocked."""
        self._field = field
        self.occupied: np.ndarray | None = None
        """Known-obstacle occupancy of the robot centre per cell (1 = the robot would
        overlap a known obstacle or wall), only with the ``obstacles`` channel."""
        if "obstacles" in cfg.channels:
            free = free_grid(ws.scene(known_only=True), cfg.field_cell_m, 0.0)
            self.occupied = (~free).astype(np.float32)
        self._init_window()

    def _bind(
        self,
        known_map: KnownMap,
        goal_xy: Sequence[float],
        config: KnownMapObservationConfig | None,
    ) -> KnownMapObservationConfig:
        """Keep the map, the goal and the layout (the default one for None); return it."""
        self.config = config if config is not None else KnownMapObservationConfig()
        self.known_map = known_map
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        return self.config

    def _init_window(self) -> None:
        """The window's sample offsets in the robot frame."""
        cfg = self.config
        k = cfg.window_cells
        offsets = (np.arange(k) - (k - 1) / 2) * cfg.window_cell_m
        # Robot frame: u ahead, v to the left. Row-major, rows from behind to ahead.
        uu, vv = np.meshgrid(offsets, offsets, indexing="ij")
        self._u = uu.ravel()
        self._v = vv.ravel()
        self._centre = (k * k) // 2
        self._inv_scale = 1.0 / cfg.scale_m

    def _cells(self, pose: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(heading), math.sin(heading)
        wx = x + c * self._u - s * self._v
        wy = y + s * self._u + c * self._v
        cell = self.config.field_cell_m
        rows, cols = self.cost_m.shape
        col = np.floor(wx / cell).astype(np.int64)
        row = np.floor(wy / cell).astype(np.int64)
        inside = (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
        np.clip(col, 0, cols - 1, out=col)
        np.clip(row, 0, rows - 1, out=row)
        return row, col, inside

    def geodesic_distance_m(self, x_m: float, y_m: float) -> float:
        """Cost-to-go from ``(x_m, y_m)`` over the known map [m]; inf if blocked."""
        return self._field.distance_m(x_m, y_m)

    def update(self, observation: np.ndarray, pose: Sequence[float]) -> None:
        """Take one step's range readings in: nothing to do on the a-priori map (the
        interface of :meth:`SensedMapFeatures.update`)."""

    def features(self, pose: Sequence[float]) -> np.ndarray:
        """The windows for the robot at ``pose`` ``(x [m], y [m], heading [rad])``, float32.

        Cost channel: ``(cost(sample) - cost(robot)) / scale``, clipped to ``[-1, 1]``;
        :data:`BLOCKED_COST` where the sample's cost is unknown. When the robot's own cost is
        unknown (it is inside the margin), the least cost in the window stands for it.
        """
        row, col, inside = self._cells(pose)
        out = np.empty(self.config.feature_size, dtype=np.float32)
        n = self.config.window_size
        at = 0
        for channel in self.config.channels:
            if channel == "cost":
                cost = np.where(inside, self.cost_m[row, col], np.inf)
                finite = np.isfinite(cost)
                here = self._field.distance_m(float(pose[0]), float(pose[1]))
                if not math.isfinite(here):
                    here = float(cost[finite].min()) if finite.any() else 0.0
                rel = np.clip((cost - here) * self._inv_scale, -1.0, 1.0)
                out[at : at + n] = np.where(finite, rel, BLOCKED_COST)
            else:
                assert self.occupied is not None
                out[at : at + n] = np.where(inside, self.occupied[row, col], 1.0)
            at += n
        return out


SENSED_CERTAINTY = 6
"""Certainty at or above which a cell of :class:`SensedMapFeatures`' certainty grid is an
obstacle (two hits of the VFF's default increment 3; ``hvff+``'s
``StallParams.sensed_certainty``). Once an obstacle, a cell stays one for the episode (the
workspaces are static)."""

REFRESH_SLACK_M = 0.5
""":class:`SensedMapFeatures` searches its grid again when a newly blocked cell's cost-to-go
is at most the largest one its window reads plus this [m] (see
:meth:`SensedMapFeatures.refresh`)."""


class _CostField:
    """A cost-to-go array queried as :class:`GoalDistanceField.distance_m` queries its own."""

    def __init__(self, cost_m: np.ndarray, cell_m: float) -> None:
        self.cost_m = cost_m
        self.cell_m = cell_m

    def distance_m(self, x: float, y: float) -> float:
        """Path length from ``(x, y)`` [m] (:func:`~hvff_gym.planning.distance_field.
        cost_at_m`); inf if none of the 3 x 3 cells around it is reached."""
        return cost_at_m(self.cost_m, self.cell_m, x, y)


def _disk(radius_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """Row and column offsets of the cells whose centre lies within ``radius_cells``."""
    k = math.ceil(radius_cells)
    dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
    inside = dr * dr + dc * dc <= radius_cells * radius_cells
    return dr[inside].astype(np.int64), dc[inside].astype(np.int64)


class SensedMapFeatures(KnownMapFeatures):
    """The windows of :class:`KnownMapFeatures` on a map the robot builds from its sensors.

    No a-priori obstacle is read: of ``known_map`` only the field's size (whose walls every
    robot knows), the robot's diameter and the range sensor's geometry are used, as the
    sensors-only policies use them. Each :meth:`update` adds one scan to a VFF certainty grid
    (:class:`~hvff_gym.policies.vff.certainty_grid.CertaintyGrid`, Borenstein and Koren's
    histogramic in-motion mapping) on the cost field's own ``field_cell_m`` cells, from the
    ranges in the observation and the pose; a cell whose certainty reaches
    :data:`SENSED_CERTAINTY` becomes an obstacle for the rest of the episode. The cost-to-go
    is the Dijkstra search of :class:`KnownMapFeatures` from the goal over the field minus
    every sensed cell grown by the robot radius plus ``margin_m`` (unknown space counts as
    free: the free-space assumption, Stentz 1994); the ``obstacles`` channel is the sensed
    cells grown by the radius alone.

    With ``config.map_source == "known+sensed"`` the grid starts from the a-priori map
    instead of the bare field: the known obstacles are blocked from the first step (grown
    as the sensed cells are) and the sensed cells add what the map does not show, the map
    ``hvff+`` plans on in a partially known workspace.

    The search is re-run lazily (:meth:`refresh`): only when a cell blocked since the last
    search had a cost-to-go low enough to lie on the shortest path of a sample the window
    reads. A blocked cell only lengthens paths through it, so the window's values are those
    of a search after every change.

    Args:
        known_map: The a-priori map: only ``size_m``, ``robot_diameter_m`` and ``sensor``
            are read, and its known obstacles with ``map_source`` ``known+sensed``.
        goal_xy: The goal [m].
        config: The window layout (``map_source`` ``sensed`` or ``known+sensed``).
    """

    def __init__(
        self,
        known_map: KnownMap,
        goal_xy: Sequence[float],
        config: KnownMapObservationConfig | None = None,
    ) -> None:
        cfg = self._bind(known_map, goal_xy, config)
        # The import here: hvff_gym.policies imports this module.
        from hvff_gym.policies.vff.certainty_grid import CertaintyGrid

        # The field's walls, and with known+sensed the known obstacles: the grid's start.
        start = known_map if cfg.map_source == "known+sensed" else replace(known_map, obstacles=())
        scene = _known_workspace(start, self.goal_xy).scene()
        cell = cfg.field_cell_m
        self._walls_free = free_grid(scene, cell, cfg.margin_m)
        self._walls_free0 = free_grid(scene, cell, 0.0)
        shape = self._walls_free.shape
        self.max_range_m = float(known_map.sensor.max_range_m)
        self._ray_angles = np.asarray(known_map.sensor.ray_angles_rad, dtype=np.float64)
        self.grid = CertaintyGrid(known_map.size_m, cell, max_beam_m=self.max_range_m)
        """The certainty grid of the readings so far."""
        if self.grid.shape != shape:
            raise ValueError(
                f"SensedMapFeatures: certainty grid {self.grid.shape} and cost grid {shape} "
                f"disagree on {known_map.size_m} m at {cell} m cells; pick a field_cell_m "
                f"that divides the field"
            )
        radius = 0.5 * known_map.robot_diameter_m
        self._disk = _disk((radius + cfg.margin_m) / cell)
        self._disk0 = _disk(radius / cell)
        self.sensed = np.zeros(shape, dtype=bool)
        """Cells sensed as obstacles this episode ``[row, col]``."""
        self.blocked = np.zeros(shape, dtype=bool)
        """Cells within the robot radius plus ``margin_m`` of a sensed cell's centre."""
        self._blocked0 = np.zeros(shape, dtype=bool)
        self.occupied = None
        if "obstacles" in cfg.channels:
            self.occupied = (~self._walls_free0).astype(np.float32)
        self._pending = np.zeros(0, dtype=np.int64)
        self.searches = 0
        """Dijkstra searches run this episode (the first at construction)."""
        self.search_time_s = 0.0
        """Their wall time [s]."""
        self._init_window()
        self._search()

    @property
    def sensed_cells(self) -> int:
        """Cells sensed as obstacles so far."""
        return int(self.sensed.sum())

    def _search(self) -> None:
        """Search the grid again from the goal (every blocked cell counted)."""
        import time

        from hvff_gym.planning.search import cost_to_go

        t0 = time.perf_counter()
        cell = self.config.field_cell_m
        rows, cols = self.blocked.shape
        gc = min(max(math.floor(self.goal_xy[0] / cell), 0), cols - 1)
        gr = min(max(math.floor(self.goal_xy[1] / cell), 0), rows - 1)
        source = None
        for free in (self._walls_free & ~self.blocked, self._walls_free0 & ~self._blocked0):
            source = self._nearest_free(free, gr, gc)
            if source is not None:
                break
        if source is None:  # the goal walled in by what was sensed: nothing is reachable
            cost = np.full((rows, cols), np.inf)
            self._result = None
        else:
            sr, sc, d = source
            result = cost_to_go(free, [((sr, sc), d)])
            cost = result.cost_cells * cell
            self._result = result
        cost.flags.writeable = False
        self.cost_m = cost
        self._field = _CostField(cost, cell)  # type: ignore[assignment]
        self._pending = np.zeros(0, dtype=np.int64)
        self.searches += 1
        self.search_time_s += time.perf_counter() - t0

    def _nearest_free(self, free: np.ndarray, gr: int, gc: int) -> tuple[int, int, float] | None:
        """The search's source, as :class:`GoalDistanceField` picks it
        (:func:`~hvff_gym.planning.distance_field.nearest_free_cell`)."""
        return nearest_free_cell(free, self.goal_xy, self.config.field_cell_m, gr, gc)

    def update(self, observation: np.ndarray, pose: Sequence[float]) -> None:
        """Add one scan: the ranges (the observation's first entries, over the max range)
        seen from ``pose`` ``(x [m], y [m], heading [rad])``. Cells that reach
        :data:`SENSED_CERTAINTY` become obstacles; the search waits for :meth:`refresh`."""
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        n = self._ray_angles.shape[0]
        r = np.asarray(observation[:n], dtype=np.float64) * self.max_range_m
        angles = self._ray_angles + heading
        ends = np.empty((n, 2))
        ends[:, 0] = x + r * np.cos(angles)
        ends[:, 1] = y + r * np.sin(angles)
        g = self.grid
        width, height = g.size_m
        origin = (min(max(x, 0.0), width), min(max(y, 0.0), height))
        g.update(origin, ends, r < self.max_range_m - 1e-9)
        # Only cells hit this scan can have risen; they lie within the range of (x, y).
        reach = self.max_range_m + g.cell_m
        r0, c0 = g.cell_index(x - reach, y - reach)
        r1, c1 = g.cell_index(x + reach, y + reach)
        window = g.values[r0 : r1 + 1, c0 : c1 + 1] >= SENSED_CERTAINTY
        window &= ~self.sensed[r0 : r1 + 1, c0 : c1 + 1]
        rows_new, cols_new = np.nonzero(window)
        if rows_new.size == 0:
            return
        rows_new += r0
        cols_new += c0
        self.sensed[rows_new, cols_new] = True
        nr, nc = self.blocked.shape
        for disk, target in ((self._disk, self.blocked), (self._disk0, self._blocked0)):
            rr = (rows_new[:, None] + disk[0][None, :]).ravel()
            cc = (cols_new[:, None] + disk[1][None, :]).ravel()
            ok = (rr >= 0) & (rr < nr) & (cc >= 0) & (cc < nc)
            rr, cc = rr[ok], cc[ok]
            if target is self.blocked:
                fresh = ~target[rr, cc]
                self._pending = np.concatenate([self._pending, rr[fresh] * nc + cc[fresh]])
            else:
                if self.occupied is not None:
                    self.occupied[rr, cc] = 1.0
            target[rr, cc] = True

    def refresh(self, limit_m: float) -> bool:
        """Search again if a cell blocked since the last search had a cost-to-go of at most
        ``limit_m`` [m] (only such a cell can lie on the shortest path of a point whose cost
        is at most ``limit_m``); True if it searched."""
        if self._pending.size == 0:
            return False
        if not (self.cost_m.ravel()[self._pending] <= limit_m).any():
            return False
        self._search()
        return True

    def features(self, pose: Sequence[float]) -> np.ndarray:
        """:meth:`KnownMapFeatures.features` on the sensed map, after a :meth:`refresh` for
        the samples the window reads (their largest cost plus :data:`REFRESH_SLACK_M`)."""
        if self._pending.size:
            row, col, inside = self._cells(pose)
            cost = np.where(inside, self.cost_m[row, col], np.inf)
            finite = cost[np.isfinite(cost)]
            limit = float(finite.max()) + REFRESH_SLACK_M if finite.size else math.inf
            self.refresh(limit)
        return super().features(pose)

    def path_cells(self, x_m: float, y_m: float) -> list[tuple[int, int]] | None:
        """The search's cells from the cell of ``(x_m, y_m)`` (or, if it is blocked, the
        reached cell within 5 cells of it that is nearest the goal counting the way there)
        to the goal, after a :meth:`refresh` for this point; None if none is reached."""
        self.refresh(self._field.distance_m(x_m, y_m) + REFRESH_SLACK_M)
        if self._result is None:
            return None
        cell = self.config.field_cell_m
        rows, cols = self.cost_m.shape
        col = min(max(math.floor(x_m / cell), 0), cols - 1)
        row = min(max(math.floor(y_m / cell), 0), rows - 1)
        if not math.isfinite(self.cost_m[row, col]):
            k = 5
            r0, r1 = max(row - k, 0), min(row + k + 1, rows)
            c0, c1 = max(col - k, 0), min(col + k + 1, cols)
            rr, cc = np.mgrid[r0:r1, c0:c1]
            away = np.hypot((cc + 0.5) * cell - x_m, (rr + 0.5) * cell - y_m)
            total = self.cost_m[r0:r1, c0:c1] + away
            if not np.isfinite(total).any():
                return None
            i = int(np.argmin(total))
            row, col = int(rr.ravel()[i]), int(cc.ravel()[i])
        return self._result.path_from((row, col))


def known_map_space(base: spaces.Box, config: KnownMapObservationConfig) -> spaces.Box:
    """The space of ``base`` observations with ``config``'s windows appended."""
    n = config.window_size
    low = np.concatenate(
        [base.low] + [np.full(n, -1.0 if c == "cost" else 0.0) for c in config.channels]
    )
    high = np.concatenate([base.high, np.ones(config.feature_size)])
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def features_for(
    previous: KnownMapFeatures | None,
    known_map: KnownMap,
    goal_xy: Sequence[float],
    config: KnownMapObservationConfig,
) -> KnownMapFeatures:
    """``previous`` if it is of this very map, goal and layout, else a new search; with
    a sensed ``config.map_source`` (``sensed``, ``known+sensed``) always a new
    :class:`SensedMapFeatures` with nothing sensed yet."""
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    if config.map_source != "known":  # what was sensed is the episode's: a new grid
        return SensedMapFeatures(known_map, goal, config)
    if (
        previous is not None
        and previous.known_map is known_map
        and previous.goal_xy == goal
        and previous.config == config
    ):
        return previous
    return KnownMapFeatures(known_map, goal, config)


class KnownMapObservation(
    gym.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray], gym.utils.RecordConstructorArgs
):
    """The env's observation with egocentric windows of the a-priori map appended.

    ## Description

    For a fair comparison with HVFF, which reads the robot's a-priori map, this gives a
    learned agent the same map as part of its observation. A square window of
    ``K x K`` samples (``window_cells``, default 9), ``window_cell_m`` apart (0.5 m: a
    4 x 4 m window), is laid around the robot, aligned with its heading; each sample reads
    the known map there. Known obstacles only: unknown ones are still met through the
    range sensor alone. Deterministic: the features are a function of the pose, the goal
    and the known map, which the wrapper re-reads at every ``reset`` (``HVFF-Random-v0``
    draws a new workspace there).

    ## Observation Space

    ``Box(float32)`` of ``N + 5 + C * K * K`` values, the env's ``N + 5`` first (see
    ``NavigationEnv``), then one block of ``K * K`` per channel in ``channels``. Sample
    ``i * K + j`` of a block lies ``(i - (K-1)/2) * window_cell_m`` ahead of the robot and
    ``(j - (K-1)/2) * window_cell_m`` to its left (row 0 behind, column 0 to the right).

    | Index        | Observation                                           | Unit | Min | Max |
    |--------------|-------------------------------------------------------|------|-----|-----|
    | 0 .. N+4     | the env's observation (see ``NavigationEnv``)          | -    | -1  | 1   |
    | ``cost``     | (cost-to-go at the sample - at the robot) [m] /        | -    | -1  | 1   |
    |              | ``cost_scale_m`` [m], clipped; 1 where unknown         |      |     |     |
    | ``obstacles``| 1 where the robot centred on the sample would overlap  | -    | 0   | 1   |
    |              | a known obstacle or wall (or outside the field), else 0|      |     |     |

    "Unknown" cost: the sample lies within the margin of a known obstacle or wall, in a
    region the goal cannot be reached from, or outside the field.

    The cost-to-go is the collision-free path length to the goal over the known obstacles,
    with ``margin_m`` clearance beyond the robot radius (a Dijkstra search on a
    ``field_cell_m`` grid, :class:`~hvff_gym.planning.distance_field.GoalDistanceField`), sampled at
    the cell holding each sample; ``cost_scale_m`` defaults to the window's half-diagonal.
    Negative values point the way to the goal.

    ## Arguments

    ```python
    import gymnasium as gym
    import hvff_gym
    from hvff_gym.envs.observations import KnownMapObservation

    env = KnownMapObservation(gym.make("HVFF-Random-v0"), channels=("cost", "obstacles"))
    ```

    - ``config``: a :class:`KnownMapObservationConfig`, or its fields as keywords.

    ## Notes

    - A ``reset`` that changes the map or goal searches the new map (about 10-20 ms).
    - Reads ``info["pose"]`` and ``info["goal"]``, which every navigation env provides.
    - ``map_source="sensed"``: the windows of :class:`SensedMapFeatures`, a map built from
      the ranges step by step (new and empty at every ``reset``; no known obstacle read);
      ``known+sensed``: that map on top of the known obstacles.
    """

    def __init__(
        self, env: gym.Env, config: KnownMapObservationConfig | None = None, **kwargs: Any
    ) -> None:
        super().__init__(env)
        if config is not None and kwargs:
            raise ValueError("KnownMapObservation: pass config or its fields as keywords, not both")
        self.config = config if config is not None else KnownMapObservationConfig(**kwargs)
        # Recorded as plain fields, so that env.spec can rebuild the wrapper (check_env does).
        gym.utils.RecordConstructorArgs.__init__(self, **self.config.to_dict())
        if getattr(env.unwrapped, "known_map", None) is None:
            raise TypeError(
                f"KnownMapObservation needs an hvff_gym navigation env "
                f"(env.unwrapped.known_map), got {type(env.unwrapped).__name__}"
            )
        base = env.observation_space
        if not isinstance(base, spaces.Box) or len(base.shape) != 1:
            raise TypeError(f"KnownMapObservation wraps a flat Box observation, got {base}")
        self.observation_space = known_map_space(base, self.config)
        self._features: KnownMapFeatures | None = None
        self._pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env, then (re)build the features of its known map and goal."""
        obs, info = self.env.reset(seed=seed, options=options)
        known_map = self.env.unwrapped.known_map  # type: ignore[attr-defined]
        self._features = features_for(self._features, known_map, info["goal"], self.config)
        self._pose = info["pose"]
        self._features.update(obs, self._pose)
        return self.observation(obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the env and append the map features at the new pose."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._pose = info["pose"]
        if self._features is not None:
            self._features.update(obs, self._pose)
        return self.observation(obs), float(reward), terminated, truncated, info

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` with the map features at the last pose appended."""
        if self._features is None:
            raise RuntimeError("KnownMapObservation: call reset() before step()")
        return np.concatenate(
            [np.asarray(observation, dtype=np.float32), self._features.features(self._pose)]
        )
