"""One step limit per env: the workspace default, or gym.make's ``max_episode_steps``."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym.envs import CUSTOM_ENV_ID, RANDOM_ENV_ID, random_max_episode_steps
from hvff_gym.envs.limits import default_max_episode_steps
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.envs.vector import NavigationVectorEnv
from hvff_gym.workspace.procedural import ProceduralParams

STILL = np.zeros(2, dtype=np.float32)
"""Standing still: no contact, no goal, so only the step limit can end the episode."""


def steps_to_truncation(env: gym.Env, limit: int) -> int:
    """Stand still until the episode ends; the step it ended on, checked to be a truncation."""
    env.reset(seed=0)
    for step in range(1, limit + 2):
        _, _, terminated, truncated, _ = env.step(STILL)
        assert not terminated
        if truncated:
            return step
    raise AssertionError(f"no truncation within {limit + 1} steps")


def test_shipped_id_truncates_at_its_registered_default() -> None:
    default = default_max_episode_steps(hvff_gym.load_workspace("SPSet08"))
    assert default == 1600 == gym.spec("HVFF-SPSet08-v0").max_episode_steps
    env = gym.make("HVFF-SPSet08-v0")
    assert env.spec is not None and env.spec.max_episode_steps == 1600
    assert env.unwrapped.max_episode_steps == 1600
    assert steps_to_truncation(env, 1600) == 1600


@pytest.mark.parametrize("limit", [500, 3000])
def test_make_max_episode_steps_wins_above_and_below_the_default(limit: int) -> None:
    env = gym.make("HVFF-SPSet08-v0", max_episode_steps=limit)
    assert steps_to_truncation(env, limit) == limit
    assert env.spec is not None and env.spec.max_episode_steps == limit
    assert env.unwrapped.max_episode_steps == limit
    # The env itself says so, not only the TimeLimit wrapper on top of it.
    inner = env.unwrapped
    inner.reset(seed=0)
    ends = [inner.step(STILL)[3] for _ in range(limit)]
    assert ends.index(True) == limit - 1


def test_random_id_on_a_larger_field_gets_a_limit_that_fits_it() -> None:
    params = ProceduralParams(size_m=(40.0, 40.0), obstacle_count=(0, 2))
    expected = random_max_episode_steps(params)
    assert expected == 6800  # 3 x the 56.6 m diagonal at 0.25 m/s, rounded up
    env = gym.make(RANDOM_ENV_ID, procedural={"size_m": [40.0, 40.0], "obstacle_count": [0, 2]})
    assert steps_to_truncation(env, expected) == expected
    assert env.spec is not None and env.spec.max_episode_steps == expected
    assert env.unwrapped.max_episode_steps == expected
    short = gym.make(
        RANDOM_ENV_ID,
        max_episode_steps=300,
        procedural={"size_m": [40.0, 40.0], "obstacle_count": [0, 2]},
    )
    assert short.spec is not None and short.spec.max_episode_steps == 300
    assert steps_to_truncation(short, 300) == 300


def test_random_id_default_field_keeps_2800() -> None:
    env = gym.make(RANDOM_ENV_ID)
    assert env.spec is not None and env.spec.max_episode_steps == 2800
    assert env.unwrapped.max_episode_steps == 2800


@pytest.mark.parametrize("limit", [None, 700, 2500])
def test_custom_id_truncates_at_the_workspace_default_or_the_make_limit(limit: int | None) -> None:
    ws = hvff_gym.load_workspace("SPSet08")
    env = gym.make(CUSTOM_ENV_ID, workspace=ws, max_episode_steps=limit)
    expected = 1600 if limit is None else limit
    assert steps_to_truncation(env, expected) == expected
    assert env.spec is not None and env.spec.max_episode_steps == expected
    assert env.unwrapped.max_episode_steps == expected


def test_direct_construction_truncates_at_the_default() -> None:
    env = NavigationEnv("SPSet08")
    assert env.max_episode_steps == 1600
    assert steps_to_truncation(env, 1600) == 1600
    assert steps_to_truncation(NavigationEnv("SPSet08", max_episode_steps=40), 40) == 40


def test_remaking_from_the_spec_keeps_the_limit() -> None:
    env = gym.make(CUSTOM_ENV_ID, workspace="SPSet01", max_episode_steps=2222)
    assert env.spec is not None
    again = gym.make(env.spec)
    assert again.spec is not None and again.spec.max_episode_steps == 2222
    assert again.unwrapped.max_episode_steps == 2222
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.max_episode_steps == 2222


def test_custom_id_without_a_workspace_says_what_to_pass() -> None:
    with pytest.raises(TypeError) as info:
        gym.make(CUSTOM_ENV_ID)
    message = str(info.value)
    assert CUSTOM_ENV_ID in message and "workspace=" in message
    assert 'gym.make("HVFF-Custom-v0", workspace=' in message


@pytest.mark.parametrize("limit", [42, 4000])
def test_episode_config_limit_holds_over_the_registered_one(limit: int) -> None:
    # The registered TimeLimit (1600) used to overrule episode={"max_episode_steps": ...}.
    env = gym.make("HVFF-SPSet08-v0", episode={"max_episode_steps": limit})
    assert env.unwrapped.max_episode_steps == limit
    assert env.spec is not None and env.spec.max_episode_steps == limit
    assert steps_to_truncation(env, limit) == limit


def test_a_limit_given_twice_with_different_values_is_refused() -> None:
    with pytest.raises(ValueError, match=r"max_episode_steps=50.*42 in episode= .*give it once"):
        gym.make("HVFF-SPSet08-v0", max_episode_steps=50, episode={"max_episode_steps": 42})
    with pytest.raises(ValueError, match=r"max_episode_steps=50.*42 in episode= .*give it once"):
        NavigationVectorEnv(2, "SPSet08", max_episode_steps=50, episode={"max_episode_steps": 42})


@pytest.mark.parametrize(
    ("env_id", "episode", "expected"),
    [
        ("HVFF-SPSet08-v0", {"max_episode_steps": 42}, 42),
        ("HVFF-SPSet08-v0", {"goal_radius_m": 0.4}, 1600),
        (RANDOM_ENV_ID, {"max_episode_steps": 77}, 77),
        (RANDOM_ENV_ID, {"goal_radius_m": 0.4}, 2800),
    ],
)
def test_batched_vector_env_takes_episode_configs_as_gym_make_does(
    env_id: str, episode: dict[str, float], expected: int
) -> None:
    # make_vec passes the registered limit beside episode=, which used to raise.
    single = gym.make(env_id, episode=episode)
    assert single.unwrapped.max_episode_steps == expected
    envs = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", episode=episode)
    assert envs.unwrapped.max_episode_steps == expected
    assert envs.unwrapped.envs[0].episode == single.unwrapped.episode
