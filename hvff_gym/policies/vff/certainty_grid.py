"""The certainty (histogram) grid of the VFF: obstacle evidence accumulated from range readings.

Section 3.1.1 of the paper, after Moravec and Elfes (1985) and Borenstein and Koren: the
field is divided into square cells, each holding a certainty value (CV) that "increases
with closeness to obstacles and decreases as the robot moves further away". The update
rule is Borenstein and Koren's histogramic in-motion mapping (1991): for every reading,
the one cell at the hit point gains ``increment`` (capped at ``max_value``) and the cells
the beam crossed lose ``decrement`` (floored at 0), so evidence builds up where the beams
keep ending and fades where they pass through.

Beam traversal is exact: each beam walks every cell it passes through (Amanatides and Woo's
voxel traversal, compiled with numba in :mod:`~hvff_gym.policies.vff._grid_kernel`), about
10 us for 24 beams of 4 m in 0.1 m cells. An earlier numpy version sampled the beams at
half-cell spacing; it took about 100 us and missed the cells a beam clips at a corner (12 %
of crossed cells).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from hvff_gym._config import check_finite
from hvff_gym.policies.vff import _grid_kernel


class GridSettings(Protocol):
    """The certainty grid's fields of a policy's parameters (``VFFParams``,
    ``VFHPlusParams``), as :meth:`CertaintyGrid.for_params` reads them."""

    @property
    def cell_m(self) -> float:
        """Cell side [m]."""
        ...

    @property
    def certainty_increment(self) -> int:
        """Gain of a hit cell per reading."""
        ...

    @property
    def certainty_decrement(self) -> int:
        """Loss of a crossed cell per reading."""
        ...

    @property
    def certainty_max(self) -> int:
        """Cap of a cell's certainty."""
        ...


