"""``vgraph-vff``: VFF along the known map's shortest visibility-graph path."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.planning.visibility import FreeSpace
from hvff_gym.policies import SCRIPTED_POLICIES, VFFPolicy, VGraphVFFParams, VGraphVFFPolicy
from hvff_gym.policies.base import PlanSummary, Track, declared_track
from hvff_gym.policies.rollout import rollout
from hvff_gym.workspace import Workspace, load_workspace

SEEDS = (0, 1, 2)


def test_it_is_registered_on_the_known_map_track() -> None:
    assert SCRIPTED_POLICIES["vgraph-vff"] is VGraphVFFPolicy
    assert declared_track(VGraphVFFPolicy) == Track("known-map", "global")


def test_it_reaches_the_goal_where_the_straight_line_is_blocked() -> None:
    env = gym.make("HVFF-Fig2-UTrap-v0")
    ws = env.unwrapped.workspace
    sight = FreeSpace([o.polygon for o in ws.obstacles], ws.size_m, 0.5 * ws.robot_diameter_m)
    assert not sight.is_visible((ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
    policy, vff = VGraphVFFPolicy.from_env(env), VFFPolicy.from_env(env)
    for seed in SEEDS:
        run = rollout(env, policy, seed=seed)
        assert run.outcome == "success", seed
        assert run.steps < 400, seed  # the oracle-like detour, not a wander: ~300 steps
        # Round one of the U's two outer corners: two vertices, then the goal itself.
        assert len(policy.vertices) == 2 and run.plans == (policy.plan_summary(),)
        assert 0 < run.counters["planner_steps"] < run.steps
        assert run.counters == {"planner_steps": run.counters["planner_steps"]}
    # Plain VFF, in the same 400 steps from the same start, comes to rest in the U.
    stuck = rollout(env, vff, seed=0, max_steps=400)
    assert stuck.outcome == "timeout" and stuck.info["distance_to_goal"] > 4.0


def test_it_reaches_the_goal_on_the_hardest_table_2_workspace() -> None:
    env = gym.make("HVFF-SPSet08-v0")
    policy = VGraphVFFPolicy.from_env(env)
    runs = [rollout(env, policy, seed=seed) for seed in SEEDS]
    assert [r.outcome for r in runs] == ["success"] * len(SEEDS)
    assert all(len(r.plans[0].virtual_goals) >= 3 for r in runs)


def test_it_follows_the_shortest_chain_where_hvff_literal_walks_the_greedy_one() -> None:
    # SPSet04: hvff-literal's plan has virtual goals and no virtual obstacle, so the two
    # differ only in the chain: vgraph-vff's is the visibility graph's shortest path (what
    # `hvff` plans with HVFFExtensions.shortest_chain), hvff-literal's the paper's greedy
    # backtracking, which skirts each obstacle in the way and is longer there.
    from hvff_gym.policies import HVFFLiteralPolicy
    from hvff_gym.policies.hvff.vgc import virtual_goal_chain

    env = gym.make("HVFF-SPSet04-v0")
    vgraph, literal = VGraphVFFPolicy.from_env(env), HVFFLiteralPolicy.from_env(env)
    a = rollout(env, vgraph, seed=0, max_steps=300)
    b = rollout(env, literal, seed=0, max_steps=300)
    assert literal.plan is not None and literal.plan.virtual_obstacle is None
    start, goal = literal.plan.robot, literal.plan.goal  # the same start: the same seed
    shortest = virtual_goal_chain(vgraph.graph, start, goal)
    assert shortest is not None and a.plans[0].virtual_goals == shortest.virtual_goals
    greedy = literal.plan.virtual_goals
    assert greedy != shortest.virtual_goals

    def length_m(goals: tuple) -> float:
        path = np.array([start, *goals, goal])
        return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())

    assert length_m(greedy) > 1.1 * length_m(shortest.virtual_goals)
    assert not np.array_equal(a.poses, b.poses)


def _partial() -> Workspace:
    """Fig2-UTrap with an unknown box across the path's last leg, left of the U."""
    d = load_workspace("Fig2-UTrap").to_dict()
    d["name"] = "Fig2-UTrap-Partial"
    box = [[6.2, 11.8], [7.6, 11.8], [7.6, 12.2], [6.2, 12.2]]
    d["obstacles"].append({"vertices": box, "known": False})
    return Workspace.from_dict(d)


def test_on_a_partial_map_it_plans_on_the_known_part_and_senses_the_rest() -> None:
    full_env, partial_env = NavigationEnv(load_workspace("Fig2-UTrap")), NavigationEnv(_partial())
    on_full, on_partial = VGraphVFFPolicy.from_env(full_env), VGraphVFFPolicy.from_env(partial_env)
    for seed in (0, 2):  # these starts go round the U's left side, past the unknown box
        full = rollout(full_env, on_full, seed=seed)
        partial = rollout(partial_env, on_partial, seed=seed)
        assert on_partial.vertices == on_full.vertices  # the unknown box is not on its map
        assert partial.outcome == "success", seed
        assert partial.steps > full.steps + 10, seed  # it met the box and drove round it


def test_with_the_map_hidden_it_is_vff() -> None:
    env = NavigationEnv(load_workspace("SPSet08").with_map_hidden())
    policy = VGraphVFFPolicy.from_env(env)
    run = rollout(env, policy, seed=4, max_steps=300)
    plain = rollout(env, VFFPolicy.from_env(env), seed=4, max_steps=300)
    np.testing.assert_array_equal(run.poses, plain.poses)
    assert policy.vertices == () and run.counters == {"planner_steps": 0}
    assert run.plans == (PlanSummary(),)


def test_a_new_goal_is_planned_for() -> None:
    env = gym.make("HVFF-Fig2-UTrap-v0")
    policy = VGraphVFFPolicy.from_env(env)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info, seed=0)
    assert len(policy.vertices) == 2
    moved = {**info, "goal": np.array([8.0, 4.0])}  # in sight below the U: no vertex
    assert policy.current_target(obs, moved) == (8.0, 4.0) and policy.vertices == ()


def test_the_parameters_are_validated() -> None:
    assert VGraphVFFParams().vertex_reached_m == 0.5  # hvff-literal's
    for bad in ({"vertex_reached_m": 0.0}, {"vertex_clearance_m": -1.0}):
        with pytest.raises(ValueError, match="VGraphVFFParams"):
            VGraphVFFParams(**bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="sight_check_every must be an int >= 1"):
        VGraphVFFParams(sight_check_every=0)
    with pytest.raises(TypeError, match="must be a VGraphVFFParams"):
        VGraphVFFPolicy.from_env(gym.make("HVFF-SPSet01-v0"), params={"vertex_reached_m": 1})
