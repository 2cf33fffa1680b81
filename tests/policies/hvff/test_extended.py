"""``hvff`` (HVFFPolicy): the grid survey, Step III along the way, the safe virtual obstacle,
T_nso from the way; measured on the trap families against ``hvff-literal``."""

from __future__ import annotations

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401  (registers the envs)
from hvff_gym.bench.families import family_workspace
from hvff_gym.planning import DEFAULT_MARGIN_M
from hvff_gym.policies import HVFFExtensions, HVFFLiteralPolicy, HVFFPolicy
from hvff_gym.policies.hvff.vgc_greedy import greedy_virtual_goal_chain
from hvff_gym.policies.rollout import rollout


def _env(family: str, seed: int) -> gym.Env:
    return gym.make("HVFF-Custom-v0", workspace=family_workspace(family, seed))


@pytest.mark.parametrize(
    "family", ["convex", "wall-corner", "split-u", "deflect", "dead-end", "frame-clip", "narrow"]
)
def test_hvff_escapes_where_the_literal_reading_times_out(family: str) -> None:
    env = _env(family, 0)
    assert rollout(env, HVFFPolicy.from_env(env), seed=0).outcome == "success"


def test_literal_reading_is_trapped_by_a_face_on_bar() -> None:
    env = _env("convex", 0)
    assert rollout(env, HVFFLiteralPolicy.from_env(env), seed=0).outcome == "timeout"


def test_survey_flags_the_bar_and_places_goals_and_a_safe_obstacle() -> None:
    env = _env("convex", 0)
    policy = HVFFPolicy.from_env(env)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info, seed=0)
    plan = policy.plan
    assert plan is not None and plan.i_ls == 1 and len(plan.virtual_goals) >= 1
    assert plan.virtual_obstacle is not None
    assert policy.plan_ms and max(policy.plan_ms) < 500.0


def test_virtual_obstacle_never_seals_the_dead_end_corridor() -> None:
    env = _env("dead-end", 0)
    policy = HVFFPolicy.from_env(env)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info, seed=0)
    plan = policy.plan
    assert plan is not None and plan.virtual_goals
    if plan.virtual_obstacle is not None:
        cells = policy.survey.cells_near(
            plan.virtual_obstacle.segment, policy.planning_map.robot_radius_m
        )
        assert policy.survey.connected(plan.robot, plan.virtual_goals[0], cells)


def test_extensions_validate() -> None:
    with pytest.raises(ValueError, match="stall_s"):
        HVFFExtensions(stall_s=0.0)
    with pytest.raises(TypeError, match="HVFFExtensions"):
        HVFFPolicy(_env("convex", 0).unwrapped.known_map, extensions="all")  # type: ignore


def _reset(policy: HVFFPolicy, env: gym.Env) -> tuple[tuple[float, float], tuple[float, float]]:
    obs, info = env.reset(seed=0)
    policy.reset(obs, info, seed=0)
    x, y, _ = info["pose"]
    gx, gy = info["goal"]
    return (float(x), float(y)), (float(gx), float(gy))


def test_shortest_chain_off_plans_the_papers_greedy_chain() -> None:
    # Fig. 3a: the shortest chain rounds the star's lower-right points, the greedy chain (on
    # the first perimeters, legs at the radius + 0.2 m; a tie of detours, so
    # counter-clockwise) its left and upper-left ones.
    env = gym.make("HVFF-Fig3a-Star-v0", start_jitter_m=0.0, heading_jitter_deg=0.0)
    shortest = HVFFPolicy.from_env(env)
    robot, goal = _reset(shortest, env)
    greedy = HVFFPolicy.from_env(env, extensions=HVFFExtensions(shortest_chain=False))
    _reset(greedy, env)
    assert shortest.plan is not None and greedy.plan is not None
    first = greedy_virtual_goal_chain(next(greedy.chain_perimeters()), robot, goal)
    assert first is not None
    assert greedy.plan.virtual_goals == first.virtual_goals
    assert all(y > x for x, y in greedy.plan.virtual_goals)  # above the diagonal robot-goal
    assert all(y < x for x, y in shortest.plan.virtual_goals)  # below it


@pytest.mark.parametrize("fallback", [True, False])
def test_grid_fallback_from_the_second_stall_unless_switched_off(fallback: bool) -> None:
    # Fig. 3a has no narrow opening (T_nso = 0), so a plan's goals are the chain or the path.
    env = gym.make("HVFF-Fig3a-Star-v0", start_jitter_m=0.0, heading_jitter_deg=0.0)
    policy = HVFFPolicy.from_env(env, extensions=HVFFExtensions(grid_fallback=fallback))
    robot, goal = _reset(policy, env)
    chain = policy._chain(robot, goal)
    grid = policy._grid_goals(robot, goal, DEFAULT_MARGIN_M)
    assert chain is not None and grid is not None and chain != grid
    policy._replan(robot, goal, "stall")  # the first stall re-plans with the chain
    assert policy.plan is not None and list(policy.plan.virtual_goals) == chain
    policy._replan(robot, goal, "stall")  # the second: the grid path, if the fallback is on
    assert list(policy.plan.virtual_goals) == (grid if fallback else chain)
