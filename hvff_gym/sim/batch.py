"""N worlds stepped and sensed together: one compiled call each for physics and ray casting.

:class:`WorldBatch` holds N :class:`~hvff_gym.sim.world.World` objects (each with its own
pymunk ``Space``) and their dynamic state as arrays. :meth:`WorldBatch.step` runs every
robot's substeps in one compiled loop that calls chipmunk directly (:mod:`._native`), and
:meth:`WorldBatch.sense` casts every robot's rays in one compiled call; both do, robot by
robot, exactly the floating-point operations of ``World.step``, ``World._update_state``,
``RayCaster.cast`` and ``RayCaster.min_distance``, so the results are bitwise those of N
separate worlds.

Why separate Spaces and not one Space holding all N robots (robots filtered so they touch
walls but not each other): one shared Space was measured slower per robot and not bitwise
equal to separate ones once robots touch walls (``benchmarks/perf_vector.py --spaces``, on
:class:`~hvff_gym.sim.shared_space.SharedSpace`);
chipmunk's per-step overhead is small next to its per-robot solver work, and a procedural
workspace per env (``HVFF-Random-v0``) needs a Space per env anyway.

With ``threads=k`` the worlds are split into k contiguous ranges stepped at once by k
threads (the compiled loops run without the GIL; chipmunk Spaces share nothing).

Worlds with moving obstacles are batched too: the same compiled loop plans them, moves
their kinematic bodies and casts against their edges, with the calls of
:func:`._moving_kernels.advance_moving_world` in its order, so they too are bitwise N
separate worlds.

This layer knows nothing of Gymnasium. Where the compiled calls do not work (see
:func:`._native.native_calls_work`), :meth:`WorldBatch.step` steps each world through its own
``World.step``: slower, the same results.
"""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from numba import njit
from numba.typed import List

from hvff_gym.sim import _moving_kernels as mk
from hvff_gym.sim._native import address, function_table, native_calls_work
from hvff_gym.sim._stepping import drive_substeps, read_state, sense_at
from hvff_gym.sim.sensor import RayCaster
from hvff_gym.sim.world import World

__all__ = ["WorldBatch"]


