"""The oracle as DAgger's expert: it labels states that the student, not it, drove into.

:class:`~hvff_gym.policies.oracle.PathFollowerPolicy` plans once per episode and tracks the
plan. When another policy drives, the robot leaves that plan; the tracker's progress point
then lags or lies far off, and its command no longer says what the oracle would do from
here. :class:`OracleLabeller` re-plans from the current pose whenever the robot is more
than ``replan_distance_m`` from the progress point, so every label is the oracle's command
on a plan through the state actually visited.

On a partially known map the oracle's labels depend on obstacles the student has not met:
it steers around an unknown wall long before any ray reaches it. :class:`SensedOracleLabeller`
plans instead on the known obstacles plus the unknown ones that have come within the range
sensor's reach of the robot so far in the episode (whole polygons, occlusion ignored), and
re-plans whenever one more comes within reach; unknown space counts as free, the free-space
assumption of planning in partially known worlds (Stentz 1994). Its labels are a function of
the known map and of what lay within sensor range of the path driven, not of what lies
beyond; on a fully known map they are :class:`OracleLabeller`'s. It still adds each met
obstacle's *whole* polygon, more than the sensors saw: :class:`SensedMapLabeller` plans
instead on the grid the robot builds from its own ranges
(:class:`~hvff_gym.envs.observations.SensedMapFeatures`), no a-priori map, so that a
``sensed`` student is taught only what it can know.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import shapely

from hvff_gym.envs import unwrap
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.envs.observations import (
    REFRESH_SLACK_M,
    KnownMapObservationConfig,
    MapSource,
    SensedMapFeatures,
)
from hvff_gym.planning import DEFAULT_MARGIN_M
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy
from hvff_gym.policies.oracle import PathFollowerPolicy
from hvff_gym.policies.tracking import PurePursuitTracker
from hvff_gym.workspace import Workspace

DEFAULT_REPLAN_DISTANCE_M = 0.35
"""Distance from the plan beyond which the labeller re-plans [m]: below the oracle's
0.25 m margin plus its 0.4 m lookahead, above the tracker's own cross-track error."""


class OracleLabeller:
    """Oracle labels for the states of any driver, built per episode from the env.

    The oracle reads the env's *full* workspace (``env.unwrapped.workspace``): it is built
    anew at every :meth:`reset`, so on ``HVFF-Random-v0`` it plans on the map of the
    episode's workspace.

    Args:
        env: The navigation env (any wrapper; ``env.unwrapped`` is read).
        replan_distance_m: Re-plan when the robot is farther than this from the plan [m].
    """

    information: ClassVar[Information] = "full-map"
    planner: ClassVar[Planner] = "global"

    def __init__(self, env: gym.Env, replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M) -> None:
        if not (math.isfinite(replan_distance_m) and replan_distance_m > 0):
            raise ValueError(
                f"OracleLabeller: replan_distance_m must be > 0, got {replan_distance_m!r}"
            )
        self.env = env
        self.replan_distance_m = float(replan_distance_m)
        self.replans = 0
        """Re-plans since construction."""
        self.oracle: PathFollowerPolicy | None = None

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Build the oracle on the current workspace and plan from ``info["pose"]``."""
        self.oracle = PathFollowerPolicy.from_env(self.env)
        self.oracle.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The oracle's action at ``info["pose"]``, re-planning first if off the plan.

        Raises:
            RuntimeError: before :meth:`reset`.
        """
        oracle = self.oracle
        if oracle is None:
            raise RuntimeError("OracleLabeller.act called before reset(observation, info)")
        action = oracle.act(observation, info)
        x, y, _ = info["pose"]
        px, py = oracle.tracker.point_at(oracle.tracker.progress_m)
        if math.hypot(x - px, y - py) > self.replan_distance_m:
            try:
                oracle.reset(observation, info)
            except ValueError:  # no plan from here (pressed into an obstacle): keep the old
                return action
            self.replans += 1
            action = oracle.act(observation, info)
        return action

    def state(self) -> dict[str, Any]:
        """Counters for run records."""
        return {"replans": self.replans}


