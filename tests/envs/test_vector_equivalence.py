"""The batched vector env equals N single envs, bitwise, for every registered id.

The reference is ``gym.make_vec(id, vectorization_mode="sync")``: Gymnasium's own vector
env over N ``gym.make(id)`` single envs, with the same autoreset mode. Episodes are kept
short (a step limit, forward-biased actions that hit walls) so that resets happen inside
the rollout, in both autoreset modes.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from hvff_gym.envs import CUSTOM_ENV_ID, env_id
from hvff_gym.workspace import FORMAT_TAG, Workspace, load_workspace, moving_workspace_names

MOVING_IDS = {env_id(n) for n in moving_workspace_names()}
IDS = sorted(i for i in gym.registry if i.startswith("HVFF-"))
REQUIRED_KWARGS: dict[str, dict[str, Any]] = {CUSTOM_ENV_ID: {"workspace": "Fig2-UTrap"}}
NUM_ENVS = 3
STEPS = 200


def same_bits(a: Any, b: Any) -> bool:
    """Equal dtype, shape and bytes (so -0.0 differs from 0.0, and NaN equals itself)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_info_equal(batched: dict[str, Any], sync: dict[str, Any], where: str) -> None:
    """Every key, mask and value of Gymnasium's batched info, bitwise.

    ``pose`` and ``goal`` are float arrays in the batched env and object arrays of the single
    env's tuples in ``SyncVectorEnv``: compared row by row, for the rows present.
    """
    assert set(batched) == set(sync), where
    for key, ref in sync.items():
        got = batched[key]
        if isinstance(ref, dict):
            assert_info_equal(got, ref, f"{where}[{key}]")
        elif key == "final_obs":
            mask = sync["_final_obs"]
            for i in np.flatnonzero(mask):
                assert same_bits(got[i], ref[i]), f"{where}[{key}][{i}]"
        elif ref.dtype == object:
            mask = sync[f"_{key}"]
            for i in np.flatnonzero(mask):
                assert same_bits(got[i], np.asarray(ref[i], dtype=np.float64)), (
                    f"{where}[{key}][{i}]: {got[i]} != {ref[i]}"
                )
        else:
            assert same_bits(got, ref), f"{where}[{key}]: {got} != {ref}"


def seek_actions(obs: np.ndarray, rng: np.random.Generator, rays: int) -> np.ndarray:
    """Turn toward the goal and drive, with noise: reaches goals and hits walls."""
    sin_bearing = obs[:, rays + 1]
    turn = np.clip(2.0 * sin_bearing, -1.0, 1.0)
    forward = 0.8 + 0.2 * rng.standard_normal(len(obs))
    noise = rng.uniform(-0.6, 0.6, (len(obs), 2))
    return np.clip(np.stack([forward - turn, forward + turn], 1) + noise, -1, 1).astype(np.float32)


def run_both(
    ident: str,
    mode: AutoresetMode,
    steps: int = STEPS,
    seed: int = 7,
    **kwargs: Any,
) -> dict[str, int]:
    """Step the batched and the sync vector env side by side; compare everything."""
    kwargs = {**REQUIRED_KWARGS.get(ident, {}), **kwargs}
    batched = gym.make_vec(
        ident,
        num_envs=NUM_ENVS,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        **kwargs,
    )
    sync = gym.make_vec(
        ident,
        num_envs=NUM_ENVS,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **kwargs,
    )
    assert batched.metadata["autoreset_mode"] == mode
    obs_b, info_b = batched.reset(seed=seed)
    obs_s, info_s = sync.reset(seed=seed)
    assert same_bits(obs_b, obs_s)
    assert_info_equal(info_b, info_s, "reset")
    rays = batched.single_observation_space.shape[0] - 5
    rng = np.random.default_rng(seed)
    counts = {"terminated": 0, "truncated": 0, "collisions": 0, "successes": 0, "moving": 0}
    for t in range(steps):
        actions = seek_actions(obs_s, rng, rays)
        obs_b, rew_b, term_b, trunc_b, info_b = batched.step(actions)
        obs_s, rew_s, term_s, trunc_s, info_s = sync.step(actions)
        for name, got, ref in (
            ("obs", obs_b, obs_s),
            ("reward", rew_b, rew_s),
            ("terminated", term_b, term_s),
            ("truncated", trunc_b, trunc_s),
        ):
            assert same_bits(got, ref), f"step {t}: {name} {got} != {ref}"
        assert_info_equal(info_b, info_s, f"step {t}")
        counts["terminated"] += int(term_s.sum())
        counts["truncated"] += int(trunc_s.sum())
        # In SAME_STEP, an ended episode's last info is final_info (info is the reset's).
        step_info = info_s.get("final_info", {})
        ended = info_s.get("_final_info", np.zeros(NUM_ENVS, dtype=bool))
        for key, name in (
            ("collision", "collisions"),
            ("is_success", "successes"),
            ("collision_moving", "moving"),
        ):
            if key not in info_s:
                continue
            counts[name] += int(info_s[key][~ended].sum())
            counts[name] += int(step_info[key][ended].sum()) if ended.any() else 0
    batched.close()
    sync.close()
    return counts