class CertaintyGrid:
    """Certainty values over the rectangle ``[0, W] x [0, H]``, one ``int32`` per cell.

    ``values[row, col]`` is the cell ``[col*c, (col+1)*c] x [row*c, (row+1)*c]`` (``c`` the
    cell side): rows are the y index, row 0 at ``y = 0``; columns the x index. This is the
    layout :meth:`hvff_gym.render.Canvas.grid` draws.

    Per :meth:`update`, a cell changes at most once per step: a cell crossed by several
    beams loses ``decrement`` once, a cell hit by several beams gains ``increment`` once,
    and a cell both hit and crossed in the same step counts as hit (a beam grazing an
    obstacle's surface must not erase what another beam has just seen there).

    Args:
        size_m: Field size ``(W, H)`` [m].
        cell_m: Cell side [m].
        increment: Gain of the hit cell per reading.
        decrement: Loss of each crossed cell per reading.
        max_value: Cap of a cell's certainty.
        max_beam_m: Longest beam [m] (the sensor's max range); longer beams are traversed
            only this far (their hit cell still counts).

    Raises:
        ValueError: if a length is not positive and finite, or the counts are not
            non-negative ints with ``max_value >= 1``.
    """

    def __init__(
        self,
        size_m: tuple[float, float],
        cell_m: float = 0.1,
        increment: int = 3,
        decrement: int = 1,
        max_value: int = 15,
        max_beam_m: float = 4.0,
    ) -> None:
        width, height = (float(v) for v in size_m)
        check_finite(
            "CertaintyGrid: ",
            (
                ("size_m[0]", width),
                ("size_m[1]", height),
                ("cell_m", cell_m),
                ("max_beam_m", max_beam_m),
            ),
        )
        for name, count in (
            ("increment", increment),
            ("decrement", decrement),
            ("max_value", max_value),
        ):
            if not isinstance(count, (int, np.integer)) or count < 0:
                raise ValueError(f"CertaintyGrid: {name} must be an int >= 0, got {count!r}")
        if max_value < 1:
            raise ValueError(f"CertaintyGrid: max_value must be >= 1, got {max_value!r}")
        self.size_m = (width, height)
        self.cell_m = float(cell_m)
        self.increment = int(increment)
        self.decrement = int(decrement)
        self.max_value = int(max_value)
        self.max_beam_m = float(max_beam_m)
        # A field of 16 m in 0.1 m cells has 160 of them, not 161 from rounding 159.99...
        self.cols = max(1, math.ceil(width / self.cell_m - 1e-9))
        self.rows = max(1, math.ceil(height / self.cell_m - 1e-9))
        self._inv_cell = 1.0 / self.cell_m
        self.values: np.ndarray = np.zeros((self.rows, self.cols), dtype=np.int32)
        """``(rows, cols)`` certainty values (updated in place by :meth:`update`)."""
        # Per-scan stamps instead of per-scan clearing: a cell whose stamp equals the scan
        # number was hit (or crossed) in this scan.
        self._hit_stamp = np.zeros((self.rows, self.cols), dtype=np.int64)
        self._cross_stamp = np.zeros((self.rows, self.cols), dtype=np.int64)
        self._scan = 0

    @classmethod
    def for_params(
        cls, size_m: tuple[float, float], params: GridSettings, max_beam_m: float
    ) -> CertaintyGrid:
        """The grid a policy's parameters describe, over a field of ``size_m``.

        Args:
            size_m: Field size ``(W, H)`` [m] (the known map's).
            params: ``cell_m``, ``certainty_increment``, ``certainty_decrement`` and
                ``certainty_max`` are read.
            max_beam_m: Longest beam [m] (the sensor's max range).

        Returns:
            An empty grid.
        """
        return cls(
            size_m,
            params.cell_m,
            params.certainty_increment,
            params.certainty_decrement,
            params.certainty_max,
            max_beam_m=max_beam_m,
        )

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return self.rows, self.cols

    def reset(self) -> None:
        """Forget everything: all certainty values back to 0."""
        self.values.fill(0)

    def cell_index(self, x: float, y: float) -> tuple[int, int]:
        """The ``(row, col)`` of the cell holding world point ``(x, y)``, clipped to the grid."""
        col = min(max(math.floor(x * self._inv_cell), 0), self.cols - 1)
        row = min(max(math.floor(y * self._inv_cell), 0), self.rows - 1)
        return row, col

    def cell_center(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates ``(x, y)`` [m] of the centre of cell ``(row, col)``."""
        return (col + 0.5) * self.cell_m, (row + 0.5) * self.cell_m

    def window(self, x: float, y: float, size_cells: int) -> tuple[int, int, int, int]:
        """The ``size_cells`` x ``size_cells`` block centred on the cell holding ``(x, y)``.

        Args:
            x: World x [m].
            y: World y [m].
            size_cells: Side of the window in cells (odd, so the robot's cell is central).

        Returns:
            Half-open bounds ``(row0, row1, col0, col1)``, clipped to the grid, so that
            ``values[row0:row1, col0:col1]`` is the window.
        """
        row, col = self.cell_index(x, y)
        half = size_cells // 2
        return (
            max(row - half, 0),
            min(row + half + 1, self.rows),
            max(col - half, 0),
            min(col + half + 1, self.cols),
        )

    def update(
        self, origin_xy: tuple[float, float] | np.ndarray, ends_xy: np.ndarray, hit: np.ndarray
    ) -> None:
        """Apply one scan: hit cells gain, crossed cells lose (section 3.1.1).

        Args:
            origin_xy: Where every beam starts, the sensor's position ``(x, y)`` [m],
                inside the field.
            ends_xy: Where each beam ends ``(N, 2)`` [m]: the hit point, or the point at
                max range for a beam that hit nothing.
            hit: ``(N,)`` bool, whether beam k hit something. A beam that did not (a
                reading at max range) marks no hit, but its cells, its end cell included,
                still lose. A hit point outside the field (range noise) counts in the
                border cell nearest to it.

        Raises:
            ValueError: if the origin is outside the field or the shapes disagree.
        """
        ox, oy = float(origin_xy[0]), float(origin_xy[1])
        width, height = self.size_m
        if not (0.0 <= ox <= width and 0.0 <= oy <= height):
            raise ValueError(
                f"CertaintyGrid.update: origin ({ox:g}, {oy:g}) is outside the "
                f"field [0, {width:g}] x [0, {height:g}]; pass the robot's position"
            )
        ends = np.asarray(ends_xy, dtype=np.float64).reshape(-1, 2)
        hit = np.asarray(hit, dtype=bool).reshape(-1)
        if ends.shape[0] != hit.shape[0]:
            raise ValueError(
                f"CertaintyGrid.update: {ends.shape[0]} beam ends but "
                f"{hit.shape[0]} hit flags; pass one flag per beam"
            )
        if ends.shape[0] == 0:
            return
        self._scan += 1
        _grid_kernel.update_grid(
            self.values,
            self._hit_stamp,
            self._cross_stamp,
            self._scan,
            ox,
            oy,
            np.ascontiguousarray(ends),
            hit,
            self.max_beam_m,
            self.cell_m,
            self.increment,
            self.decrement,
            self.max_value,
        )
