"""Compiled forms of NavigationEnv's observation and reward: one row for the single env
(:func:`observe_row`, which ``NavigationEnv._observe`` calls), arrays for the batched vector
env.

Each function does, row by row, exactly the floating-point operations of the single env's
plain code (``actions.wheel_speeds_mps``, :func:`hvff_gym.envs.observations.
sensor_observation`, :func:`hvff_gym.envs.rewards.reward_signals`, ``weighted_terms``,
``total_reward``), so the batched values are bitwise the single env's.
Python's ``min(a, b)`` returns ``a`` unless ``b < a``, and ``max(a, b)`` ``a`` unless
``b > a``: the comparisons below keep that order. Trigonometry runs in numba, which calls the
same C library functions as Python's ``math``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit

__all__ = [
    "TERM_CODES",
    "finish_step",
    "observe",
    "observe_row",
    "term_codes",
    "wheel_commands",
]


@njit(cache=True)
def observe_row(
    ranges: np.ndarray,
    x: float,
    y: float,
    heading: float,
    speed: float,
    turn_rate: float,
    goal_x: float,
    goal_y: float,
    distance: float,
    inv_diag: float,
    inv_range: float,
    v_max: float,
    omega_max: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """One observation (``NavigationEnv._observe``) into ``out`` (float32, rays + 5), from
    the ranges [m], the pose, the measured speed and turn rate, the goal, its distance [m]
    and the normalising scales; the plain form is
    :func:`hvff_gym.envs.observations.sensor_observation`."""
    n = ranges.shape[0]
    bearing = math.atan2(goal_y - y, goal_x - x) - heading
    for k in range(n):
        out[k] = ranges[k] * inv_range
    d = distance * inv_diag
    out[n] = 1.0 if d > 1.0 else d
    out[n + 1] = math.sin(bearing)
    out[n + 2] = math.cos(bearing)
    v = speed / v_max
    v = -1.0 if v < -1.0 else v
    out[n + 3] = 1.0 if v > 1.0 else v
    w = turn_rate / omega_max
    w = -1.0 if w < -1.0 else w
    out[n + 4] = 1.0 if w > 1.0 else w


@njit(cache=True)
def observe(
    ranges: np.ndarray,
    pose: np.ndarray,
    velocity: np.ndarray,
    goal: np.ndarray,
    distance: np.ndarray,
    inv_diag: np.ndarray,
    inv_range: float,
    v_max: float,
    omega_max: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`observe_row` of every row, written into ``out`` (float32, (N, rays + 5))."""
    for i in range(ranges.shape[0]):
        observe_row(
            ranges[i], pose[i, 0], pose[i, 1], pose[i, 2], velocity[i, 0], velocity[i, 1],
            goal[i, 0], goal[i, 1], distance[i], inv_diag[i], inv_range, v_max, omega_max[i],
            out[i],
        )  # fmt: skip


TERM_CODES = {"progress": 0, "collision": 1, "success": 2, "time": 3}
"""The reward terms :func:`finish_step` computes, by code."""


