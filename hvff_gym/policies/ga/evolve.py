"""The one evolve loop of the GA baselines (the paper's Table 2: Geisler and Manikas 2002,
Sedighi et al. 2004): tournament selection, elitism, the stall stop, the generations.

An encoding (:mod:`~hvff_gym.policies.ga.geisler`'s rows of columns,
:mod:`~hvff_gym.policies.ga.hermanu`'s oriented sections, :mod:`~hvff_gym.policies.ga.sedighi`'s
via points) supplies the steps that depend on what a chromosome is, as an
:class:`Encoding`: the initial population, the fitness (minimised) with the number of
blocked cells of each chromosome, breeding the children of chosen parents (crossover and
mutation), joining the elite and the children into the next population, and decoding a
chromosome into its path. :func:`evolve` does the rest, the same for all:

1. the initial population, scored;
2. per generation: the ``elite`` best (a stable sort, so ties keep their order) survive
   unchanged; ``population_size - elite`` children are bred from parents chosen by
   tournaments of ``tournament_size`` (:func:`tournament`); the new population is scored;
3. stop after ``generations``, or once the best chromosome is feasible and the best cost has
   not improved by more than 1e-9 for ``stall_generations`` generations.

Every random draw comes from the run's generator in a fixed order, so a run is reproducible
from its seed. ``pairing`` fixes how the parents' tournaments are drawn (see
:data:`Pairing`); each encoding keeps the order it has always drawn in, so results stay
bitwise the same as before the loop was shared. :func:`evolve_path` runs the loop and
decodes its best chromosome into the run's :class:`GAResult`, for every planner; the
parameters every GA has (the counts, the crossover rate, the blocked penalty) are
:class:`GAParams`, which each GA's parameters extend.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import ClassVar, Generic, Literal, Protocol, TypeVar

import numpy as np

from hvff_gym.policies.ga.grid import Cell

Population = TypeVar("Population")
"""An encoding's population: an array of genes, a list of via tuples, ..."""

Pairing = Literal["halves", "interleaved"]
"""How :func:`evolve` draws the parents of ``n`` children: ``"halves"``: one tournament round
for every child's first parent, then one for every second parent (Geisler's order);
``"interleaved"``: one round of ``2 n`` tournaments, child ``k`` getting winners ``2k`` and
``2k + 1`` (Sedighi's order)."""

_PAIRINGS: tuple[Pairing, ...] = ("halves", "interleaved")


def check_ga_sizes(
    params: object,
    population_size: int,
    generations: int,
    stall_generations: int,
    tournament_size: int,
    elite: int,
) -> None:
    """Validate the counts every GA's parameters share; the message names ``params``' class.

    Raises:
        ValueError: naming the field, the value and the allowed range.
    """
    name = type(params).__name__
    if population_size < 4 or generations < 1 or stall_generations < 1:
        raise ValueError(
            f"{name}: population_size >= 4, generations >= 1 and "
            f"stall_generations >= 1 needed, got {params}"
        )
    if not 1 <= tournament_size <= population_size:
        raise ValueError(
            f"{name}: tournament_size must be in [1, population_size], got {tournament_size}"
        )
    if not 0 <= elite < population_size:
        raise ValueError(f"{name}: elite must be in [0, population_size), got {elite}")


def check_ga_params(params: GASizes, rates: Iterable[str]) -> None:
    """Validate a GA's parameters: the counts (:func:`check_ga_sizes`), then each field named
    in ``rates``, a probability or a share, in ``[0, 1]``.

    Args:
        params: The parameters (a dataclass with the :class:`GASizes` fields).
        rates: Names of its fields that must lie in ``[0, 1]``.

    Raises:
        ValueError: naming the class, the field, the value and the allowed range.
    """
    check_ga_sizes(
        params,
        params.population_size,
        params.generations,
        params.stall_generations,
        params.tournament_size,
        params.elite,
    )
    for name in rates:
        value = getattr(params, name)
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{type(params).__name__}: {name} must be in [0, 1], got {value!r}")


class GASizes(Protocol):
    """The counts :func:`evolve` reads from a GA's parameters (checked by
    :func:`check_ga_sizes`)."""

    @property
    def population_size(self) -> int:
        """Chromosomes per generation."""
        ...

    @property
    def generations(self) -> int:
        """Largest number of generations."""
        ...

    @property
    def stall_generations(self) -> int:
        """Generations without improvement (of a feasible best) before stopping."""
        ...

    @property
    def tournament_size(self) -> int:
        """Chromosomes drawn per tournament."""
        ...

    @property
    def elite(self) -> int:
        """Best chromosomes copied unchanged into the next generation."""
        ...


@dataclass(frozen=True)
class GAParams:
    """The parameters every GA baseline has: the counts :func:`evolve` reads (the
    :class:`GASizes`), the crossover rate and the fitness' blocked penalty. The defaults
    are Geisler and Manikas's (:class:`~hvff_gym.policies.ga.geisler.GeislerParams`); each
    GA's parameters add their operators' and may set other defaults.

    Attributes:
        population_size: Chromosomes per generation.
        generations: Largest number of generations.
        stall_generations: Stop once the best chromosome is feasible and has not improved
            for this many generations.
        tournament_size: Chromosomes drawn per tournament selection.
        crossover_rate: Probability that two parents are recombined.
        elite: Best chromosomes copied unchanged into the next generation.
        blocked_penalty: Fitness cost of one blocked cell on the path (Sedighi's: of one
            blocked segment sample) [cells of length].
    """

    population_size: int = 60
    generations: int = 150
    stall_generations: int = 30
    tournament_size: int = 3
    crossover_rate: float = 0.9
    elite: int = 2
    blocked_penalty: float = 100.0

    RATES: ClassVar[tuple[str, ...]] = ("crossover_rate",)
    """The fields that must lie in ``[0, 1]`` (:func:`check_ga_params`)."""

    def __post_init__(self) -> None:
        check_ga_params(self, self.RATES)