@njit(cache=True)
def _step_world(
    i: int,
    table: np.ndarray,
    spaces: np.ndarray,
    bodies: np.ndarray,
    controls: np.ndarray,
    cmd: np.ndarray,
    wheels: np.ndarray,
    omega_set: np.ndarray,
    substeps: np.ndarray,
    params: np.ndarray,
    pose: np.ndarray,
    velocity: np.ndarray,
    contact: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``World.step`` of world i (:mod:`._stepping`'s substeps and state read-back).

    ``params[i]`` is ``(substep_dt_s, dv_max, wheel_base_m)``; ``wheels``, ``omega_set``,
    ``pose`` and ``velocity`` are updated in place. ``contact[i]`` is world i's contact
    flag: cleared here, set by its compiled pre-solve callback during ``cpSpaceStep``.
    """
    contact[i] = 0
    left, right, om = drive_substeps(
        table, spaces[i], bodies[i], controls[i], cmd[i, 0], cmd[i, 1], wheels[i, 0],
        wheels[i, 1], omega_set[i], substeps[i], params[i, 0], params[i, 1], params[i, 2],
    )  # fmt: skip
    wheels[i, 0] = left
    wheels[i, 1] = right
    omega_set[i] = om
    x, y, heading, v, omega = read_state(table, bodies[i])
    pose[i, 0] = x
    pose[i, 1] = y
    pose[i, 2] = heading
    velocity[i, 0] = v
    velocity[i, 1] = omega


@njit(cache=True)
def _sense_world(
    i: int,
    pose: np.ndarray,
    ray_angles: np.ndarray,
    max_range_m: float,
    grid: np.ndarray,
    offsets: Any,
    cell_p: Any,
    cell_e: Any,
    all_p: Any,
    all_e: Any,
    ranges: np.ndarray,
    nearest: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``World.ranges`` and the nearest edge of world i (:func:`._stepping.sense_at`).

    ``grid[i]`` is ``(cell_m, nx, ny)`` of world i's caster; the lists hold its arrays.
    """
    nearest[i] = sense_at(
        pose[i, 0], pose[i, 1], pose[i, 2], ray_angles, max_range_m, grid[i, 0],
        int(grid[i, 1]), int(grid[i, 2]), offsets[i], cell_p[i], cell_e[i], all_p[i],
        all_e[i], ranges[i],
    )  # fmt: skip


STEP, SENSE = 1, 2
"""The phases of :func:`_run_worlds` (bit flags): physics, ray casting."""


# fmt: off
@njit(cache=True, nogil=True)
def _run_worlds(
    lo: int, hi: int, phases: int, active: np.ndarray, cmd: np.ndarray,
    table: np.ndarray, spaces: np.ndarray, bodies: np.ndarray, controls: np.ndarray,
    wheels: np.ndarray, omega_set: np.ndarray, substeps: np.ndarray, params: np.ndarray,
    pose: np.ndarray, velocity: np.ndarray, contact: np.ndarray,
    ray_angles: np.ndarray, max_range_m: float, grid: np.ndarray, offsets: Any, cell_p: Any,
    cell_e: Any, all_p: Any, all_e: Any, moving: np.ndarray, mfloats: Any, mints: Any,
    moving_contact: np.ndarray, ranges: np.ndarray, nearest: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`_step_world` then :func:`_sense_world` (as ``phases`` says) of every active
    world ``lo <= i < hi``, one world after the other, in one pass.

    A world with moving obstacles (``moving[i]``; its planner's arrays ``mfloats[i]``,
    ``mints[i]``, its moving-contact flag ``moving_contact[i]``) has them planned and its
    bodies given their velocities before its substeps, set on their poses and committed
    after (and the joints its next step needs decided: the batch turns them on or off after
    the pass), and its scan takes in their edges: ``advance_moving_world``'s calls, in its order.

    Without the GIL, so that threads run disjoint ranges at once (the contact callbacks
    are compiled too: no Python runs inside). (numba's own ``prange`` threads were 4-15x
    slower on the shared machine: OpenMP workers spin against the other loads.) Flat
    arguments, not tuples: numba's dispatcher types arrays and typed lists in C, tuples in
    Python (tuples measured 30 % slower a call at N = 64).
    """
    for i in range(lo, hi):
        if not active[i]:
            continue
        if phases & STEP:
            if moving[i]:
                mk.plan_step(pose[i, 0], pose[i, 1], mfloats[i], mints[i])
                mk.bodies_before(table, mfloats[i], mints[i])
                moving_contact[i] = 0
            _step_world(
                i, table, spaces, bodies, controls, cmd, wheels, omega_set, substeps, params,
                pose, velocity, contact,
            )
            if moving[i]:
                mk.bodies_after(table, spaces[i], mfloats[i], mints[i])
                mk.want_joints(pose[i, 0], pose[i, 1], mfloats[i], mints[i])
        if phases & SENSE:
            _sense_world(
                i, pose, ray_angles, max_range_m, grid, offsets, cell_p, cell_e, all_p, all_e,
                ranges, nearest,
            )
            if moving[i]:
                nearest[i] = mk.sense_moving(
                    pose[i, 0], pose[i, 1], pose[i, 2], ray_angles, max_range_m, mfloats[i],
                    mints[i], ranges[i], nearest[i],
                )
# fmt: on


_NO_FLOATS = np.zeros(0)
_NO_INTS = np.zeros(0, dtype=np.int64)
"""A static world's entries in the moving obstacles' lists (never read)."""

THREADED_MIN_WORLDS = 16
"""Below this many worlds, :class:`WorldBatch` ignores ``threads``: handing work to a thread
costs more than a few worlds' step."""


class WorldBatch:
    """N worlds of the same robot and sensor, stepped and sensed as arrays.

    Args:
        worlds: The worlds, each freshly reset (their state is read by :meth:`attach`).
        threads: Threads that step and sense the worlds, each a contiguous share of them
            (from :data:`THREADED_MIN_WORLDS` worlds on; 1: the calling thread only). A world
            is always stepped by one thread, so the results do not depend on ``threads``.

    Attributes:
        pose: ``(N, 3)`` x [m], y [m], heading [rad] (wrapped to (-pi, pi]), as ``World.pose``.
        velocity: ``(N, 2)`` forward speed [m/s] and turn rate [rad/s], as ``World.velocity``.
        native: Whether :meth:`step` runs the compiled loop (else each ``World.step``).

    While the batch steps natively, the worlds' own ``pose``, ``velocity`` and wheel speeds
    are stale: :meth:`write_back` refreshes one world (for rendering).
    """

    def __init__(self, worlds: list[World], threads: int = 1) -> None:
        n = len(worlds)
        if n < 1:
            raise ValueError(f"WorldBatch needs at least one world, got {n}")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ValueError(f"WorldBatch(threads=...) must be an int >= 1, got {threads!r}")
        chunks = int(threads) if n >= THREADED_MIN_WORLDS else 1
        bounds = np.linspace(0, n, chunks + 1).round().astype(int).tolist()
        self._chunks = list(itertools.pairwise(bounds))
        self._pool: ThreadPoolExecutor | None = (
            ThreadPoolExecutor(chunks - 1, thread_name_prefix="WorldBatch") if chunks > 1 else None
        )
        first = worlds[0]
        self.num_worlds = n
        self.native = native_calls_work()
        self._table = function_table() if self.native else np.zeros(0, dtype=np.uint64)
        self.ray_angles_rad = np.ascontiguousarray(first.sensor.ray_angles_rad)
        self.max_range_m = float(first.sensor.max_range_m)
        self.worlds: list[World] = list(worlds)
        self._spaces = np.zeros(n, dtype=np.uint64)
        self._bodies = np.zeros(n, dtype=np.uint64)
        self._controls = np.zeros(n, dtype=np.uint64)
        self._wheels = np.zeros((n, 2))
        self._omega_set = np.zeros(n)
        self._substeps = np.zeros(n, dtype=np.int64)
        self._params = np.zeros((n, 3))
        self._grid = np.zeros((n, 3))
        self.pose = np.zeros((n, 3))
        self.velocity = np.zeros((n, 2))
        self.radius_m = np.zeros(n)
        self._contact = np.zeros(n, dtype=np.uint8)
        self._casters: list[RayCaster | None] = [None] * n
        self._offsets: Any = List()
        self._cell_p: Any = List()
        self._cell_e: Any = List()
        self._all_p: Any = List()
        self._all_e: Any = List()
        self._moving = np.zeros(n, dtype=np.bool_)
        self._moving_contact = np.zeros(n, dtype=np.uint8)
        self._mfloats: Any = List()
        self._mints: Any = List()
        for i, world in enumerate(worlds):
            c = world.caster
            for lst, arr in zip(self._lists(), self._caster_arrays(c), strict=True):
                lst.append(arr)
            self._mfloats.append(_NO_FLOATS)
            self._mints.append(_NO_INTS)
            self.attach(i, world)

    def _lists(self) -> tuple[Any, ...]:
        return (self._offsets, self._cell_p, self._cell_e, self._all_p, self._all_e)

    @staticmethod
    def _caster_arrays(c: RayCaster) -> tuple[np.ndarray, ...]:
        return (c._offsets, c._cell_p, c._cell_e, c._p, c._e)

    def attach(self, i: int, world: World) -> None:
        """Take world i's state: after its ``reset``, or a new world (a new workspace).

        Raises:
            ValueError: for a world whose sensor differs from the batch's.
        """
        if world.sensor.max_range_m != self.max_range_m or not np.array_equal(
            world.sensor.ray_angles_rad, self.ray_angles_rad
        ):
            raise ValueError("WorldBatch: every world must have the same sensor configuration")
        self.worlds[i] = world
        caster = world.caster
        if caster is not self._casters[i]:
            self._casters[i] = caster
            for lst, arr in zip(self._lists(), self._caster_arrays(caster), strict=True):
                lst[i] = arr
            self._grid[i] = (caster.cell_m, caster._nx, caster._ny)
        self._spaces[i] = address(world.space._space)
        self._bodies[i] = address(world.body._body)
        self._controls[i] = address(world.control._body)
        self._wheels[i] = world.wheel_speeds_mps
        self._omega_set[i] = world.control_omega_rad_s
        self._substeps[i] = world.substeps
        dt = world.substep_dt_s
        self._params[i] = (dt, world.drive.max_wheel_accel_mps2 * dt, world.wheel_base_m)
        self.pose[i] = world.pose
        self.velocity[i] = world.velocity
        self.radius_m[i] = world.radius_m
        self._contact[i] = 0
        flag = self._contact[i : i + 1]
        if world.contact_flag.ctypes.data != flag.ctypes.data:
            world.share_contact_flag(flag)
        moving = world.moving
        self._moving[i] = moving is not None
        self._any_moving = bool(self._moving.any())
        self._mfloats[i] = _NO_FLOATS if moving is None else moving.floats
        self._mints[i] = _NO_INTS if moving is None else moving.ints
        self._moving_contact[i] = 0
        if moving is not None:
            flag = self._moving_contact[i : i + 1]
            if world.moving_contact_flag.ctypes.data != flag.ctypes.data:
                world.share_moving_contact_flag(flag)

    def _physics(self) -> tuple[Any, ...]:
        """The arrays :func:`_run_worlds` steps with (its ``physics``)."""
        return (
            self._table, self._spaces, self._bodies, self._controls, self._wheels,
            self._omega_set, self._substeps, self._params, self.pose, self.velocity,
            self._contact,
        )  # fmt: skip

    def _sensing(self) -> tuple[Any, ...]:
        """The arrays and lists :func:`_run_worlds` casts rays with (its ``sensing``)."""
        return (
            self.ray_angles_rad, self.max_range_m, self._grid, self._offsets, self._cell_p,
            self._cell_e, self._all_p, self._all_e, self._moving, self._mfloats, self._mints,
            self._moving_contact,
        )  # fmt: skip

    def moving_touched(self, active: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: a contact with a moving obstacle during the last step (False for
        inactive worlds and worlds without moving obstacles), as ``World.in_moving_contact``."""
        return self._moving_contact.astype(bool) & active & self._moving

    def moving_centres(self, out: np.ndarray) -> None:
        """Each moving world's obstacle centroids now into ``out[i]`` (``(N, k, 2)``, every
        moving world with k obstacles; the other rows untouched), in one compiled call."""
        mk.gather_centres(self._moving, self._mfloats, self._mints, out)

    def step(self, cmd_mps: np.ndarray, active: np.ndarray) -> np.ndarray:
        """One control step of every active world with wheel commands ``cmd_mps`` (N, 2).

        The commands must be finite and within ``+-v_max`` (as for ``World.step``).

        Returns:
            ``(N,)`` bool: a contact during the step (False for inactive worlds).
        """
        if self.native:
            no_ranges, no_nearest = np.zeros((0, 0)), np.zeros(0)
            self._run(STEP, active, cmd_mps, no_ranges, no_nearest)
            self._sync_joints(active)
            return self._contact.astype(bool) & active
        touched = np.zeros(self.num_worlds, dtype=bool)
        for i in np.flatnonzero(active):
            world = self.worlds[i]
            touched[i] = world.step((float(cmd_mps[i, 0]), float(cmd_mps[i, 1])))
            self.pose[i] = world.pose
            self.velocity[i] = world.velocity
        return touched

    def advance(
        self, cmd_mps: np.ndarray, active: np.ndarray, ranges: np.ndarray, nearest: np.ndarray
    ) -> np.ndarray:
        """:meth:`step` then :meth:`sense`, in one compiled pass over the worlds (the same
        results; each thread is handed its worlds once).

        Returns:
            ``(N,)`` bool: a contact during the step (False for inactive worlds).
        """
        if not self.native:
            touched = self.step(cmd_mps, active)
            self.sense(active, ranges, nearest)
            return touched
        self._run(STEP | SENSE, active, cmd_mps, ranges, nearest)
        self._sync_joints(active)
        return self._contact.astype(bool) & active

    def _sync_joints(self, active: np.ndarray) -> None:
        """Turn moving obstacles' joints on or off where the step decided
        (:func:`~._moving_kernels.want_joints`), as ``World.step`` does after its step."""
        if not self._any_moving:
            return
        for i in np.flatnonzero(self._moving & active):
            moving = self.worlds[i].moving
            assert moving is not None
            if moving.counters[mk.K_JOINTS]:
                self.worlds[i].sync_joints()

    def sense(self, active: np.ndarray, ranges: np.ndarray, nearest: np.ndarray) -> None:
        """Noise-free ranges ``(N, rays)`` [m] and distance to the nearest segment ``(N,)``
        [m] of every active world, written into ``ranges`` and ``nearest``."""
        self._run(SENSE, active, np.zeros((0, 2)), ranges, nearest)

    def _run(
        self, phases: int, active: np.ndarray, cmd: np.ndarray, ranges: Any, nearest: Any
    ) -> None:
        """:func:`_run_worlds` over the worlds: one range a thread, this one included."""
        # The kernel's arguments, flat (a typed tuple: mypy infers tuple[object, ...] for a
        # display that mixes ints, arrays and lists, which no parameter of the kernel takes).
        physics, sensing = self._physics(), self._sensing()
        args: tuple[Any, ...] = (phases, active, cmd, *physics, *sensing, ranges, nearest)
        if self._pool is None:
            _run_worlds(0, self.num_worlds, *args)
            return
        pending = [self._pool.submit(_run_worlds, lo, hi, *args) for lo, hi in self._chunks[1:]]
        lo, hi = self._chunks[0]
        _run_worlds(lo, hi, *args)
        for future in pending:
            future.result()

    def close(self) -> None:
        """Stop the threads, if any (the batch steps on in the calling thread alone)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
            self._chunks = [(0, self.num_worlds)]

    def write_back(self, i: int) -> None:
        """Give world i the batch's state (pose, velocity, wheel speeds), e.g. to render it."""
        if not self.native:
            return
        world = self.worlds[i]
        x, y, heading = self.pose[i].tolist()
        world.pose = (x, y, heading)
        v, omega = self.velocity[i].tolist()
        world.velocity = (v, omega)
        left, right = self._wheels[i].tolist()
        world.set_drive_state(left, right, float(self._omega_set[i]))
