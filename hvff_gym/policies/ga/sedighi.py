"""Sedighi et al. (2004): a genetic algorithm over via points, moving in any direction.

Encoding. A chromosome is a variable-length list of via cells anywhere in the grid; the path
is the polyline ``start, via_1, ..., via_m, goal`` through the cells' centres, so (unlike
Geisler and Manikas's row-by-row encoding, :mod:`hvff_gym.policies.ga.geisler`) it may move
in any direction, back toward the start's row included.

Fitness (minimised), in cells: ``blocked_penalty * (blocked samples on the segments) +
length + turn_weight * turns``, where a segment is checked on the grid by a sampled
supercover (:meth:`~hvff_gym.policies.ga.grid.PlanningGrid.segment_blocked`) and a turn is a
via point at which the heading changes by more than ``turn_threshold_rad``. A path is
feasible iff no segment crosses a blocked cell. Each distinct segment is checked once per
run (a dict cache), which keeps a run to a fraction of a second.

Operators: tournament selection, one-point crossover of the via lists (a cut in each
parent, so children change length), mutations (move a via point by a few cells, insert a
via point near a segment's midpoint, delete a via point), and elitism, in the shared loop of
:mod:`~hvff_gym.policies.ga.evolve`. The initial
population has random walks of visible hops (each segment feasible, the last one toward
the goal perhaps not) and random via points (0 to ``max_initial_vias`` free cells).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from hvff_gym.policies.ga.evolve import GAParams, GAResult, evolve_path
from hvff_gym.policies.ga.grid import Cell, PlanningGrid


@dataclass(frozen=True)
class SedighiParams(GAParams):
    """Parameters of :func:`plan_sedighi`: every GA's
    (:class:`~hvff_gym.policies.ga.evolve.GAParams`, here with a smaller population, fewer
    generations, ``crossover_rate`` 0.8 and ``blocked_penalty`` 20 per blocked segment
    sample) and the via-point operators'.

    Attributes:
        move_rate: Probability that a child has one via point moved.
        move_cells: Largest move of a via point per axis [cells].
        insert_rate: Probability that a child gets a via point inserted (a free cell within
            ``insert_radius_fraction`` of the segment's length from its midpoint).
        insert_radius_fraction: See ``insert_rate``.
        repair_rate: Probability that an insertion targets a blocked segment (if the
            child has one) rather than a random one: the "improved" operator that lets the
            GA bend a path around an obstacle it crosses.
        delete_rate: Probability that a child loses a via point.
        max_initial_vias: Largest number of via points of an initial chromosome.
        walk_fraction: Share of the initial population drawn as random walks of visible
            hops (:func:`_walk`); the rest are 0 to ``max_initial_vias`` random free cells.
        walk_tries: Random cells tried per hop of such a walk.
        max_vias: Longest via list allowed.
        turn_weight: Cost of one turn [cells of length].
        turn_threshold_rad: Heading change above which a via point counts as a turn [rad].
    """

    population_size: int = 40
    generations: int = 100
    stall_generations: int = 25
    crossover_rate: float = 0.8
    blocked_penalty: float = 20.0
    move_rate: float = 0.6
    move_cells: int = 4
    insert_rate: float = 0.3
    insert_radius_fraction: float = 0.5
    repair_rate: float = 0.7
    delete_rate: float = 0.2
    max_initial_vias: int = 10
    walk_fraction: float = 0.5
    walk_tries: int = 40
    max_vias: int = 16
    turn_weight: float = 1.0
    turn_threshold_rad: float = 0.1

    RATES: ClassVar[tuple[str, ...]] = (
        "crossover_rate",
        "move_rate",
        "insert_rate",
        "delete_rate",
        "repair_rate",
        "walk_fraction",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.max_initial_vias <= self.max_vias:
            raise ValueError(
                f"SedighiParams: need 0 <= max_initial_vias <= max_vias, got "
                f"{self.max_initial_vias} and {self.max_vias}"
            )


Chromosome = tuple[Cell, ...]
"""The via cells, start and goal excluded."""


class _Evaluator:
    """Fitness of chromosomes with a per-run cache of segment checks."""

    def __init__(self, grid: PlanningGrid, start: Cell, goal: Cell, p: SedighiParams) -> None:
        self.grid, self.start, self.goal, self.p = grid, start, goal, p
        self._segments: dict[tuple[Cell, Cell], int] = {}

    def blocked(self, a: Cell, b: Cell) -> int:
        key = (a, b) if a <= b else (b, a)
        hit = self._segments.get(key)
        if hit is None:
            hit = self._segments[key] = self.grid.segment_blocked(a, b)
        return hit

    def cost(self, vias: Chromosome) -> tuple[float, int]:
        """``(fitness, blocked samples)`` of a chromosome."""
        pts = (self.start, *vias, self.goal)
        blocked = 0
        length = 0.0
        turns = 0
        heading: float | None = None
        for a, b in itertools.pairwise(pts):
            if a == b:
                continue
            blocked += self.blocked(a, b)
            dr, dc = b[0] - a[0], b[1] - a[1]
            length += math.hypot(dr, dc)
            h = math.atan2(dr, dc)
            if heading is not None:
                turn = abs(math.atan2(math.sin(h - heading), math.cos(h - heading)))
                turns += turn > self.p.turn_threshold_rad
            heading = h
        p = self.p
        return p.blocked_penalty * blocked + length + p.turn_weight * turns, blocked


def _random_free(rng: np.random.Generator, grid: PlanningGrid) -> Cell:
    r, c = grid.free_cells[int(rng.integers(grid.free_cells.shape[0]))].tolist()
    return (r, c)


def _near_free(
    rng: np.random.Generator, grid: PlanningGrid, centre: tuple[float, float], radius: float
) -> Cell:
    """A random free cell within ``radius`` cells (per axis) of ``centre``, else any."""
    rows, cols = grid.shape
    for _ in range(8):
        r = int(np.clip(round(centre[0] + rng.uniform(-radius, radius)), 0, rows - 1))
        c = int(np.clip(round(centre[1] + rng.uniform(-radius, radius)), 0, cols - 1))
        if grid.free[r, c]:
            return (r, c)
    return _random_free(rng, grid)


def _walk(rng: np.random.Generator, ev: _Evaluator, p: SedighiParams) -> Chromosome:
    """A random walk of visible hops from the start: each via is the first of up to
    ``walk_tries`` random free cells that the previous point sees (a feasible segment);
    the walk stops once the goal is in sight or after ``max_initial_vias`` hops."""
    vias: list[Cell] = []
    here = ev.start
    for _ in range(p.max_initial_vias):
        if ev.blocked(here, ev.goal) == 0:
            break
        for _ in range(p.walk_tries):
            cell = _random_free(rng, ev.grid)
            if cell != here and ev.blocked(here, cell) == 0:
                vias.append(cell)
                here = cell
                break
    return tuple(vias)


def _mutate(
    rng: np.random.Generator, vias: list[Cell], ev: _Evaluator, p: SedighiParams
) -> list[Cell]:
    grid = ev.grid
    if vias and rng.random() < p.move_rate:
        i = int(rng.integers(len(vias)))
        vias[i] = _near_free(rng, grid, vias[i], p.move_cells)
    if len(vias) < p.max_vias and rng.random() < p.insert_rate:
        pts = [ev.start, *vias, ev.goal]
        bad = [k for k in range(len(pts) - 1) if ev.blocked(pts[k], pts[k + 1])]
        if bad and rng.random() < p.repair_rate:
            i = bad[int(rng.integers(len(bad)))]
        else:
            i = int(rng.integers(len(pts) - 1))
        a, b = pts[i], pts[i + 1]
        mid = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))
        reach = max(2.0, p.insert_radius_fraction * math.hypot(b[0] - a[0], b[1] - a[1]))
        vias.insert(i, _near_free(rng, grid, mid, reach))
    if vias and rng.random() < p.delete_rate:
        del vias[int(rng.integers(len(vias)))]
    return vias


class _SedighiEncoding:
    """The via-point encoding as an :class:`~hvff_gym.policies.ga.evolve.Encoding`: a
    population is a list of via tuples, scored with one :class:`_Evaluator` per run."""

    def __init__(self, ev: _Evaluator) -> None:
        self.ev, self.grid, self.p = ev, ev.grid, ev.p

    def initial(self, rng: np.random.Generator) -> list[Chromosome]:
        """Random walks of visible hops (:func:`_walk`), then random free via cells."""
        p, ev, grid = self.p, self.ev, self.grid
        n_walk = round(p.walk_fraction * p.population_size)
        pop: list[Chromosome] = [_walk(rng, ev, p) for _ in range(n_walk)]
        pop += [
            tuple(_random_free(rng, grid) for _ in range(int(rng.integers(p.max_initial_vias + 1))))
            for _ in range(p.population_size - n_walk)
        ]
        return pop

    def evaluate(self, pop: list[Chromosome]) -> tuple[np.ndarray, np.ndarray]:
        """Fitness and blocked samples of every chromosome (:meth:`_Evaluator.cost`)."""
        scored = [self.ev.cost(c) for c in pop]
        return np.array([s[0] for s in scored]), np.array([s[1] for s in scored])

    def breed(
        self, rng: np.random.Generator, pop: list[Chromosome], first: np.ndarray, second: np.ndarray
    ) -> list[Chromosome]:
        """Cut-and-splice crossover of the via lists, then :func:`_mutate`."""
        p, ev = self.p, self.ev
        kids: list[Chromosome] = []
        for k in range(first.shape[0]):
            a, b = pop[int(first[k])], pop[int(second[k])]
            if rng.random() < p.crossover_rate:
                child = list(a[: int(rng.integers(len(a) + 1))]) + list(
                    b[int(rng.integers(len(b) + 1)) :]
                )
            else:
                child = list(a)
            child = _mutate(rng, child, ev, p)[: p.max_vias]
            kids.append(tuple(child))
        return kids

    def survivors(
        self, pop: list[Chromosome], elite: np.ndarray, kids: list[Chromosome]
    ) -> list[Chromosome]:
        """The elite's chromosomes, then the children."""
        return [pop[int(i)] for i in elite] + kids

    def decode_path(self, pop: list[Chromosome], index: int) -> list[Cell]:
        """Chromosome ``index``'s path: the start, its via cells and the goal, a cell equal
        to the one before it left out."""
        ev = self.ev
        cells = [ev.start]
        for c in (*pop[index], ev.goal):
            if c != cells[-1]:
                cells.append(c)
        return cells


def plan_sedighi(
    grid: PlanningGrid,
    start: Cell,
    goal: Cell,
    rng: np.random.Generator,
    params: SedighiParams | None = None,
) -> GAResult:
    """Run the via-point GA from cell ``start`` to cell ``goal`` on ``grid``, drawing from ``rng``
    (the arguments of :func:`~hvff_gym.policies.ga.geisler.plan_geisler`; ``params``:
    :class:`SedighiParams` defaults if None)."""
    p = params or SedighiParams()
    encoding = _SedighiEncoding(_Evaluator(grid, start, goal, p))
    return evolve_path(encoding, rng, p, pairing="interleaved")[0]
