"""The shared GA loop: elitism, the stall stop, the parents' draw order, pinned GA runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs import env_id
from hvff_gym.policies.ga import plan_geisler, plan_sedighi, planning_grid
from hvff_gym.policies.ga.evolve import GAResult, evolve, tournament


@dataclass(frozen=True)
class Sizes:
    population_size: int = 8
    generations: int = 12
    stall_generations: int = 3
    tournament_size: int = 2
    elite: int = 2


class Toy:
    """Chromosomes are floats, cost ``|x - 3|``; records what the loop hands it."""

    def __init__(self, blocked: int = 0, flat: bool = False) -> None:
        self.blocked, self.flat = blocked, flat
        self.best_costs: list[float] = []
        self.parents: list[tuple[np.ndarray, np.ndarray]] = []
        self.costs_seen: list[np.ndarray] = []

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        return np.linspace(-5.0, 10.0, 8)

    def evaluate(self, pop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        costs = np.ones_like(pop) if self.flat else np.abs(pop - 3.0)
        self.best_costs.append(float(costs.min()))
        self.costs_seen.append(costs)
        return costs, np.full(pop.shape[0], self.blocked)

    def breed(
        self, rng: np.random.Generator, pop: np.ndarray, first: np.ndarray, second: np.ndarray
    ) -> np.ndarray:
        self.parents.append((first, second))
        return 0.5 * (pop[first] + pop[second]) + rng.normal(0.0, 0.5, first.shape[0])

    def survivors(self, pop: np.ndarray, elite: np.ndarray, kids: np.ndarray) -> np.ndarray:
        return np.concatenate([pop[elite], kids])


def test_elitism_keeps_the_best_cost_from_ever_rising() -> None:
    toy = Toy()
    run = evolve(toy, np.random.default_rng(0), Sizes(stall_generations=100))
    assert run.generations_run == 12 and len(toy.best_costs) == 13
    assert all(b <= a for a, b in zip(toy.best_costs, toy.best_costs[1:], strict=False))
    # linspace(-5, 10, 8): -5 + 4 * 15/7 = 3.571 is nearest 3, so the initial best is 0.571.
    assert toy.best_costs[0] == pytest.approx(abs(-5.0 + 15.0 * 4 / 7 - 3.0))
    assert toy.best_costs[-1] < toy.best_costs[0]
    assert run.population.shape == (8,) and run.best == int(np.argmin(run.costs))


def test_stall_stop_needs_a_feasible_best() -> None:
    feasible = evolve(Toy(flat=True), np.random.default_rng(0), Sizes())
    assert feasible.generations_run == 3  # no improvement: stops after stall_generations
    blocked = evolve(Toy(flat=True, blocked=1), np.random.default_rng(0), Sizes())
    assert blocked.generations_run == 12  # infeasible: runs every generation


@pytest.mark.parametrize("pairing", ["halves", "interleaved"])
def test_parents_are_drawn_in_the_pairings_order(pairing: str) -> None:
    toy = Toy()
    evolve(toy, np.random.default_rng(5), Sizes(generations=1), pairing=pairing)  # type: ignore[arg-type]
    ((first, second),) = toy.parents
    replay = np.random.default_rng(5)  # Toy.initial draws nothing
    costs = toy.costs_seen[0]
    if pairing == "halves":
        expected = (tournament(replay, costs, 2, 6), tournament(replay, costs, 2, 6))
    else:
        winners = tournament(replay, costs, 2, 12)
        expected = (winners[0::2], winners[1::2])
    assert np.array_equal(first, expected[0]) and np.array_equal(second, expected[1])


def test_unknown_pairing_is_refused() -> None:
    with pytest.raises(ValueError, match="pairing must be one of"):
        evolve(Toy(), np.random.default_rng(0), Sizes(), pairing="random")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("planner", "name", "seed", "cost", "generations", "n_cells"),
    [
        (plan_geisler, "SPSet01", 0, 144.0, 124, 94),
        (plan_geisler, "Fig2-UTrap", 1, 106.0, 87, 78),
        (plan_sedighi, "SPSet02", 2, 87.48486481561207, 92, 4),
        (plan_sedighi, "Fig3a-Star", 1, 83.8844389345739, 51, 3),
    ],
)
def test_ga_runs_are_bitwise_those_before_the_shared_loop(
    planner: Callable[..., GAResult],
    name: str,
    seed: int,
    cost: float,
    generations: int,
    n_cells: int,
) -> None:
    # Pinned from the GAs' own loops (before evolve.py): the shared loop draws in their order.
    env = gym.make(env_id(name))
    ws = env.unwrapped.workspace  # type: ignore[attr-defined]
    grid = planning_grid(env.unwrapped.known_map)  # type: ignore[attr-defined]
    start, goal = grid.cell_of((ws.start.x, ws.start.y)), grid.cell_of((ws.goal.x, ws.goal.y))
    result = planner(grid, start, goal, np.random.default_rng(seed))
    assert result.feasible
    assert (result.cost, result.generations_run, len(result.cells)) == (cost, generations, n_cells)
