"""A reset that raises leaves the env exactly as it was: same episode, same generator."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from hvff_gym.envs import RANDOM_ENV_ID

ACTIONS = [
    np.array([0.6, 0.5], dtype=np.float32),
    np.array([0.05, 0.1], dtype=np.float32),
    np.array([1.0, 0.9], dtype=np.float32),
]


def _trace(env: gym.Env, steps: int) -> list[tuple[Any, ...]]:
    out = []
    for k in range(steps):
        obs, reward, terminated, truncated, info = env.step(ACTIONS[k % len(ACTIONS)])
        out.append((obs.tobytes(), reward, terminated, truncated, repr(sorted(info.items()))))
    return out


# A bad key, and a start that is only found invalid once the new workspace is known
# (outside every field).
BAD_RESETS: list[dict[str, Any]] = [
    {"options": {"foo": 1}},
    {"seed": 7, "options": {"foo": 1}},
    {"seed": 7, "options": {"start": (0.0, 0.0, 0.0)}},
    {"options": {"goal": (0.01, 0.01)}},
]


@pytest.mark.parametrize("ident", [RANDOM_ENV_ID, "HVFF-SPSet01-v0"])
@pytest.mark.parametrize("bad", BAD_RESETS, ids=["key", "seeded-key", "seeded-start", "goal"])
def test_failed_reset_changes_nothing(ident: str, bad: dict[str, Any]) -> None:
    env, twin = gym.make(ident), gym.make(ident)
    for e in (env, twin):
        e.reset(seed=4)
        _trace(e, 3)
    workspace = env.unwrapped.workspace
    with pytest.raises(ValueError):
        env.reset(**bad)
    assert env.unwrapped.workspace is workspace
    # The episode goes on as if the reset had never been asked for, bitwise.
    assert _trace(env, 5) == _trace(twin, 5)
    # And so does the generator: the next (unseeded) episode is the twin's.
    obs, info = env.reset()
    obs_twin, info_twin = twin.reset()
    assert obs.tobytes() == obs_twin.tobytes()
    assert repr(sorted(info.items())) == repr(sorted(info_twin.items()))
    assert _trace(env, 5) == _trace(twin, 5)


def test_random_env_failed_reset_does_not_report_bogus_progress() -> None:
    env = gym.make(RANDOM_ENV_ID)
    env.reset(seed=0)
    env.step(np.array([0.5, 0.5], dtype=np.float32))
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"foo": 1})
    _, _, _, _, info = env.step(np.array([0.5, 0.5], dtype=np.float32))
    # At most 0.5 m/s for 0.1 s: progress cannot exceed 0.05 m.
    assert abs(info["rewards"]["progress"]) <= 0.05 + 1e-9
