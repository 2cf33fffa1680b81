"""Pure-pursuit tracking of a planned polyline by a differential-drive robot.

Planners that produce a whole path before the robot moves (the oracle in
:mod:`hvff_gym.policies.oracle`, later the GA planner) hand it to a
:class:`PurePursuitTracker`, which turns the robot's pose into a unicycle command
``(forward_mps, turn_rad_s)``; :meth:`hvff_gym.policies.base.ScriptedPolicy.wheel_command`
turns that into an action.

The tracker is pure pursuit with four additions that a wheeled robot with bounded wheel
acceleration needs:

* **Monotone progress.** The robot's progress along the path (arc length ``s``) only grows,
  and the closest point is searched only in a window ``[s, s + search_window_m]`` ahead of
  it, so a path that doubles back (a U around a thin wall) is followed around the bend, not
  cut across.
* **Turning on the spot** when the lookahead point is far off the heading (with hysteresis),
  braking the turn so that it stops where it should despite the wheels' acceleration limit.
* **Speed ramps**: the commanded forward speed changes by at most ``max_accel_mps2`` per
  second, below the wheels' limit, so that the wheels can follow the command and the
  commanded curvature is the driven one.
* **Slowing down** over the last ``goal_slowdown_m`` of the path and stopping within
  ``arrive_tolerance_m`` of its last point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from hvff_gym._config import check_finite
from hvff_gym.sim.config import DriveConfig


@dataclass(frozen=True)
class PurePursuitParams:
    """Tuning of :class:`PurePursuitTracker`. Defaults are for the default robot (0.5 m
    diameter and wheel base, v_max 0.5 m/s, wheel acceleration 1 m/s^2, 0.1 s control step).

    Attributes:
        lookahead_m: Arc length from the progress point to the point steered at [m].
            0.4 m: a chord of the path this long stays within 0.2 m of it (half the
            lookahead), inside the oracle's 0.25 m safety margin, while being ten control
            steps at cruise speed, long enough to damp the 0.1 s control delay and the
            wheels' lag without oscillating.
        cruise_speed_fraction: Forward speed on straight stretches, as a fraction of v_max.
            0.8: leaves 20 % of wheel speed for steering, so that moderate corrections do
            not saturate a wheel (which would slow the robot).
        max_turn_rate_rad_s: Largest commanded turn rate [rad/s]. 1.6 rad/s is the wheels at
            +-0.4 m/s (80 % of v_max) when turning on the spot.
        turn_in_place_rad: Heading error to the lookahead point above which the robot stops
            and turns on the spot [rad]. 1.0 rad (57 deg): beyond it pure pursuit would
            drive an arc tighter than the robot's own radius, sweeping sideways.
        resume_driving_rad: Heading error below which a turn on the spot ends and driving
            resumes [rad]. 0.25 rad (14 deg), well below ``turn_in_place_rad``, so the two
            modes do not chatter.
        turn_brake_fraction: Fraction of the drive's angular-acceleration limit
            (``2 * max_wheel_accel_mps2 / wheel_base``, 4 rad/s^2 by default) that the turn on
            the spot plans to brake with. 0.5 leaves room for the 0.1 s control delay, so a
            turn ends without overshooting ``resume_driving_rad``.
        max_accel_mps2: Ramp of the commanded forward speed [m/s^2]. 0.5, half the wheels'
            limit: the wheels follow the ramp with room left for the steering differential,
            so the commanded curvature is the one driven.
        goal_slowdown_m: Distance to the path's end over which the speed falls linearly [m].
            0.6 m, about five times the 0.125 m the wheels need to stop from v_max.
        min_speed_fraction: Speed floor during the slow-down, as a fraction of v_max. 0.15,
            so the robot still arrives instead of creeping asymptotically.
        arrive_tolerance_m: Within this distance of the last point the tracker stops [m].
            0.05 m, a tenth of the robot's diameter; the env's goal radius (0.3 m) ends the
            episode earlier anyway.
        search_window_m: How far ahead of the last progress the closest point is searched
            [m]. 1.0 m: at most 0.05 m is driven per control step, so the window is never
            outrun, yet it is short enough that the other arm of a U (at least
            ``search_window_m`` further along the path) is never taken for the closest point.
    """

    lookahead_m: float = 0.4
    cruise_speed_fraction: float = 0.8
    max_turn_rate_rad_s: float = 1.6
    turn_in_place_rad: float = 1.0
    resume_driving_rad: float = 0.25
    turn_brake_fraction: float = 0.5
    max_accel_mps2: float = 0.5
    goal_slowdown_m: float = 0.6
    min_speed_fraction: float = 0.15
    arrive_tolerance_m: float = 0.05
    search_window_m: float = 1.0

    def __post_init__(self) -> None:
        check_finite("PurePursuitParams.", ((f.name, getattr(self, f.name)) for f in fields(self)))
        for name in ("cruise_speed_fraction", "turn_brake_fraction", "min_speed_fraction"):
            if getattr(self, name) > 1.0:
                raise ValueError(
                    f"PurePursuitParams.{name} is a fraction in (0, 1], got {getattr(self, name)!r}"
                )
        if self.resume_driving_rad >= self.turn_in_place_rad:
            raise ValueError(
                f"PurePursuitParams.resume_driving_rad ({self.resume_driving_rad})"
                f" must be below turn_in_place_rad ({self.turn_in_place_rad}), "
                f"or turning on the spot never ends"
            )
        if self.turn_in_place_rad >= math.pi:
            raise ValueError(
                f"PurePursuitParams.turn_in_place_rad must be < pi, got {self.turn_in_place_rad!r}"
            )
        if self.search_window_m <= self.lookahead_m / 2:
            raise ValueError(
                f"PurePursuitParams.search_window_m ({self.search_window_m}) "
                f"must exceed half of lookahead_m ({self.lookahead_m})"
            )


class PurePursuitTracker:
    """Follows a polyline with pure pursuit; see the module docstring.

    Call :meth:`set_path` once per path, then :meth:`command` every control step with the
    robot's pose. The tracker keeps state (progress, mode, last commanded speed), so one
    tracker follows one robot.

    Args:
        drive: The robot's drive limits and control step (``env.unwrapped.drive`` or
            ``known_map.drive``).
        wheel_base_m: Distance between the wheels [m] (the robot's diameter).
        params: Tuning; the defaults suit the default robot.

    Raises:
        ValueError: if ``wheel_base_m`` is not a positive number.
    """

    def __init__(
        self, drive: DriveConfig, wheel_base_m: float, params: PurePursuitParams | None = None
    ) -> None:
        if not (
            isinstance(wheel_base_m, (int, float))
            and math.isfinite(wheel_base_m)
            and wheel_base_m > 0
        ):
            raise ValueError(f"PurePursuitTracker: wheel_base_m must be > 0, got {wheel_base_m!r}")
        self.params = params if params is not None else PurePursuitParams()
        self.drive = drive
        self.wheel_base_m = float(wheel_base_m)
        p = self.params
        v_max = drive.max_wheel_speed_mps
        self._v_cruise = p.cruise_speed_fraction * v_max
        self._v_min = p.min_speed_fraction * v_max
        self._dv = p.max_accel_mps2 * drive.control_dt_s
        self._omega_max = min(p.max_turn_rate_rad_s, 2.0 * v_max / self.wheel_base_m)
        self._turn_brake = (
            p.turn_brake_fraction * 2.0 * drive.max_wheel_accel_mps2 / self.wheel_base_m
        )
        self._xs: list[float] = []
        self._ys: list[float] = []
        self._cum: list[float] = [0.0]
        self._progress = 0.0
        self._seg = 0
        self._turning = False
        self._v_cmd = 0.0
        self._done = False
        self._lookahead: tuple[float, float] | None = None

    # ------------------------------------------------------------------ path

    def set_path(self, points: np.ndarray) -> None:
        """Start following ``points`` ``(K, 2)`` [m] from its first point; resets all state.

        Repeated consecutive points are dropped. A single point is a path of length 0: the
        robot turns toward it and drives there.

        Raises:
            ValueError: if ``points`` is not a non-empty finite ``(K, 2)`` array.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ValueError(
                f"PurePursuitTracker.set_path: points must have shape (K, 2) "
                f"with K >= 1, got {pts.shape}"
            )
        if not np.isfinite(pts).all():
            raise ValueError("PurePursuitTracker.set_path: points must be finite")
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(np.diff(pts, axis=0) != 0.0, axis=1)
        pts = pts[keep]
        self._xs = pts[:, 0].tolist()
        self._ys = pts[:, 1].tolist()
        steps = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
        self._cum = [0.0, *np.cumsum(steps).tolist()]
        self._progress = 0.0
        self._seg = 0
        self._turning = False
        self._v_cmd = 0.0
        self._done = False
        self._lookahead = None

    @property
    def path(self) -> np.ndarray:
        """The path being followed ``(K, 2)`` [m] (repeated points removed)."""
        return np.column_stack((self._xs, self._ys)).reshape(-1, 2)

    @property
    def path_length_m(self) -> float:
        """Length of the path [m]."""
        return self._cum[-1]

    @property
    def progress_m(self) -> float:
        """Arc length of the closest path point found so far [m]; it never decreases."""
        return self._progress

    @property
    def lookahead_point(self) -> tuple[float, float] | None:
        """The point steered at by the last :meth:`command` [m], or None before it."""
        return self._lookahead

    @property
    def turning_in_place(self) -> bool:
        """Whether the last command was a turn on the spot."""
        return self._turning

    def point_at(self, s_m: float) -> tuple[float, float]:
        """The path point at arc length ``s_m`` [m] (clamped to the path's ends)."""
        if not self._xs:
            raise RuntimeError("PurePursuitTracker: call set_path before using the tracker")
        return self._point_from(0, s_m)

    def _point_from(self, seg: int, s: float) -> tuple[float, float]:
        cum, xs, ys = self._cum, self._xs, self._ys
        last = len(xs) - 1
        if s >= cum[-1] or last == 0:
            return xs[-1], ys[-1]
        s = max(s, 0.0)
        while seg < last - 1 and cum[seg + 1] < s:
            seg += 1
        t = (s - cum[seg]) / (cum[seg + 1] - cum[seg])
        return (xs[seg] + t * (xs[seg + 1] - xs[seg]), ys[seg] + t * (ys[seg + 1] - ys[seg]))

    def _advance(self, x: float, y: float) -> None:
        """Move the progress to the closest path point within the search window."""
        cum, xs, ys = self._cum, self._xs, self._ys
        nseg = len(xs) - 1
        lo = self._progress
        hi = lo + self.params.search_window_m
        best_d2 = math.inf
        best_s = lo
        k = self._seg
        while k < nseg and cum[k] <= hi:
            a = max(lo, cum[k])
            b = min(hi, cum[k + 1])
            if b >= a:
                length = cum[k + 1] - cum[k]
                ux = (xs[k + 1] - xs[k]) / length
                uy = (ys[k + 1] - ys[k]) / length
                t = (x - xs[k]) * ux + (y - ys[k]) * uy + cum[k]
                t = min(max(t, a), b)
                d = t - cum[k]
                ex = xs[k] + d * ux - x
                ey = ys[k] + d * uy - y
                d2 = ex * ex + ey * ey
                if d2 < best_d2:  # strict: the earliest of equally close points wins
                    best_d2, best_s = d2, t
            k += 1
        self._progress = best_s
        while self._seg < nseg - 1 and cum[self._seg + 1] <= best_s:
            self._seg += 1

    # ------------------------------------------------------------------ control

    @property
    def done(self) -> bool:
        """Whether the robot has reached the path's end (the last command was a stop)."""
        return self._done

    def command(self, pose: tuple[float, float, float]) -> tuple[float, float]:
        """The unicycle command for the robot at ``pose`` ``(x [m], y [m], heading [rad])``.

        Returns:
            ``(forward_mps, turn_rad_s)``; pass it to ``ScriptedPolicy.wheel_command``.

        Raises:
            RuntimeError: if no path was set.
        """
        if not self._xs:
            raise RuntimeError("PurePursuitTracker: call set_path before command")
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        p = self.params
        if len(self._xs) > 1:
            self._advance(x, y)
        total = self._cum[-1]
        s_look = self._progress + p.lookahead_m
        lx, ly = self._point_from(self._seg, s_look)
        self._lookahead = (lx, ly)
        dx, dy = lx - x, ly - y
        dist = math.hypot(dx, dy)
        remaining = total - self._progress
        if s_look >= total:  # steering at the last point: what is left is the way to it
            remaining = dist
        if remaining <= p.arrive_tolerance_m:
            self._done = True
            self._turning = False
            self._v_cmd = 0.0
            return 0.0, 0.0
        self._done = False
        alpha = math.atan2(dy, dx) - heading
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        err = abs(alpha)
        if self._turning:
            self._turning = err > p.resume_driving_rad
        else:
            self._turning = err > p.turn_in_place_rad
        if self._turning:
            self._v_cmd = 0.0
            # Brake so the turn stops at the target: omega^2 = 2 * decel * remaining angle.
            omega = min(self._omega_max, math.sqrt(2.0 * self._turn_brake * err))
            return 0.0, math.copysign(omega, alpha)
        # Pure pursuit: the arc through the robot, tangent to its heading, that reaches the
        # lookahead point has curvature 2 sin(alpha) / distance.
        v_target = self._v_cruise
        if remaining < p.goal_slowdown_m:
            v_target = max(self._v_min, self._v_cruise * remaining / p.goal_slowdown_m)
        kappa = 2.0 * math.sin(alpha) / max(dist, 1e-6)
        if abs(kappa) * v_target > self._omega_max:  # slow down rather than widen the arc
            v_target = self._omega_max / abs(kappa)
        v = min(v_target, self._v_cmd + self._dv)
        self._v_cmd = v
        return v, v * kappa
