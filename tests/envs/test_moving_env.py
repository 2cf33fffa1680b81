"""The env with moving obstacles: info, collision_moving, the known map, rendering, vectors.

The registry sweep (``test_registry_sweep.py``) runs check_env, determinism, pickling and
rendering for ``HVFF-UTrap-MovingBar-v0`` as for every id.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.envs import CUSTOM_ENV_ID
from hvff_gym.workspace import FORMAT_TAG, Workspace, load_workspace

MOVING_ID = "HVFF-UTrap-MovingBar-v0"


def bar_ahead(on_block: str = "wait", start_delay_s: float = 1000.0) -> Workspace:
    """Start (8, 2) facing +y; a bar across x 7-9 at y 3.0-3.3 that waits out the episode."""
    return Workspace.from_dict(
        {
            "format": FORMAT_TAG,
            "name": "BarAhead",
            "size_m": [16.0, 16.0],
            "start": {"x": 8.0, "y": 2.0, "heading_deg": 90.0},
            "goal": {"x": 8.0, "y": 14.0},
            "obstacles": [
                {
                    "vertices": [[7.0, 3.0], [9.0, 3.0], [9.0, 3.3], [7.0, 3.3]],
                    "motion": {
                        "type": "waypoints",
                        "waypoints": [[8.0, 3.15], [12.0, 3.15]],
                        "speed_mps": 0.3,
                        "start_delay_s": start_delay_s,
                        "on_block": on_block,
                    },
                }
            ],
        }
    )


def drive_forward(env: gym.Env, steps: int = 60) -> tuple[list[dict[str, Any]], list[float], bool]:
    env.reset(seed=0)
    infos, rewards, terminated = [], [], False
    for _ in range(steps):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 1.0], np.float32))
        infos.append(info)
        rewards.append(float(reward))
        if terminated or truncated:
            break
    return infos, rewards, terminated


def test_a_contact_with_a_moving_obstacle_is_collision_moving_and_terminates() -> None:
    env = gym.make(CUSTOM_ENV_ID, workspace=bar_ahead(), start_jitter_m=0.0,
                   heading_jitter_deg=0.0)  # fmt: skip
    infos, rewards, terminated = drive_forward(env)
    last = infos[-1]
    assert terminated and last["collision_moving"] and not last["collision"]
    assert last["collisions"] == 0  # walls and static obstacles only
    assert last["rewards"]["collision"] == -10.0 and rewards[-1] < -9.0
    assert not any(i["collision_moving"] for i in infos[:-1])


def test_collision_moving_continue_keeps_going_and_static_collision_is_apart() -> None:
    env = gym.make(CUSTOM_ENV_ID, workspace=bar_ahead(), start_jitter_m=0.0,
                   heading_jitter_deg=0.0, collision_moving="continue")  # fmt: skip
    infos, _, terminated = drive_forward(env, 40)
    assert not terminated and len(infos) == 40
    assert sum(i["collision_moving"] for i in infos) >= 5
    assert env.unwrapped.episode.on_collision_moving == "continue"  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="collision_moving"):
        gym.make(CUSTOM_ENV_ID, workspace=bar_ahead(), collision_moving="ignore")


def test_info_reports_the_poses_only_where_obstacles_move() -> None:
    env = gym.make(MOVING_ID)
    _, info = env.reset(seed=1)
    assert info["moving_obstacles"][0] == pytest.approx((4.0, 5.55))  # the bar's centroid
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(2, np.float32))
    ((x, y),) = info["moving_obstacles"]
    assert (x, y) == pytest.approx((4.3, 5.55))  # 10 steps of 0.03 m
    _, static_info = gym.make("HVFF-Fig2-UTrap-v0").reset(seed=1)
    assert "moving_obstacles" not in static_info and "collision_moving" not in static_info


def test_the_known_map_never_holds_a_moving_obstacle_but_the_sensor_sees_it() -> None:
    env = gym.make(MOVING_ID)
    known = env.unwrapped.known_map  # type: ignore[attr-defined]
    assert known.obstacles == load_workspace("Fig2-UTrap").known_obstacles
    hidden = gym.make(CUSTOM_ENV_ID, workspace=bar_ahead(), start_jitter_m=0.0,
                      heading_jitter_deg=0.0)  # fmt: skip
    obs, _ = hidden.reset(seed=0)
    empty = gym.make(CUSTOM_ENV_ID, workspace=Workspace.from_dict(
        {**bar_ahead().to_dict(), "obstacles": []}), start_jitter_m=0.0,
        heading_jitter_deg=0.0)  # fmt: skip
    obs_empty, _ = empty.reset(seed=0)
    n = hidden.unwrapped.sensor.num_rays  # type: ignore[attr-defined]
    # The ray straight ahead reads the bar 1 m away (of 4 m range: 0.25), not the far wall.
    ahead = int(np.argmin(np.abs(hidden.unwrapped.sensor.ray_angles_rad)))  # type: ignore[attr-defined]
    assert obs[:n][ahead] == pytest.approx(0.25, abs=1e-6)
    assert obs_empty[:n][ahead] == 1.0


def test_same_seed_same_actions_bitwise_and_pickling_mid_episode() -> None:
    def rollout(env: gym.Env, steps: int, rng: np.random.Generator) -> bytes:
        out = []
        for _ in range(steps):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            out.append(obs.tobytes() + repr((r, term, trunc, sorted(info.items()))).encode())
            if term or trunc:
                env.reset(seed=5)
        return b"".join(out)

    a, b = gym.make(MOVING_ID), gym.make(MOVING_ID)
    a.reset(seed=4)
    b.reset(seed=4)
    assert rollout(a, 150, np.random.default_rng(0)) == rollout(b, 150, np.random.default_rng(0))
    clone, deep = pickle.loads(pickle.dumps(a)), copy.deepcopy(a)
    rest = rollout(a, 30, np.random.default_rng(1))
    assert rollout(clone, 30, np.random.default_rng(1)) == rest
    assert rollout(deep, 30, np.random.default_rng(1)) == rest


def test_a_random_walk_follows_the_reset_seed() -> None:
    data = bar_ahead(start_delay_s=0.0).to_dict()
    data["obstacles"][0]["vertices"] = [[11.0, 11.0], [12.0, 11.0], [12.0, 12.0], [11.0, 12.0]]
    data["obstacles"][0]["motion"] = {"type": "random-walk", "speed_mps": 1.0, "turn_every_s": 0.3}
    ws = Workspace.from_dict(data)

    def walk(seed: int) -> list[tuple[float, float]]:
        env = gym.make(CUSTOM_ENV_ID, workspace=ws)
        env.reset(seed=seed)
        return [env.step(np.zeros(2, np.float32))[4]["moving_obstacles"][0] for _ in range(30)]

    assert walk(3) == walk(3) != walk(4)


def test_rgb_array_draws_the_moving_obstacle_and_its_trail() -> None:
    env = gym.make(MOVING_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(15):
        env.step(np.zeros(2, np.float32))
    frame = env.render()
    assert frame is not None and frame.shape == (512, 512, 3) and frame.dtype == np.uint8
    fill = np.all(frame == (204, 121, 167), axis=-1)
    assert fill.sum() > 100  # the bar, 1.0 x 0.3 m at 32 px/m, and its trail
    static = gym.make("HVFF-Fig2-UTrap-v0", render_mode="rgb_array")
    static.reset(seed=0)
    assert not np.all(static.render() == (204, 121, 167), axis=-1).any()


def test_the_batched_vector_env_batches_the_moving_keys() -> None:
    envs = gym.make_vec(MOVING_ID, num_envs=2, vectorization_mode="vector_entry_point")
    _, info = envs.reset(seed=0)
    assert info["moving_obstacles"].shape == (2, 1, 2) and info["_moving_obstacles"].all()
    assert info["moving_obstacles"][1].tolist() == [
        list(load_workspace("UTrap-MovingBar").moving_obstacles[0].polygon.centroid.coords[0])
    ]
    _, _, _, _, info = envs.step(np.zeros((2, 2), np.float32))
    assert info["collision_moving"].dtype == np.bool_ and not info["collision_moving"].any()
    assert info["moving_obstacles"][0, 0] == pytest.approx((4.03, 5.55))
    envs.close()
    sync = gym.make_vec(MOVING_ID, num_envs=2, vectorization_mode="sync")
    _, info = sync.reset(seed=0)
    assert info["moving_obstacles"].shape == (2,)  # the single envs' tuples, as objects
    sync.close()


class Forward:
    """Full speed ahead, whatever it sees."""

    def reset(self, observation: np.ndarray, info: dict[str, Any], seed: int | None = None) -> None:
        """Nothing to forget."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Both wheels forward."""
        return np.array([1.0, 1.0], np.float32)


def test_the_episode_loop_names_the_outcome_collision_moving() -> None:
    from hvff_gym.policies.rollout import rollout

    env = gym.make(CUSTOM_ENV_ID, workspace=bar_ahead(), start_jitter_m=0.0,
                   heading_jitter_deg=0.0)  # fmt: skip
    run = rollout(env, Forward(), seed=0)
    assert run.outcome == "collision_moving" and run.collided and run.terminated
    # The same drive with no bar reaches the goal straight ahead.
    free = Workspace.from_dict({**bar_ahead().to_dict(), "obstacles": []})
    env = gym.make(CUSTOM_ENV_ID, workspace=free, start_jitter_m=0.0, heading_jitter_deg=0.0)
    assert rollout(env, Forward(), seed=0).outcome == "success"
