"""The shared pieces of the value-encoded GAs: Section, breed_section, the parameter checks,
PlanningGrid.from_free and Evolution.result."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np
import pytest

from hvff_gym.policies.ga import GAParams, GeislerParams, HermanuParams, SedighiParams, ValueParams
from hvff_gym.policies.ga.evolve import Evolution, GAResult, check_ga_params
from hvff_gym.policies.ga.grid import PlanningGrid
from hvff_gym.policies.ga.hermanu import transposed
from hvff_gym.policies.ga.values import Section, breed_section, decode, lines_between

ART = """
.....#..
..#..#..
..#.....
..####..
........
"""


def _free(art: str = ART) -> np.ndarray:
    return np.array([[ch == "." for ch in line] for line in art.split()], dtype=bool)


def _walk_cost(free: np.ndarray, cells: list[tuple[int, int]], penalty: float) -> float:
    """Blocked cells and length of a decoded path counted cell by cell (no prefix sums)."""
    visited = [cells[0]]
    for (r0, c0), (r1, c1) in itertools.pairwise(cells):
        assert r0 == r1 or c0 == c1, "decoded paths move along one axis at a time"
        n = max(abs(r1 - r0), abs(c1 - c0))
        dr, dc = np.sign(r1 - r0), np.sign(c1 - c0)
        visited += [(r0 + k * dr, c0 + k * dc) for k in range(1, n + 1)]
    blocked = sum(not free[r, c] for r, c in visited)
    return penalty * blocked + (len(visited) - 1)


def test_from_free_derives_prefix_sums_and_free_cells_read_only() -> None:
    free = _free()
    grid = PlanningGrid.from_free(free, 0.5, 0.1)
    assert grid.shape == free.shape and grid.cell_m == 0.5 and grid.margin_m == 0.1
    for r in range(free.shape[0]):
        for c in range(free.shape[1] + 1):
            assert grid.blocked_cumsum[r, c] == np.count_nonzero(~free[r, :c])
    assert {tuple(rc) for rc in grid.free_cells.tolist()} == set(
        zip(*np.nonzero(free), strict=True)
    )
    for a in (grid.free, grid.blocked_cumsum, grid.free_cells):
        assert not a.flags.writeable
    free[0, 0] = False  # the grid holds its own copy
    assert grid.free[0, 0]


def test_transposed_is_the_grid_of_the_transposed_mask() -> None:
    grid = PlanningGrid.from_free(_free(), 1.0, 0.1)
    flipped = transposed(grid)
    expected = PlanningGrid.from_free(_free().T, 1.0, 0.1)
    assert np.array_equal(flipped.free, expected.free)
    assert np.array_equal(flipped.blocked_cumsum, expected.blocked_cumsum)
    assert np.array_equal(flipped.free_cells, expected.free_cells)


@pytest.mark.parametrize(
    ("start", "goal"), [((0, 0), (4, 7)), ((4, 6), (0, 1)), ((2, 1), (2, 6)), ((0, 3), (1, 3))]
)
def test_section_costs_match_a_cell_by_cell_walk(
    start: tuple[int, int], goal: tuple[int, int]
) -> None:
    free = _free()
    grid = PlanningGrid.from_free(free, 1.0, 0.1)
    sec = Section(grid, lines_between(start[0], goal[0]), start[1], goal[1])
    genes = sec.initial(np.random.default_rng(3), 40, 0.5)
    costs, blocked = sec.costs(genes, 100.0)
    for g, cost, hits in zip(genes, costs, blocked, strict=True):
        assert cost == _walk_cost(free, sec.decode(g, transpose=False), 100.0)
        assert cost >= 100.0 * hits


def test_section_costs_of_geislers_single_row() -> None:
    """Start and goal in one row: Geisler's section is that one row (one gene)."""
    free = _free()
    grid = PlanningGrid.from_free(free, 1.0, 0.1)
    for col, expected in ((0, 0.0), (2, 100.0)):
        sec = Section(grid, np.array([3]), 4, col)
        cost, blocked = sec.costs(np.array([[col]]), 100.0)
        assert cost[0] == expected and blocked[0] == (expected > 0)
    assert decode(np.array([0]), np.array([3])) == [(3, 0)]


@dataclass(frozen=True)
class _Ops:
    crossover_rate: float = 0.9
    mutation_rate: float = 0.3
    shift_fraction: float = 0.5
    max_shift_cells: int = 2
    blocked_penalty: float = 100.0


