"""PathFollowerPolicy, the oracle: it reaches every shipped goal without contact, its plan is
short and feasible, it sees unknown obstacles, handles starts and goals near walls, and is
deterministic."""

from __future__ import annotations

import math
from typing import Any, cast

import gymnasium as gym
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

import hvff_gym
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.policies.base import Policy
from hvff_gym.policies.oracle import DEFAULT_MARGIN_M, PathFollowerPolicy
from hvff_gym.policies.rollout import rollout

TRIALS = 15
LENGTH_TOLERANCE = 0.15
"""The driven path may differ from the planned one by this fraction (the brief's ~15 %).
Measured on every shipped workspace: the driven path is 1-3 % *shorter* (the episode ends
0.3 m before the goal, and the tracker rounds corners)."""


def _workspace(obstacles: list[dict[str, Any]]) -> hvff_gym.Workspace:
    return hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "Room",
            "size_m": [10.0, 10.0],
            "start": {"x": 2.0, "y": 2.0, "heading_deg": 0.0},
            "goal": {"x": 8.0, "y": 8.0},
            "obstacles": obstacles,
        }
    )


UNKNOWN_BLOCK = _workspace(
    [{"vertices": [[3.5, 3.5], [6.5, 3.5], [6.5, 6.5], [3.5, 6.5]], "known": False}]
)
"""A block on the straight start-goal line that is on no map."""
NARROW_GAP = _workspace(
    [
        {"vertices": [[0.0, 4.9], [4.6, 4.9], [4.6, 5.1], [0.0, 5.1]]},
        {"vertices": [[5.4, 4.9], [10.0, 4.9], [10.0, 5.1], [5.4, 5.1]]},
    ]
)
"""A wall with a 0.8 m gap: passable by the 0.5 m robot, not with 0.25 m margins."""


def unwrap(env: gym.Env) -> NavigationEnv:
    return cast(NavigationEnv, env.unwrapped)


def run_episode(
    env: gym.Env,
    policy: PathFollowerPolicy,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
) -> tuple[dict[str, Any], bool, np.ndarray]:
    """One episode: its last info, whether any step had a contact, and the poses driven."""
    run = rollout(env, policy, seed=seed, options=options)
    return run.info, run.collided, run.poses


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_oracle_reaches_every_shipped_goal_without_contact(name: str) -> None:
    env = gym.make(f"HVFF-{name}-v0")
    oracle = PathFollowerPolicy.from_env(env)
    failures = []
    for k in range(TRIALS):
        info, collided, _ = run_episode(env, oracle, seed=k)
        if collided or not info["is_success"]:
            failures.append((k, info["is_success"], collided, info["pose"]))
        plan = oracle.plan
        assert plan.margin_m == DEFAULT_MARGIN_M and not plan.start_connected
        driven, planned = info["path_length_m"], oracle.planned_length_m
        assert abs(driven - planned) <= LENGTH_TOLERANCE * planned, (k, driven, planned)
        # It kept most of its margin: the tracker cuts corners by less than 0.03 m.
        assert info["min_clearance_m"] > DEFAULT_MARGIN_M - 0.05, (k, info["min_clearance_m"])
    assert not failures, f"{name}: failed trials (seed, success, collided, pose): {failures}"


def test_oracle_sees_unknown_obstacles() -> None:
    env = NavigationEnv(UNKNOWN_BLOCK)
    assert not env.known_map.obstacles  # nothing on the robot's map
    oracle = PathFollowerPolicy.from_env(env)
    info, collided, _ = run_episode(env, oracle, seed=0)
    assert info["is_success"] and not collided
    block = shapely.box(3.5, 3.5, 6.5, 6.5)
    clearance = block.distance(LineString(oracle.planned_path))
    assert clearance > UNKNOWN_BLOCK.robot_radius_m + DEFAULT_MARGIN_M - 0.005
    assert oracle.planned_length_m > math.dist((2.0, 2.0), (8.0, 8.0)) + 0.5


