"""Hermanu et al. (2004): Geisler and Manikas's value encoding, row-wise *or* column-wise.

The second of the University of Tulsa group's three grid GAs (Table 2 of the HVFF paper;
the paper spells the name "Hermami"): Geisler and Manikas (2002,
:mod:`~hvff_gym.policies.ga.geisler`) encode a path row by row, so it can only advance in
y; Hermanu et al. let each chromosome choose the axis it advances along, rows or columns;
Sedighi et al. (2004) then let a path switch axis (twice) on the way.

Encoding. A chromosome is one fixed-length integer string ``[o | row genes | column genes]``:

- ``o`` (gene 0), the orientation gene: 0 row-wise, 1 column-wise;
- the row section, one gene per grid row from the start's row to the goal's row: the
  column at which the path passes that row (Geisler and Manikas's encoding);
- the column section, one gene per grid column from the start's column to the goal's
  column: the row at which the path passes that column (the same encoding, transposed).

Only the section ``o`` selects is decoded (row-wise: in row ``r_i`` run along the row from
column ``g_i`` to ``g_{i+1}``, then step to row ``r_{i+1}``; column-wise the same with rows
and columns exchanged); the other section is carried unexpressed. The first and last gene of
each section are fixed to the start's and goal's values. A decoded path is monotone in y
(row-wise) or in x (column-wise): where every path must at some point move away from the
goal along both axes, no chromosome is feasible (:func:`orientations_feasible` decides this
per orientation on the grid; it is False for both on SPSet06-08, for rows on SPSet02 and
SPSet05, for columns on SPSet04, which is the pattern of the paper's reported Hermanu
column, except SPSet06: see the class docstring of :class:`HermanuGAPolicy`).

Fitness (minimised), in cells, as Geisler and Manikas's: ``blocked_penalty * (blocked
cells on the path) + length``, length being the cells moved along the lines plus one per
step to the next line; a path is feasible iff it visits no blocked cell.

Operators, in the shared loop of :mod:`~hvff_gym.policies.ga.evolve` (tournament selection,
elitism, the stall stop), per child of parents ``a`` and ``b``: the child is ``a``'s copy
and expresses ``a``'s orientation; with ``crossover_rate`` its expressed section takes
``b``'s genes of that section from a random cut on (one-point crossover); each interior gene
of the expressed section mutates with ``mutation_rate`` (a shift of at most
``max_shift_cells``, or a random free value of that line, as Geisler and Manikas); last, the
orientation gene flips with ``flip_rate`` (the child then expresses its carried section).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Information, Planner
from hvff_gym.policies.ga.evolve import GAResult, evolve_path
from hvff_gym.policies.ga.geisler import monotone_path_exists
from hvff_gym.policies.ga.grid import Cell, PlanningGrid
from hvff_gym.policies.ga.policy import GAPolicy
from hvff_gym.policies.ga.values import Section, ValueParams, breed_section, lines_between

ROW_WISE = 0
"""Orientation gene of a row-wise chromosome (one gene per row, as Geisler and Manikas)."""

COLUMN_WISE = 1
"""Orientation gene of a column-wise chromosome (one gene per column)."""

Orientation = Literal["row", "column"]
"""The axis a decoded path advances along, as :class:`HermanuResult` reports it."""

_ORIENTATION_NAMES: dict[int, Orientation] = {ROW_WISE: "row", COLUMN_WISE: "column"}


@dataclass(frozen=True)
class HermanuParams(ValueParams):
    """Parameters of :func:`plan_hermanu`: :class:`~hvff_gym.policies.ga.values.ValueParams`'
    at Geisler and Manikas's defaults (the encoding Hermanu et al. extend, so that Table 2's
    two columns differ by the encoding only), crossover and mutation acting on the
    expressed section, and ``flip_rate``, ours (the sources give no rate).

    Attributes:
        flip_rate: Per-child probability that the orientation gene flips.
    """

    flip_rate: float = 0.05

    RATES: ClassVar[tuple[str, ...]] = (*ValueParams.RATES, "flip_rate")


@dataclass(frozen=True)
class HermanuResult(GAResult):
    """A :class:`~hvff_gym.policies.ga.evolve.GAResult` with the best chromosome's axis.

    Attributes:
        orientation: ``"row"`` (advances row by row, y-monotone) or ``"column"``
            (x-monotone); None if no GA ran.
    """

    orientation: Orientation | None = None


@functools.lru_cache(maxsize=32)
def transposed(grid: PlanningGrid) -> PlanningGrid:
    """``grid`` with rows and columns exchanged (cell ``(r, c)`` becomes ``(c, r)``), so
    that a column-wise section is scored and mutated exactly as a row-wise one."""
    return PlanningGrid.from_free(grid.free.T, grid.cell_m, grid.margin_m)


def orientations_feasible(grid: PlanningGrid, start: Cell, goal: Cell) -> tuple[bool, bool]:
    """Whether ANY row-wise, and ANY column-wise, chromosome from ``start`` to ``goal`` is
    feasible (:func:`~hvff_gym.policies.ga.geisler.monotone_path_exists` on the grid and on
    its transpose); exact for the encoding."""
    flipped = transposed(grid)
    return (
        monotone_path_exists(grid, start, goal),
        monotone_path_exists(flipped, (start[1], start[0]), (goal[1], goal[0])),
    )


class _HermanuEncoding:
    """The orientation-gene encoding as an :class:`~hvff_gym.policies.ga.evolve.Encoding`:
    a population is a ``(P, 1 + rows + cols)`` integer array (see the module docstring)."""

    def __init__(self, rows: Section, cols: Section, p: HermanuParams) -> None:
        self.rows, self.cols, self.p = rows, cols, p
        self.row_slice = slice(1, 1 + rows.size)
        self.col_slice = slice(1 + rows.size, 1 + rows.size + cols.size)

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """Orientations alternating row, column, ...; each section by
        :meth:`Section.initial`."""
        n_pop = self.p.population_size
        genes = np.empty((n_pop, 1 + self.rows.size + self.cols.size), dtype=np.int64)
        genes[:, 0] = np.arange(n_pop) % 2
        genes[:, self.row_slice] = self.rows.initial(rng, n_pop, self.p.line_fraction)
        genes[:, self.col_slice] = self.cols.initial(rng, n_pop, self.p.line_fraction)
        return genes

    def evaluate(self, genes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each chromosome scored on the section its orientation gene expresses."""
        penalty = self.p.blocked_penalty
        row_cost, row_blocked = self.rows.costs(genes[:, self.row_slice], penalty)
        col_cost, col_blocked = self.cols.costs(genes[:, self.col_slice], penalty)
        column = genes[:, 0] == COLUMN_WISE
        return np.where(column, col_cost, row_cost), np.where(column, col_blocked, row_blocked)

    def breed(
        self, rng: np.random.Generator, genes: np.ndarray, first: np.ndarray, second: np.ndarray
    ) -> np.ndarray:
        """One-point crossover and per-gene mutation of the expressed section, then the
        orientation flip (module docstring). Every draw is made for every child, masks
        choose where it applies, so the draw order does not depend on the population."""
        p = self.p
        pa, pb = genes[first], genes[second]
        kids = pa.copy()
        n_child = pa.shape[0]
        for code, sec, sl in (
            (ROW_WISE, self.rows, self.row_slice),
            (COLUMN_WISE, self.cols, self.col_slice),
        ):
            if sec.size > 2:  # else no interior gene: the section is fixed
                kids[:, sl] = breed_section(rng, pa[:, sl], pb[:, sl], sec, p, pa[:, 0] == code)
        flip = rng.random(n_child) < p.flip_rate
        kids[flip, 0] = 1 - kids[flip, 0]
        return kids

    def survivors(self, genes: np.ndarray, elite: np.ndarray, kids: np.ndarray) -> np.ndarray:
        """The elite's rows, then the children's."""
        return np.concatenate([genes[elite].copy(), kids])

    def decode(self, chromosome: np.ndarray) -> list[Cell]:
        """The corner cells of the path ``chromosome`` expresses, start to goal."""
        if chromosome[0] == COLUMN_WISE:
            return self.cols.decode(chromosome[self.col_slice], transpose=True)
        return self.rows.decode(chromosome[self.row_slice], transpose=False)

    def decode_path(self, genes: np.ndarray, index: int) -> list[Cell]:
        """The corner cells of chromosome ``index``'s path (:meth:`decode`)."""
        return self.decode(genes[index])


