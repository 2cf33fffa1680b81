"""hvff_gym.envs.wrappers.ExploringStarts: drawn starts are free, reachable, seeded; bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.envs.wrappers import ExploringStarts
from hvff_gym.planning.distance_field import GoalDistanceField


def test_drawn_starts_are_free_reachable_and_about_the_requested_share() -> None:
    env = ExploringStarts(
        gym.make("HVFF-SPSet08-v0"), probability=0.5, margin_m=0.15, min_goal_distance_m=1.0
    )
    inner = env.unwrapped
    ws = inner.workspace
    field = GoalDistanceField(ws.scene(), (ws.goal.x, ws.goal.y))
    nominal = (ws.start.x, ws.start.y)
    drawn = 0
    for k in range(60):
        _, info = env.reset(seed=k)
        x, y, _ = info["pose"]
        if info["exploring_start"]:
            drawn += 1
            assert inner.world.caster.min_distance(x, y) >= ws.robot_radius_m + 0.15
            assert 1.0 <= field.distance_m(x, y) < math.inf
        else:
            assert math.hypot(x - nominal[0], y - nominal[1]) <= inner.start_jitter_m + 1e-9
        assert info["clearance_m"] > 0
    assert 18 <= drawn <= 42  # Binomial(60, 0.5): outside this with probability < 0.2 %


def test_exploring_starts_are_deterministic_per_seed_and_respect_options() -> None:
    a = ExploringStarts(gym.make("HVFF-SPSet05-v0"), probability=1.0)
    b = ExploringStarts(gym.make("HVFF-SPSet05-v0"), probability=1.0)
    for k in range(5):
        oa, ia = a.reset(seed=k)
        ob, ib = b.reset(seed=k)
        assert np.array_equal(oa, ob) and ia["pose"] == ib["pose"]
        action = np.array([0.3, 0.6], dtype=np.float32)
        assert np.array_equal(a.step(action)[0], b.step(action)[0])
    _, info = a.reset(seed=0, options={"start": (3.0, 2.0, 0.0)})
    assert info["exploring_start"] is False and info["pose"][:2] == (3.0, 2.0)
    _, info = ExploringStarts(gym.make("HVFF-SPSet05-v0"), probability=0.0).reset(seed=0)
    assert info["exploring_start"] is False


def test_bad_arguments_and_envs_are_refused() -> None:
    with pytest.raises(ValueError, match=r"probability must be in \[0, 1\], got 1.5"):
        ExploringStarts(gym.make("HVFF-SPSet01-v0"), probability=1.5)
    with pytest.raises(ValueError, match="margin_m"):
        ExploringStarts(gym.make("HVFF-SPSet01-v0"), margin_m=-0.1)
    with pytest.raises(TypeError, match="got RandomNavigationEnv"):
        ExploringStarts(gym.make("HVFF-Random-v0"))
    with pytest.raises(TypeError, match="got CartPoleEnv"):
        ExploringStarts(gym.make("CartPole-v1"))
    env = ExploringStarts(gym.make("HVFF-SPSet01-v0"), probability=1.0, min_goal_distance_m=1000.0)
    with pytest.raises(RuntimeError, match="no free start found"):
        env.reset(seed=0)


def test_numbers_are_real_numbers_numpy_included_bools_never() -> None:
    env = ExploringStarts(
        gym.make("HVFF-SPSet01-v0"),
        probability=np.float32(0.5),
        margin_m=np.float32(0.1),
        min_goal_distance_m=np.int64(2),
    )
    assert (env.probability, env.min_goal_distance_m) == (0.5, 2.0)
    for name in ("probability", "margin_m", "min_goal_distance_m"):
        with pytest.raises(ValueError, match=name):
            ExploringStarts(gym.make("HVFF-SPSet01-v0"), **{name: True})
    with pytest.raises(ValueError, match="probability"):
        ExploringStarts(gym.make("HVFF-SPSet01-v0"), probability=math.nan)
