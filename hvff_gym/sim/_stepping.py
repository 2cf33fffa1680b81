"""The compiled control step of one world: substeps through chipmunk's C calls, the robot's
state read back, the range scan and the nearest edge (numba, ``cache=True``).

One copy of each piece, used by both callers: :meth:`World.step <hvff_gym.sim.world.World.
step>` (one world, :func:`advance_world`: a single compiled call per control step) and
:class:`~hvff_gym.sim.batch.WorldBatch` (N worlds in one compiled loop), and
:class:`~hvff_gym.sim.shared_space.SharedSpace` (N robots in one Space). Each piece does,
operation for operation, what ``World``'s Python code does (``World._step_python``,
``World._update_state``, ``RayCaster.cast`` and ``RayCaster.min_distance``), so the results
are bitwise the same (``tests/sim/test_world.py``, ``tests/sim/test_batch.py``). No
``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hvff_gym.sim import _kernels
from hvff_gym.sim._native import (
    GET_ANGLE,
    GET_ANGULAR_VELOCITY,
    GET_POSITION,
    GET_VELOCITY,
    SET_ANGULAR_VELOCITY,
    SET_VELOCITY,
    SPACE_STEP,
    call_get_double,
    call_get_vect,
    call_ptr_double,
    call_ptr_vect,
)

# The layout of a world's float64 state vector (:func:`advance_world`'s ``state``).
CMD_L, CMD_R, WHEEL_L, WHEEL_R, OMEGA_SET = 0, 1, 2, 3, 4
"""Commanded and current wheel speeds [m/s], the control body's turn rate [rad/s]."""
DT, DV_MAX, BASE, SUBSTEPS = 5, 6, 7, 8
"""Substep length [s], wheel speed change per substep [m/s], wheel base [m], substeps."""
MAX_RANGE, CELL, NX, NY = 9, 10, 11, 12
"""The sensor's range [m] and its caster's bucket grid (cell [m], columns, rows)."""
STATE_SIZE = 13

# The layout of a world's uint64 handle vector: chipmunk pointers (renewed by each reset).
SPACE, BODY, CONTROL = 0, 1, 2
HANDLES_SIZE = 3


