"""The pymunk world: static walls and obstacles, a differential-drive robot, contacts.

This layer knows nothing of Gymnasium, policies or pygame.

How the robot is driven: a kinematic *control body* carries the commanded velocity and is
joined to the robot by a ``PivotJoint`` and a ``GearJoint`` with ``max_bias = 0`` and a finite
``max_force`` (the technique of pymunk's ``examples/tank.py``). The joints pull the robot's
linear and angular velocity toward the command with bounded force, so contacts with walls win
and the robot cannot be driven through them. Overwriting ``body.velocity`` before each step
instead lets the robot pass through walls (measured with pymunk 7.4).

Obstacles and walls are static ``Segment`` shapes: a ``Poly`` would take the convex hull and
erase the concave traps the benchmark is about.

Contacts are resolved once per physics substep, so the robot can overlap a wall by about the
distance it moves in one substep. The world therefore shortens the substep below
``drive.physics_dt_s`` when the robot could move more than :data:`MAX_SUBSTEP_TRAVEL_M` (or a
quarter of its radius) in one: the overlap stays below 0.01 m at any speed (measured 0.096 m at
5 m/s with fixed 0.02 s substeps), at the cost of more substeps for fast robots.

Moving obstacles (a scene's ``moving_obstacles``) are dynamic ``Poly`` bodies of their
motion's ``mass_kg`` with an infinite moment (they translate, never turn), each held to its
planned velocity by a ``PivotJoint`` to a kinematic guide (``max_bias = 0``, ``max_force`` =
the motion's ``max_force_n``: the robot's own drive technique). Each control step
:class:`~hvff_gym.sim.moving.MovingObstacles` plans their moves (never into a wall or static
obstacle, ``on_block`` where they would meet the robot); body and guide get the velocity that
covers the move, pymunk resolves the contacts with the robot through the substeps, and each
body ends on its planned pose where nothing touched it (the substeps' rounding dropped) or
where pymunk put it where something did (short of a wall it would sink into:
:func:`~hvff_gym.sim._moving_kernels.settle`). The force between robot and moving obstacle
is thus bounded (``max_force_n`` plus the obstacle's momentum,
:class:`~hvff_gym.sim.scene.MovingBody`): a pushing obstacle cannot crush the robot into a wall,
and a robot whose drive force (``DriveConfig.max_drive_force_n``) exceeds an obstacle's
``max_force_n`` shoves it. Their shapes collide with the robot and with the walls and static
obstacles, not with each other.

A joint and a static collision only matter to an obstacle that the robot can reach: one far
from it moves on its plan at the velocity it is given, and its plan never meets the static
world. Since chipmunk solves every joint in each of its 20 iterations a substep (five joints
cost as much as the rest of the step), an obstacle has its joint and its collisions with the
static world only while the robot could reach it in the next step or a contact holds it off
its plan (:func:`~hvff_gym.sim._moving_kernels.want_joints`, decided after each step and at
reset; :meth:`World.sync_joints` turns them on or off, in a fixed order, so that the space
is the same for the same history).
The range sensor casts against their current edges as well (an extra segment set, no
buckets; obstacles out of range skipped); a contact with one sets
:attr:`World.moving_contact_flag`, not :attr:`World.contact_flag`. Natively all of it is
one compiled call per control step (:func:`~hvff_gym.sim._moving_kernels.
advance_moving_world`); otherwise the same kernels plan and pymunk's Python API moves the
bodies, with the same results. In a scene without moving obstacles none of this runs:
the static path is unchanged, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pymunk
import shapely
from shapely.geometry import Polygon

from hvff_gym.sim import _kernels, _moving_kernels, _stepping
from hvff_gym.sim._native import address, function_table, install_contact_flag, native_calls_work
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig
from hvff_gym.sim.moving import MovingObstacles
from hvff_gym.sim.scene import SimScene
from hvff_gym.sim.sensor import apply_noise, pymunk_ranges
from hvff_gym.sim.shapes import (
    MOVING_CATEGORY,
    MOVING_COLLISION_TYPE,
    ROBOT_CATEGORY,
    ROBOT_COLLISION_TYPE,
    STATIC_CATEGORY,
    STATIC_COLLISION_TYPE,
    add_robot,
    new_space,
    place_robot,
    static_shapes,
)
from hvff_gym.sim.static import prepared_solid, static_geometry

RAY_FILTER = pymunk.ShapeFilter(mask=STATIC_CATEGORY)
"""Query filter that sees walls and obstacles, never the robot."""
MOVING_RAY_FILTER = pymunk.ShapeFilter(mask=STATIC_CATEGORY | MOVING_CATEGORY)
"""Query filter that sees walls, static and moving obstacles, never the robot."""
MAX_SUBSTEP_TRAVEL_M = 0.01
"""Farthest a point of the robot may move in one physics substep at full speed [m]. It bounds
the overlap during contact; the default drive (0.5 m/s, 0.02 s substeps) just meets it."""
# pymunk's stubs type these properties as overloaded methods; they are plain properties.
_SET_VELOCITY = cast(Callable[[pymunk.Body, Any], None], cast(property, pymunk.Body.velocity).fset)
_SET_ANGULAR_VELOCITY = cast(
    Callable[[pymunk.Body, float], None], cast(property, pymunk.Body.angular_velocity).fset
)


def _raw_space_step(space: pymunk.Space) -> Callable[[float], None]:
    """``cpSpaceStep`` bound to ``space``, or ``space.step`` if pymunk's internals moved.

    Safe only for a space that is never modified from inside a step (no ``add_later`` or
    post-step callbacks), which holds for :class:`World`.
    """
    try:
        from pymunk._chipmunk import lib

        handle = space._space
        step = lib.cpSpaceStep
    except (ImportError, AttributeError):  # pragma: no cover - other pymunk layouts
        return space.step
    return lambda dt: step(handle, dt)


def physics_substeps(drive: DriveConfig, radius_m: float) -> tuple[int, float]:
    """Substeps per control step and their length [s] for a robot of ``radius_m``.

    ``drive.substeps`` of ``drive.physics_dt_s``, or more and shorter ones when a point of the
    robot (whose rim moves at most at the wheel speed limit) could otherwise move more than
    :data:`MAX_SUBSTEP_TRAVEL_M`, or a quarter of its radius, in one substep.
    """
    travel_m = min(MAX_SUBSTEP_TRAVEL_M, 0.25 * radius_m)
    # The tolerance keeps an exact fit (0.5 m/s * 0.1 s / 0.01 m = 5) from rounding up to 6.
    needed = math.ceil(drive.max_wheel_speed_mps * drive.control_dt_s / travel_m - 1e-9)
    if needed <= drive.substeps:
        return drive.substeps, drive.physics_dt_s
    return needed, drive.control_dt_s / needed


_MOVING_FREE = pymunk.ShapeFilter(categories=MOVING_CATEGORY, mask=ROBOT_CATEGORY)
"""A moving obstacle's shape with its joint off: it meets only the robot (its plan keeps it
clear of the static world)."""
_MOVING_JOINED = pymunk.ShapeFilter(
    categories=MOVING_CATEGORY, mask=ROBOT_CATEGORY | STATIC_CATEGORY
)
"""With its joint on: the robot can shove it, so the walls and static obstacles stop it."""


class World:
    """A scene simulated in pymunk, with one robot and its range sensor.

    Args:
        scene: The field, obstacles, robot and start pose
            (``World(workspace.sim_scene())`` for a workspace: see
            :meth:`Workspace.sim_scene <hvff_gym.workspace.Workspace.sim_scene>`).
        drive: Drive and stepping parameters.
        sensor: Range sensor geometry and noise.

    The robot starts at rest at ``scene.start_pose``. The ``Space`` is rebuilt by every
    :meth:`reset`, so an episode never depends on the one before it; what is pure geometry
    is not: the segments, the sensor's buckets and the obstacles' union come from
    :func:`~hvff_gym.sim.static.static_geometry` (built once per scene, shared by every world
    on an equal one), and the static pymunk shapes are made once per world and moved into
    each new space. Pickling stores the robot's state and rebuilds the space.
    """

    def __init__(
        self,
        scene: SimScene,
        drive: DriveConfig | None = None,
        sensor: RangeSensorConfig | None = None,
    ) -> None:
        self.scene = scene
        """What this world simulates (read, never written)."""
        self.drive = drive if drive is not None else DriveConfig()
        self.sensor = sensor if sensor is not None else RangeSensorConfig()
        self.radius_m = scene.robot_radius_m
        self.wheel_base_m = scene.robot_diameter_m
        self.substeps, self.substep_dt_s = physics_substeps(self.drive, self.radius_m)
        """Physics substeps per control step, and their length [s] (see the module notes)."""
        self._geometry = static_geometry(scene, self.sensor.max_range_m)
        self.segments = self._geometry.segments
        self.caster = self._geometry.caster
        self._solid = prepared_solid(self._geometry)
        self._static: list[Any] | None = None
        self._ray_angles = np.ascontiguousarray(self.sensor.ray_angles_rad, dtype=np.float64)
        self._noisy = self.sensor.is_noisy
        self.native = native_calls_work()
        """Whether :meth:`step` is one compiled call (else pymunk's Python API, the same
        results; see :func:`~hvff_gym.sim._native.native_calls_work`)."""
        self._table = function_table() if self.native else np.zeros(0, dtype=np.uint64)
        self._handles = np.zeros(_stepping.HANDLES_SIZE, dtype=np.uint64)
        self._state = self._initial_state()
        self._scan = np.empty(self._ray_angles.shape[0])
        self._scan_pose: tuple[float, float, float] | None = None
        self._nearest = math.inf
        self.contact_flag = np.zeros(1, dtype=np.uint8)
        """``contact_flag[0]`` is set to 1 by every robot-wall contact (a compiled pymunk
        pre-solve callback, :func:`~hvff_gym.sim._native.install_contact_flag`) and cleared
        at the start of every :meth:`step` and by :meth:`reset`."""
        self.pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
        """Robot pose ``(x [m], y [m], heading [rad])``, heading wrapped to (-pi, pi]."""
        self.velocity: tuple[float, float] = (0.0, 0.0)
        """Measured forward speed [m/s] and turn rate [rad/s] of the robot body."""
        self.moving: MovingObstacles | None = None
        """The moving obstacles' state and planner, or None for a scene without them."""
        self.moving_contact_flag = np.zeros(1, dtype=np.uint8)
        """``moving_contact_flag[0]`` is 1 after a step in which the robot touched a moving
        obstacle (as :attr:`contact_flag` for walls and static obstacles)."""
        self._moving_bodies: list[pymunk.Body] = []
        self._moving_guides: list[pymunk.Body] = []
        self._moving_pivots: list[pymunk.PivotJoint | None] = []
        self._moving_polys: list[pymunk.Poly] = []
        if scene.moving_obstacles:
            # The robot may move this far in a step toward a waiting obstacle.
            margin_m = self.drive.max_wheel_speed_mps * self.drive.control_dt_s
            self.moving = MovingObstacles(
                scene, self.drive.control_dt_s, margin_m + MAX_SUBSTEP_TRAVEL_M
            )
            starts = shapely.union_all([Polygon(o.vertices) for o in scene.moving_obstacles])
            self._moving_start_wkb = shapely.to_wkb(starts)
        self.reset(*scene.start_pose)

    # ------------------------------------------------------------------ construction

    def _initial_state(self) -> np.ndarray:
        """The compiled step's state vector (layout in :mod:`._stepping`), wheels at rest."""
        state = np.zeros(_stepping.STATE_SIZE)
        caster = self.caster
        state[_stepping.DT] = self.substep_dt_s
        state[_stepping.DV_MAX] = self.drive.max_wheel_accel_mps2 * self.substep_dt_s
        state[_stepping.BASE] = self.wheel_base_m
        state[_stepping.SUBSTEPS] = self.substeps
        state[_stepping.MAX_RANGE] = caster.max_range_m
        state[_stepping.CELL] = caster.cell_m
        state[_stepping.NX] = caster._nx
        state[_stepping.NY] = caster._ny
        return state

    def _build_space(self) -> None:
        # A new space at every reset, but the same static shapes: they leave the old space
        # (a shape lives in one space at a time) and enter the new one in the same order, so
        # chipmunk numbers and indexes them as it did fresh ones.
        old = self.__dict__.get("space")
        if self._static is None:
            self._static = static_shapes(self.segments)
        elif old is not None:
            old.remove(*self._static[1:], self._static[0])
        space = new_space()
        space.add(*self._static)
        mask = STATIC_CATEGORY if self.moving is None else STATIC_CATEGORY | MOVING_CATEGORY
        body, shape, control = add_robot(space, self.drive, self.radius_m, mask)
        install_contact_flag(space, ROBOT_COLLISION_TYPE, STATIC_COLLISION_TYPE, self.contact_flag)
        if self.moving is not None:
            self._add_moving_bodies(space)
        self.space = space
        self.body = body
        self.shape = shape
        self.control = control
        if self.native:
            self._handles[_stepping.SPACE] = address(space._space)
            self._handles[_stepping.BODY] = address(body._body)
            self._handles[_stepping.CONTROL] = address(control._body)

    def _add_moving_bodies(self, space: pymunk.Space) -> None:
        """One body per moving obstacle, at its current offset (vertices in the file's
        coordinates: the body's position is the offset from them), and a kinematic guide
        that holds its velocity through a pivot joint of bounded force when the joint is on
        (see the module notes); all joints off, the bodies kinematic (:meth:`sync_joints`)."""
        assert self.moving is not None
        bodies, guides, polys = [], [], []
        for obstacle, offset in zip(self.moving.obstacles, self.moving.offsets, strict=True):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)  # dynamic when joined
            body.position = offset
            poly = pymunk.Poly(body, obstacle.vertices, radius=0.0)
            poly.collision_type = MOVING_COLLISION_TYPE
            poly.filter = _MOVING_FREE
            poly.friction = 0.3
            poly.elasticity = 0.0
            guide = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            guide.position = offset
            space.add(body, poly)  # the guide goes in with the joint
            bodies.append(body)
            guides.append(guide)
            polys.append(poly)
        install_contact_flag(
            space, ROBOT_COLLISION_TYPE, MOVING_COLLISION_TYPE, self.moving_contact_flag
        )
        self._moving_bodies = bodies
        self._moving_guides = guides
        self._moving_pivots = [None] * len(bodies)
        self._moving_polys = polys
        self.moving.bodies[:] = [address(b._body) for b in (*bodies, *guides)]
        self.moving.istate[:, _moving_kernels.I_JOINED] = 0

    def sync_joints(self) -> None:
        """Turn each moving obstacle's joint on or off as
        :func:`~hvff_gym.sim._moving_kernels.want_joints` decided (``I_WANT``).

        On: the body is dynamic (the motion's ``mass_kg``, an infinite moment), its guide
        and its pivot joint to the guide in the space, its shape colliding with the static
        world too. Off: a kinematic body (velocity zeroed:
        :func:`~._moving_kernels.bodies_before` sets it each step), no guide nor joint in the
        space, colliding with the robot only. chipmunk removes a joint by moving the last
        one into its place, so from the first obstacle that changes on, every joint that is
        on comes off (the last first) and the wanted ones go back on in the obstacles'
        order: the solver's list of joints stays a function of which are on. A body whose
        joint stays on stays dynamic, its velocity kept."""
        moving = self.moving
        if moving is None:
            return
        want = moving.istate[:, _moving_kernels.I_WANT]
        joined = moving.istate[:, _moving_kernels.I_JOINED]
        moving.counters[_moving_kernels.K_JOINTS] = 0
        changed = np.flatnonzero(want != joined)
        if not len(changed):
            return
        first = int(changed[0])
        space = self.space
        for i in range(len(joined) - 1, first - 1, -1):
            pivot = self._moving_pivots[i]
            if joined[i] and pivot is not None:
                space.remove(pivot, self._moving_guides[i])
                if not want[i]:
                    self._moving_bodies[i].body_type = pymunk.Body.KINEMATIC
                    self._moving_polys[i].filter = _MOVING_FREE
        for i in range(first, len(want)):
            if not want[i]:
                continue
            pivot = self._moving_pivots[i]
            if pivot is None or not joined[i]:  # newly on: dynamic, a new joint
                obstacle = moving.obstacles[i]
                body = self._moving_bodies[i]
                body.body_type = pymunk.Body.DYNAMIC  # keeps position and velocity
                body.mass = obstacle.mass_kg
                body.moment = math.inf
                pivot = pymunk.PivotJoint(self._moving_guides[i], body, (0.0, 0.0), (0.0, 0.0))
                pivot.max_bias = 0.0  # hold the velocity, never pull toward the guide
                pivot.max_force = obstacle.max_force_n
                self._moving_pivots[i] = pivot
                self._moving_polys[i].filter = _MOVING_JOINED
            space.add(self._moving_guides[i], pivot)
        joined[:] = want

    def _want_joints(self) -> None:
        """Decide the joints for the next step from the robot's pose now, and sync them."""
        assert self.moving is not None
        x, y = self.pose[0], self.pose[1]
        if _moving_kernels.want_joints(x, y, self.moving.floats, self.moving.ints):
            self.sync_joints()

    @property
    def in_moving_contact(self) -> bool:
        """Whether the robot touched a moving obstacle during the last :meth:`step`."""
        return bool(self.moving_contact_flag[0])

    @property
    def in_contact(self) -> bool:
        """Whether the robot touched a wall or obstacle during the last :meth:`step`."""
        return bool(self.contact_flag[0])

    def share_contact_flag(self, flag: np.ndarray) -> None:
        """Record contacts in ``flag[0]`` (a one-element ``uint8`` view, e.g. into a batch's
        array) from now on, in this space and every space :meth:`reset` builds."""
        self.contact_flag = flag
        install_contact_flag(self.space, ROBOT_COLLISION_TYPE, STATIC_COLLISION_TYPE, flag)

    def share_moving_contact_flag(self, flag: np.ndarray) -> None:
        """As :meth:`share_contact_flag`, for contacts with moving obstacles
        (:attr:`moving_contact_flag`); a world without them ignores it."""
        self.moving_contact_flag = flag
        if self.moving is not None:
            install_contact_flag(self.space, ROBOT_COLLISION_TYPE, MOVING_COLLISION_TYPE, flag)

    def reset(self, x_m: float, y_m: float, heading_rad: float, motion_seed: int = 0) -> None:
        """Rebuild the space and place the robot at rest at the given pose; moving
        obstacles back at their start poses, random walks seeded from ``motion_seed``."""
        if self.moving is not None:
            self.moving.reset(motion_seed)
            self.moving_contact_flag[0] = 0
        self._build_space()
        place_robot(self.space, self.body, self.control, x_m, y_m, heading_rad)
        self.set_drive_state(0.0, 0.0, 0.0)
        self.contact_flag[0] = 0
        self._update_state()
        if self.moving is not None:
            self._want_joints()

    @property
    def wheel_speeds_mps(self) -> tuple[float, float]:
        """Current left and right wheel speeds [m/s] (after the acceleration limit)."""
        left, right = self._state[_stepping.WHEEL_L : _stepping.WHEEL_R + 1].tolist()
        return left, right

    @property
    def control_omega_rad_s(self) -> float:
        """The turn rate last commanded to the control body [rad/s] (the joints follow it)."""
        return float(self._state[_stepping.OMEGA_SET])

    def set_drive_state(self, left_mps: float, right_mps: float, control_omega: float) -> None:
        """Set the wheel speeds [m/s] and the control body's commanded turn rate [rad/s]
        (what a :class:`~hvff_gym.sim.batch.WorldBatch` stepped for this world)."""
        state = self._state
        state[_stepping.WHEEL_L] = left_mps
        state[_stepping.WHEEL_R] = right_mps
        state[_stepping.OMEGA_SET] = control_omega

    # ------------------------------------------------------------------ stepping

    def step(self, wheel_cmd_mps: tuple[float, float]) -> bool:
        """Advance one control step with the commanded wheel speeds (left, right) [m/s].

        The wheel speeds ramp toward the command within the acceleration limit at every
        physics substep. The command must already be finite and within ``+-v_max``.

        Natively (:attr:`native`) the substeps, the new pose and the noise-free range scan at
        it are one compiled call (:func:`~hvff_gym.sim._stepping.advance_world`), bitwise
        the Python loop's results; :meth:`ranges` and :meth:`clearance_m` then read that
        scan while the pose stays the one it was taken at. The substeps, their length, the
        acceleration limit and the wheel base are read at construction (as
        ``WorldBatch.attach`` reads them), not at every step.

        With moving obstacles (:attr:`moving`) their step is planned first and the scan takes
        in their edges after it (see the module notes).

        Returns:
            True if the robot touched a wall or static obstacle during the step (pymunk
            contact); a moving obstacle's contact is :attr:`in_moving_contact`.
        """
        if self.moving is None:
            return self._step_static(wheel_cmd_mps)
        moving = self.moving
        if self.native:
            caster = self.caster
            state = self._state
            state[_stepping.CMD_L] = wheel_cmd_mps[0]
            state[_stepping.CMD_R] = wheel_cmd_mps[1]
            x, y, _ = self.pose
            self.pose, self.velocity, self._nearest, touched = _moving_kernels.advance_moving_world(
                self._table, self._handles, state, self.contact_flag, self._ray_angles,
                caster._offsets, caster._cell_p, caster._cell_e, caster._p, caster._e,
                self._scan, x, y, self.moving_contact_flag, moving.floats, moving.ints,
            )  # fmt: skip
            self._scan_pose = self.pose
            if moving.counters[_moving_kernels.K_JOINTS]:
                self.sync_joints()
            return touched
        # pymunk's Python API: the same plan, bodies and commit (the compiled call's reference).
        planned = moving.plan(self.pose[:2])
        inv_dt = 1.0 / self.drive.control_dt_s
        held = moving.istate[:, _moving_kernels.I_HELD]
        for i, (body, guide, (ax, ay), (bx, by)) in enumerate(
            zip(
                self._moving_bodies, self._moving_guides, moving.offsets, planned.tolist(),
                strict=True,
            )
        ):  # fmt: skip
            guide.velocity = ((bx - ax) * inv_dt, (by - ay) * inv_dt)
            if not held[i]:
                body.velocity = guide.velocity
        self.moving_contact_flag[0] = 0
        touched = self._step_python(wheel_cmd_mps)
        snap = _moving_kernels.SNAP_M
        for i, body in enumerate(self._moving_bodies):
            (x, y), (bx, by) = body.position, planned[i]
            if abs(x - bx) <= snap and abs(y - by) <= snap:
                body.position = (bx, by)  # exactly the planned, checked pose
                self.space.reindex_shapes_for_body(body)
                held[i] = 0
            else:  # pushed off its plan: where pymunk put it, not inside a wall
                x, y, cut = _moving_kernels.settle(moving.floats, moving.ints, i, x, y)
                if cut:
                    body.position = (x, y)
                    body.velocity = (0.0, 0.0)
                    self.space.reindex_shapes_for_body(body)
                planned[i] = (x, y)
                held[i] = 1
        moving.commit()
        self._want_joints()
        return touched

    def _step_static(self, wheel_cmd_mps: tuple[float, float]) -> bool:
        """:meth:`step` of the robot alone (the whole step in a scene without moving
        obstacles)."""
        if not self.native:
            return self._step_python(wheel_cmd_mps)
        state = self._state
        state[_stepping.CMD_L] = wheel_cmd_mps[0]
        state[_stepping.CMD_R] = wheel_cmd_mps[1]
        caster = self.caster
        self.pose, self.velocity, self._nearest, touched = _stepping.advance_world(
            self._table, self._handles, state, self.contact_flag, self._ray_angles,
            caster._offsets, caster._cell_p, caster._cell_e, caster._p, caster._e, self._scan,
        )  # fmt: skip
        self._scan_pose = self.pose
        return touched

    def _step_python(self, wheel_cmd_mps: tuple[float, float]) -> bool:
        """:meth:`step` through pymunk's Python API (where the compiled calls do not work;
        the reference the compiled step is tested against)."""
        dt = self.substep_dt_s
        dv_max = self.drive.max_wheel_accel_mps2 * dt
        left, right = self.wheel_speeds_mps
        cmd_l, cmd_r = float(wheel_cmd_mps[0]), float(wheel_cmd_mps[1])
        base = self.wheel_base_m
        body, control, space = self.body, self.control, self.space
        # Property setters called directly skip pymunk's per-attribute __setattr__ hook, and
        # the raw step skips Space.step's bookkeeping for bodies added or removed during a
        # step, which this world never does; together they halve the cost of a control step.
        set_velocity = _SET_VELOCITY
        set_angular_velocity = _SET_ANGULAR_VELOCITY
        raw_step = _raw_space_step(space)
        omega_set = self.control_omega_rad_s
        flag = self.contact_flag
        flag[0] = 0
        for _ in range(self.substeps):
            d = cmd_l - left
            left += dv_max if d > dv_max else (-dv_max if d < -dv_max else d)
            d = cmd_r - right
            right += dv_max if d > dv_max else (-dv_max if d < -dv_max else d)
            v = 0.5 * (left + right)
            angle = body.angle
            set_velocity(control, (v * math.cos(angle), v * math.sin(angle)))
            omega = (right - left) / base
            if omega != omega_set:
                set_angular_velocity(control, omega)
                omega_set = omega
            raw_step(dt)
        self.set_drive_state(left, right, omega_set)
        self._update_state()
        return bool(flag[0])

    def _update_state(self) -> None:
        body = self.body
        x, y = body.position
        a = body.angle
        c, s = math.cos(a), math.sin(a)
        vx, vy = body.velocity
        self.pose = (x, y, math.atan2(s, c))
        self.velocity = (vx * c + vy * s, body.angular_velocity)

    def ray_directions(self) -> np.ndarray:
        """World-frame unit vectors of the rays, shape ``(N, 2)``."""
        angles = self._ray_angles + self.pose[2]
        return np.stack((np.cos(angles), np.sin(angles)), axis=1)

    def ranges(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """Range readings [m] from the robot's centre, with noise drawn from ``rng``.

        Noise and dropout apply only when configured and an ``rng`` is given.
        """
        if self.pose is self._scan_pose:  # the scan :meth:`step` took here
            out = self._scan.copy()
        else:
            x, y, heading = self.pose
            out = self.caster.cast(x, y, heading, self._ray_angles)
            if self.moving is not None:
                extra = np.empty_like(out)
                _kernels.cast_rays(
                    x, y, heading, self._ray_angles, self.moving.edge_p, self.moving.edge_e,
                    self.caster.max_range_m, extra,
                )  # fmt: skip
                np.minimum(out, extra, out=out)
        if rng is not None and self._noisy:
            apply_noise(out, self.sensor, rng)
        return out

    def reference_ranges(self) -> np.ndarray:
        """Noise-free ranges from pymunk's own ray queries (the test reference)."""
        x, y, _ = self.pose
        ray_filter = RAY_FILTER if self.moving is None else MOVING_RAY_FILTER
        return pymunk_ranges(
            self.space, (x, y), self.ray_directions(), self.sensor.max_range_m, ray_filter
        )

    def is_free(self, x_m: float, y_m: float) -> bool:
        """Whether the robot fits at ``(x_m, y_m)``: inside the field, clear of every wall
        and obstacle (known or not, their edges and their insides) and of every moving
        obstacle at its start pose (the test of an episode's start)."""
        if not self._fits_static(x_m, y_m):
            return False
        if self.moving is None:
            return True
        starts = shapely.from_wkb(self._moving_start_wkb)
        return bool(shapely.distance(starts, shapely.Point(x_m, y_m)) >= self.radius_m)

    def _fits_static(self, x_m: float, y_m: float) -> bool:
        """:meth:`is_free` against the walls and static obstacles only."""
        r = self.radius_m
        w, h = self.scene.size_m
        if not (r <= x_m <= w - r and r <= y_m <= h - r):
            return False
        if self.caster.min_distance(x_m, y_m) < r:
            return False
        return not bool(shapely.contains_xy(self._solid, x_m, y_m))

    def clearance_m(self) -> float:
        """Distance from the robot's rim to the nearest wall or obstacle edge [m].

        Negative when the robot overlaps a segment (penetration depth).
        """
        if self.pose is self._scan_pose:
            return self._nearest - self.radius_m
        x, y, _ = self.pose
        nearest = self.caster.min_distance(x, y)
        if self.moving is not None:
            moving = self.moving
            nearest = min(nearest, float(_kernels.min_distance(x, y, moving.edge_p, moving.edge_e)))
        return nearest - self.radius_m

    # ------------------------------------------------------------------ pickling

    def __getstate__(self) -> dict[str, Any]:
        body, control = self.body, self.control
        state = {
            k: v
            for k, v in self.__dict__.items()
            if k
            not in (
                "space",
                "body",
                "shape",
                "control",
                "_solid",
                "_static",
                "_table",
                "_moving_bodies",
                "_moving_guides",
                "_moving_pivots",
                "_moving_polys",
            )
        }
        # A held moving obstacle keeps its body's velocity into the next step.
        state["_moving_velocities"] = [tuple(b.velocity) for b in self._moving_bodies]
        state["_bodies"] = (
            (tuple(body.position), body.angle, tuple(body.velocity), body.angular_velocity),
            (
                tuple(control.position),
                control.angle,
                tuple(control.velocity),
                control.angular_velocity,
            ),
        )
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        bodies = state.pop("_bodies")
        moving_velocities = state.pop("_moving_velocities", [])
        self.__dict__.update(state)
        self.native = native_calls_work()
        self._table = function_table() if self.native else np.zeros(0, dtype=np.uint64)
        self._scan_pose = None
        self._solid = prepared_solid(self._geometry)
        self._static = None
        self._moving_bodies = []
        self._moving_guides = []
        self._moving_pivots = []
        self._moving_polys = []
        self._build_space()
        for b, (pos, angle, vel, omega) in zip((self.body, self.control), bodies, strict=True):
            b.position = pos
            b.angle = angle
            b.velocity = vel
            b.angular_velocity = omega
        for b, vel in zip(self._moving_bodies, moving_velocities, strict=True):
            b.velocity = vel
        self.sync_joints()  # the joints that were on, back on in their order
        self.space.reindex_shapes_for_body(self.body)
        self._update_state()
