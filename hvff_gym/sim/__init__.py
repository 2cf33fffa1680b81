"""Simulation core: pymunk world, differential-drive robot, range sensor (no Gymnasium).

``hvff_gym.sim.config`` holds the configuration dataclasses and imports no physics;
``hvff_gym.sim.world.World`` is the pymunk world (imports pymunk and numba).
"""

from hvff_gym.sim.config import DriveConfig, RangeSensorConfig

__all__ = ["DriveConfig", "RangeSensorConfig"]
