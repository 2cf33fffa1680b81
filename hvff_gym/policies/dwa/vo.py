"""``dwa-vo``: the Dynamic Window Approach with a velocity-obstacle test on tracked clusters.

:class:`DWAVOPolicy` is :class:`~hvff_gym.policies.dwa.policy.DWAPolicy` plus a prediction:
each step a :class:`~hvff_gym.policies.range_tracker.RangeTracker` reads the ranges and
the pose, and for every candidate ``(v, omega)`` of the dynamic window the robot's disc,
following the candidate's arc, is checked against each *moving* track's disc carried
forward at its estimated velocity (the velocity obstacle of Fiorini and Shiller 1998,
sampled in time along DWA's circular trajectories rather than built as a cone, since the
candidates are arcs, not straight lines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from hvff_gym._config import check_finite
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.dwa.params import DWAParams
from hvff_gym.policies.dwa.policy import DWAPolicy
from hvff_gym.policies.dwa.window import arc_pose
from hvff_gym.policies.range_tracker import RangeTracker, Track, TrackerParams


@dataclass(frozen=True)
class VOParams:
    """The velocity-obstacle test of :class:`DWAVOPolicy` (all ours).

    Attributes:
        horizon_s: How far ahead each candidate's arc and each moving track are predicted
            [s]. Ours, 3.0 s: a 0.3 m/s obstacle covers 0.9 m, the robot at 0.5 m/s 1.5 m.
        time_step_s: Spacing of the predicted instants [s]. Ours, 0.1 s (the control
            step: the robot moves 0.05 m between two, well under its 0.25 m radius).
        margin_m: Added to the robot's radius and the track's [m]. Ours, 0.1 m.
        min_time_to_collision_s: A candidate whose predicted contact comes sooner is
            inadmissible [s]. Ours, 1.0 s: braking from full speed takes 0.5 s, and a
            moving obstacle keeps coming while the robot brakes.
        time_to_collision_weight: Weight in G of the normalised time to the predicted
            contact (``min(t_c, horizon) / horizon``, 1 for a candidate with none), beside
            DWA's heading, clearance and velocity weights. Ours, 0.4. With no moving track
            every candidate scores 1, the term normalises to 0 and G is DWA's.
    """

    horizon_s: float = 3.0
    time_step_s: float = 0.1
    margin_m: float = 0.1
    min_time_to_collision_s: float = 1.0
    time_to_collision_weight: float = 0.4

    def __post_init__(self) -> None:
        check_finite("VOParams.", ((f.name, getattr(self, f.name)) for f in fields(self)),
                     strict=False)  # fmt: skip
        for name in ("horizon_s", "time_step_s"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"VOParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.time_step_s > self.horizon_s:
            raise ValueError(
                f"VOParams.time_step_s ({self.time_step_s}) must not exceed horizon_s "
                f"({self.horizon_s})"
            )
        if self.min_time_to_collision_s > self.horizon_s:
            raise ValueError(
                f"VOParams.min_time_to_collision_s ({self.min_time_to_collision_s}) must not "
                f"exceed horizon_s ({self.horizon_s}); a contact beyond the horizon is never "
                f"predicted"
            )


@dataclass(frozen=True)
class VOState:
    """What :class:`DWAVOPolicy`'s prediction gave in its last step.

    Attributes:
        moving: The tracks that counted as moving (copies of ``(x, y, vx, vy, radius)``
            [m, m, m/s, m/s, m]) ``(T, 5)``.
        time_to_collision_s: Predicted time to contact of each candidate ``(K,)`` [s]
            (``inf``: none within the horizon).
        blocked: Candidates the test made inadmissible ``(K,)``.
        fallback: Whether it would have left none admissible (then only the candidates with
            the latest contact stayed).
    """

    moving: np.ndarray
    time_to_collision_s: np.ndarray
    blocked: np.ndarray
    fallback: bool


class DWAVOPolicy(DWAPolicy):
    """``dwa-vo``: DWA (Fox, Burgard and Thrun 1997) that predicts what moves.

    Description:
        Every step a :class:`~hvff_gym.policies.range_tracker.RangeTracker` turns the
        range readings into world points with ``info["pose"]``, clusters them, tracks the
        small clusters with an alpha-beta filter and marks the ones that move (a sustained
        speed and free-space violations: see its module). For each candidate ``(v,
        omega)`` of DWA's window, the robot's centre is predicted along the candidate's
        arc, and each moving track's centre at its estimated velocity (constant), at the
        instants ``time_step_s, 2 time_step_s, ...`` up to ``horizon_s``; the first instant
        at which the two come within robot radius + track radius + ``margin_m`` is the
        candidate's time to collision ``t_c`` (Fiorini and Shiller's velocity obstacle,
        "Motion Planning in Dynamic Environments using Velocity Obstacles", IJRR 17(7),
        1998, sampled along arcs).

    Admissibility and objective:
        Both, on purpose: a candidate with ``t_c < min_time_to_collision_s`` is
        inadmissible (no time left to brake out of the way), and the others are
        penalised through a fourth term of G, ``time_to_collision_weight * min(t_c,
        horizon) / horizon`` normalised over the admissible candidates as DWA's own terms
        are. A hard test over the whole horizon would leave nothing admissible whenever a
        crossing obstacle is predicted to reach every arc held for 3 s (most arcs do, the
        window being small), and a penalty alone would let the robot drive into a contact
        it can no longer avoid. If the test leaves nothing of DWA's admissible set, the
        candidates with the latest contact stay (``VOState.fallback``). Static obstacles,
        the bar's own hit points included, go through DWA's test unchanged.

    Information:
        Sensors only: the ranges and ``info["pose"]`` and ``info["goal"]``, as ``dwa``;
        never the known map's obstacles and never ``info["moving_obstacles"]``.

    Identity with ``dwa``:
        With no moving track every candidate's ``t_c`` is ``inf``: nothing is blocked,
        the extra term is 0 for all, and the actions are ``dwa``'s, bit for bit.

    Args:
        known_map: The a-priori map: drive limits, robot radius and sensor geometry only.
        params: DWA tuning; see :class:`~hvff_gym.policies.dwa.params.DWAParams`.
        vo: The prediction; see :class:`VOParams`.
        tracker: The tracker's tuning; see
            :class:`~hvff_gym.policies.range_tracker.TrackerParams`.
    """

    name = "dwa-vo"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "local"

    def __init__(
        self,
        known_map: KnownMap,
        params: DWAParams | None = None,
        vo: VOParams | None = None,
        tracker: TrackerParams | None = None,
    ) -> None:
        super().__init__(known_map, params)
        self.vo = self.checked_params(vo, VOParams, "vo")
        tracker_params = self.checked_params(tracker, TrackerParams, "tracker")
        self.tracker = RangeTracker(
            self.ray_angles_rad, self.max_range_m, self.dt_s, tracker_params
        )
        count = math.floor(self.vo.horizon_s / self.vo.time_step_s + 1e-9)
        self._times_s = self.vo.time_step_s * np.arange(1, count + 1, dtype=np.float64)
        self.vo_state: VOState | None = None
        self.moving_steps = 0
        """Steps of this episode with at least one moving track."""
        self.fallback_steps = 0
        """Steps of this episode on which the test would have left nothing admissible."""

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """As ``dwa``, and forget every track."""
        super().reset(observation, info, seed=seed)
        self.tracker.reset()
        self.vo_state = None
        self.moving_steps = 0
        self.fallback_steps = 0

    def moving_obstacle_terms(
        self,
        observation: np.ndarray,
        info: Info,
        v_mps: np.ndarray,
        omega_rad_s: np.ndarray,
        admissible: np.ndarray,
    ) -> tuple[np.ndarray, tuple[float, np.ndarray] | None]:
        """Track, predict, and block or penalise the candidates (see the class)."""
        pose = info["pose"]
        self.tracker.update(self.ranges_m(observation), pose)
        moving = self.tracker.moving_tracks
        ttc = self.time_to_collision(pose, v_mps, omega_rad_s, moving)
        blocked = ttc < self.vo.min_time_to_collision_s
        kept = admissible & ~blocked
        fallback = bool(admissible.any() and not kept.any())
        if fallback:
            latest = float(ttc[admissible].max())
            kept = admissible & (ttc >= latest)
        if moving:
            self.moving_steps += 1
        self.fallback_steps += int(fallback)
        self.vo_state = VOState(
            moving=np.array(
                [[*t.position_m, *t.velocity_mps, t.radius_m] for t in moving], dtype=np.float64
            ).reshape(-1, 5),
            time_to_collision_s=ttc,
            blocked=blocked,
            fallback=fallback,
        )
        if not moving:
            return admissible, None
        term = np.minimum(ttc, self.vo.horizon_s) / self.vo.horizon_s
        return kept, (self.vo.time_to_collision_weight, term)

    def time_to_collision(
        self,
        pose: tuple[float, float, float],
        v_mps: np.ndarray,
        omega_rad_s: np.ndarray,
        tracks: list[Track],
    ) -> np.ndarray:
        """Earliest predicted contact of each candidate's arc with a moving track.

        Args:
            pose: The robot's ``(x, y, heading)`` [m, m, rad].
            v_mps: Forward speed of each candidate ``(K,)`` [m/s].
            omega_rad_s: Turn rate of each candidate ``(K,)`` [rad/s].
            tracks: The moving tracks (constant velocity).

        Returns:
            ``(K,)`` times [s], the first predicted instant at which the robot's disc comes
            within ``margin_m`` of a track's, ``inf`` where none does within the horizon.
        """
        k = v_mps.shape[0]
        out = np.full(k, math.inf)
        if not tracks:
            return out
        t = self._times_s
        ax, ay, _ = arc_pose(v_mps[:, None], omega_rad_s[:, None], t[None, :])
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(heading), math.sin(heading)
        wx = x + c * ax - s * ay  # (K, J) world positions
        wy = y + s * ax + c * ay
        robot_r = self.known_map.robot_radius_m + self.vo.margin_m
        for track in tracks:
            tx = track.position_m[0] + track.velocity_mps[0] * t
            ty = track.position_m[1] + track.velocity_mps[1] * t
            reach = robot_r + track.radius_m
            close = (wx - tx[None, :]) ** 2 + (wy - ty[None, :]) ** 2 < reach * reach
            first = np.where(close.any(axis=1), t[np.argmax(close, axis=1)], math.inf)
            out = np.minimum(out, first)
        return out

    def draw(self, canvas: Any) -> None:
        """DWA's arcs, then each moving track (an orange ring of its radius and an arrow
        of its predicted travel over the horizon)."""
        super().draw(canvas)
        st = self.vo_state
        if st is None:
            return
        for x, y, vx, vy, radius in st.moving:
            canvas.circle((x, y), float(radius), (230, 159, 0), 2)
            h = self.vo.horizon_s
            canvas.arrow((x, y), (vx * h, vy * h), (230, 159, 0), 2)


__all__ = ["DWAVOPolicy", "VOParams", "VOState"]