@pytest.mark.slow
@pytest.mark.parametrize("ident", IDS)
def test_every_id_equals_sync_in_both_autoreset_modes(ident: str) -> None:
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        counts = run_both(ident, mode, max_episode_steps=60)
        # Resets happen inside the rollout: truncations at 60 steps at the least.
        assert counts["terminated"] + counts["truncated"] >= NUM_ENVS * 2, counts


@pytest.mark.slow
def test_noise_geodesic_progress_and_continued_collisions_are_equal() -> None:
    # A sensor with noise and dropout draws from each sub-env's generator; geodesic
    # progress reads each sub-env's distance field; "continue" keeps colliding robots going.
    counts = run_both(
        "HVFF-SPSet01-v0",
        AutoresetMode.NEXT_STEP,
        sensor={"noise_std_m": 0.03, "dropout_prob": 0.1},
        reward={"progress_metric": "geodesic"},
        collision="continue",
    )
    assert counts["collisions"] > 0, counts


@pytest.mark.slow
def test_goals_and_terminating_collisions_are_equal() -> None:
    # A 10 m goal radius (the start is 12.7 m away) makes goals reachable in 200 steps.
    counts = run_both("HVFF-SPSet07-v0", AutoresetMode.SAME_STEP, goal_radius_m=10.0)
    assert counts["successes"] > 0, counts
    counts = run_both("HVFF-SPSet01-v0", AutoresetMode.SAME_STEP)
    assert counts["collisions"] > 0 and counts["terminated"] >= counts["collisions"], counts


def five_moving() -> Workspace:
    """``UTrap-MovingBar`` with five moving obstacles of every motion and ``on_block``: its
    bar, a bar below it (ping-pong, dwelling), a bar that pushes inside the U's cavity (a
    loop), a reversing box, a pushing random walk; the start in the U's mouth, so that
    robots that head for the goal run into the cavity and meet the bar."""
    d = load_workspace("UTrap-MovingBar").to_dict()
    d["name"] = "UTrap-Moving5"
    d["start"] = {"x": 8.0, "y": 6.2, "heading_deg": 90.0}
    d["obstacles"] += [
        {"vertices": [[1.5, 3.05], [2.5, 3.05], [2.5, 3.35], [1.5, 3.35]], "known": False,
         "motion": {"type": "waypoints", "waypoints": [[2.0, 3.2], [14.0, 3.2]],
                    "speed_mps": 0.4, "mode": "ping-pong", "dwell_s": 0.5}},
        {"vertices": [[6.7, 8.3], [7.7, 8.3], [7.7, 8.6], [6.7, 8.6]], "known": False,
         "motion": {"type": "waypoints", "waypoints": [[7.2, 8.45], [8.8, 8.45]],
                    "speed_mps": 0.4, "mode": "loop", "on_block": "push"}},
        {"vertices": [[12.0, 3.8], [12.6, 3.8], [12.6, 4.4], [12.0, 4.4]], "known": False,
         "motion": {"type": "velocity", "velocity_mps": [0.3, 0.2], "on_block": "reverse"}},
        {"vertices": [[9.0, 12.5], [9.6, 12.5], [9.6, 13.1], [9.0, 13.1]], "known": False,
         "motion": {"type": "random-walk", "speed_mps": 0.3, "turn_every_s": 2.0,
                    "on_block": "push"}},
    ]  # fmt: skip
    assert d["format"] == FORMAT_TAG
    return Workspace.from_dict(d)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_moving_obstacles_are_batched_bitwise_with_collisions_and_resets(
    mode: AutoresetMode,
) -> None:
    counts = run_both("HVFF-UTrap-MovingBar-v0", mode, steps=300, max_episode_steps=80)
    assert counts["terminated"] + counts["truncated"] >= NUM_ENVS * 3, counts
    moving = run_both(CUSTOM_ENV_ID, mode, steps=300, workspace=five_moving(),
                      max_episode_steps=100)  # fmt: skip
    # Episodes end in contacts with moving obstacles (and reset inside the rollout).
    assert moving["moving"] > 0 and moving["terminated"] >= moving["moving"], moving


@pytest.mark.slow
def test_moving_obstacles_with_noise_and_continued_collisions_are_equal() -> None:
    counts = run_both(
        CUSTOM_ENV_ID,
        AutoresetMode.NEXT_STEP,
        steps=300,
        workspace=five_moving(),
        sensor={"noise_std_m": 0.03, "dropout_prob": 0.1},
        collision_moving="continue",
    )
    assert counts["moving"] > 0, counts
