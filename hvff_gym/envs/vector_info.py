"""Batched ``info`` dicts of the vector env: Gymnasium's arrays with ``_`` masks.

Gymnasium's vector envs batch the single envs' infos key by key (``VectorEnv._add_info``): an
array of ``num_envs`` rows per key and a boolean mask ``_key`` of the rows that have it,
nested dicts batched the same way. These helpers make such dicts from single-env infos and
restrict one to some rows (``final_info``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["batch_info", "final_entries", "mask_info", "navigation_info"]


def batch_info(
    infos: Sequence[dict[str, Any]], rows: Sequence[int], num_envs: int
) -> dict[str, Any]:
    """Single-env info dicts as one batched info: arrays of ``num_envs`` rows and ``_`` masks.

    ``infos[k]`` goes to row ``rows[k]``; the other rows are zero and unmasked. A value's
    dtype is its type's, as ``SyncVectorEnv`` makes it (``int``: int64, ``float``: float64,
    ``bool``: bool); a tuple (``pose``, ``goal``, ``moving_obstacles``' tuple of pairs) is a
    row of a float64 ``(num_envs, *shape)``.
    """
    out: dict[str, Any] = {}
    mask = np.zeros(num_envs, dtype=np.bool_)
    mask[list(rows)] = True
    if not infos:
        return out
    for key, value in infos[0].items():
        if isinstance(value, dict):
            out[key] = batch_info([info[key] for info in infos], rows, num_envs)
        else:
            if isinstance(value, tuple):
                array = np.zeros((num_envs, *np.shape(value)), dtype=np.float64)
            else:
                array = np.zeros(num_envs, dtype=type(value))
            for row, info in zip(rows, infos, strict=True):
                array[row] = info[key]
            out[key] = array
        out[f"_{key}"] = mask.copy()
    return out


def mask_info(info: dict[str, Any], keep: np.ndarray) -> None:
    """Keep only the rows of ``keep`` in a batched info: others zeroed, masks set to ``keep``."""
    for key in list(info):
        value = info[key]
        if key.startswith("_"):
            info[key] = keep.copy()
        elif isinstance(value, dict):
            mask_info(value, keep)
        else:
            value[~keep] = 0


def final_entries(
    obs: np.ndarray, info: dict[str, Any], done_rows: Sequence[int]
) -> dict[str, Any]:
    """``SAME_STEP`` autoreset's ``final_obs`` / ``final_info`` entries (with masks) for the
    sub-envs of ``done_rows``: their last observations (an object array, None elsewhere)
    and ``info`` (the step's batched info, modified: restricted to those rows)."""
    n = obs.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    keep[list(done_rows)] = True
    final_obs = np.full(n, None, dtype=object)
    for i in done_rows:
        final_obs[i] = obs[i].copy()
    mask_info(info, keep)
    return {
        "final_obs": final_obs,
        "_final_obs": keep.copy(),
        "final_info": info,
        "_final_info": keep.copy(),
    }


def navigation_info(
    pose: np.ndarray,
    goal: np.ndarray,
    steps: np.ndarray,
    time_table: np.ndarray,
    control_dt_s: float,
    tallies: dict[str, np.ndarray],
    outcome: dict[str, Any],
) -> dict[str, Any]:
    """The vector env's batched ``info`` after a step, every row present (all masks True):
    ``NavigationEnv._info``'s keys, each an array of ``num_envs`` rows.

    Args:
        pose: ``(N, 3)`` poses; goal: ``(N, 2)`` goals.
        steps: ``(N,)`` step counts; ``time_s`` is ``time_table[steps]`` (rounded times),
            computed per row past its end (DISABLED autoreset stepping past the limit).
        control_dt_s: The control step [s].
        tallies: ``distance_to_goal``, ``collisions``, ``path_length_m``,
            ``min_clearance_m`` as ``(N,)`` arrays.
        outcome: The step's ``reached``, ``touched``, ``clearance`` arrays and ``terms``
            (reward term name -> ``(N,)`` array).
    """
    n = steps.shape[0]
    if int(steps.max()) < len(time_table):
        time_s = time_table[steps]
    else:
        time_s = np.array([round(int(k) * control_dt_s, 9) for k in steps])
    values: dict[str, Any] = {
        "pose": pose.copy(),
        "goal": goal.copy(),
        "distance_to_goal": tallies["distance_to_goal"].copy(),
        "is_success": outcome["reached"].copy(),
        "collision": outcome["touched"].copy(),
        "collisions": tallies["collisions"].copy(),
        "path_length_m": tallies["path_length_m"].copy(),
        "clearance_m": outcome["clearance"].copy(),
        "min_clearance_m": tallies["min_clearance_m"].copy(),
        "time_s": time_s,
    }
    # Every row present: one block of True masks, a row of it per key.
    masks = iter(np.ones((len(values) + len(outcome["terms"]) + 2, n), dtype=np.bool_))
    info: dict[str, Any] = {}
    for key, value in values.items():
        info[key] = value
        info[f"_{key}"] = next(masks)
    rewards: dict[str, Any] = {}
    for name, term in outcome["terms"].items():
        rewards[name] = term.copy()
        rewards[f"_{name}"] = next(masks)
    info["rewards"] = rewards
    info["_rewards"] = next(masks)
    return info
