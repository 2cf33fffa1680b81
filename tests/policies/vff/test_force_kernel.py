"""The compiled parts of VFF's act equal, bitwise, the numpy expressions they replaced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hvff_gym.policies.vff._force_kernel import constant_weights, free_travel, window_offsets


def _numpy_window(values, row0, row1, col0, col1, cell_m, x, y):
    active = values[row0:row1, col0:col1]
    rows, cols = np.nonzero(active)
    off_x = (cols + (col0 + 0.5)) * cell_m - x
    off_y = (rows + (row0 + 0.5)) * cell_m - y
    return off_x, off_y, active[rows, cols]


def _numpy_free(heading, corridor, off_x, off_y):
    c, s = math.cos(heading), math.sin(heading)
    along = c * off_x + s * off_y
    lateral = c * off_y - s * off_x
    room = corridor * corridor - lateral * lateral
    in_way = (along > 0.0) & (room > 0.0)
    if not in_way.any():
        return math.inf
    reach = along[in_way] - np.sqrt(room[in_way])
    return max(float(reach.min()), 0.0)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("seed", range(20))
def test_kernels_are_numpy_bitwise(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(5, 60, size=2)
    values = np.where(rng.random((rows, cols)) < 0.3, rng.integers(1, 16, (rows, cols)), 0)
    values = values.astype(np.int32)
    cell_m = float(rng.choice([0.1, 0.05, 0.2, 0.137]))
    x, y = rng.uniform(0.0, cols * cell_m), rng.uniform(0.0, rows * cell_m)
    row0, col0 = int(rng.integers(0, rows)), int(rng.integers(0, cols))
    row1, col1 = int(rng.integers(row0, rows + 1)), int(rng.integers(col0, cols + 1))

    want = _numpy_window(values, row0, row1, col0, col1, cell_m, x, y)
    got = window_offsets(values, row0, row1, col0, col1, cell_m, x, y)
    assert all(_same(w, g) for w, g in zip(want, got, strict=True))

    off_x, off_y, certainty = got
    off_x[: len(off_x) // 4] = 0.0  # cells under the robot: the clamp
    off_y[: len(off_y) // 4] = 0.0
    min_d, gain = 0.05, float(rng.uniform(1e-4, 1e-2))
    d = np.maximum(np.sqrt(off_x * off_x + off_y * off_y), min_d)
    assert _same(
        certainty * (gain / (d * d * d)), constant_weights(off_x, off_y, certainty, min_d, gain)
    )

    for heading in rng.uniform(-math.pi, math.pi, size=8):
        corridor = float(rng.uniform(0.05, 1.0))
        want_free = _numpy_free(heading, corridor, off_x, off_y)
        got_free = free_travel(math.cos(heading), math.sin(heading), corridor, off_x, off_y)
        assert np.float64(want_free).tobytes() == np.float64(got_free).tobytes()


def test_free_travel_empty_and_behind() -> None:
    none = np.zeros(0)
    assert free_travel(1.0, 0.0, 0.2, none, none) == math.inf
    assert free_travel(1.0, 0.0, 0.2, np.array([-1.0]), np.array([0.0])) == math.inf
    assert free_travel(1.0, 0.0, 0.2, np.array([0.1]), np.array([0.0])) == 0.0
