"""A reactive potential-field heuristic that acts from the observation alone.

Like LunarLander's ``heuristic``, this is a plain, tested function next to the env, used by
the examples and as a smoke test of the observation layout. It is *not* the paper's VFF or
HVFF (those live in ``hvff_gym.policies``): it has no certainty grid and no map, and like
every pure potential field it is trapped by concave obstacles.
"""

from __future__ import annotations

import math

import numpy as np

from hvff_gym.sim.config import RangeSensorConfig

INFLUENCE_M = 1.2
"""Obstacles farther than this from the robot's centre do not repel [m]."""
REPULSION_GAIN = 0.6
"""Weight of the summed repulsion against the unit attraction toward the goal."""


def potential_field_heuristic(
    observation: np.ndarray, sensor: RangeSensorConfig | None = None
) -> np.ndarray:
    """Wheel command in ``[-1, 1]^2`` that descends a potential field built from the rays.

    Args:
        observation: A ``NavigationEnv`` observation.
        sensor: The env's sensor configuration (for the ray angles and max range);
            the default ring if None.

    Returns:
        ``float32`` action ``(left, right)``.
    """
    sensor = sensor if sensor is not None else RangeSensorConfig()
    n = sensor.num_rays
    ranges_m = np.asarray(observation[:n], dtype=np.float64) * sensor.max_range_m
    sin_b, cos_b = float(observation[n + 1]), float(observation[n + 2])
    angles = sensor.ray_angles_rad
    # Repulsion grows as 1/r - 1/r0 inside the influence distance, pointing away from the hit.
    near = ranges_m < INFLUENCE_M
    strength = np.where(near, 1.0 / np.maximum(ranges_m, 0.05) - 1.0 / INFLUENCE_M, 0.0)
    fx = cos_b - REPULSION_GAIN * float(np.sum(strength * np.cos(angles)))
    fy = sin_b - REPULSION_GAIN * float(np.sum(strength * np.sin(angles)))
    heading_error = math.atan2(fy, fx)
    front = float(
        ranges_m[np.abs(np.angle(np.exp(1j * angles))) < math.radians(30)].min(
            initial=sensor.max_range_m
        )
    )
    forward = max(0.0, math.cos(heading_error)) * min(1.0, max(0.0, (front - 0.3) / 0.7))
    turn = max(-1.0, min(1.0, 1.5 * heading_error / math.pi * 2.0))
    left, right = forward - turn, forward + turn
    scale = max(1.0, abs(left), abs(right))
    return np.array([left / scale, right / scale], dtype=np.float32)