class Encoding(Protocol[Population]):
    """The encoding-specific steps of a GA, called by :func:`evolve`."""

    def initial(self, rng: np.random.Generator) -> Population:
        """The initial population of ``population_size`` chromosomes."""
        ...

    def evaluate(self, population: Population) -> tuple[np.ndarray, np.ndarray]:
        """``(costs, blocked)`` of every chromosome: fitness (lower is better) and the
        number of blocked cells (0: feasible)."""
        ...

    def breed(
        self,
        rng: np.random.Generator,
        population: Population,
        first: np.ndarray,
        second: np.ndarray,
    ) -> Population:
        """The children of parents ``first[k]`` and ``second[k]`` (indices into
        ``population``), one per pair; ``population`` itself must not change."""
        ...

    def survivors(
        self, population: Population, elite: np.ndarray, children: Population
    ) -> Population:
        """The next population: ``population[elite]`` (best first), then ``children``."""
        ...

    def decode_path(self, population: Population, index: int) -> list[Cell]:
        """The path chromosome ``index`` of ``population`` encodes, as grid cells from the
        start cell to the goal cell."""
        ...


@dataclass(frozen=True)
class GAResult:
    """The best path a GA run found.

    Attributes:
        cells: The path as grid cells, start cell to goal cell.
        feasible: Whether it visits no blocked cell / crosses none.
        cost: Its fitness (lower is better).
        generations_run: Generations evaluated before stopping.
    """

    cells: list[Cell]
    feasible: bool
    cost: float
    generations_run: int


@dataclass(frozen=True)
class Evolution(Generic[Population]):
    """The last population of an :func:`evolve` run.

    Attributes:
        population: The last population.
        costs: Its fitness, per chromosome.
        blocked: Its blocked-cell counts, per chromosome.
        generations_run: Generations evaluated before stopping (0: the initial one only).
    """

    population: Population
    costs: np.ndarray
    blocked: np.ndarray
    generations_run: int

    @property
    def best(self) -> int:
        """Index of the best chromosome (the first of equals)."""
        return int(np.argmin(self.costs))

    def result(self, cells: list[Cell]) -> GAResult:
        """The run's :class:`GAResult`: the best chromosome, decoded into ``cells`` by the
        caller, with its feasibility and cost and the generations run."""
        b = self.best
        return GAResult(
            cells=cells,
            feasible=bool(self.blocked[b] == 0),
            cost=float(self.costs[b]),
            generations_run=self.generations_run,
        )


def tournament(rng: np.random.Generator, costs: np.ndarray, k: int, count: int) -> np.ndarray:
    """``count`` tournaments of ``k`` chromosomes drawn with replacement; the indices of the
    winners (the lowest cost; the first drawn of equals)."""
    draws = rng.integers(costs.shape[0], size=(count, k))
    return draws[np.arange(count), np.argmin(costs[draws], axis=1)]


def _parents(
    rng: np.random.Generator, costs: np.ndarray, k: int, n_child: int, pairing: Pairing
) -> tuple[np.ndarray, np.ndarray]:
    """The first and second parents of ``n_child`` children (see :data:`Pairing`)."""
    if pairing == "halves":
        first = tournament(rng, costs, k, n_child)
        return first, tournament(rng, costs, k, n_child)
    winners = tournament(rng, costs, k, 2 * n_child)
    return winners[0::2], winners[1::2]


def evolve(
    encoding: Encoding[Population],
    rng: np.random.Generator,
    sizes: GASizes,
    pairing: Pairing = "halves",
) -> Evolution[Population]:
    """Run a GA (see the module docstring) and return its last population.

    Args:
        encoding: The encoding-specific steps.
        rng: The run's random generator (the run is deterministic given its state).
        sizes: Population size, generations, stall stop, tournament size, elite.
        pairing: How parents are drawn (:data:`Pairing`).

    Raises:
        ValueError: for an unknown ``pairing``.
    """
    if pairing not in _PAIRINGS:
        raise ValueError(f"evolve: pairing must be one of {_PAIRINGS}, got {pairing!r}")
    population = encoding.initial(rng)
    costs, blocked = encoding.evaluate(population)
    best_cost, stall, gen = float(costs.min()), 0, 0
    n_child = sizes.population_size - sizes.elite
    for gen in range(1, sizes.generations + 1):  # noqa: B007 - gen is read after the loop
        order = np.argsort(costs, kind="stable")
        first, second = _parents(rng, costs, sizes.tournament_size, n_child, pairing)
        children = encoding.breed(rng, population, first, second)
        population = encoding.survivors(population, order[: sizes.elite], children)
        costs, blocked = encoding.evaluate(population)
        current = float(costs.min())
        if current < best_cost - 1e-9:
            best_cost, stall = current, 0
        else:
            stall += 1
        if stall >= sizes.stall_generations and blocked[int(np.argmin(costs))] == 0:
            break
    return Evolution(population=population, costs=costs, blocked=blocked, generations_run=gen)


def evolve_path(
    encoding: Encoding[Population],
    rng: np.random.Generator,
    sizes: GASizes,
    pairing: Pairing = "halves",
) -> tuple[GAResult, Evolution[Population]]:
    """Run :func:`evolve` and decode its best chromosome (:meth:`Encoding.decode_path`):
    the run's :class:`GAResult` and its last population (the arguments of :func:`evolve`)."""
    run = evolve(encoding, rng, sizes, pairing)
    return run.result(encoding.decode_path(run.population, run.best)), run