class SensedOracleLabeller(OracleLabeller):
    """The oracle on the map known so far: the known obstacles, plus each unknown obstacle
    once the robot has come within ``sensor.max_range_m`` of it (see the module docstring).

    Args:
        env: The navigation env (any wrapper; ``env.unwrapped`` is read).
        replan_distance_m: Re-plan when the robot is farther than this from the plan [m].

    Attributes:
        sensed: Indices into ``workspace.obstacles`` of the unknown obstacles met this
            episode.
        sensed_replans: Re-plans because an obstacle came within reach (also counted in
            ``replans``).
    """

    information: ClassVar[Information] = "known-map"

    def __init__(self, env: gym.Env, replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M) -> None:
        super().__init__(env, replan_distance_m)
        self.sensed: set[int] = set()
        self.sensed_replans = 0
        self._workspace: Workspace | None = None
        self._known_map: KnownMap | None = None
        self._unknown: list[tuple[int, Any]] = []

    def _oracle(self) -> PathFollowerPolicy:
        """An oracle whose whole workspace is the known map plus the sensed obstacles."""
        ws, km = self._workspace, self._known_map
        assert ws is not None and km is not None
        seen = tuple(
            dataclasses.replace(o, known=True)
            for i, o in enumerate(ws.obstacles)
            if o.known or i in self.sensed
        )
        known_map = dataclasses.replace(km, obstacles=seen)
        workspace = dataclasses.replace(ws, obstacles=seen)
        return PathFollowerPolicy(known_map, workspace)

    def _newly_sensed(self, info: Info) -> bool:
        """Add the unknown obstacles within sensor range of ``info["pose"]``; True if any."""
        if not self._unknown:
            return False
        assert self._known_map is not None
        x, y, _ = info["pose"]
        here = shapely.Point(float(x), float(y))
        reach = self._known_map.sensor.max_range_m
        new = [i for i, poly in self._unknown if poly.distance(here) <= reach]
        if not new:
            return False
        self.sensed.update(new)
        self._unknown = [(i, p) for i, p in self._unknown if i not in self.sensed]
        return True

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Forget what was sensed, note what is sensed from the start, plan."""
        inner: Any = self.env.unwrapped
        self._workspace, self._known_map = inner.workspace, inner.known_map
        assert self._workspace is not None
        self.sensed = set()
        self._unknown = [
            (i, o.polygon) for i, o in enumerate(self._workspace.obstacles) if not o.known
        ]
        self._newly_sensed(info)
        self.oracle = self._oracle()
        self.oracle.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """As :meth:`OracleLabeller.act`, on a new plan first if an obstacle came within
        reach (keeping the old plan if there is none from here)."""
        if self.oracle is not None and self._newly_sensed(info):
            oracle = self._oracle()
            try:
                oracle.reset(observation, info)
            except ValueError:
                pass
            else:
                self.oracle = oracle
                self.replans += 1
                self.sensed_replans += 1
        return super().act(observation, info)

    def state(self) -> dict[str, Any]:
        """Counters for run records."""
        return {"replans": self.replans, "sensed_replans": self.sensed_replans}


class SensedMapLabeller(OracleLabeller):
    """A planner on the map the robot builds from its own range readings: no a-priori map.

    It keeps its own :class:`~hvff_gym.envs.observations.SensedMapFeatures` (the grid a
    ``sensed`` student builds, from the same ranges and poses: VFF's certainty grid,
    cells at :data:`~hvff_gym.envs.observations.SENSED_CERTAINTY` and above obstacles for the
    episode, grown by the robot radius plus the oracle's 0.25 m margin), follows the search's
    8-connected cell path from the robot's cell to the goal with the oracle's pure pursuit
    tracker, and takes a new path whenever the grid is searched again (a cell blocked since
    the last search had a cost-to-go within :data:`~hvff_gym.envs.observations.REFRESH_SLACK_M`
    of the robot's, so it may lie on the path) or the robot is farther than
    ``replan_distance_m`` from the path. Unknown space counts as free (Stentz 1994). It
    reads the ranges, ``info["pose"]`` and ``info["goal"]``, and of the env's known map only
    the field size, robot and sensor: it labels from what a ``sensed`` student can know.

    Args:
        env: The navigation env (any wrapper; ``env.unwrapped.known_map`` is read for its
            field size, robot and sensor only).
        replan_distance_m: Re-plan when the robot is farther than this from the path [m].

    Attributes:
        sensed_replans: New paths because the grid was searched again (also counted in
            ``replans``).
    """

    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "global"
    map_source: ClassVar[MapSource] = "sensed"
    """The grid's start: the bare field (``sensed``) or the a-priori map (``known+sensed``)."""

    def __init__(self, env: gym.Env, replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M) -> None:
        super().__init__(env, replan_distance_m)
        self.sensed_replans = 0
        self.map: SensedMapFeatures | None = None
        self.tracker: PurePursuitTracker | None = None
        self._driver: ScriptedPolicy | None = None
        self._searches = 0

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """An empty sensed map, this scan in, a path from ``info["pose"]``."""
        known_map = unwrap(self.env).known_map
        config = KnownMapObservationConfig(margin_m=DEFAULT_MARGIN_M, map_source=self.map_source)
        self.map = SensedMapFeatures(known_map, info["goal"], config)
        self.tracker = PurePursuitTracker(known_map.drive, known_map.robot_diameter_m)
        self._driver = ScriptedPolicy(known_map)
        self.map.update(observation, info["pose"])
        self._set_path(info["pose"], keep_speed=False)

    def _set_path(self, pose: Any, *, keep_speed: bool = True) -> bool:
        """Follow the search's path from ``pose``; False (path unchanged) if none."""
        assert self.map is not None and self.tracker is not None
        x, y = float(pose[0]), float(pose[1])
        cells = self.map.path_cells(x, y)
        self._searches = self.map.searches
        if cells is None:
            if not keep_speed:  # nothing reachable from the start: head for the goal
                self.tracker.set_path(np.array([[x, y], self.map.goal_xy]))
            return False
        c = self.map.config.field_cell_m
        rc = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        points = np.vstack([[x, y], (rc[:, ::-1] + 0.5) * c, [self.map.goal_xy]])
        # A new path, the same robot: the tracker's speed ramp carries over (set_path would
        # start it from rest, and the path changes every few steps near what is sensed).
        v_cmd = self.tracker._v_cmd
        self.tracker.set_path(points)
        if keep_speed:
            self.tracker._v_cmd = v_cmd
        return True

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Take the scan in; a new path if the grid was searched again or the robot is off
        the path; pure pursuit along it.

        Raises:
            RuntimeError: before :meth:`reset`.
        """
        sensed, tracker, driver = self.map, self.tracker, self._driver
        if sensed is None or tracker is None or driver is None:
            raise RuntimeError("SensedMapLabeller.act called before reset(observation, info)")
        pose = info["pose"]
        sensed.update(observation, pose)
        x, y = float(pose[0]), float(pose[1])
        sensed.refresh(sensed.geodesic_distance_m(x, y) + REFRESH_SLACK_M)
        if sensed.searches != self._searches:
            if self._set_path(pose):
                self.replans += 1
                self.sensed_replans += 1
        else:
            px, py = tracker.point_at(tracker.progress_m)
            if math.hypot(x - px, y - py) > self.replan_distance_m and self._set_path(pose):
                self.replans += 1
        forward, turn = tracker.command(pose)
        return driver.wheel_command(forward, turn)

    def state(self) -> dict[str, Any]:
        """Counters for run records (searches: this episode's)."""
        return {
            "replans": self.replans,
            "sensed_replans": self.sensed_replans,
            "searches": 0 if self.map is None else self.map.searches,
        }


class KnownSensedMapLabeller(SensedMapLabeller):
    """:class:`SensedMapLabeller` on the a-priori map completed by the sensed grid
    (``map_source`` ``known+sensed``): the known obstacles are blocked from the first step,
    the sensed cells add the unknown ones as the ranges find them. It reads the known map
    and the sensors, the labels of a ``known+sensed`` student on a partially known map; on
    a fully known map it plans on the known obstacles (plus what it senses of them)."""

    information: ClassVar[Information] = "known-map"
    map_source: ClassVar[MapSource] = "known+sensed"


EXPERTS: dict[str, type[OracleLabeller]] = {
    "oracle": OracleLabeller,
    "sensed-oracle": SensedOracleLabeller,
    "sensed-map": SensedMapLabeller,
    "known-sensed-map": KnownSensedMapLabeller,
}
"""DAgger's experts by name: ``oracle`` (every obstacle, known or not), ``sensed-oracle``
(the known map plus the obstacles met so far) and ``sensed-map`` (a planner on the grid the
robot builds from its own ranges, no a-priori map) and ``known-sensed-map`` (that grid on
top of the a-priori map)."""
