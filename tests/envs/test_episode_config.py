"""EpisodeConfig: one place that validates the episode settings, as episode= or keywords."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym.envs.episode import EPISODE_KEYWORDS, EpisodeConfig
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.envs.random_nav import RandomNavigationEnv

WS = "Fig2-UTrap"


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"goal_radius_m": 0.0}, r"EpisodeConfig\.goal_radius_m must be > 0, got 0\.0; use e\.g\."),
        ({"goal_radius_m": math.nan}, r"EpisodeConfig\.goal_radius_m must be a finite number"),
        ({"goal_radius_m": True}, r"EpisodeConfig\.goal_radius_m .* got True"),
        (
            {"start_jitter_m": -0.1},
            r"EpisodeConfig\.start_jitter_m must be a finite number >= 0, "
            r"got -0\.1",
        ),
        (
            {"heading_jitter_deg": 200.0},
            r"EpisodeConfig\.heading_jitter_deg must be in \[0, 180\] "
            r"\(\+-180 deg already covers every heading\), got 200\.0",
        ),
        (
            {"on_collision": "ignore"},
            r"EpisodeConfig\.on_collision \(the collision= argument\) "
            r"must be 'terminate' or 'continue', got 'ignore'; 'continue'",
        ),
        ({"max_episode_steps": 0}, r"max_episode_steps must be an int >= 1 or None .* got 0"),
        ({"max_episode_steps": 2.5}, r"max_episode_steps .* got 2\.5"),
    ],
)
def test_errors_name_the_field_the_value_and_the_fix(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        EpisodeConfig(**kwargs)


def test_values_are_stored_as_plain_python_numbers() -> None:
    c = EpisodeConfig(
        goal_radius_m=np.float32(0.5),
        heading_jitter_deg=np.int64(10),
        max_episode_steps=np.int64(40),
    )
    assert type(c.goal_radius_m) is float and c.heading_jitter_deg == 10.0
    assert type(c.heading_jitter_deg) is float and type(c.max_episode_steps) is int


def test_episode_takes_a_config_or_a_dict_like_the_keywords() -> None:
    by_keywords = NavigationEnv(
        WS,
        goal_radius_m=0.4,
        collision="continue",
        start_jitter_m=0.1,
        heading_jitter_deg=5.0,
        max_episode_steps=77,
    )
    config = EpisodeConfig(
        goal_radius_m=0.4,
        on_collision="continue",
        start_jitter_m=0.1,
        heading_jitter_deg=5.0,
        max_episode_steps=77,
    )
    by_config = NavigationEnv(WS, episode=config)
    by_dict = NavigationEnv(
        WS,
        episode={
            "goal_radius_m": 0.4,
            "on_collision": "continue",
            "start_jitter_m": 0.1,
            "heading_jitter_deg": 5.0,
            "max_episode_steps": 77,
        },
    )
    assert by_keywords.episode == by_config.episode == by_dict.episode == config
    runs = []
    for env in (by_keywords, by_config, by_dict):
        obs, _ = env.reset(seed=9)
        runs.append(obs.tobytes())
    assert runs[0] == runs[1] == runs[2]


def test_gym_make_takes_episode_too() -> None:
    env = gym.make(
        "HVFF-Custom-v0",
        workspace=WS,
        episode={"on_collision": "continue", "max_episode_steps": 42},
    )
    inner = env.unwrapped
    assert isinstance(inner, NavigationEnv)
    assert inner.episode.on_collision == "continue" and inner.max_episode_steps == 42
    assert env.spec is not None and env.spec.max_episode_steps == 42
    # On a shipped id the episode's limit holds over the registered one (2400 for SPSet01).
    shipped = gym.make("HVFF-SPSet01-v0", episode={"max_episode_steps": 42})
    assert shipped.unwrapped.max_episode_steps == 42  # type: ignore[attr-defined]
    assert shipped.spec is not None and shipped.spec.max_episode_steps == 42
    env.close()
    shipped.close()


def test_the_resolved_limit_lives_in_the_config() -> None:
    env = NavigationEnv(WS)
    assert env.episode.max_episode_steps == env.max_episode_steps > 0
    env.max_episode_steps = 12
    assert env.episode.max_episode_steps == 12
    with pytest.raises(ValueError, match="max_episode_steps"):
        env.max_episode_steps = 0


def test_a_setting_given_twice_is_refused() -> None:
    with pytest.raises(
        ValueError,
        match=r"goal_radius_m=0\.5 and episode= are both given; "
        r"put goal_radius_m into episode=",
    ):
        NavigationEnv(WS, episode={"start_jitter_m": 0.0}, goal_radius_m=0.5)
    with pytest.raises(ValueError, match=r"collision='continue' and episode="):
        NavigationEnv(WS, episode=EpisodeConfig(), collision="continue")
    with pytest.raises(
        ValueError,
        match=r"unknown key\(s\) \['radius'\] for EpisodeConfig; "
        r"valid keys are",
    ):
        NavigationEnv(WS, episode={"radius": 0.5})
    with pytest.raises(TypeError, match="EpisodeConfig or a dict"):
        NavigationEnv(WS, episode=0.5)  # type: ignore[arg-type]


def test_random_env_checks_the_same_config() -> None:
    env = RandomNavigationEnv(episode={"goal_radius_m": 0.4})
    assert env.goal_radius_m == 0.4 and env.max_episode_steps == 2800
    with pytest.raises(ValueError, match=r"below procedural\.min_start_goal_m"):
        RandomNavigationEnv(episode={"goal_radius_m": 50.0})
    with pytest.raises(ValueError, match=r"EpisodeConfig\.heading_jitter_deg"):
        RandomNavigationEnv(heading_jitter_deg=-1.0)


def test_as_keywords_are_the_gym_make_names() -> None:
    env = NavigationEnv(WS, collision="continue")
    keywords = env.episode.as_keywords()
    assert list(keywords) == [
        "max_episode_steps",
        "goal_radius_m",
        "start_jitter_m",
        "heading_jitter_deg",
        "collision",
    ]
    # collision_moving only when not its default: summaries of static runs stay as they were.
    assert set(keywords) == set(EPISODE_KEYWORDS) - {"collision_moving"}
    again = NavigationEnv(WS, **keywords)
    assert again.episode == env.episode
    moving = NavigationEnv(WS, collision_moving="continue").episode.as_keywords()
    assert list(moving)[-1] == "collision_moving" and set(moving) == set(EPISODE_KEYWORDS)
    assert NavigationEnv(WS, **moving).episode.on_collision_moving == "continue"
    assert hvff_gym.load_workspace(WS) == again.workspace
