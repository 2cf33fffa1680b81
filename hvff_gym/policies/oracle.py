"""The reference planner: an ORACLE that cheats on knowledge.

:class:`PathFollowerPolicy` reads the whole workspace, known *and unknown* obstacles, plans
the shortest path with a safety margin before the robot moves, and tracks it with
:class:`~hvff_gym.policies.tracking.PurePursuitTracker`. No real robot of the paper's
setting could do this (it knows only its a-priori map and its sensors), so the oracle is not
a competitor: it is the benchmark's upper bound, and
:func:`hvff_gym.planning.shortest_feasible_length_m` gives each workspace the path length
against which path efficiency is measured.

The planning half (:func:`~hvff_gym.planning.plan_path`, a cached search from the goal on
the one grid, smoothed) lives in :mod:`hvff_gym.planning.reference_length`; this module is
the policy that drives the plan.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar, TypeVar

import gymnasium as gym
import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning import DEFAULT_MARGIN_M, PlannedPath, plan_path
from hvff_gym.planning.grid import DEFAULT_CELL_M
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy
from hvff_gym.policies.tracking import PurePursuitParams, PurePursuitTracker
from hvff_gym.workspace import Workspace

__all__ = ["DEFAULT_MARGIN_M", "PathFollowerPolicy", "PlannedPath", "plan_path"]

_O = TypeVar("_O", bound="PathFollowerPolicy")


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
    information: ClassVar[Information] = "full-map"
    planner: ClassVar[Planner] = "global"

    def __init__(
        self,
        known_map: KnownMap,
        workspace: Workspace,
        *,
        margin_m: float = DEFAULT_MARGIN_M,
        cell_m: float = DEFAULT_CELL_M,
        params: PurePursuitParams | None = None,
    ) -> None:
        super().__init__(known_map)
        if (
            workspace.name != known_map.name
            or workspace.size_m != known_map.size_m
            or workspace.robot_diameter_m != known_map.robot_diameter_m
            or workspace.known_obstacles != known_map.obstacles
        ):
            raise ValueError(
                f"PathFollowerPolicy: workspace {workspace.name!r} does not match "
                f"the known map {known_map.name!r}; pass the env's own "
                f"workspace (use PathFollowerPolicy.from_env(env))"
            )
        if not (isinstance(margin_m, (int, float)) and math.isfinite(margin_m) and margin_m >= 0.0):
            raise ValueError(
                f"PathFollowerPolicy: margin_m must be a finite number >= 0, got {margin_m!r}"
            )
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
            raise TypeError(
                f"{cls.__name__}.from_env needs an hvff_gym NavigationEnv "
                f"(env.unwrapped.known_map and .workspace), got "
                f"{type(unwrapped).__name__}"
            )
        return cls(known_map, workspace, **kwargs)

    # ------------------------------------------------------------------ episode

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Plan from ``info["pose"]`` to ``info["goal"]`` and start tracking the plan (the
        planner is deterministic: ``seed`` is unused)."""
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        t0 = time.perf_counter()
        self._plan = plan_path(self.workspace.scene(), (x, y), (gx, gy), self.margin_m, self.cell_m)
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
            canvas.line(
                self.tracker.point_at(self.tracker.progress_m),
                self.tracker.lookahead_point,
                (230, 159, 0),
                2,
            )
            canvas.marker(self.tracker.lookahead_point, (230, 159, 0), 5, "+")
        canvas.text(
            (0.2, self.workspace.size_m[1] - 0.2),
            f"oracle (knows all obstacles): plan {self._plan.length_m:.2f} m",
            (0, 0, 0),
            16,
        )
