"""The value encoding of Geisler and Manikas (2002), shared by Hermanu et al. (2004).

A *section* is one gene per grid line (row) from the start's line to the goal's: the value
(column) at which the path passes that line; its first and last genes are fixed to the
start's and the goal's values. Decoded, the path runs along line ``r_i`` from value ``g_i``
to ``g_{i+1}``, then steps to line ``r_{i+1}``. :mod:`~hvff_gym.policies.ga.geisler` evolves
one row-wise section; :mod:`~hvff_gym.policies.ga.hermanu` a row-wise and a column-wise one
(the latter as rows of the transposed grid). This module holds what both do the same:

- :class:`Section`: the section's lines, its fitness (``blocked_penalty * blocked cells +
  length``, through per-line prefix sums), the free values of each line and decoding;
- :func:`breed_section`: Geisler and Manikas's operators, one-point crossover and per-gene
  mutation (a shift of at most ``max_shift_cells`` or a random free value of the line);
- :func:`check_value_operators`: the checks of the operators' parameters;
- :class:`ValueParams`: those parameters on top of every GA's
  (:class:`~hvff_gym.policies.ga.evolve.GAParams`), which ``GeislerParams`` and
  ``HermanuParams`` extend.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from hvff_gym.policies.ga.evolve import GAParams
from hvff_gym.policies.ga.grid import Cell, PlanningGrid


class ValueOperators(Protocol):
    """The parameters :func:`breed_section` and :func:`check_value_operators` read
    (``GeislerParams``, ``HermanuParams``)."""

    @property
    def crossover_rate(self) -> float:
        """Probability that a child is recombined (one-point) with its second parent."""
        ...

    @property
    def mutation_rate(self) -> float:
        """Per-gene probability of a mutation (interior genes)."""
        ...

    @property
    def shift_fraction(self) -> float:
        """Share of mutations that shift the value (the rest draw a random free one)."""
        ...

    @property
    def max_shift_cells(self) -> int:
        """Largest value shift of a shift mutation [cells]."""
        ...

    @property
    def blocked_penalty(self) -> float:
        """Fitness cost of one blocked cell on the path [cells of length]."""
        ...


def check_value_operators(params: ValueOperators) -> None:
    """Validate ``max_shift_cells`` and ``blocked_penalty`` (the rates are checked by
    :func:`~hvff_gym.policies.ga.evolve.check_ga_params`); the message names ``params``'
    class.

    Raises:
        ValueError: naming the field, the value and the allowed range.
    """
    name = type(params).__name__
    if not (isinstance(params.max_shift_cells, int) and params.max_shift_cells >= 1):
        raise ValueError(
            f"{name}: max_shift_cells must be an integer >= 1, got {params.max_shift_cells!r}"
        )
    if not (math.isfinite(params.blocked_penalty) and params.blocked_penalty > 0.0):
        raise ValueError(
            f"{name}: blocked_penalty must be a finite number > 0, got {params.blocked_penalty!r}"
        )


@dataclass(frozen=True)
class ValueParams(GAParams):
    """Every GA's parameters (:class:`~hvff_gym.policies.ga.evolve.GAParams`) and the value
    encoding's operators (:func:`breed_section`), at Geisler and Manikas's values.

    Attributes:
        mutation_rate: Per-gene probability of a mutation (interior genes).
        shift_fraction: Share of mutations that shift the value by at most
            ``max_shift_cells`` (the rest draw a random free value of that line).
        max_shift_cells: Largest value shift of a shift mutation [cells].
        line_fraction: Share of the initial genes (of each section) drawn as noisy straight
            lines from the start's value to the goal's (the rest: a random free value per
            line).
    """

    mutation_rate: float = 0.04
    shift_fraction: float = 0.7
    max_shift_cells: int = 4
    line_fraction: float = 0.5

    RATES: ClassVar[tuple[str, ...]] = (
        *GAParams.RATES,
        "mutation_rate",
        "shift_fraction",
        "line_fraction",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        check_value_operators(self)


def lines_between(a: int, b: int) -> np.ndarray:
    """The lines (rows or columns) a section visits from ``a`` to ``b``, both included.

    For ``a == b`` the line is listed twice, ``[a, a]``: the section is then one run along
    that line, from the start's value (first gene) to the goal's (last gene).
    """
    if a == b:
        return np.array([a, a], dtype=np.int64)
    step = 1 if b > a else -1
    return np.arange(a, b + step, step, dtype=np.int64)


def decode(genes: np.ndarray, rows: np.ndarray) -> list[Cell]:
    """The cells of the path a section encodes (row runs, then a step to the next row);
    only the corners are listed (the path between them is straight)."""
    g, r = genes.tolist(), rows.tolist()
    cells: list[Cell] = [(r[0], g[0])]
    for i in range(len(g) - 1):
        for cell in ((r[i], g[i + 1]), (r[i + 1], g[i + 1])):
            if cell != cells[-1]:
                cells.append(cell)
    return cells


@dataclass(frozen=True, eq=False)
class Section:
    """One value-encoded section, seen as rows of ``grid``.

    Attributes:
        grid: The planning grid with this section's lines as its rows (the transposed
            grid for a column-wise section).
        lines: The lines visited, start to goal, each next to the previous one
            (:func:`lines_between`; Geisler's single row when start and goal share it).
        first: The start's value (fixed first gene).
        last: The goal's value (fixed last gene).
    """

    grid: PlanningGrid
    lines: np.ndarray
    first: int
    last: int

    @property
    def size(self) -> int:
        """Genes in the section."""
        return int(self.lines.shape[0])

    @functools.cached_property
    def free_options(self) -> list[np.ndarray]:
        """The free values of each line (what a random-value mutation draws from)."""
        return [np.flatnonzero(self.grid.free[r]) for r in self.lines.tolist()]

    def costs(self, genes: np.ndarray, penalty: float) -> tuple[np.ndarray, np.ndarray]:
        """Fitness and blocked-cell count of every row of ``genes`` ``(P, size)``.

        The run along line ``i`` covers values ``g_i .. g_{i+1}`` (both included, through
        per-line prefix sums of blocked cells); the step to line ``i + 1`` lands on that
        run's first cell, so only the goal's cell is added at the end (unless the last run
        already covers it: lines ``[a, a]``).
        """
        cum, lines = self.grid.blocked_cumsum, self.lines
        lo = np.minimum(genes[:, :-1], genes[:, 1:])
        hi = np.maximum(genes[:, :-1], genes[:, 1:])
        r = lines[:-1][None, :]
        blocked = (cum[r, hi + 1] - cum[r, lo]).sum(axis=1)
        if lines.shape[0] < 2 or lines[-1] != lines[-2]:
            blocked = blocked + (~self.grid.free[lines[-1], genes[:, -1]]).astype(np.int64)
        steps = abs(int(lines[-1]) - int(lines[0]))
        length = np.abs(np.diff(genes, axis=1)).sum(axis=1) + steps
        return penalty * blocked + length, blocked

    def initial(self, rng: np.random.Generator, count: int, line_fraction: float) -> np.ndarray:
        """``count`` initial sections: the first ``round(line_fraction * count)`` noisy
        straight lines from ``first`` to ``last`` (a random walk of steps in [-2, 2] added),
        the rest a random free value per line (Hermanu's draw order, all chromosomes of a
        line at once)."""
        n, width = self.size, self.grid.shape[1]
        genes = np.empty((count, n), dtype=np.int64)
        n_line = round(line_fraction * count)
        base = np.linspace(self.first, self.last, n)
        walk = np.cumsum(rng.integers(-2, 3, size=(n_line, n)), axis=1)
        genes[:n_line] = np.clip(np.rint(base[None, :] + walk), 0, width - 1)
        for i, options in enumerate(self.free_options):
            if options.size:
                genes[n_line:, i] = options[rng.integers(options.size, size=count - n_line)]
            else:
                genes[n_line:, i] = rng.integers(width, size=count - n_line)
        genes[:, 0], genes[:, -1] = self.first, self.last
        return genes

    def decode(self, genes: np.ndarray, transpose: bool) -> list[Cell]:
        """The corner cells of the path one section encodes, as ``(row, col)`` of the
        planning grid (``transpose`` for a column-wise section)."""
        cells = decode(genes, self.lines)
        return [(c, r) for r, c in cells] if transpose else cells


def breed_section(
    rng: np.random.Generator,
    first: np.ndarray,
    second: np.ndarray,
    section: Section,
    params: ValueOperators,
    express: np.ndarray | None = None,
) -> np.ndarray:
    """Children of the sections ``first[k]`` and ``second[k]`` ``(C, size)``, ``size > 2``.

    A child is ``first[k]``; with ``crossover_rate`` it takes ``second[k]``'s genes from a
    random cut in ``[1, size - 1)`` on; then each interior gene mutates with
    ``mutation_rate``: with ``shift_fraction`` a shift by at most ``max_shift_cells``
    (clipped to the grid), else a random free value of its line (any value if the line has
    none). Every draw is made for every child, in this order (cuts, crossover draws,
    mutation draws, shift draws, shifts, then one draw per random-value mutation), and
    ``express`` (``(C,)`` bool, None for all) only masks where crossover and mutation
    apply, so the draws do not depend on it.

    Returns:
        The children ``(C, size)`` (new arrays; the parents are not changed).
    """
    n_child, n = int(first.shape[0]), int(first.shape[1])
    width = section.grid.shape[1]
    cut = rng.integers(1, n - 1, size=n_child)
    cross = rng.random(n_child) < params.crossover_rate
    if express is not None:
        cross &= express
    take_b = (np.arange(n)[None, :] >= cut[:, None]) & cross[:, None]
    kids = np.where(take_b, second, first)
    mutate = rng.random((n_child, n)) < params.mutation_rate
    if express is not None:
        mutate &= express[:, None]
    mutate[:, 0] = mutate[:, -1] = False
    shift = rng.random((n_child, n)) < params.shift_fraction
    step = params.max_shift_cells
    delta = rng.integers(-step, step + 1, size=(n_child, n))
    kids = np.where(mutate & shift, np.clip(kids + delta, 0, width - 1), kids)
    for k, i in zip(*np.nonzero(mutate & ~shift), strict=True):
        options = section.free_options[i]
        kids[k, i] = options[rng.integers(options.size)] if options.size else rng.integers(width)
    return kids
