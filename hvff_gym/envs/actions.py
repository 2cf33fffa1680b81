"""The action: ``Box(-1, 1, (2,))``, left and right wheel speed as a fraction of v_max."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

_REAL_KINDS = "iuf"
"""numpy dtype kinds of a real-valued action: signed, unsigned, float (no bool, complex, str)."""


def parse_action(action: Any) -> tuple[float, float]:
    """``(left, right)`` from any array-like of two real numbers.

    Raises:
        ValueError: for anything else (complex, strings, bools, objects, dicts, sets,
            generators, a wrong number of elements).
    """
    if type(action) is np.ndarray and action.shape == (2,) and action.dtype.kind in _REAL_KINDS:
        # What a policy passes: one tolist() makes both Python numbers (exact, as float()).
        left, right = action.tolist()
        return float(left), float(right)
    try:
        array = np.asarray(action)
    except (TypeError, ValueError) as exc:  # e.g. ragged nested lists
        raise ValueError(
            f"action must be two real numbers (left, right), got {action!r} ({exc})"
        ) from None
    if array.dtype.kind not in _REAL_KINDS:
        raise ValueError(
            f"action must be two real numbers (left, right), got {action!r} "
            f"(a {type(action).__name__} of dtype {array.dtype})"
        )
    flat = array.reshape(-1)
    if flat.shape != (2,):
        raise ValueError(f"action must have 2 elements (left, right), got shape {np.shape(action)}")
    return float(flat[0]), float(flat[1])


def wheel_speeds_mps(action: Any, max_wheel_speed_mps: float) -> tuple[float, float]:
    """The commanded ``(left, right)`` wheel speeds [m/s] of ``action``.

    Finite values outside ``[-1, 1]`` are clipped (documented in the env).

    Raises:
        ValueError: for an action that is not two finite real numbers.
    """
    left, right = parse_action(action)
    if not (math.isfinite(left) and math.isfinite(right)):
        raise ValueError(f"action must be finite, got {action!r}; check the policy's output")
    # min(max(a, -1.0), 1.0), spelled as the comparisons min and max make (a unless -1.0 > a,
    # then unless 1.0 < it: -0.0 stays -0.0), without two builtin calls per wheel.
    left = -1.0 if left < -1.0 else (1.0 if left > 1.0 else left)
    right = -1.0 if right < -1.0 else (1.0 if right > 1.0 else right)
    return left * max_wheel_speed_mps, right * max_wheel_speed_mps
