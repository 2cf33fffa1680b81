"""HVFF-BARN-v0: BARN's episode (1 m goal radius, 1,000 steps) on a world by index."""

from __future__ import annotations

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401  (registers the ids)


def test_barn_env_has_barns_episode_and_refuses_a_workspace() -> None:
    env = gym.make("HVFF-BARN-v0", world=299)
    assert env.unwrapped.workspace.name == "BARN-299"
    assert env.unwrapped.goal_radius_m == 1.0 and env.unwrapped.max_episode_steps == 1000
    env.close()
    with pytest.raises(TypeError, match="takes world="):
        gym.make("HVFF-BARN-v0", workspace="SPSet01")
    with pytest.raises(ValueError, match=r"0\.\.299"):
        gym.make("HVFF-BARN-v0", world=300)
