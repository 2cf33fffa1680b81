"""HVFF+ (``"hvff+"``): HVFF that re-plans from a detected stall, beyond the paper.

:class:`HVFFPlusPolicy` detects a local minimum from lack of progress and re-runs Steps II-V
(:mod:`~hvff_gym.policies.hvff.policy`) with the obstacles sensed so far (certainty grid
cells above a threshold, Section 3.1.1) added to the map, which lets it escape traps it was
not told about. Its effect is reported separately from the paper's HVFF.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info
from hvff_gym.policies.hvff.policy import HVFFLiteralPolicy, HVFFParams
from hvff_gym.policies.vff import Vector
from hvff_gym.workspace import Obstacle


@dataclass(frozen=True)
class StallParams:
    """Local-minimum detection and re-planning of :class:`HVFFPlusPolicy` (beyond the paper).

    Attributes:
        window_s: Length of the window over which progress is judged [s]. Ours, 15: long
            enough that VFF's slow swing around a convex obstacle is not mistaken for a trap.
        min_displacement_m: A stall is less net displacement than this over the window [m].
            Ours, 1.0: two robot diameters.
        sensed_certainty: Grid cells at or above this certainty become obstacles on the
            re-planning map. Ours, 6: hit at least twice, so one noisy reading is not a wall.
        cooldown_s: Least time between two re-plans [s]. Ours: the window length.
        max_replans: Re-plans per episode at most. Ours, 8.
    """

    window_s: float = 15.0
    min_displacement_m: float = 1.0
    sensed_certainty: int = 6
    cooldown_s: float = 15.0
    max_replans: int = 8


class HVFFPlusPolicy(HVFFLiteralPolicy):
    """HVFF plus stall detection and re-planning with sensed obstacles (beyond the paper).

    When the robot's net displacement over ``stall.window_s`` stays below
    ``stall.min_displacement_m`` (a local minimum: the classic symptom), Steps II-V are re-run
    on the a-priori map with the obstacles sensed so far (certainty grid cells at or above
    ``stall.sensed_certainty``, as polygons) added, and virtual goals are placed from the
    robot's position whatever I_LS says. Only sensor data is added: the unknown obstacles are
    never read from a map.

    Args:
        known_map: The a-priori map (known obstacles only).
        params: HVFF tuning.
        stall: Stall detection and re-planning; see :class:`StallParams`.
    """

    name = "hvff+"

    def __init__(
        self,
        known_map: KnownMap,
        params: HVFFParams | None = None,
        stall: StallParams | None = None,
    ) -> None:
        super().__init__(known_map, params)
        self.stall = stall if stall is not None else StallParams()
        self.base_map = known_map
        dt = known_map.drive.control_dt_s
        self._window_steps = max(1, round(self.stall.window_s / dt))
        self._cooldown_steps = max(1, round(self.stall.cooldown_s / dt))
        self._history: deque[Vector] = deque(maxlen=self._window_steps + 1)
        self._last_plan_step = 0
        self.replans = 0

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """New episode: back to the a-priori map, no history."""
        if self.planning_map is not self.base_map:
            self._map_for(self.base_map)
        super().reset(observation, info, seed=seed)
        self._history.clear()
        self._last_plan_step = 0
        self.replans = 0

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Detect a stall, re-plan if one is found, then act as HVFF."""
        x, y, _ = info["pose"]
        robot = (float(x), float(y))
        self._history.append(robot)
        if self._stalled():
            self._replan(robot, info)
        return super().act(observation, info)

    def _stalled(self) -> bool:
        s = self.stall
        if len(self._history) <= self._window_steps or self.replans >= s.max_replans:
            return False
        if self._steps - self._last_plan_step < self._cooldown_steps:
            return False
        return math.dist(self._history[0], self._history[-1]) < s.min_displacement_m

    def _replan(self, robot: Vector, info: Info) -> None:
        sensed = self.sensed_obstacles()
        km = dataclasses.replace(self.base_map, obstacles=self.base_map.obstacles + tuple(sensed))
        self._map_for(km)
        gx, gy = info["goal"]
        self._adopt(self.make_plan(robot, (float(gx), float(gy)), force_goals=True, replanned=True))
        self.replans += 1
        self._last_plan_step = self._steps
        self._history.clear()

    def sensed_obstacles(self) -> list[Obstacle]:
        """Certainty-grid cells at or above the threshold, merged into simple polygons.

        Cells within the robot's radius of each other are merged (the robot cannot pass
        between them), then simplified to a tenth of the radius so the visibility graph
        stays small.
        """
        g = self.grid
        rows, cols = np.nonzero(g.values >= self.stall.sensed_certainty)
        if rows.size == 0:
            return []
        c = g.cell_m
        w, h = self.base_map.size_m
        cells = shapely.box(cols * c, rows * c, (cols + 1) * c, (rows + 1) * c)
        half_gap = 0.5 * self.base_map.robot_radius_m
        merged = shapely.union_all(shapely.buffer(cells, half_gap, quad_segs=1))
        merged = merged.buffer(-half_gap, quad_segs=1).intersection(box(0.0, 0.0, w, h))
        out = []
        for poly in getattr(merged, "geoms", [merged]):
            if not isinstance(poly, Polygon) or poly.area < c * c:
                continue
            simple = Polygon(poly.exterior).simplify(0.1 * self.base_map.robot_radius_m)
            if isinstance(simple, Polygon) and simple.is_valid and not simple.is_empty:
                coords = tuple((float(px), float(py)) for px, py in simple.exterior.coords[:-1])
                if len(coords) >= 3:
                    out.append(Obstacle(vertices=coords, known=True))
        return out
