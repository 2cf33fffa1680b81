"""The one input of the simulation: plain geometry of a walled field, a robot and its start.

A :class:`SimScene` is what :class:`~hvff_gym.sim.world.World` and the pieces it is built
from (:func:`~hvff_gym.sim.static.static_geometry`,
:func:`~hvff_gym.sim.sensor.scene_segments`, :class:`~hvff_gym.sim.moving.MovingObstacles`)
read, and nothing more: numbers and strings in tuples, no workspace model, so the simulation
layer imports nothing above it. It is frozen and hashable (by value), the key of the
static-geometry cache.

Build it with :meth:`Workspace.sim_scene() <hvff_gym.workspace.Workspace.sim_scene>`, which
validated every number when the workspace was loaded and keeps the scene it built, so that
the scene (and the cache entry keyed by it) lives as long as its workspace. Nothing here is
validated again: a scene built by hand must hold what a validated workspace holds (simple
polygons inside the field, convex moving ones, a robot that fits), or pymunk and the kernels
get garbage.

This module imports neither pymunk nor numba.
"""

from __future__ import annotations

from dataclasses import dataclass

Point = tuple[float, float]
"""A point ``(x, y)`` [m]."""
Vertices = tuple[Point, ...]
"""A polygon's vertices [m], not closed (the last is joined to the first)."""


@dataclass(frozen=True)
class MovingBody:
    """A convex polygon that translates (never turns): its start pose and its motion's numbers.

    The fields mean what :class:`hvff_gym.workspace.Motion`'s fields of the same names mean
    (the workspace format documents them); only those of ``motion_type`` are read.

    Attributes:
        vertices: The polygon's vertices at the start of an episode [m], convex.
        motion_type: ``"waypoints"``, ``"velocity"`` or ``"random-walk"``.
        speed_mps: Speed along the path [m/s] (waypoints, random-walk).
        waypoints: The anchor's path [m] (waypoints; the first is at the vertices' position).
        mode: ``"loop"`` or ``"ping-pong"`` (waypoints).
        dwell_s: Pause at each waypoint reached [s] (waypoints; 0: none).
        velocity_mps: ``(vx, vy)`` [m/s] (velocity).
        turn_every_s: Time between heading draws [s] (random-walk).
        start_delay_s: Standing still this long after a reset [s].
        on_block: ``"wait"``, ``"reverse"`` or ``"push"``: what it does when its next step
            would meet the robot.
        mass_kg: Mass of its pymunk body [kg].
        max_force_n: Most force with which it holds to its planned velocity [N].
    """

    vertices: Vertices
    motion_type: str
    speed_mps: float
    waypoints: tuple[Point, ...]
    mode: str
    dwell_s: float
    velocity_mps: Point
    turn_every_s: float
    start_delay_s: float
    on_block: str
    mass_kg: float
    max_force_n: float


@dataclass(frozen=True)
class SimScene:
    """A walled field ``[0, W] x [0, H]`` with static and moving obstacles, a disc robot.

    Attributes:
        size_m: Field size ``(W, H)`` [m]; the rectangle is walled.
        obstacles: Every static obstacle's vertices (known and unknown alike: the physics
            and the sensor meet them all), each a simple polygon, concave allowed.
        robot_diameter_m: Robot diameter [m], also the differential drive's wheel base.
        start_pose: The nominal start ``(x [m], y [m], heading [rad])``.
        moving_obstacles: The moving obstacles, in the workspace's order.
    """

    size_m: Point
    obstacles: tuple[Vertices, ...]
    robot_diameter_m: float
    start_pose: tuple[float, float, float]
    moving_obstacles: tuple[MovingBody, ...] = ()

    @property
    def robot_radius_m(self) -> float:
        """Robot radius [m]."""
        return 0.5 * self.robot_diameter_m

    def wall_segments(self) -> list[tuple[Point, Point]]:
        """The four boundary walls as segments, counter-clockwise from the origin."""
        w, h = self.size_m
        c = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        return [(c[i], c[(i + 1) % 4]) for i in range(4)]