def hermanu_encoding(
    grid: PlanningGrid, start: Cell, goal: Cell, params: HermanuParams | None = None
) -> _HermanuEncoding:
    """The encoding of a run from cell ``start`` to cell ``goal`` on ``grid`` (exposed for
    tests and tools: ``initial``, ``evaluate``, ``breed``, ``survivors``, ``decode``)."""
    p = params or HermanuParams()
    rows = Section(grid, lines_between(start[0], goal[0]), start[1], goal[1])
    cols = Section(transposed(grid), lines_between(start[1], goal[1]), start[0], goal[0])
    return _HermanuEncoding(rows, cols, p)


def plan_hermanu(
    grid: PlanningGrid,
    start: Cell,
    goal: Cell,
    rng: np.random.Generator,
    params: HermanuParams | None = None,
) -> HermanuResult:
    """Run Hermanu et al.'s GA from cell ``start`` to cell ``goal`` on ``grid``, drawing
    from ``rng`` (the arguments of :func:`~hvff_gym.policies.ga.geisler.plan_geisler`; ``params``:
    :class:`HermanuParams` defaults if None)."""
    p = params or HermanuParams()
    result, run = evolve_path(hermanu_encoding(grid, start, goal, p), rng, p, pairing="halves")
    orientation = _ORIENTATION_NAMES[int(run.population[run.best][0])]
    return HermanuResult(**vars(result), orientation=orientation)