def term_codes(weights: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """``weights`` as the arrays :func:`finish_step` takes: term codes and weights, in order.

    Raises:
        ValueError: for a term without a batched signal (see :func:`reward_terms`).
    """
    unknown = [name for name in weights if name not in TERM_CODES]
    if unknown:
        raise ValueError(
            f"reward term(s) {unknown} have no batched signal; the batched terms are "
            f"{list(TERM_CODES)} (use vectorization_mode='sync')"
        )
    codes = np.array([TERM_CODES[name] for name in weights], dtype=np.int64)
    return codes, np.array(list(weights.values()), dtype=np.float64)


@njit(cache=True)
def wheel_commands(
    actions: np.ndarray, active: np.ndarray, v_max: float, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """``actions.wheel_speeds_mps`` of every active row into ``out`` (N, 2) [m/s].

    Returns:
        The first active row with a non-finite action (nothing written past it), or -1.
    """
    for i in range(actions.shape[0]):
        if not active[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        for k in range(2):
            a = float(actions[i, k])
            if not math.isfinite(a):
                return i
            a = -1.0 if a < -1.0 else a
            out[i, k] = (1.0 if a > 1.0 else a) * v_max
    return -1


@njit(cache=True)
def finish_step(
    active: np.ndarray,
    touched: np.ndarray,
    touched_moving: np.ndarray,
    progress_before: np.ndarray,
    progress_after: np.ndarray,
    distance: np.ndarray,
    nearest: np.ndarray,
    radius: np.ndarray,
    steps: np.ndarray,
    collisions: np.ndarray,
    min_clearance: np.ndarray,
    codes: np.ndarray,
    weights: np.ndarray,
    goal_radius_m: float,
    terminate_on_collision: bool,
    terminate_on_collision_moving: bool,
    max_steps: int,
    time_limit: bool,
    clearance: np.ndarray,
    reached: np.ndarray,
    terms: np.ndarray,
    reward: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Counters, clearance, reward terms and episode ends of every active row, in place.

    ``NavigationEnv._simulate``'s counters, ``_sense``'s minimum clearance, ``reward_signals``
    with ``weighted_terms`` and ``total_reward`` (terms by :data:`TERM_CODES`, summed from
    -0.0 left to right), ``_is_terminated`` and ``_is_truncated``; with ``time_limit``,
    Gymnasium's ``TimeLimit`` as well (the limit truncates a terminating step too).
    ``touched_moving`` (a contact with a moving obstacle) counts in the collision term and
    ends the episode with ``terminate_on_collision_moving``, not in ``collisions``.
    """
    for i in range(active.shape[0]):
        if not active[i]:
            continue
        steps[i] += 1
        if touched[i]:
            collisions[i] += 1
        c = nearest[i] - radius[i]
        clearance[i] = c
        if c < min_clearance[i]:
            min_clearance[i] = c
        r = distance[i] <= goal_radius_m
        reached[i] = r
        total = -0.0
        for k in range(codes.shape[0]):
            code = codes[k]
            w = weights[k]
            term = 0.0
            if code == 0:
                b = progress_before[i]
                a = progress_after[i]
                if math.isfinite(b) and math.isfinite(a):
                    term = w * (b - a)
            elif code == 1:
                if touched[i] or touched_moving[i]:
                    term = w * 1.0
            elif code == 2:
                if r:
                    term = w * 1.0
            else:
                term = w * 1.0
            terms[k, i] = term
            total = total + term
        reward[i] = total
        end = (
            r
            or (touched[i] and terminate_on_collision)
            or (touched_moving[i] and terminate_on_collision_moving)
        )
        terminated[i] = end
        limit = steps[i] >= max_steps
        truncated[i] = limit if time_limit else (limit and not end)


def checked_wheel_commands(
    actions: Any, active: np.ndarray, v_max_mps: float, num_envs: int
) -> np.ndarray:
    """``actions`` (``(num_envs, 2)`` real numbers) as wheel speeds [m/s] for the ``active``
    rows, clipped as ``actions.wheel_speeds_mps`` clips one.

    Raises:
        ValueError: for another shape or dtype, or a non-finite action (naming its row).
    """
    array = np.asarray(actions)
    if array.dtype.kind not in "iuf" or array.shape != (num_envs, 2):
        raise ValueError(
            f"actions must be {num_envs} rows of two real numbers (left, right), "
            f"shape ({num_envs}, 2); got shape {array.shape}, dtype {array.dtype}"
        )
    if array.dtype.kind != "f":
        array = array.astype(np.float64)
    cmd = np.empty((num_envs, 2))
    bad = wheel_commands(array, active, v_max_mps, cmd)
    if bad >= 0:
        raise ValueError(
            f"actions must be finite; row {bad} is not: {array[bad].tolist()}; check the "
            f"policy's output"
        )
    return cmd
