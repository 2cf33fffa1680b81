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

from hvff_gym.policies.ga.evolve import GAResult, check_ga_sizes, evolve
from hvff_gym.policies.ga.grid import Cell, PlanningGrid


@dataclass(frozen=True)
class GeislerParams:
    """Parameters of :func:`plan_geisler`.

    Attributes:
        population_size: Chromosomes per generation.
        generations: Largest number of generations.
        stall_generations: Stop once the best chromosome is feasible and has not improved
            for this many generations.
        tournament_size: Chromosomes drawn per tournament selection.
        crossover_rate: Probability that two parents are recombined (one-point).
        mutation_rate: Per-gene probability of a mutation.
        shift_fraction: Share of mutations that shift the column by at most
            ``max_shift_cells`` (the rest draw a random free column of the row).
        max_shift_cells: Largest column shift of a shift mutation [cells].
        line_fraction: Share of the initial population drawn as noisy straight lines
            between the start and goal columns (the rest: random free column per row).
        elite: Best chromosomes copied unchanged into the next generation.
        blocked_penalty: Fitness cost of one blocked cell on the path [cells of length].
    """

    population_size: int = 60
    generations: int = 150
    stall_generations: int = 30
    tournament_size: int = 3
    crossover_rate: float = 0.9
    mutation_rate: float = 0.04
    shift_fraction: float = 0.7
    max_shift_cells: int = 4
    line_fraction: float = 0.5
    elite: int = 2
    blocked_penalty: float = 100.0

    def __post_init__(self) -> None:
        check_ga_sizes(
            self,
            self.population_size,
            self.generations,
            self.stall_generations,
            self.tournament_size,
            self.elite,
        )
        for name in ("crossover_rate", "mutation_rate", "shift_fraction", "line_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(
                    f"GeislerParams: {name} must be in [0, 1], got {getattr(self, name)!r}"
                )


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


def _costs(
    genes: np.ndarray, rows: np.ndarray, grid: PlanningGrid, penalty: float
) -> tuple[np.ndarray, np.ndarray]:
    """Fitness and blocked-cell count of every chromosome ``(P, n)``."""
    cum = grid.blocked_cumsum
    lo = np.minimum(genes[:, :-1], genes[:, 1:])
    hi = np.maximum(genes[:, :-1], genes[:, 1:])
    r = rows[:-1][None, :]
    blocked = (cum[r, hi + 1] - cum[r, lo]).sum(axis=1)
    blocked = blocked + (~grid.free[rows[-1], genes[:, -1]]).astype(np.int64)
    length = np.abs(np.diff(genes, axis=1)).sum(axis=1) + (genes.shape[1] - 1)
    return penalty * blocked + length, blocked


def _initial(
    rng: np.random.Generator,
    n_pop: int,
    rows: np.ndarray,
    c0: int,
    c1: int,
    grid: PlanningGrid,
    params: GeislerParams,
) -> np.ndarray:
    n, cols = rows.shape[0], grid.shape[1]
    genes = np.empty((n_pop, n), dtype=np.int64)
    n_line = round(params.line_fraction * n_pop)
    for k in range(n_pop):
        if k < n_line:
            base = np.linspace(c0, c1, n)
            walk = np.cumsum(rng.integers(-2, 3, size=n))
            genes[k] = np.clip(np.rint(base + walk), 0, cols - 1)
        else:
            for i, r in enumerate(rows.tolist()):
                options = np.flatnonzero(grid.free[r])
                genes[k, i] = rng.choice(options) if options.size else rng.integers(cols)
    genes[:, 0], genes[:, -1] = c0, c1
    return genes


class _GeislerEncoding:
    """Geisler and Manikas's encoding as an :class:`~hvff_gym.policies.ga.evolve.Encoding`:
    a population is a ``(P, n)`` array of columns, one gene per row of ``rows``."""

    def __init__(
        self, grid: PlanningGrid, rows: np.ndarray, c0: int, c1: int, p: GeislerParams
    ) -> None:
        self.grid, self.rows, self.c0, self.c1, self.p = grid, rows, c0, c1, p
        self.free_options = [np.flatnonzero(grid.free[r]) for r in rows.tolist()]

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """Noisy straight lines and random free columns (:func:`_initial`)."""
        return _initial(rng, self.p.population_size, self.rows, self.c0, self.c1, self.grid, self.p)

    def evaluate(self, genes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fitness and blocked cells of every chromosome (:func:`_costs`)."""
        return _costs(genes, self.rows, self.grid, self.p.blocked_penalty)

    def breed(
        self, rng: np.random.Generator, genes: np.ndarray, first: np.ndarray, second: np.ndarray
    ) -> np.ndarray:
        """One-point crossover and per-gene mutation (shift or random free column)."""
        p, free_options = self.p, self.free_options
        n, cols = self.rows.shape[0], self.grid.shape[1]
        n_child = len(first)
        pa = genes[first]
        pb = genes[second]
        if n > 2:
            cut = rng.integers(1, n - 1, size=n_child)
            cross = rng.random(n_child) < p.crossover_rate
            take_b = (np.arange(n)[None, :] >= cut[:, None]) & cross[:, None]
            kids = np.where(take_b, pb, pa)
            mutate = rng.random((n_child, n)) < p.mutation_rate
            mutate[:, 0] = mutate[:, -1] = False
            shift = rng.random((n_child, n)) < p.shift_fraction
            delta = rng.integers(-p.max_shift_cells, p.max_shift_cells + 1, size=(n_child, n))
            kids = np.where(mutate & shift, np.clip(kids + delta, 0, cols - 1), kids)
            for k, i in zip(*np.nonzero(mutate & ~shift), strict=True):
                options = free_options[i]
                kids[k, i] = rng.choice(options) if options.size else rng.integers(cols)
        else:
            kids = pa
        return kids

    def survivors(self, genes: np.ndarray, elite: np.ndarray, kids: np.ndarray) -> np.ndarray:
        """The elite's rows, then the children's."""
        return np.concatenate([genes[elite].copy(), kids])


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
    run = evolve(_GeislerEncoding(grid, rows, start[1], goal[1], p), rng, p, pairing="halves")
    b = run.best
    return GAResult(
        cells=decode(run.population[b], rows),
        feasible=bool(run.blocked[b] == 0),
        cost=float(run.costs[b]),
        generations_run=run.generations_run,
    )


def decode(genes: np.ndarray, rows: np.ndarray) -> list[Cell]:
    """The cells of the path a chromosome encodes (row runs, then a step to the next row);
    only the corners are listed (the path between them is straight)."""
    g, r = genes.tolist(), rows.tolist()
    cells: list[Cell] = [(r[0], g[0])]
    for i in range(len(g) - 1):
        for cell in ((r[i], g[i + 1]), (r[i + 1], g[i + 1])):
            if cell != cells[-1]:
                cells.append(cell)
    return cells