def test_breed_section_keeps_the_ends_and_the_parents() -> None:
    grid = PlanningGrid.from_free(_free(), 1.0, 0.1)
    sec = Section(grid, lines_between(0, 4), 0, 7)
    pop = sec.initial(np.random.default_rng(0), 30, 0.5)
    first, second = pop[:15].copy(), pop[15:].copy()
    kids = breed_section(np.random.default_rng(1), first, second, sec, _Ops())
    assert np.array_equal(first, pop[:15]) and np.array_equal(second, pop[15:])
    assert np.all(kids[:, 0] == 0) and np.all(kids[:, -1] == 7)
    assert kids.min() >= 0 and kids.max() < grid.shape[1]
    assert not np.array_equal(kids, first)  # rates this high change some child


def test_breed_section_express_masks_without_changing_the_draws() -> None:
    grid = PlanningGrid.from_free(_free(), 1.0, 0.1)
    sec = Section(grid, lines_between(0, 4), 0, 7)
    pop = sec.initial(np.random.default_rng(0), 30, 0.5)
    first, second = pop[:15], pop[15:]
    express = np.arange(15) % 2 == 0
    rng_all, rng_masked = np.random.default_rng(5), np.random.default_rng(5)
    ops = _Ops(shift_fraction=1.0)  # no random-value mutation: the draws are the same count
    kids_all = breed_section(rng_all, first, second, sec, ops)
    kids_masked = breed_section(rng_masked, first, second, sec, ops, express)
    assert np.array_equal(kids_masked[~express], first[~express])
    assert np.array_equal(kids_masked[express], kids_all[express])
    assert rng_all.random() == rng_masked.random()


def test_ga_params_checks_name_the_class_and_field() -> None:
    with pytest.raises(ValueError, match=r"GeislerParams: mutation_rate must be in \[0, 1\]"):
        GeislerParams(mutation_rate=1.5)
    with pytest.raises(ValueError, match=r"SedighiParams: walk_fraction must be in \[0, 1\]"):
        SedighiParams(walk_fraction=-0.1)
    with pytest.raises(ValueError, match=r"HermanuParams: flip_rate must be in \[0, 1\]"):
        HermanuParams(flip_rate=2.0)
    with pytest.raises(ValueError, match="GeislerParams: max_shift_cells must be an integer"):
        GeislerParams(max_shift_cells=0)
    with pytest.raises(ValueError, match="GeislerParams: blocked_penalty must be a finite"):
        GeislerParams(blocked_penalty=0.0)
    with pytest.raises(ValueError, match="GeislerParams: elite must be in"):
        GeislerParams(elite=60)
    with pytest.raises(ValueError, match="SedighiParams: tournament_size"):
        SedighiParams(tournament_size=41)
    check_ga_params(SedighiParams(), ("crossover_rate", "walk_fraction"))  # valid: no error


def test_hermanu_defaults_are_geislers() -> None:
    g, h = GeislerParams(), HermanuParams()
    for f in dataclasses.fields(GeislerParams):
        assert getattr(h, f.name) == getattr(g, f.name), f.name


def test_the_gas_parameters_share_one_base() -> None:
    shared = [f.name for f in dataclasses.fields(GAParams)]
    assert shared == [
        "population_size",
        "generations",
        "stall_generations",
        "tournament_size",
        "crossover_rate",
        "elite",
        "blocked_penalty",
    ]
    assert issubclass(GeislerParams, ValueParams) and issubclass(HermanuParams, ValueParams)
    assert issubclass(SedighiParams, GAParams) and not issubclass(SedighiParams, ValueParams)
    # Siblings: ga-geisler refuses Hermanu's parameters (and the other way round).
    assert not issubclass(HermanuParams, GeislerParams)
    assert not issubclass(GeislerParams, HermanuParams)
    # Sedighi keeps its own defaults of the shared fields.
    s = SedighiParams()
    assert (s.population_size, s.generations, s.stall_generations) == (40, 100, 25)
    assert (s.crossover_rate, s.blocked_penalty, s.elite) == (0.8, 20.0, 2)
    # The shared checks name the class they run for.
    with pytest.raises(ValueError, match=r"HermanuParams: crossover_rate must be in \[0, 1\]"):
        HermanuParams(crossover_rate=1.5)
    with pytest.raises(ValueError, match=r"SedighiParams: elite must be in"):
        SedighiParams(elite=40)


def test_evolution_result_reports_the_best_chromosome() -> None:
    run = Evolution(
        population=np.zeros((3, 2)),
        costs=np.array([5.0, 2.0, 2.0]),
        blocked=np.array([0, 1, 0]),
        generations_run=7,
    )
    assert run.result([(0, 0), (1, 1)]) == GAResult([(0, 0), (1, 1)], False, 2.0, 7)
    run = Evolution(np.zeros((2, 2)), np.array([1.0, 3.0]), np.array([0, 4]), 0)
    assert run.result([]) == GAResult([], True, 1.0, 0)
