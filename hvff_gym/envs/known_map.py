"""The robot's a-priori map: what a policy may know before it moves.

The paper's robot navigates a *partially known* environment: some obstacles are on its map
(the areas likely to cause local minima), others it meets only through its sensors. A
:class:`KnownMap` holds exactly what a scripted policy is allowed to read: the field bounds,
the known obstacles, the robot's size and drive limits, and the sensor geometry. It never
contains unknown obstacles, so a policy built from it cannot cheat.
"""

from __future__ import annotations

from dataclasses import dataclass

from hvff_gym.planning.scene import Scene
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig
from hvff_gym.workspace import Obstacle, Workspace


@dataclass(frozen=True)
class KnownMap:
    """A-priori map and robot model available to policies.

    Attributes:
        name: The workspace's name.
        size_m: Field size ``(W, H)`` [m]; the rectangle ``[0, W] x [0, H]`` is walled.
        obstacles: The known obstacles only.
        robot_diameter_m: Robot diameter [m], also the wheel base.
        goal_radius_m: The goal counts as reached within this distance of its centre [m].
        sensor: Range sensor geometry (ray angles, max range) and noise.
        drive: Drive limits and control step.
    """

    name: str
    size_m: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    robot_diameter_m: float
    goal_radius_m: float
    sensor: RangeSensorConfig
    drive: DriveConfig

    @classmethod
    def from_workspace(
        cls,
        workspace: Workspace,
        sensor: RangeSensorConfig,
        drive: DriveConfig,
        goal_radius_m: float,
    ) -> KnownMap:
        """The a-priori map of ``workspace``: its known obstacles, without the unknown ones."""
        return cls(
            name=workspace.name,
            size_m=workspace.size_m,
            obstacles=workspace.known_obstacles,
            robot_diameter_m=workspace.robot_diameter_m,
            goal_radius_m=goal_radius_m,
            sensor=sensor,
            drive=drive,
        )

    @property
    def robot_radius_m(self) -> float:
        """Robot radius [m]."""
        return 0.5 * self.robot_diameter_m

    @property
    def max_turn_rate_rad_s(self) -> float:
        """Turn rate with the wheels at opposite full speed, ``2 v_max / b`` [rad/s]."""
        return 2.0 * self.drive.max_wheel_speed_mps / self.robot_diameter_m

    def scene(self) -> Scene:
        """The planning scene of the a-priori map: the known obstacles only."""
        return Scene(
            self.size_m,
            tuple(o.polygon for o in self.obstacles),
            self.robot_radius_m,
            f"<known map of {self.name}>",
        )
