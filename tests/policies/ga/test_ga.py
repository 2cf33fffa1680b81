"""The GA baselines: Geisler's encoding limits, Sedighi's success, determinism, the policy."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs import env_id, unwrap
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.ga import (
    GeislerParams,
    SedighiGAPolicy,
    SedighiParams,
    monotone_path_exists,
    plan_geisler,
    plan_sedighi,
    planning_grid,
)
from hvff_gym.policies.ga.grid import PlanningGrid
from hvff_gym.policies.rollout import rollout


def _problem(name: str) -> tuple[PlanningGrid, tuple[int, int], tuple[int, int]]:
    env = gym.make(env_id(name))
    ws = unwrap(env).workspace
    grid = planning_grid(unwrap(env).known_map)
    return grid, grid.cell_of((ws.start.x, ws.start.y)), grid.cell_of((ws.goal.x, ws.goal.y))


def test_geisler_feasible_on_spset01_most_seeds() -> None:
    grid, s, g = _problem("SPSet01")
    found = sum(plan_geisler(grid, s, g, np.random.default_rng(k)).feasible for k in range(8))
    assert found >= 6


@pytest.mark.parametrize("name", ["SPSet02", "SPSet05"])
def test_geisler_never_feasible_without_monotone_path(name: str) -> None:
    grid, s, g = _problem(name)
    assert not monotone_path_exists(grid, s, g)
    params = GeislerParams(generations=40)
    for k in range(3):
        result = plan_geisler(grid, s, g, np.random.default_rng(k), params)
        assert not result.feasible
        rows = [c[0] for c in result.cells]
        assert all(b >= a for a, b in itertools.pairwise(rows))  # y-monotone


@pytest.mark.slow
@pytest.mark.parametrize("name", ["SPSet02", "SPSet05"])
def test_sedighi_feasible_most_seeds(name: str) -> None:
    grid, s, g = _problem(name)
    found = sum(plan_sedighi(grid, s, g, np.random.default_rng(k)).feasible for k in range(8))
    assert found >= 5


def test_sedighi_deterministic_per_seed() -> None:
    grid, s, g = _problem("SPSet02")
    a = plan_sedighi(grid, s, g, np.random.default_rng(3))
    b = plan_sedighi(grid, s, g, np.random.default_rng(3))
    assert a == b


def test_params_validate() -> None:
    with pytest.raises(ValueError, match="elite"):
        SedighiParams(elite=100)
    with pytest.raises(ValueError, match="mutation_rate"):
        GeislerParams(mutation_rate=2.0)


def test_policy_registered_and_reaches_goal() -> None:
    assert {"ga-geisler", "ga-sedighi"} <= set(SCRIPTED_POLICIES)
    env = gym.make(env_id("SPSet02"))
    policy = SedighiGAPolicy.from_env(env)
    run = rollout(env, policy, seed=1)  # the env's start jitter and the GA's run: seed 1
    assert policy.plan_feasible and policy.planned_path.shape[1] == 2
    assert policy.generations_run > 0 and policy.planning_time_s > 0
    assert run.info["is_success"] and run.outcome == "success"


@pytest.mark.slow
def test_reset_seed_seeds_the_ga_run() -> None:
    env = gym.make(env_id("SPSet02"))
    obs, info = env.reset(seed=0)  # one start: only the GA's seed differs below
    policy = SedighiGAPolicy.from_env(env)

    def planned(**seed: int) -> np.ndarray:
        policy.reset(obs, info, **seed)
        return policy.planned_path.copy()

    first = planned(seed=1)
    np.testing.assert_array_equal(planned(seed=1), first)
    assert not np.array_equal(planned(seed=2), first)  # another seed, another GA run
    np.testing.assert_array_equal(planned(), planned(seed=2))  # None: the last seed again
    fresh = SedighiGAPolicy.from_env(env)
    fresh.reset(obs, info)
    np.testing.assert_array_equal(fresh.planned_path, planned(seed=0))  # 0 at first


def test_the_deprecated_seed_method_still_seeds_the_next_run() -> None:
    env = gym.make(env_id("SPSet02"))
    obs, info = env.reset(seed=0)
    old, new = SedighiGAPolicy.from_env(env), SedighiGAPolicy.from_env(env)
    with pytest.deprecated_call(match=r"reset\(observation, info, seed=s\)"):
        old.seed(3)
    old.reset(obs, info)
    new.reset(obs, info, seed=3)
    np.testing.assert_array_equal(old.planned_path, new.planned_path)