@pytest.mark.parametrize(
    "options",
    [
        {"start": (0.3, 5.0, 180.0), "goal": (9.7, 5.0)},  # start and goal against walls
        {"start": (0.3, 0.3, 225.0), "goal": (9.7, 9.7)},  # start in a corner, facing it
        {"start": (3.2, 5.0, 0.0), "goal": (6.8, 5.0)},  # both touching the hidden block
    ],
)
def test_start_and_goal_inside_the_margin_are_connected(options: dict[str, Any]) -> None:
    env = NavigationEnv(UNKNOWN_BLOCK)
    oracle = PathFollowerPolicy.from_env(env)
    info, collided, _ = run_episode(env, oracle, options=options)
    assert info["is_success"] and not collided
    plan = oracle.plan
    assert plan.start_connected and plan.goal_connected
    assert plan.margin_m == DEFAULT_MARGIN_M  # connected, not planned with a smaller margin
    assert info["goal"] == options["goal"]


def test_margin_is_shrunk_when_nothing_passes_at_the_requested_one() -> None:
    env = NavigationEnv(NARROW_GAP)
    oracle = PathFollowerPolicy.from_env(env)
    info, collided, _ = run_episode(env, oracle, seed=0)
    assert info["is_success"] and not collided
    assert oracle.plan.margin_m == DEFAULT_MARGIN_M / 2
    assert oracle.plan.requested_margin_m == DEFAULT_MARGIN_M
    with pytest.raises(ValueError, match=r"keeps margin_m=0\.25"):
        shortest_feasible_length_m(NARROW_GAP.scene(), (2.0, 2.0), (8.0, 8.0))
    assert (
        shortest_feasible_length_m(NARROW_GAP.scene(), (2.0, 2.0), (8.0, 8.0), margin_m=0.1) > 8.0
    )


def test_two_runs_with_the_same_seed_are_bitwise_identical() -> None:
    trajectories = []
    for _ in range(2):
        env = gym.make("HVFF-SPSet08-v0")
        _, _, poses = run_episode(env, PathFollowerPolicy.from_env(env), seed=4)
        trajectories.append(poses)
    np.testing.assert_array_equal(trajectories[0], trajectories[1])


def test_interface_and_name() -> None:
    env = gym.make("HVFF-SPSet01-v0")
    oracle = PathFollowerPolicy.from_env(env)
    assert oracle.name == "oracle"
    assert isinstance(oracle, Policy)
    assert oracle.workspace is unwrap(env).workspace
    obs, info = env.reset(seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        oracle.act(obs, info)
    oracle.reset(obs, info)
    action = oracle.act(obs, info)
    assert action.dtype == np.float32 and action.shape == (2,)
    assert env.action_space.contains(action)


def test_constructor_rejects_a_foreign_workspace_and_env() -> None:
    env = NavigationEnv("SPSet01")
    with pytest.raises(ValueError, match="does not match the known map"):
        PathFollowerPolicy(env.known_map, hvff_gym.load_workspace("SPSet02"))
    with pytest.raises(ValueError, match="margin_m"):
        PathFollowerPolicy(env.known_map, env.workspace, margin_m=-0.1)
    with pytest.raises(TypeError, match="NavigationEnv"):
        PathFollowerPolicy.from_env(gym.make("CartPole-v1"))


def test_overlay_draws_the_plan() -> None:
    env = gym.make("HVFF-SPSet05-v0", render_mode="rgb_array")
    oracle = PathFollowerPolicy.from_env(env)
    assert rollout(env, oracle, seed=0, max_steps=30).steps == 30
    plain = env.render()
    unwrap(env).add_overlay(oracle.draw)
    drawn = env.render()
    assert plain is not None and drawn is not None
    changed = np.any(plain != drawn, axis=2)
    assert changed.sum() > 1000  # a 6 px band along a ~22 m path
    # The band passes over the plan's midpoint.
    mid = oracle.tracker.point_at(0.5 * oracle.planned_length_m)
    col, row = unwrap(env)._renderer.to_px(mid)  # the env's renderer, created by render()
    assert changed[row - 3 : row + 4, col - 3 : col + 4].any()
