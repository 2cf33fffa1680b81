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
:meth:`SensedSurvey.in_sight` asks whether a straight segment keeps that clearance from the
sensed cells (``hvff+``'s reach of a virtual goal).

Beyond the paper (whose Step II reads only the a-priori map).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hvff_gym.planning.visibility import Point2
from hvff_gym.policies.hvff.step3 import (
    SURVEY_MARGIN_M,
    TRAP_TOLERANCE_M,
    GridSurvey,
    walk_descent,
)

SENSED_MARGIN_M = 0.5 * SURVEY_MARGIN_M
"""Clearance beyond the robot radius around a sensed cell's centre [m]: half the a-priori
survey's. A hit cell holds the obstacle's surface somewhere inside it, so its centre lies up
to half a cell (0.05 m) off the surface, either way; at the full 0.2 m a sensed opening a
tenth of a metre under the survey's 0.9 m would close, and the test must be sure before it
fires (an opening VFF takes must not read as a trap)."""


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
        self.blocked = np.zeros(self.shape, dtype=bool)  # by sensed cells alone
        self._seen = np.zeros(self.shape, dtype=bool)
        self.sensed_cells = 0

    def reset(self) -> None:
        """A new episode: nothing sensed."""
        np.copyto(self.free, self.base_free)
        self.blocked.fill(False)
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
        self.blocked[rr[ok], cc[ok]] = True
        added = int(np.unique(r * cols + q).size)
        self.sensed_cells += added
        return added

    def in_sight(self, start: Point2, end: Point2) -> bool:
        """Whether the straight drive from ``start`` to ``end`` stays clear of what has been
        sensed: no survey cell the segment passes (sampled every half cell) lies within the
        robot radius plus the margin of a sensed cell's centre. Only sensed cells count
        (:attr:`blocked`), not the a-priori map's, which the plan was made on; the cell of
        ``start`` itself is not judged (the robot stands there)."""
        c = self.cell_m
        length = math.dist(start, end)
        n = max(1, math.ceil(2.0 * length / c))
        t = np.linspace(0.0, 1.0, n + 1)
        px = start[0] + t * (end[0] - start[0])
        py = start[1] + t * (end[1] - start[1])
        rows, cols = self.shape
        r = np.clip(np.floor(py / c).astype(np.int64), 0, rows - 1)
        q = np.clip(np.floor(px / c).astype(np.int64), 0, cols - 1)
        away = (r != r[0]) | (q != q[0])
        return not bool(self.blocked[r[away], q[away]].any())

    def descent_end(self, start: Point2, target: Point2) -> tuple[Point2, float] | None:
        """Where the steepest descent of the distance to ``target`` from ``start`` rests on
        the free grid, and its distance to ``target`` [m]; None if no free cell lies within
        5 cells of ``start`` (:func:`~hvff_gym.policies.hvff.step3.walk_descent`)."""
        return walk_descent(self.free, self.cell_m, start, target)

    def trapped(self, start: Point2, target: Point2) -> bool:
        """The survey's ``I_LS`` on the sensed map: the descent from ``start`` toward
        ``target`` rests farther than :data:`TRAP_TOLERANCE_M` from it."""
        end = self.descent_end(start, target)
        return end is not None and end[1] > TRAP_TOLERANCE_M
