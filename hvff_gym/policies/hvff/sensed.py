"""Step II's survey on what the robot has sensed, kept up to date step by step (``hvff+``).

:class:`SensedSurvey` is :class:`~hvff_gym.policies.hvff.step3.GridSurvey`'s free grid of
the a-priori map with the certainty-grid cells sensed so far (Section 3.1.1, certainty at or
above a threshold) taken out, grown by the robot radius plus :data:`SENSED_MARGIN_M`. Its
:meth:`SensedSurvey.trapped` is the survey's ``I_LS`` for one start: the steepest descent of
the goal distance from the robot's cell, walked cell by cell (the same rule as
:func:`~hvff_gym.planning.minima.descent_field`, without computing the whole field), rests
away from the target. Unknown space counts as free, so the test is optimistic: when it fires,
the obstacles already sensed trap VFF, whatever is still unseen. It costs about a
millisecond, so ``hvff+`` can ask it whenever the sensed map changes, not only after a stall.

Beyond the paper (whose Step II reads only the a-priori map).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hvff_gym.planning.grid import point_to_cell
from hvff_gym.planning.visibility import Point2
from hvff_gym.policies.hvff.step3 import SURVEY_MARGIN_M, TRAP_TOLERANCE_M, GridSurvey

SENSED_MARGIN_M = 0.5 * SURVEY_MARGIN_M
"""Clearance beyond the robot radius around a sensed cell's centre [m]: half the a-priori
survey's. A hit cell holds the obstacle's surface somewhere inside it, so its centre lies up
to half a cell (0.05 m) off the surface, either way; at the full 0.2 m a sensed opening a
tenth of a metre under the survey's 0.9 m would close, and the test must be sure before it
fires (an opening VFF takes must not read as a trap)."""

_NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


class SensedSurvey:
    """The a-priori survey grid minus the sensed cells, each grown by a clearance.

    Step II of the paper (Section 5, the areas prone to VFF's local minima, as
    :class:`~hvff_gym.policies.hvff.step3.GridSurvey` finds them) on the known map plus
    VFF's certainty grid (Section 3.1.1; Borenstein and Koren 1991's histogramic in-motion
    mapping), beyond the paper.

    Cells once sensed stay out for the episode (the workspaces are static; a cell that a
    later beam crosses and lowers below the threshold was still an obstacle).

    Args:
        survey: The a-priori map's :class:`GridSurvey` (its free grid and cell).
        robot_radius_m: Robot radius [m].
        margin_m: Clearance beyond the radius around each sensed cell's centre [m]
            (:data:`SENSED_MARGIN_M`).
    """

    def __init__(
        self, survey: GridSurvey, robot_radius_m: float, margin_m: float = SENSED_MARGIN_M
    ) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise ValueError(
                f"SensedSurvey(margin_m=...) must be a finite number >= 0, got {margin_m!r}"
            )
        self.cell_m = survey.cell_m
        self.base_free = survey.free
        self.shape = (int(self.base_free.shape[0]), int(self.base_free.shape[1]))
        # A survey cell is blocked when its centre lies within radius + margin of a sensed
        # cell's centre.
        reach = (robot_radius_m + margin_m) / self.cell_m
        k = math.ceil(reach)
        dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
        inside = dr * dr + dc * dc <= reach * reach
        self._disk = (dr[inside].astype(np.int64), dc[inside].astype(np.int64))
        self.free = self.base_free.copy()
        self._seen = np.zeros(self.shape, dtype=bool)
        self.sensed_cells = 0

    def reset(self) -> None:
        """A new episode: nothing sensed."""
        np.copyto(self.free, self.base_free)
        self._seen.fill(False)
        self.sensed_cells = 0

    def add(self, occupied_xy: npt.NDArray[np.float64]) -> int:
        """Take the sensed points ``(K, 2)`` [m] (occupied cell centres) out of the free
        grid, each grown by the clearance; returns how many survey cells are new."""
        if occupied_xy.shape[0] == 0:
            return 0
        c = self.cell_m
        rows, cols = self.shape
        r = np.clip(np.floor(occupied_xy[:, 1] / c).astype(np.int64), 0, rows - 1)
        q = np.clip(np.floor(occupied_xy[:, 0] / c).astype(np.int64), 0, cols - 1)
        new = ~self._seen[r, q]
        if not new.any():
            return 0
        r, q = r[new], q[new]
        # Duplicates (two points in one survey cell) are harmless below.
        self._seen[r, q] = True
        rr = (r[:, None] + self._disk[0][None, :]).ravel()
        cc = (q[:, None] + self._disk[1][None, :]).ravel()
        ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        self.free[rr[ok], cc[ok]] = False
        added = int(np.unique(r * cols + q).size)
        self.sensed_cells += added
        return added

    def descent_end(self, start: Point2, target: Point2) -> tuple[Point2, float] | None:
        """Where the steepest descent of the distance to ``target`` from ``start`` rests on
        the free grid, and its distance to ``target`` [m]; None if no free cell lies within
        5 cells of ``start`` (as :meth:`~hvff_gym.planning.minima.DescentField.end_of`)."""
        free = self.free.tobytes()  # flat, row-major: indexing bytes beats numpy scalars
        rows, cols = self.shape
        c = self.cell_m
        r0, c0 = point_to_cell(start, c, self.shape)
        best: tuple[float, int, int] | None = None
        for r in range(max(r0 - 5, 0), min(r0 + 6, rows)):
            for q in range(max(c0 - 5, 0), min(c0 + 6, cols)):
                if free[r * cols + q]:
                    d = math.hypot(r - r0, q - c0)
                    if best is None or d < best[0]:
                        best = (d, r, q)
        if best is None:
            return None
        _, r, q = best
        tx, ty = target
        here = math.hypot((q + 0.5) * c - tx, (r + 0.5) * c - ty)
        for _ in range(rows * cols):
            step: tuple[float, int, int] | None = None
            for dr, dc in _NEIGHBOURS:
                nr, nq = r + dr, q + dc
                if 0 <= nr < rows and 0 <= nq < cols and free[nr * cols + nq]:
                    d = math.hypot((nq + 0.5) * c - tx, (nr + 0.5) * c - ty)
                    if d < (here if step is None else step[0]) - 1e-9:
                        step = (d, nr, nq)
            if step is None:
                break
            here, r, q = step
        return ((q + 0.5) * c, (r + 0.5) * c), here

    def trapped(self, start: Point2, target: Point2) -> bool:
        """The survey's ``I_LS`` on the sensed map: the descent from ``start`` toward
        ``target`` rests farther than :data:`TRAP_TOLERANCE_M` from it."""
        end = self.descent_end(start, target)
        return end is not None and end[1] > TRAP_TOLERANCE_M
