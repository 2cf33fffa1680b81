"""HVFF-Random-v0: a new procedural workspace per reset, the same one per seed."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym import ProceduralParams, generate_workspace
from hvff_gym.envs import RANDOM_ENV_ID, random_max_episode_steps
from hvff_gym.planning import cspace


def test_made_with_a_step_limit_for_the_field() -> None:
    # The registered spec cannot know the limit: it depends on procedural.size_m.
    assert gym.spec(RANDOM_ENV_ID).max_episode_steps is None
    env = gym.make(RANDOM_ENV_ID)
    # 3 x the 16 m field's diagonal (22.6 m) at 0.25 m/s, in 0.1 s steps, rounded up.
    assert env.spec is not None
    assert env.spec.max_episode_steps == random_max_episode_steps() == 2800
    assert env.unwrapped.max_episode_steps == 2800


def test_same_seed_same_workspace_and_start_across_instances() -> None:
    a, b = gym.make(RANDOM_ENV_ID), gym.make(RANDOM_ENV_ID)
    obs_a, info_a = a.reset(seed=5)
    obs_b, info_b = b.reset(seed=5)
    assert a.unwrapped.workspace == b.unwrapped.workspace
    np.testing.assert_array_equal(obs_a, obs_b)
    assert info_a["pose"] == info_b["pose"]
    # The seed in info rebuilds the workspace outside the env.
    assert generate_workspace(info_a["workspace_seed"]) == a.unwrapped.workspace


def test_seeds_and_successive_resets_give_new_workspaces() -> None:
    env = gym.make(RANDOM_ENV_ID)
    seen = []
    for seed in (0, 1, 2):
        env.reset(seed=seed)
        seen.append(env.unwrapped.workspace)
    for _ in range(2):
        env.reset()
        seen.append(env.unwrapped.workspace)
    assert len({ws.obstacles for ws in seen}) == 5
    assert len({(ws.goal.x, ws.goal.y) for ws in seen}) == 5


def test_spaces_stay_fixed_and_the_world_follows_the_workspace() -> None:
    env = gym.make(RANDOM_ENV_ID)
    obs_space, act_space = env.observation_space, env.action_space
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        u = env.unwrapped
        assert env.observation_space == obs_space and env.action_space == act_space
        assert obs_space.contains(obs)
        ws = u.workspace
        assert u.known_map.name == ws.name
        assert info["goal"] == (ws.goal.x, ws.goal.y)
        # The ray caster and contact geometry are those of the new workspace: the reported
        # clearance is the rim's distance to this workspace's nearest obstacle or wall.
        x, y, _ = info["pose"]
        expected = cspace.clearance_m(ws.scene(), (x, y)) - ws.robot_radius_m
        assert info["clearance_m"] == pytest.approx(expected, abs=1e-6)
        # Placement checks use the new obstacles too (the same seed draws the same workspace,
        # so options can refer to it).
        assert ws.obstacles
        inside = ws.obstacles[0].polygon.representative_point()
        with pytest.raises(ValueError, match="overlap an obstacle"):
            env.reset(seed=seed, options={"start": (inside.x, inside.y, 0.0)})


def test_procedural_kwargs_reach_the_generator() -> None:
    env = gym.make(RANDOM_ENV_ID, procedural={"difficulty": 0.0, "obstacle_count": [0, 0]})
    env.reset(seed=3)
    assert env.unwrapped.procedural == ProceduralParams(difficulty=0.0, obstacle_count=(0, 0))
    assert env.unwrapped.workspace.obstacles == ()
    with pytest.raises(ValueError, match="valid keys are"):
        gym.make(RANDOM_ENV_ID, procedural={"dificulty": 0.5})
    with pytest.raises(ValueError, match="draws its own workspaces"):
        gym.make(RANDOM_ENV_ID, workspace="SPSet08")


def test_frames_show_the_new_workspace() -> None:
    env = gym.make(RANDOM_ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    env.reset(seed=1)
    second = env.render()
    assert (first != second).mean() > 0.01  # not just the robot: the obstacles moved
    env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), first)


def test_pickled_env_keeps_its_workspace_and_sequence() -> None:
    env = gym.make(RANDOM_ENV_ID)
    env.reset(seed=9)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.workspace == env.unwrapped.workspace
    env.reset()
    clone.reset()
    assert clone.unwrapped.workspace == env.unwrapped.workspace


def test_exported_from_the_package() -> None:
    assert hvff_gym.generate_workspace is generate_workspace
    assert RANDOM_ENV_ID in hvff_gym.envs.register_envs()


def test_moving_obstacles_pass_check_env_and_rebuild_from_the_seed() -> None:
    from gymnasium.utils.env_checker import check_env

    from hvff_gym.workspace.moving_procedural import with_moving_obstacles

    env = gym.make(RANDOM_ENV_ID, moving_obstacles=3, moving_speed_mps=(0.2, 0.3))
    check_env(env.unwrapped, skip_render_check=True)
    _, info = env.reset(seed=4)
    ws = env.unwrapped.workspace
    assert len(ws.moving_obstacles) == 3 and len(info["moving_obstacles"]) == 3
    assert all(0.2 - 1e-3 <= m.motion.speed_mps <= 0.3 + 1e-3 for m in ws.moving_obstacles)
    s = info["workspace_seed"]
    assert ws == with_moving_obstacles(generate_workspace(s), 3, s, (0.2, 0.3))
    # The static map is the one moving_obstacles=0 draws for the same reset seed.
    plain = gym.make(RANDOM_ENV_ID)
    plain.reset(seed=4)
    assert plain.unwrapped.workspace.obstacles == ws.obstacles


def test_moving_obstacles_same_seed_same_episode() -> None:
    def episode() -> tuple[list[np.ndarray], list[object]]:
        env = gym.make(RANDOM_ENV_ID, moving_obstacles=3)
        obs, info = env.reset(seed=11)
        frames, where = [obs], [info["moving_obstacles"]]
        rng = np.random.default_rng(0)
        for _ in range(80):
            obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            frames.append(obs)
            where.append(info["moving_obstacles"])
            if term or trunc:
                break
        return frames, where

    (obs_a, where_a), (obs_b, where_b) = episode(), episode()
    assert len(obs_a) == len(obs_b)
    for a, b in zip(obs_a, obs_b, strict=True):
        np.testing.assert_array_equal(a, b)
    assert where_a == where_b
    assert where_a[0] != where_a[-1]  # they moved


def test_default_is_unchanged_and_bad_moving_arguments_say_what_is_wrong() -> None:
    a, b = gym.make(RANDOM_ENV_ID), gym.make(RANDOM_ENV_ID, moving_obstacles=0)
    for env in (a, b):
        env.reset(seed=2)
    assert a.unwrapped.workspace == b.unwrapped.workspace
    assert not a.unwrapped.workspace.moving_obstacles
    _, info = a.reset(seed=3)
    assert "moving_obstacles" not in info and "collision_moving" not in info
    # np_random is drawn as before moving_obstacles existed: the same map seeds per reset
    # (those of commit 9422997), with steps between the resets.
    seeds = [a.reset(seed=5)[1]["workspace_seed"]]
    for _ in range(3):
        for _ in range(20):
            a.step(np.array([0.8, 0.5], np.float32))
        seeds.append(a.reset()[1]["workspace_seed"])
    assert seeds == [1440510676, 1728730615, 281451239, 97227738]
    for bad in (-1, 21, 2.0, True, "3"):
        with pytest.raises(ValueError, match=r"moving_obstacles=.*int in \[0, 20\]"):
            gym.make(RANDOM_ENV_ID, moving_obstacles=bad)
    for speed in ((0.5, 0.2), (0.0, 0.3), (0.1, 6.0), 0.3, (0.1, float("nan"))):
        with pytest.raises(ValueError, match=r"moving_speed_mps=.*0 < min <= max <= 5"):
            gym.make(RANDOM_ENV_ID, moving_obstacles=1, moving_speed_mps=speed)
