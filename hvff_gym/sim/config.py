"""Configuration of the simulated robot: drive, stepping and range sensor.

Plain frozen dataclasses with units in their names; this module imports neither pymunk nor
numba, so registering the envs stays cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvff_gym._config import check_finite, is_int, is_real, plain_numbers


@dataclass(frozen=True)
class DriveConfig:
    """Differential drive and physics stepping.

    The wheel base equals the robot's diameter (``SimScene.robot_diameter_m``).

    Attributes:
        max_wheel_speed_mps: Wheel speed limit v_max [m/s]; actions are fractions of it.
        max_wheel_accel_mps2: Wheel acceleration limit [m/s^2].
        physics_dt_s: Longest physics substep [s]. The world takes shorter ones when the
            robot could move more than ``hvff_gym.sim.world.MAX_SUBSTEP_TRAVEL_M`` (0.01 m)
            in one, e.g. 0.002 s at 5 m/s, so that contacts stay tight at any speed.
        control_dt_s: One control step (one ``env.step``) [s]; a multiple of ``physics_dt_s``.
        robot_mass_kg: Robot mass [kg].
        max_drive_force_n: Force limit of the joint that drives the robot [N]: what the
            motors can push against a wall.
        max_drive_torque_nm: Torque limit of the joint that turns the robot [N m].
    """

    max_wheel_speed_mps: float = 0.5
    max_wheel_accel_mps2: float = 1.0
    physics_dt_s: float = 0.02
    control_dt_s: float = 0.1
    robot_mass_kg: float = 10.0
    max_drive_force_n: float = 200.0
    max_drive_torque_nm: float = 50.0

    def __post_init__(self) -> None:
        names = (
            "max_wheel_speed_mps",
            "max_wheel_accel_mps2",
            "physics_dt_s",
            "control_dt_s",
            "robot_mass_kg",
            "max_drive_force_n",
            "max_drive_torque_nm",
        )
        plain_numbers(self, names)
        check_finite("DriveConfig.", ((name, getattr(self, name)) for name in names))
        ratio = self.control_dt_s / self.physics_dt_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"DriveConfig.control_dt_s ({self.control_dt_s}) must be a whole "
                f"multiple of physics_dt_s ({self.physics_dt_s})"
            )

    @property
    def substeps(self) -> int:
        """Physics substeps of ``physics_dt_s`` per control step (the world may take more)."""
        return round(self.control_dt_s / self.physics_dt_s)


@dataclass(frozen=True)
class RangeSensorConfig:
    """Geometry and noise of the range sensor ring.

    Attributes:
        num_rays: Number of rays (default 24, like a sonar ring).
        fov_deg: Field of view [deg]. 360 spreads the rays evenly around the robot, starting
            straight ahead; less spreads them from ``-fov/2`` to ``+fov/2`` inclusive.
        max_range_m: Maximum range [m]; a ray that hits nothing reads this.
        noise_std_m: Standard deviation of additive Gaussian range noise [m] (0 = exact).
        dropout_prob: Probability that a reading is lost and reads ``max_range_m``.
    """

    num_rays: int = 24
    fov_deg: float = 360.0
    max_range_m: float = 4.0
    noise_std_m: float = 0.0
    dropout_prob: float = 0.0

    def __post_init__(self) -> None:
        plain_numbers(self, ("num_rays", "fov_deg", "max_range_m", "noise_std_m", "dropout_prob"))
        if not is_int(self.num_rays) or self.num_rays < 1:
            raise ValueError(
                f"RangeSensorConfig.num_rays must be an int >= 1, got {self.num_rays!r}"
            )

        def real(name: str) -> bool:
            value = getattr(self, name)
            return is_real(value) and math.isfinite(value)

        if not (real("fov_deg") and 0.0 < self.fov_deg <= 360.0):
            raise ValueError(f"RangeSensorConfig.fov_deg must be in (0, 360], got {self.fov_deg!r}")
        if not (real("max_range_m") and self.max_range_m > 0.0):
            raise ValueError(f"RangeSensorConfig.max_range_m must be > 0, got {self.max_range_m!r}")
        if not (real("noise_std_m") and self.noise_std_m >= 0.0):
            raise ValueError(
                f"RangeSensorConfig.noise_std_m must be >= 0, got {self.noise_std_m!r}"
            )
        if not (real("dropout_prob") and 0.0 <= self.dropout_prob <= 1.0):
            raise ValueError(
                f"RangeSensorConfig.dropout_prob must be in [0, 1], got {self.dropout_prob!r}"
            )

    @property
    def ray_angles_rad(self) -> np.ndarray:
        """Ray directions relative to the robot's heading [rad], shape ``(num_rays,)``."""
        if self.fov_deg >= 360.0:
            return np.arange(self.num_rays, dtype=np.float64) * (2.0 * math.pi / self.num_rays)
        if self.num_rays == 1:
            return np.zeros(1)
        half = math.radians(self.fov_deg) / 2.0
        return np.linspace(-half, half, self.num_rays)

    @property
    def is_noisy(self) -> bool:
        """Whether readings are perturbed (noise or dropout)."""
        return self.noise_std_m > 0.0 or self.dropout_prob > 0.0