class HermanuGAPolicy(GAPolicy):
    """Hermanu et al.'s GA (``ga-hermanu``): plan on the known map's grid, then track.

    Follows A. Hermanu, T. W. Manikas, K. Ashenayi and R. L. Wainwright, "Autonomous robot
    navigation using a genetic algorithm with an efficient genotype structure", Intelligent
    Engineering Systems Through Artificial Neural Networks (ANNIE) 14, ASME Press, 2004 (the
    reference as the Tulsa group's later papers give it; we found no copy of the paper, so
    the title and venue are not checked against it), rebuilt from what cites it: Sedighi,
    Ashenayi, Manikas, Wainwright and Tai, "Autonomous Local Path Planning for a Mobile
    Robot Using a Genetic Algorithm", CEC 2004, sections I-II (the earlier encodings it
    improves on) and Table 2 of the HVFF paper (the success rates it reports); Manikas,
    Ashenayi and Wainwright, "Genetic Algorithms for Autonomous Robot Navigation", IEEE
    Instrumentation & Measurement Magazine 10(6), 2007 (the group's GA encodings); and
    Sedighi's 2004 thesis as Ridgway (2014, University of Tulsa) summarises it: a
    value-encoded chromosome of row-wise or column-wise coordinates with two switch
    points. We read Hermanu et al.'s step between Geisler and Manikas (row-wise only) and
    Sedighi (switching) as: one orientation per chromosome, row-wise or column-wise. The
    paper's reported rates agree with that reading where our grid can tell: success only
    where a y-monotone or an x-monotone path exists (SPSet01, 02, 04, 05; 0 % on SPSet07
    and 08, where neither exists); on SPSet06 neither exists on our grid either, yet 20 %
    is reported.

    Choices the sources leave open (see the module docstring for the operators):

    - the orientation as a gene of a fixed-length string that carries both sections
      (rather than two separate populations), so that selection chooses the axis and
      :func:`~hvff_gym.policies.ga.evolve.evolve` runs it unchanged; the first population
      alternates orientations so that both are tried from the start;
    - crossover and mutation act on the expressed section only (they are Geisler and
      Manikas's operators on the path that is scored); the carried section changes only
      by crossover when its parent expresses it, and a flip (``flip_rate``) expresses it;
    - Geisler and Manikas's fitness (blocked penalty plus length; no turn term, which is
      Sedighi et al.'s addition), selection (tournaments), elitism and parameters, so the
      measured Geisler and Hermanu columns differ by the encoding only;
    - our 0.25 m grid (:mod:`~hvff_gym.policies.ga.grid`) instead of the original 16 x 16.

    Args:
        known_map: The env's a-priori map.
        params: GA parameters.
        **kwargs: ``cell_m``, ``margin_m``, ``tracker_params`` of
            :class:`~hvff_gym.policies.ga.policy.GAPolicy`.
    """

    name = "ga-hermanu"
    information: ClassVar[Information] = "known-map"
    planner: ClassVar[Planner] = "global"

    def __init__(
        self, known_map: KnownMap, params: HermanuParams | None = None, **kwargs: Any
    ) -> None:
        super().__init__(known_map, **kwargs)
        self.params = self.checked_params(params, HermanuParams)

    def _run(self, start: Cell, goal: Cell, rng: np.random.Generator) -> GAResult:
        return plan_hermanu(self.grid, start, goal, rng, self.params)

    def draw(self, canvas: Any) -> None:
        """Overlay: the GA's staircase through cell centres (thin, blue), the driven path
        (green) and a note with the best chromosome's orientation."""
        result = self.result
        if self.plan_feasible and result is not None and len(result.cells) >= 2:
            staircase = np.array([self.grid.centre(c) for c in result.cells])
            canvas.polyline(staircase, (0, 114, 178, 160), 2)
        super().draw(canvas)
        if isinstance(result, HermanuResult) and result.orientation is not None:
            canvas.text(
                (0.2, self.known_map.size_m[1] - 0.7),
                f"best chromosome: {result.orientation}-wise",
                (0, 0, 0),
                16,
            )
