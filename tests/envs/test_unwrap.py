"""unwrap(env): the NavigationEnv under any wrappers, typed; a clear TypeError otherwise."""

from __future__ import annotations

import gymnasium as gym
import pytest
from gymnasium.wrappers import RecordEpisodeStatistics

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs import unwrap
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.envs.random_nav import RandomNavigationEnv
from hvff_gym.envs.wrappers import ExploringStarts


def test_unwrap_reaches_through_wrappers() -> None:
    env = ExploringStarts(RecordEpisodeStatistics(gym.make("HVFF-SPSet01-v0")))
    inner = unwrap(env)
    assert isinstance(inner, NavigationEnv) and inner is env.unwrapped
    assert inner.workspace.name == "SPSet01"
    assert unwrap(inner) is inner
    assert isinstance(unwrap(gym.make("HVFF-Random-v0")), RandomNavigationEnv)


def test_unwrap_refuses_other_envs() -> None:
    with pytest.raises(
        TypeError,
        match=r"unwrap\(\) needs an HVFF navigation env .*got "
        r"\w*TimeLimit around CartPoleEnv",
    ):  # rl-zoo3 may patch it
        unwrap(gym.make("CartPole-v1"))
    with pytest.raises(TypeError, match="got int around int"):
        unwrap(3)
