"""The VFH+ policy (Ulrich and Borenstein 1998), ``vfh+``, on VFF's certainty grid."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy, wrap_angle
from hvff_gym.policies.vff.certainty_grid import CertaintyGrid
from hvff_gym.policies.vfh.histogram import (
    binary_histogram,
    candidate_directions,
    masked_histogram,
    primary_histogram,
    select_direction,
    turning_limits,
)
from hvff_gym.policies.vfh.params import VFHPlusParams


@dataclass(frozen=True)
class VFHState:
    """What :class:`VFHPlusPolicy` computed in its last step, for tests and drawing.

    Attributes:
        position: Robot position ``(x, y)`` [m].
        heading_rad: Robot heading [rad].
        primary: The primary polar histogram ``H^p`` ``(n,)``.
        binary: The binary histogram ``H^b`` ``(n,)``, True where blocked.
        masked: The masked histogram ``H^m`` ``(n,)``, True where blocked.
        phi_right_rad: Right turning limit relative to the heading [rad].
        phi_left_rad: Left turning limit relative to the heading [rad].
        target_sector: The goal's direction as a sector position.
        candidates: Candidate directions (sector positions) ``(C,)``.
        costs: Their costs ``(C,)``.
        chosen_sector: The chosen direction as a sector position, or None if every sector
            was blocked (the robot then stops and turns toward the goal).
        forward_mps: Commanded forward speed [m/s].
        turn_rad_s: Commanded turn rate [rad/s].
    """

    position: tuple[float, float]
    heading_rad: float
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    phi_right_rad: float
    phi_left_rad: float
    target_sector: float
    candidates: np.ndarray
    costs: np.ndarray
    chosen_sector: float | None
    forward_mps: float
    turn_rad_s: float


class VFHPlusPolicy(ScriptedPolicy):
    """VFH+: Ulrich and Borenstein, "VFH+: Reliable Obstacle Avoidance for Fast Mobile
    Robots", Proc. IEEE ICRA 1998, pp. 1572-1577; the direct successor of the VFF the
    paper builds on, from the same group.

    Every step the range readings update the same
    :class:`~hvff_gym.policies.vff.certainty_grid.CertaintyGrid` VFF uses (histogramic
    in-motion mapping), and the four stages of the paper's Section 2 reduce its circular
    active window to a direction (:mod:`~hvff_gym.policies.vfh.histogram`):

    1. the primary polar histogram ``H^p`` (Section 2.1): cell magnitudes ``m = c^2 (a - b
       d^2)``, each cell enlarged by ``gamma = arcsin(r_{r+s} / d)`` for the robot's
       radius plus the safety distance;
    2. the binary polar histogram ``H^b`` (Section 2.2) with the thresholds tau_low and
       tau_high and hysteresis between them;
    3. the masked polar histogram ``H^m`` (Section 2.3): the robot's trajectories are
       circles to its right and left, of radius ``v / Omega_max`` at its current speed
       ``v`` (read from the observation); a cell that blocks a circle blocks every
       direction beyond it on that side (limits ``phi_r``, ``phi_l``);
    4. the candidate directions of the free valleys (Section 2.4: wide valleys, more than
       ``s_max`` sectors, give both borders' ``k +- s_max / 2`` and the target if between;
       narrow ones their centre) and the cost ``g(c) = mu_1 Delta(c, k_t) + mu_2 Delta(c,
       theta / alpha) + mu_3 Delta(c, k_{n,i-1})``, least cost chosen.

    Speed control is VFH's (Borenstein and Koren, "The Vector Field Histogram - Fast
    Obstacle Avoidance for Mobile Robots", IEEE Trans. Robotics and Automation 7(3),
    1991, Section "speed control"), which VFH+ keeps: ``V' = V_max (1 - min(H_c, h_m) /
    h_m)``, ``H_c`` the primary histogram in the direction of travel, then ``V = V' (1 -
    Omega / Omega_max) + V_min``. The turn rate is proportional to the error to the chosen
    direction. With every sector blocked the robot stops and turns toward the goal. The
    paper's equation numbers are not cited: the text at hand was not legible enough to be
    sure of them; the sections and symbols are the paper's.

    Sensors only: the policy reads the ranges and the forward speed from the observation
    and the pose and goal from ``info``, never the known map's obstacles.

    Args:
        known_map: The a-priori map; the field size (for the grid), robot radius, sensor
            geometry and drive limits are used.
        params: Tuning; see :class:`VFHPlusParams`.
    """

    name = "vfh+"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "local"

    def __init__(self, known_map: KnownMap, params: VFHPlusParams | None = None) -> None:
        super().__init__(known_map)
        params = self.checked_params(params, VFHPlusParams)
        self.params = params
        self.grid = CertaintyGrid.for_params(known_map.size_m, params, self.max_range_m)
        self._v_max, self._omega_max = self.capped_speeds(
            params.max_speed_mps, params.max_turn_rate_rad_s
        )
        self._enlarged_m = known_map.robot_radius_m + params.safety_distance_m
        n = params.sectors
        self._binary = np.zeros(n, dtype=bool)
        self._previous_sector = 0.0
        self.state: VFHState | None = None

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """An empty grid, a free binary histogram, the heading as the previous direction
        (VFH+ draws no random numbers: ``seed`` is unused)."""
        self.grid.reset()
        self._binary = np.zeros(self.params.sectors, dtype=bool)
        heading = float(info["pose"][2])
        self._previous_sector = self._sector(heading)
        self.state = None

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Update the grid, run the four stages, steer toward the chosen direction.

        Args:
            observation: The env's observation (ranges and forward speed are used).
            info: The env's ``info`` (``pose`` and ``goal``).

        Returns:
            ``float32`` wheel command ``(left, right)`` in ``[-1, 1]``.
        """
        p = self.params
        n = p.sectors
        pose = info["pose"]
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        ends, hit = self.hit_points(observation, info)
        self.grid.update((x, y), ends, hit)

        row0, row1, col0, col1 = self.grid.window(x, y, p.window_cells)
        active = self.grid.values[row0:row1, col0:col1]
        rows, cols = np.nonzero(active)
        dx = (cols + (col0 + 0.5)) * p.cell_m - x
        dy = (rows + (row0 + 0.5)) * p.cell_m - y
        certainty = active[rows, cols].astype(np.float64)

        primary = primary_histogram(
            dx, dy, certainty, n, self._enlarged_m, p.near_weight, p.window_radius_m
        )
        self._binary = binary_histogram(primary, self._binary, p.threshold_low, p.threshold_high)
        speed = max(float(observation[self.ray_angles_rad.shape[0] + 3]) * self._v_max_drive, 0.0)
        strong = (certainty >= p.mask_certainty) & (np.hypot(dx, dy) <= p.window_radius_m)
        phi_r, phi_l = turning_limits(
            heading, dx[strong], dy[strong], speed / self._omega_max, self._enlarged_m
        )
        masked = masked_histogram(self._binary, heading, phi_r, phi_l)

        gx, gy = info["goal"]
        target = self._sector(math.atan2(gy - y, gx - x))
        candidates = candidate_directions(masked, target, p.wide_valley_sectors)
        chosen: float | None = None
        costs = np.zeros(0)
        if candidates.shape[0]:
            i, costs = select_direction(
                candidates,
                target,
                self._sector(heading),
                self._previous_sector,
                (p.target_weight, p.heading_weight, p.previous_weight),
                n,
            )
            chosen = float(candidates[i])
            self._previous_sector = chosen
            direction = chosen * p.sector_rad
        else:
            direction = target * p.sector_rad

        error = wrap_angle(direction - heading)
        turn = min(max(p.turn_gain_per_s * error, -self._omega_max), self._omega_max)
        if chosen is None:
            forward = 0.0
        else:
            h_c = float(primary[round(self._sector(heading)) % n])
            v_prime = self._v_max * (1.0 - min(h_c, p.density_limit) / p.density_limit)
            forward = v_prime * (1.0 - abs(turn) / self._omega_max) + p.min_speed_mps
            forward = min(forward, self._v_max)
        self.state = VFHState(
            position=(x, y),
            heading_rad=heading,
            primary=primary,
            binary=self._binary.copy(),
            masked=masked,
            phi_right_rad=phi_r,
            phi_left_rad=phi_l,
            target_sector=target,
            candidates=candidates,
            costs=costs,
            chosen_sector=chosen,
            forward_mps=forward,
            turn_rad_s=turn,
        )
        return self.wheel_command(forward, turn)

    # ------------------------------------------------------------------ helpers

    @property
    def _v_max_drive(self) -> float:
        """The drive's v_max, which the observation's speed is a fraction of [m/s]."""
        return self.known_map.drive.max_wheel_speed_mps

    def _sector(self, angle_rad: float) -> float:
        """The sector position ``[0, n)`` of a world direction."""
        n = self.params.sectors
        return (angle_rad / self.params.sector_rad) % n

    # ------------------------------------------------------------------ drawing

    def draw(self, canvas: Any) -> None:
        """Draw the masked polar histogram around the robot (a spoke per sector: vermilion
        where blocked, its length growing with ``H^p``; green where free), the turning
        limits (grey), the chosen direction (blue arrow) and the goal's direction (green)."""
        st = self.state
        if st is None:
            return
        p = self.params
        x, y = st.position
        inner = self.known_map.robot_radius_m + 0.05
        scale = 1.0 / max(p.threshold_high, 1e-9)
        alpha = p.sector_rad
        for k in range(p.sectors):
            a = k * alpha
            c, s = math.cos(a), math.sin(a)
            if st.masked[k]:
                length = 0.2 + min(float(st.primary[k]) * scale, 3.0) * 0.3
                color: tuple[int, int, int] = (213, 94, 0)
            else:
                length = 0.15
                color = (0, 158, 115)
            canvas.line(
                (x + inner * c, y + inner * s),
                (x + (inner + length) * c, y + (inner + length) * s),
                color,
                2,
            )
        for limit in (st.phi_right_rad, st.phi_left_rad):
            a = st.heading_rad + limit
            canvas.line((x, y), (x + 1.2 * math.cos(a), y + 1.2 * math.sin(a)), (120, 120, 120), 1)
        t = st.target_sector * alpha
        canvas.line((x, y), (x + 1.5 * math.cos(t), y + 1.5 * math.sin(t)), (0, 158, 115), 1)
        if st.chosen_sector is not None:
            a = st.chosen_sector * alpha
            canvas.arrow((x, y), (1.2 * math.cos(a), 1.2 * math.sin(a)), (0, 114, 178), 3)
