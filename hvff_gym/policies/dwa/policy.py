"""The Dynamic Window Approach (Fox, Burgard and Thrun 1997): ``dwa`` and ``dwa-global``.

Every control step the policy

1. samples the dynamic window V_d around its last command (the wheel speeds the drive can
   reach in one control step, :mod:`~hvff_gym.policies.dwa.window`) within the limits V_s;
2. keeps the admissible velocities V_a: those on whose arc the robot can stop before its
   disc touches a range reading's hit point;
3. picks the admissible ``(v, omega)`` that maximises ``G = sigma(alpha heading + beta dist
   + gamma vel)`` and commands it.

``dwa`` aims the heading term at the goal (sensors only); ``dwa-global`` at a carrot on the
path :func:`hvff_gym.planning.plan_path` finds on the known map, so the two side by side
show what a global plan adds to the same local method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning import PlannedPath, plan_path
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy
from hvff_gym.policies.dwa.params import CarrotParams, DWAParams
from hvff_gym.policies.dwa.window import (
    arc_pose,
    free_arc_length,
    stopping_distance_m,
    window_samples,
)
from hvff_gym.policies.tracking import PurePursuitParams, PurePursuitTracker

Point = tuple[float, float]


@dataclass(frozen=True)
class DWAState:
    """What :class:`DWAPolicy` computed in its last step, for tests and drawing.

    Attributes:
        pose: Robot pose ``(x, y, heading)`` [m, m, rad].
        target: The point the heading term aimed at ``(x, y)`` [m].
        previous_wheels_mps: Wheel speeds ``(left, right)`` before the step (the window's
            centre) [m/s].
        left_mps: Left wheel speed of each candidate ``(K,)`` [m/s].
        right_mps: Right wheel speed of each candidate ``(K,)`` [m/s].
        v_mps: Forward speed of each candidate ``(K,)`` [m/s].
        omega_rad_s: Turn rate of each candidate ``(K,)`` [rad/s].
        free_m: Free arc length of each candidate ``(K,)`` [m] (``inf``: nothing on it).
        stop_m: Stopping distance of each candidate ``(K,)`` [m].
        reachable: Whether each candidate lies in the dynamic window (V_d n V_s).
        admissible: Whether each candidate is reachable and in V_a.
        score: ``G`` of each candidate ``(K,)`` (``-inf`` where not admissible).
        chosen: Index of the chosen candidate, or -1 if none was admissible (then the robot
            brakes as hard as the window allows).
        command_mps: The commanded wheel speeds ``(left, right)`` [m/s].
    """

    pose: tuple[float, float, float]
    target: Point
    previous_wheels_mps: tuple[float, float]
    left_mps: np.ndarray
    right_mps: np.ndarray
    v_mps: np.ndarray
    omega_rad_s: np.ndarray
    free_m: np.ndarray
    stop_m: np.ndarray
    reachable: np.ndarray
    admissible: np.ndarray
    score: np.ndarray
    chosen: int
    command_mps: tuple[float, float]


class DWAPolicy(ScriptedPolicy):
    """Dynamic Window Approach: Fox, Burgard and Thrun, "The Dynamic Window Approach to
    Collision Avoidance", IEEE Robotics & Automation Magazine 4(1), 1997.

    Implemented, with the paper's symbols: the search space of circular trajectories; V_s
    (the wheel speed limit); the dynamic window V_d, here the wheel-speed box the drive
    reaches in one control step (``max_wheel_accel_mps2 * control_dt_s`` per wheel), since
    a differential drive limits the wheels, not ``v`` and ``omega`` separately; the
    admissible velocities V_a (``v <= sqrt(2 dist(v, omega) v_b)``, here: the stop along
    the arc, after holding the command for one control step, fits in ``dist``); the
    resulting search space V_r = V_s n V_a n V_d; and the objective ``G(v, omega) =
    sigma(alpha heading + beta dist + gamma vel)`` with each term normalised to [0, 1]:
    ``heading = 180 - theta`` (theta the target's bearing from the pose the robot reaches
    after this step and a full stop along the arc, the paper's "predicted position"),
    ``dist = min(dist, cap)`` and ``vel = v``, each rescaled to span [0, 1] over the
    admissible candidates of the window (our reading of the paper's normalisation: with a
    fixed scale the heading term, which varies by a few percent across one window, was
    outweighed by ``dist``, and dwa-global circled the field along its walls), and sigma a
    box filter over neighbouring samples.

    Obstacles are the current range readings' hit points, the robot's radius (plus
    ``collision_margin_m``) accounted for exactly (see
    :func:`~hvff_gym.policies.dwa.window.free_arc_length`). The policy reads the ranges,
    ``info["pose"]`` and ``info["goal"]``, never the known map's obstacles (``dwa-global``
    does: :class:`DWAGlobalPolicy`).

    The window's centre is the policy's own last command: the world ramps each wheel to its
    command within one step when the command lies in the window (it always does), so the
    wheels' speeds are exactly the last command. At :meth:`reset` the centre comes from the
    observation's forward speed and turn rate (at rest after ``env.reset``).

    Args:
        known_map: The a-priori map: the drive limits, robot radius and sensor geometry are
            used, never the obstacles.
        params: Tuning; see :class:`DWAParams`.
    """

    name = "dwa"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "local"

    def __init__(self, known_map: KnownMap, params: DWAParams | None = None) -> None:
        super().__init__(known_map)
        params = self.checked_params(params, DWAParams)
        self.params = params
        drive = known_map.drive
        self.v_max_mps = drive.max_wheel_speed_mps
        self.accel_mps2 = drive.max_wheel_accel_mps2
        self.dt_s = drive.control_dt_s
        self.reach_mps = self.accel_mps2 * self.dt_s
        """Largest change of a wheel speed in one control step [m/s] (the window's half-side)."""
        self.wheel_base_m = known_map.robot_diameter_m
        self._radius_m = known_map.robot_radius_m + params.collision_margin_m
        self._wheels: tuple[float, float] = (0.0, 0.0)
        self.state: DWAState | None = None

    # ------------------------------------------------------------------ hooks

    def heading_target(self, observation: np.ndarray, info: Info) -> Point:
        """The point the heading term aims at: the goal (``dwa-global`` overrides it)."""
        gx, gy = info["goal"]
        return float(gx), float(gy)

    def moving_obstacle_terms(
        self,
        observation: np.ndarray,
        info: Info,
        v_mps: np.ndarray,
        omega_rad_s: np.ndarray,
        admissible: np.ndarray,
    ) -> tuple[np.ndarray, tuple[float, np.ndarray] | None]:
        """Hook for what moves (``dwa-vo`` overrides it): the admissible candidates after
        the policy's own test, and an extra term of G as ``(weight, term)`` (normalised
        like the others), or None. ``dwa`` returns ``(admissible, None)``.

        Args:
            observation: The env's observation.
            info: The env's ``info``.
            v_mps: Forward speed of each candidate ``(K,)`` [m/s].
            omega_rad_s: Turn rate of each candidate ``(K,)`` [rad/s].
            admissible: Reachable candidates whose stop fits in the free arc ``(K,)``.
        """
        return admissible, None

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Start from the observed velocity (DWA draws no random numbers: ``seed`` unused)."""
        n = self.ray_angles_rad.shape[0]
        v = float(observation[n + 3]) * self.v_max_mps
        omega = float(observation[n + 4]) * self.known_map.max_turn_rate_rad_s
        half = 0.5 * self.wheel_base_m * omega
        clip = self.v_max_mps
        self._wheels = (min(max(v - half, -clip), clip), min(max(v + half, -clip), clip))
        self.state = None

    @property
    def wheel_speeds_mps(self) -> tuple[float, float]:
        """The last commanded (left, right) wheel speeds [m/s], the window's centre."""
        return self._wheels

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Search the dynamic window and command the best admissible velocity.

        Args:
            observation: The env's observation (the ranges are used).
            info: The env's ``info`` (``pose`` and ``goal``).

        Returns:
            ``float32`` wheel command ``(left, right)`` in ``[-1, 1]``.
        """
        p = self.params
        pose = info["pose"]
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        left0, right0 = self._wheels
        vg, wg, reach = window_samples(
            left0, right0, self.reach_mps, self.v_max_mps, self.wheel_base_m,
            p.velocity_samples, p.min_forward_mps,
        )  # fmt: skip
        v, omega, reachable = vg.ravel(), wg.ravel(), reach.ravel()
        half = 0.5 * self.wheel_base_m * omega
        left, right = v - half, v + half

        # Obstacles: the hit points in the robot frame.
        ranges = self.ranges_m(observation)
        hit = ranges < self.max_range_m - 1e-9
        ang = self.ray_angles_rad[hit]
        pts = np.stack((ranges[hit] * np.cos(ang), ranges[hit] * np.sin(ang)), axis=1)

        fastest = np.maximum(np.abs(left), np.abs(right))
        stop = stopping_distance_m(np.abs(v), fastest, self.accel_mps2, self.dt_s)
        free = free_arc_length(np.abs(v), omega, pts, self._radius_m, omega * self.dt_s)
        # A disc turning on the spot sweeps nothing new: v = 0 is always admissible.
        admissible = reachable & ((v <= 1e-12) | (stop <= free))
        admissible, extra_term = self.moving_obstacle_terms(observation, info, v, omega,
                                                            admissible)  # fmt: skip

        # Heading: the target's bearing from the pose after this step and a stop on the arc.
        t_pred = self.dt_s + fastest / (2.0 * self.accel_mps2)
        px, py, pth = arc_pose(v, omega, t_pred)
        tx, ty = self.heading_target(observation, info)
        c, s = math.cos(heading), math.sin(heading)
        rx, ry = tx - x, ty - y
        lx, ly = c * rx + s * ry, -s * rx + c * ry  # target in the robot frame
        theta = np.arctan2(ly - py, lx - px) - pth
        theta = np.abs(np.arctan2(np.sin(theta), np.cos(theta)))
        heading_term = 1.0 - theta / math.pi
        dist_term = np.minimum(free, p.clearance_cap_m) / p.clearance_cap_m
        vel_term = np.maximum(v, 0.0) / self.v_max_mps
        raw = (
            p.heading_weight * _normalised(heading_term, admissible)
            + p.clearance_weight * _normalised(dist_term, admissible)
            + p.velocity_weight * _normalised(vel_term, admissible)
        )
        if extra_term is not None:
            weight, term = extra_term
            raw = raw + weight * _normalised(term, admissible)
        score = self._smooth(raw, admissible, reachable)
        score = np.where(admissible, score, -math.inf)
        if admissible.any():
            chosen = int(np.argmax(score))  # ties: the first sample (deterministic)
            cmd = (float(left[chosen]), float(right[chosen]))
        else:
            chosen = -1
            cmd = self._brake(left, right, v, heading_term, reachable)
        action = np.array([cmd[0] / self.v_max_mps, cmd[1] / self.v_max_mps], dtype=np.float32)
        # What the env will apply: the float32 action times v_max (see envs.actions).
        self._wheels = (float(action[0]) * self.v_max_mps, float(action[1]) * self.v_max_mps)
        self.state = DWAState(
            pose=(x, y, heading),
            target=(tx, ty),
            previous_wheels_mps=(left0, right0),
            left_mps=left,
            right_mps=right,
            v_mps=v,
            omega_rad_s=omega,
            free_m=free,
            stop_m=stop,
            reachable=reachable,
            admissible=admissible,
            score=score,
            chosen=chosen,
            command_mps=self._wheels,
        )
        return action

    # ------------------------------------------------------------------ helpers

    def _smooth(
        self, values: np.ndarray, admissible: np.ndarray, reachable: np.ndarray
    ) -> np.ndarray:
        """The paper's sigma: the mean over the reachable neighbours of each sample (a box
        of ``smoothing_cells``), where an inadmissible neighbour counts as 0, so a velocity
        next to a colliding one scores lower. Neighbours outside the window do not count,
        so the window's rim (full acceleration) is not penalised."""
        k = self.params.smoothing_cells
        if k == 0:
            return values
        n = self.params.velocity_samples
        score = np.pad(np.where(admissible, values, 0.0).reshape(n, n), k)
        weight = np.pad(reachable.reshape(n, n).astype(np.float64), k)
        total = np.zeros((n, n))
        count = np.zeros((n, n))
        for di in range(2 * k + 1):
            for dj in range(2 * k + 1):
                total += score[di : di + n, dj : dj + n]
                count += weight[di : di + n, dj : dj + n]
        return (total / np.maximum(count, 1.0)).ravel()

    def _brake(
        self,
        left: np.ndarray,
        right: np.ndarray,
        v: np.ndarray,
        heading_term: np.ndarray,
        reachable: np.ndarray,
    ) -> tuple[float, float]:
        """No admissible velocity: the slowest reachable sample, turning toward the target
        among equally slow ones (the current command if none is reachable)."""
        if not reachable.any():
            return self._wheels
        slowest = reachable & (v <= v[reachable].min() + 1e-12)
        i = int(np.argmax(np.where(slowest, heading_term, -math.inf)))
        return float(left[i]), float(right[i])

    # ------------------------------------------------------------------ drawing

    def draw(self, canvas: Any) -> None:
        """Draw a few candidate arcs (grey: admissible, vermilion: not) over the next 2 s,
        the chosen one (blue, thick) and the heading target (green cross)."""
        st = self.state
        if st is None:
            return
        x, y, heading = st.pose
        n = st.v_mps.shape[0]
        every = max(1, n // 15)
        for i in list(range(0, n, every)) + ([st.chosen] if st.chosen >= 0 else []):
            chosen = i == st.chosen
            color = (0, 114, 178) if chosen else ((150, 150, 150) if st.admissible[i] else
                                                  (213, 94, 0))  # fmt: skip
            canvas.polyline(
                _arc_points(x, y, heading, st.v_mps[i], st.omega_rad_s[i], 2.0),
                color,
                3 if chosen else 1,
            )
        canvas.marker(st.target, (0, 158, 115), 7, "+")


def _normalised(term: np.ndarray, admissible: np.ndarray) -> np.ndarray:
    """``term`` rescaled to span [0, 1] over the admissible candidates (0 if it is the same
    for all of them), so each term of G weighs by its weight, not by how much it happens to
    vary across one small window."""
    if not admissible.any():
        return np.zeros_like(term)
    lo = float(term[admissible].min())
    span = float(term[admissible].max()) - lo
    if span <= 1e-12:
        return np.zeros_like(term)
    return (term - lo) / span


def _arc_points(
    x: float, y: float, heading: float, v: float, omega: float, horizon_s: float
) -> np.ndarray:
    """World points of the arc ``(v, omega)`` from the pose over ``horizon_s``."""
    t = np.linspace(0.0, horizon_s, 16)
    ax, ay, _ = arc_pose(np.full_like(t, v), np.full_like(t, omega), t)
    c, s = math.cos(heading), math.sin(heading)
    return np.stack((x + c * ax - s * ay, y + s * ax + c * ay), axis=1)


class DWAGlobalPolicy(DWAPolicy):
    """``dwa-global``: :class:`DWAPolicy` with the heading term aimed at a carrot on the
    known map's path (the "global dynamic window" idea of Brock and Khatib 1999, here with
    the package's own planner, :func:`hvff_gym.planning.plan_path`, on
    ``known_map.scene()``, the way the oracle plans on the full map).

    The path is planned once, at :meth:`reset`, over the known obstacles only; the carrot
    is the point ``lookahead_m`` ahead of the robot's progress along it (the monotone
    progress of :class:`~hvff_gym.policies.tracking.PurePursuitTracker`, so a path that
    doubles back round a U is followed round the bend). Unknown obstacles are met through
    the range readings alone, as in ``dwa``. Without a path on the known map (a start or
    goal enclosed by known obstacles) the carrot is the goal, and the policy is ``dwa``.

    Args:
        known_map: The a-priori map; its known obstacles are planned on.
        params: DWA tuning; see :class:`DWAParams`.
        carrot: Path and carrot settings; see :class:`CarrotParams`.
    """

    name = "dwa-global"
    information: ClassVar[Information] = "known-map"
    planner: ClassVar[Planner] = "global"

    def __init__(
        self,
        known_map: KnownMap,
        params: DWAParams | None = None,
        carrot: CarrotParams | None = None,
    ) -> None:
        super().__init__(known_map, params)
        carrot = self.checked_params(carrot, CarrotParams, "carrot")
        self.carrot = carrot
        self._tracker = PurePursuitTracker(
            known_map.drive,
            known_map.robot_diameter_m,
            PurePursuitParams(
                lookahead_m=carrot.lookahead_m, search_window_m=carrot.search_window_m
            ),
        )
        self.path: PlannedPath | None = None
        """The known map's path of the current episode (None if none was found)."""

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Plan on the known map from ``info["pose"]`` to ``info["goal"]``, then as ``dwa``."""
        super().reset(observation, info, seed=seed)
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        try:
            self.path = plan_path(
                self.known_map.scene(),
                (float(x), float(y)),
                (float(gx), float(gy)),
                self.carrot.margin_m,
                self.carrot.cell_m,
            )
        except ValueError:
            self.path = None
        if self.path is not None:
            self._tracker.set_path(self.path.points)

    def heading_target(self, observation: np.ndarray, info: Info) -> Point:
        """The carrot on the known map's path (the goal if there is no path)."""
        if self.path is None:
            return super().heading_target(observation, info)
        self._tracker.command(info["pose"])  # advances the progress and the lookahead point
        point = self._tracker.lookahead_point
        assert point is not None
        return float(point[0]), float(point[1])

    def draw(self, canvas: Any) -> None:
        """The known map's path (translucent purple), then the arcs as ``dwa``."""
        if self.path is not None:
            canvas.polyline(self.path.points, (204, 121, 167, 110), 4)
        super().draw(canvas)


__all__ = ["DWAGlobalPolicy", "DWAPolicy", "DWAState"]
