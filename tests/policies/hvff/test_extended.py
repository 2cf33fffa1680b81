"""``hvff`` (HVFFPolicy): the grid survey, Step III along the way, the safe virtual obstacle,
T_nso from the way; measured on the trap families against ``hvff-literal``."""

from __future__ import annotations

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401  (registers the envs)
from hvff_gym.bench.families import family_workspace
from hvff_gym.policies import HVFFExtensions, HVFFLiteralPolicy, HVFFPolicy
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
