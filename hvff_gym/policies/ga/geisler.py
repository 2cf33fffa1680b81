"""Geisler and Manikas (2002): a value-encoded genetic algorithm on a grid, row by row.

Encoding. One gene per grid row from the start's row to the goal's row (rows increasing
toward the goal; decreasing if the goal is below the start); the gene is the column at
which the path passes that row. The first and last genes are fixed to the start's and the
goal's columns. The path decoded from genes ``g`` over rows ``r_0 .. r_n`` is: in row
``r_i`` move along the row from column ``g_i`` to ``g_{i+1}``, then step to row ``r_{i+1}``.
Rows only advance, so **every decoded path is monotone in y**: where every path from the
start to the goal must at some point move away from the goal's row, no chromosome is
feasible (:func:`monotone_path_exists` decides this on the grid; Table 2's 0 % for
Geisler's GA on SPSet02 and SPSet05-08 is this limitation).

Fitness (minimised), in cells: ``blocked_penalty * (blocked cells on the path) + length``,
length being the horizontal cells moved plus one per row step. A path is feasible iff it
visits no blocked cell. Operators: tournament selection, one-point crossover, and per-gene
mutation (a small shift of the column, or a random free column of that row), with elitism,
in the shared loop of :mod:`~hvff_gym.policies.ga.evolve`.
The initial population mixes random free columns per row with noisy straight lines from the
start column to the goal column. Fitness is evaluated for the whole population at once with
per-row prefix sums of blocked cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvff_gym.policies.ga.evolve import GAResult, evolve_path
from hvff_gym.policies.ga.grid import Cell, PlanningGrid
from hvff_gym.policies.ga.values import Section, ValueParams, breed_section, decode

__all__ = ["GeislerParams", "decode", "monotone_path_exists", "plan_geisler"]


@dataclass(frozen=True)
class GeislerParams(ValueParams):
    """Parameters of :func:`plan_geisler`: :class:`~hvff_gym.policies.ga.values.ValueParams`'
    fields (those of every GA, :class:`~hvff_gym.policies.ga.evolve.GAParams`, and the value
    encoding's operators) at their defaults, which are Geisler and Manikas's. A class of its
    own so that ``ga-geisler`` takes these and not Hermanu's."""


def monotone_path_exists(grid: PlanningGrid, start: Cell, goal: Cell) -> bool:
    """Whether ANY Geisler chromosome from ``start`` to ``goal`` is feasible.

    Sweeps rows from the start's toward the goal's: a column is reachable in the next row
    iff it is free there and joined, by a free run of the current row, to a reachable
    column. Exact for the encoding (it enumerates what the decoded paths can do).
    """
    free = grid.free
    step = 1 if goal[0] >= start[0] else -1
    if not (free[start] and free[goal]):
        return False
    reach = np.zeros(free.shape[1], dtype=bool)
    reach[start[1]] = True
    for r in range(start[0], goal[0] + step, step):
        if r != start[0]:
            reach &= free[r]
        # spread along free runs of row r
        run = np.zeros_like(reach)
        cols = free.shape[1]
        c = 0
        while c < cols:
            if not free[r, c]:
                c += 1
                continue
            e = c
            while e < cols and free[r, e]:
                e += 1
            if reach[c:e].any():
                run[c:e] = True
            c = e
        reach = run
        if not reach.any():
            return False
    return bool(reach[goal[1]])


def _initial(
    rng: np.random.Generator, n_pop: int, section: Section, line_fraction: float
) -> np.ndarray:
    """Geisler's initial population, chromosome by chromosome (its own draw order, unlike
    :meth:`~hvff_gym.policies.ga.values.Section.initial`'s): ``round(line_fraction *
    n_pop)`` noisy straight lines from the start's column to the goal's, then a random free
    column per row."""
    n, cols = section.size, section.grid.shape[1]
    genes = np.empty((n_pop, n), dtype=np.int64)
    n_line = round(line_fraction * n_pop)
    for k in range(n_pop):
        if k < n_line:
            base = np.linspace(section.first, section.last, n)
            walk = np.cumsum(rng.integers(-2, 3, size=n))
            genes[k] = np.clip(np.rint(base + walk), 0, cols - 1)
        else:
            for i, options in enumerate(section.free_options):
                genes[k, i] = rng.choice(options) if options.size else rng.integers(cols)
    genes[:, 0], genes[:, -1] = section.first, section.last
    return genes


class _GeislerEncoding:
    """Geisler and Manikas's encoding as an :class:`~hvff_gym.policies.ga.evolve.Encoding`:
    a population is a ``(P, n)`` array of columns, one gene per row of ``section.lines``."""

    def __init__(self, section: Section, p: GeislerParams) -> None:
        self.section, self.p = section, p

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """Noisy straight lines and random free columns (:func:`_initial`)."""
        return _initial(rng, self.p.population_size, self.section, self.p.line_fraction)

    def evaluate(self, genes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fitness and blocked cells of every chromosome (:meth:`Section.costs`)."""
        return self.section.costs(genes, self.p.blocked_penalty)

    def breed(
        self, rng: np.random.Generator, genes: np.ndarray, first: np.ndarray, second: np.ndarray
    ) -> np.ndarray:
        """One-point crossover and per-gene mutation (shift or random free column,
        :func:`~hvff_gym.policies.ga.values.breed_section`); none with two genes or
        fewer (both fixed)."""
        if self.section.size <= 2:
            return genes[first]
        return breed_section(rng, genes[first], genes[second], self.section, self.p)

    def survivors(self, genes: np.ndarray, elite: np.ndarray, kids: np.ndarray) -> np.ndarray:
        """The elite's rows, then the children's."""
        return np.concatenate([genes[elite].copy(), kids])

    def decode_path(self, genes: np.ndarray, index: int) -> list[Cell]:
        """The corner cells of chromosome ``index``'s path (:meth:`Section.decode`)."""
        return self.section.decode(genes[index], transpose=False)


def plan_geisler(
    grid: PlanningGrid,
    start: Cell,
    goal: Cell,
    rng: np.random.Generator,
    params: GeislerParams | None = None,
) -> GAResult:
    """Run Geisler and Manikas's GA from cell ``start`` to cell ``goal``.

    Args:
        grid: The known map's occupancy grid.
        start: Start cell ``(row, col)``.
        goal: Goal cell.
        rng: The run's random generator (the run is deterministic given its state).
        params: GA parameters (:class:`GeislerParams` defaults if None).
    """
    p = params or GeislerParams()
    step = 1 if goal[0] >= start[0] else -1
    rows = np.arange(start[0], goal[0] + step, step, dtype=np.int64)
    section = Section(grid, rows, start[1], goal[1])
    return evolve_path(_GeislerEncoding(section, p), rng, p, pairing="halves")[0]
