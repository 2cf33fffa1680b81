"""Episode step limits, shared by the env and its registration (imports no physics)."""

from __future__ import annotations

import math

from hvff_gym.sim.config import DriveConfig
from hvff_gym.workspace import Workspace

EPISODE_SPEED_MPS = 0.25
"""Speed used to size the step limit: half the default v_max, a realistic average [m/s]."""
EPISODE_PATH_FACTOR = 3.0
"""The step limit fits a path this many times the start-goal distance."""



def default_max_episode_steps(workspace: Workspace, drive: DriveConfig | None = None) -> int:
    """Step limit that fits a path 3x the start-goal distance at half the default v_max.

    Rounded up to a multiple of 100 steps.
    """
    drive = drive if drive is not None else DriveConfig()
    distance_m = math.hypot(workspace.goal.x - workspace.start.x,
                            workspace.goal.y - workspace.start.y)
    steps = EPISODE_PATH_FACTOR * distance_m / (EPISODE_SPEED_MPS * drive.control_dt_s)
    return int(math.ceil(steps / 100.0) * 100)
