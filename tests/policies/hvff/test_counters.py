"""The HVFF policies' per-episode counters and plan history (``episode_counters``,
``plan_history``), which the benchmark reports: how often each extension fired."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # registers the envs
from hvff_gym.bench.families import family_workspace
from hvff_gym.policies import HVFFExtensions, HVFFLiteralPolicy, HVFFPlusPolicy, HVFFPolicy
from hvff_gym.policies.rollout import rollout

KEYS = ["replans", "stalls", "sensed_replans", "fallback_steps", "planner_steps"]
PLUS_KEYS = [*KEYS[:3], "sighted_holds", "vo_refusals", *KEYS[3:]]


def _steered(
    env: gym.Env, policy: HVFFLiteralPolicy, seed: int, max_steps: int = 3000
) -> tuple[int, int]:
    """Run an episode by hand; the steps, and those whose VFF target was not the real goal
    (read from the VFF state, independently of the counters)."""
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info, seed=seed)
    steps = toward_planner = 0
    for _ in range(max_steps):
        action = policy.act(obs, info)
        steps += 1
        assert policy.state is not None
        toward_planner += tuple(policy.state.target) != tuple(map(float, info["goal"]))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return steps, toward_planner


def test_literal_counts_its_planner_steps_and_plans_once() -> None:
    env = gym.make("HVFF-Fig3a-Star-v0")
    policy = HVFFLiteralPolicy.from_env(env)
    steps, toward_planner = _steered(env, policy, seed=0)
    counters = policy.episode_counters()
    assert list(counters) == KEYS
    assert counters["planner_steps"] == toward_planner
    assert 0 < toward_planner < steps  # the virtual goals first, the real goal last
    assert (counters["replans"], counters["stalls"], counters["sensed_replans"]) == (0, 0, 0)
    assert counters["fallback_steps"] == 0
    history = policy.plan_history()
    assert history == [policy.plan_summary()]
    assert len(history[0].virtual_goals) >= 1 and history[0].virtual_obstacle_segment is not None


@pytest.mark.parametrize("fallback", [True, False])
def test_forced_stalls_count_and_the_fallback_steers_only_when_on(fallback: bool) -> None:
    # A stall is < 0.5 m of progress in stall_s; at 0.5 s (the robot covers at most 0.25 m
    # in it) every target stalls, so re-plans come one after the other, up to max_replans.
    env = gym.make("HVFF-Fig3a-Star-v0")
    ext = HVFFExtensions(stall_s=0.5, grid_fallback=fallback)
    policy = HVFFPolicy.from_env(env, extensions=ext)
    steps, toward_planner = _steered(env, policy, seed=0)
    c = policy.episode_counters()
    assert list(c) == KEYS
    assert c["stalls"] >= 2 and c["replans"] >= c["stalls"]
    assert c["replans"] <= ext.max_replans and c["sensed_replans"] == 0
    assert c["planner_steps"] == toward_planner <= steps
    if fallback:
        assert 0 < c["fallback_steps"] <= c["planner_steps"]
    else:
        assert c["fallback_steps"] == 0
    # Every plan adopted, in order: the first, then one per re-plan.
    history = policy.plan_history()
    assert len(history) == 1 + c["replans"]
    assert history[-1] == policy.plan_summary()


def test_counters_reset_with_the_episode() -> None:
    env = gym.make("HVFF-Fig3a-Star-v0")
    policy = HVFFPolicy.from_env(env, extensions=HVFFExtensions(stall_s=0.5))
    rollout(env, policy, seed=0)
    assert policy.episode_counters()["replans"] >= 2
    obs, info = env.reset(seed=1)
    policy.reset(obs, info, seed=1)
    assert policy.episode_counters() == dict.fromkeys(KEYS, 0)
    assert len(policy.plan_history()) == 1


def test_on_spset04_the_grid_fallback_is_replaced_by_t_nso_and_never_steers() -> None:
    # SPSet04, trial 1 (reset(seed=1)): three stalls, measured. From the second on the
    # re-plan takes the grid path, but the way crosses one of the 1.2 m gaps between the
    # bars (a narrow opening, T_nso = 1), and T_nso's chains to and from its aligning goals
    # replace the path: no step steers toward a grid-path goal. (So on Table 2, 15 trials,
    # the fallback never steered: fallback_steps was 0 in all 105 hvff episodes.)
    env = gym.make("HVFF-SPSet04-v0")
    policy = HVFFPolicy.from_env(env)
    run = rollout(env, policy, seed=1)
    assert run.outcome == "success"
    c = policy.episode_counters()
    assert (c["replans"], c["stalls"], c["fallback_steps"]) == (3, 3, 0)
    assert policy.plan is not None and policy.plan.t_nso == 1 and policy.plan.grid_fallback == ()
    assert len(policy.plan_history()) == 4


def test_hvff_plus_counts_its_sensed_replans() -> None:
    # Tuning seed 52 of the dead-end family, map hidden: the sensed map calls re-plans
    # before any stall (tests/policies/hvff/test_plus.py).
    env = gym.make("HVFF-Custom-v0", workspace=family_workspace("dead-end", 52).with_map_hidden())
    policy = HVFFPlusPolicy.from_env(env)
    run = rollout(env, policy, seed=0)
    assert run.outcome == "success"
    c = policy.episode_counters()
    assert list(c) == PLUS_KEYS
    assert c["sensed_replans"] == policy.sensed_replans >= 3
    assert len(policy.plan_history()) == 1 + c["replans"] + c["sensed_replans"]
    assert np.isfinite(c["planner_steps"]) and c["planner_steps"] > 0


def test_hvff_plus_counts_how_often_its_sight_and_descent_rules_fired() -> None:
    # The hidden SPSet05, trial 7: without the two rules the robot left a virtual goal for
    # the goal across an unknown box's corner and hit it; with them it holds the virtual
    # goal until the next target is in sight, and a virtual obstacle size was refused.
    from hvff_gym.policies import StallParams

    env = gym.make("HVFF-Custom-v0", workspace=hvff_gym.load_workspace("SPSet05").with_map_hidden())
    policy = HVFFPlusPolicy.from_env(env)
    run = rollout(env, policy, seed=7)
    assert run.outcome == "success"
    c = policy.episode_counters()
    assert list(c) == PLUS_KEYS
    assert c["sighted_holds"] > 0 and c["vo_refusals"] > 0
    assert run.counters["sighted_holds"] == c["sighted_holds"]
    off = HVFFPlusPolicy.from_env(env, stall=StallParams(sighted_reach=False, vo_descent=False))
    run = rollout(env, off, seed=7)
    assert run.outcome == "collision"
    assert (off.sighted_holds, off.vo_refusals) == (0, 0)
    obs, info = env.reset(seed=1)
    policy.reset(obs, info, seed=1)
    assert policy.episode_counters() == dict.fromkeys(PLUS_KEYS, 0)
