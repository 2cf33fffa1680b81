"""N robots in one pymunk Space: the design :class:`~hvff_gym.sim.batch.WorldBatch` was chosen
against, kept so that the choice can be measured again.

:class:`~hvff_gym.sim.batch.WorldBatch` steps N worlds, each in a Space of its own. The
alternative is one Space holding every robot over one copy of the walls and obstacles, robots
filtered so that they touch the static shapes and never each other: one ``cpSpaceStep`` a
substep for all N instead of N. :class:`SharedSpace` builds that Space from N worlds
(:mod:`~hvff_gym.sim.shapes`, the same robot) and steps it with the same compiled
pieces (:func:`~hvff_gym.sim._stepping.drive_control`,
:func:`~hvff_gym.sim._stepping.read_state`), so that the two differ in the Space alone.
``benchmarks/perf_vector.py --spaces`` times both and counts the robot-steps in which they
differ bitwise: chipmunk solves a shared Space's contacts in another order, so robots that
touch walls end elsewhere by rounding. No env uses it; moving obstacles, contact flags and
the range sensor are not here.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hvff_gym.sim._native import (
    SPACE_STEP,
    address,
    call_ptr_double,
    function_table,
    native_calls_work,
)
from hvff_gym.sim._stepping import drive_control, read_state
from hvff_gym.sim.shapes import STATIC_CATEGORY, add_robot, new_space, place_robot, static_shapes
from hvff_gym.sim.world import World

__all__ = ["SharedSpace"]


@njit(cache=True)
def _step_shared(
    table: np.ndarray,
    space: int,
    bodies: np.ndarray,
    controls: np.ndarray,
    cmd: np.ndarray,
    wheels: np.ndarray,
    omega_set: np.ndarray,
    substeps: int,
    params: np.ndarray,
    pose: np.ndarray,
    velocity: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """One control step of N robots in one Space: every robot's drive, then one
    ``cpSpaceStep``, each substep; then every robot's state read back.

    ``params`` is ``(substep_dt_s, dv_max, wheel_base_m)``; ``wheels`` ``(N, 2)``,
    ``omega_set``, ``pose`` and ``velocity`` are updated in place.
    """
    dt, dv_max, base = params[0], params[1], params[2]
    for _ in range(substeps):
        for i in range(bodies.shape[0]):
            wheels[i, 0], wheels[i, 1], omega_set[i] = drive_control(
                table, bodies[i], controls[i], cmd[i, 0], cmd[i, 1], wheels[i, 0],
                wheels[i, 1], omega_set[i], dv_max, base,
            )  # fmt: skip
        call_ptr_double(table[SPACE_STEP], space, dt)
    for i in range(bodies.shape[0]):
        pose[i, 0], pose[i, 1], pose[i, 2], velocity[i, 0], velocity[i, 1] = read_state(
            table, bodies[i]
        )


class SharedSpace:
    """The robots of N worlds in one pymunk Space, stepped by one compiled loop.

    Args:
        worlds: Worlds on one scene with one drive: the Space takes the first world's static
            segments, drive, substeps and robot radius, and each world's robot at rest at
            that world's pose (the worlds themselves are neither read again nor changed).

    Attributes:
        pose: ``(N, 3)`` x [m], y [m], heading [rad] (wrapped to (-pi, pi]), as ``World.pose``.
        velocity: ``(N, 2)`` forward speed [m/s] and turn rate [rad/s], as ``World.velocity``.

    Raises:
        ValueError: for no worlds.
        RuntimeError: where the compiled chipmunk calls do not work
            (:func:`~hvff_gym.sim._native.native_calls_work`): this class has no Python path.
    """

    def __init__(self, worlds: list[World]) -> None:
        if not worlds:
            raise ValueError("SharedSpace needs at least one world, got none")
        if not native_calls_work():
            raise RuntimeError(
                "SharedSpace: the compiled chipmunk calls do not work on this platform "
                "(hvff_gym.sim._native.native_calls_work); it has no Python fallback"
            )
        first = worlds[0]
        self.num_worlds = len(worlds)
        self.space = new_space()
        """The one Space (it keeps the bodies alive whose addresses the compiled loop uses)."""
        self.space.add(*static_shapes(first.segments))
        robots = []
        for world in worlds:
            body, _, control = add_robot(self.space, first.drive, first.radius_m, STATIC_CATEGORY)
            place_robot(self.space, body, control, *world.pose)
            robots.append((address(body._body), address(control._body)))
        self._bodies = np.array([b for b, _ in robots], dtype=np.uint64)
        self._controls = np.array([c for _, c in robots], dtype=np.uint64)
        self._handle = address(self.space._space)
        self._table = function_table()
        dt = first.substep_dt_s
        self._params = np.array([dt, first.drive.max_wheel_accel_mps2 * dt, first.wheel_base_m])
        self._substeps = int(first.substeps)
        self._wheels = np.zeros((self.num_worlds, 2))
        self._omega_set = np.zeros(self.num_worlds)
        self.pose = np.array([world.pose for world in worlds], dtype=np.float64)
        self.velocity = np.zeros((self.num_worlds, 2))

    def step(self, cmd_mps: np.ndarray) -> None:
        """One control step of every robot with wheel commands ``cmd_mps`` ``(N, 2)`` [m/s]
        (finite, within ``+-v_max``); :attr:`pose` and :attr:`velocity` then hold the
        result."""
        _step_shared(
            self._table, self._handle, self._bodies, self._controls,
            np.ascontiguousarray(cmd_mps, dtype=np.float64), self._wheels, self._omega_set,
            self._substeps, self._params, self.pose, self.velocity,
        )  # fmt: skip