# fmt: off
@njit(cache=True)
def drive_control(
    table: np.ndarray, body: int, control: int, cmd_l: float, cmd_r: float, left: float,
    right: float, omega_set: float, dv_max: float, base: float,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """One substep's drive, before ``cpSpaceStep``: the wheels ramped toward the command by at
    most ``dv_max``, the control body given their velocity along the robot's heading and
    (where it changed) their turn rate; the new ``(left, right, omega_set)``."""
    d = cmd_l - left
    left += dv_max if d > dv_max else (-dv_max if d < -dv_max else d)
    d = cmd_r - right
    right += dv_max if d > dv_max else (-dv_max if d < -dv_max else d)
    v = 0.5 * (left + right)
    angle = call_get_double(table[GET_ANGLE], body)
    call_ptr_vect(table[SET_VELOCITY], control, v * math.cos(angle), v * math.sin(angle))
    omega = (right - left) / base
    if omega != omega_set:
        call_ptr_double(table[SET_ANGULAR_VELOCITY], control, omega)
        omega_set = omega
    return left, right, omega_set
# fmt: on


@njit(cache=True)
def drive_substeps(
    table: np.ndarray,
    space: int,
    body: int,
    control: int,
    cmd_l: float,
    cmd_r: float,
    left: float,
    right: float,
    omega_set: float,
    substeps: int,
    dt: float,
    dv_max: float,
    base: float,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """``World._step_python``'s substep loop: :func:`drive_control`, ``cpSpaceStep``, for
    each substep; the new ``(left, right, omega_set)``."""
    for _ in range(substeps):
        left, right, omega_set = drive_control(
            table, body, control, cmd_l, cmd_r, left, right, omega_set, dv_max, base
        )
        call_ptr_double(table[SPACE_STEP], space, dt)
    return left, right, omega_set


@njit(cache=True)
def read_state(
    table: np.ndarray, body: int
) -> tuple[float, float, float, float, float]:  # pragma: no cover - compiled
    """``World._update_state``: ``(x, y, heading, forward speed, turn rate)`` of ``body``,
    the heading wrapped to (-pi, pi]."""
    x, y = call_get_vect(table[GET_POSITION], body)
    a = call_get_double(table[GET_ANGLE], body)
    c = math.cos(a)
    s = math.sin(a)
    vx, vy = call_get_vect(table[GET_VELOCITY], body)
    return (
        x,
        y,
        math.atan2(s, c),
        vx * c + vy * s,
        call_get_double(table[GET_ANGULAR_VELOCITY], body),
    )


@njit(cache=True)
def sense_at(
    x: float,
    y: float,
    heading: float,
    ray_angles: np.ndarray,
    max_range_m: float,
    cell: float,
    nx: int,
    ny: int,
    offsets: np.ndarray,
    cell_p: np.ndarray,
    cell_e: np.ndarray,
    all_p: np.ndarray,
    all_e: np.ndarray,
    ranges: np.ndarray,
) -> float:  # pragma: no cover - compiled
    """``RayCaster.cast`` into ``ranges``, and ``RayCaster.min_distance`` returned, at
    ``(x, y, heading)``; the arrays are the caster's."""
    ci = min(max(int(x / cell), 0), nx - 1)
    cj = min(max(int(y / cell), 0), ny - 1)
    c = ci * ny + cj
    a = offsets[c]
    b = offsets[c + 1]
    p = cell_p[a:b]
    e = cell_e[a:b]
    _kernels.cast_rays(x, y, heading, ray_angles, p, e, max_range_m, ranges)
    d = _kernels.min_distance(x, y, p, e)
    if not d <= max_range_m:  # RayCaster.min_distance's test, NaN included
        d = _kernels.min_distance(x, y, all_p, all_e)
    return d


@njit(cache=True)
def advance_world(
    table: np.ndarray,
    handles: np.ndarray,
    state: np.ndarray,
    contact: np.ndarray,
    ray_angles: np.ndarray,
    offsets: np.ndarray,
    cell_p: np.ndarray,
    cell_e: np.ndarray,
    all_p: np.ndarray,
    all_e: np.ndarray,
    ranges: np.ndarray,
) -> tuple[tuple[float, float, float], tuple[float, float], float, bool]:  # pragma: no cover
    """One control step of one world, then its scan: ``(pose, velocity, nearest, contact)``.

    ``state`` (see the layout above) holds the command and is updated in place (wheels,
    control turn rate); ``ranges`` receives the noise-free scan, ``nearest`` is the distance
    from the centre to the nearest edge [m]; ``contact[0]`` is the world's contact flag
    (cleared here, set by its compiled pre-solve callback during ``cpSpaceStep``). Flat
    arrays only: numba's dispatcher unboxes an array in a fraction of a microsecond, a
    typed list in several.
    """
    contact[0] = 0
    left, right, omega_set = drive_substeps(
        table, handles[SPACE], handles[BODY], handles[CONTROL], state[CMD_L], state[CMD_R],
        state[WHEEL_L], state[WHEEL_R], state[OMEGA_SET], int(state[SUBSTEPS]), state[DT],
        state[DV_MAX], state[BASE],
    )  # fmt: skip
    state[WHEEL_L] = left
    state[WHEEL_R] = right
    state[OMEGA_SET] = omega_set
    x, y, heading, v, omega = read_state(table, handles[BODY])
    nearest = sense_at(
        x, y, heading, ray_angles, state[MAX_RANGE], state[CELL], int(state[NX]),
        int(state[NY]), offsets, cell_p, cell_e, all_p, all_e, ranges,
    )  # fmt: skip
    return (x, y, heading), (v, omega), nearest, contact[0] != 0
