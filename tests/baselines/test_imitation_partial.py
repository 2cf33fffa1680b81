"""baselines.imitation on partially known maps: the unknown-fraction draw, the known-map
window built from the known obstacles alone (in training as in validation), the staggered
family's walls can be unknown, the sensed oracle, and the ``train``/``finetune`` options."""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import shapely

import hvff_gym  # noqa: F401 - registers the ids

pytest.importorskip("stable_baselines3")

from baselines.imitation import collection, dagger, episodes, validation
from baselines.imitation.__main__ import build_parser
from baselines.imitation.expert import OracleLabeller, SensedOracleLabeller
from baselines.imitation.partial import (
    RandomUnknownFraction,
    UnknownFractions,
    set_unknown_fraction,
)
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.envs.observations import KnownMapFeatures, KnownMapObservationConfig
from hvff_gym.policies.base import Policy
from hvff_gym.policies.learned import StudentObservation
from hvff_gym.policies.oracle import PathFollowerPolicy
from hvff_gym.workspace.partial import unknown_count

WINDOW = KnownMapObservationConfig(window_cells=9, window_cell_m=0.5)
SENSOR_DIM = 29
"""The env's own observation: 24 ranges and 5 more values."""


def test_fractions_draw_the_zero_share_exactly_and_the_rest_uniformly() -> None:
    draws = np.array(
        [UnknownFractions(0.2, 0.8, 0.3).draw(np.random.default_rng(k)) for k in range(3000)]
    )
    zero = draws == 0.0
    assert zero.mean() == pytest.approx(0.3, abs=0.03)
    rest = draws[~zero]
    assert rest.min() >= 0.2 and rest.max() <= 0.8
    assert rest.mean() == pytest.approx(0.5, abs=0.02)
    # a validation episode's fraction depends on its seed only
    f = UnknownFractions(0.0, 1.0, 0.25)
    assert f.for_episode(500_007) == UnknownFractions(0.0, 1.0, 0.25).for_episode(500_007)
    assert len({f.for_episode(500_000 + k) for k in range(20)}) > 10


@pytest.mark.parametrize(
    ("args", "match"),
    [((0.6, 0.4, 0.0), "low <= high"), ((0.0, 1.5, 0.0), "high"), ((0.0, 1.0, -0.1), "zero_share")],
)
def test_fractions_refuse_a_bad_range_or_share(
    args: tuple[float, float, float], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        UnknownFractions(*args)


def test_train_and_finetune_take_the_range_and_refuse_a_bad_one(
    capsys: pytest.CaptureFixture[str],
) -> None:
    parser = build_parser()
    args = parser.parse_args(
        ["train", "--out", "x", "--unknown-fraction-range", "0,1", "--expert", "sensed-oracle"]
    )
    assert args.unknown_fraction_range == (0.0, 1.0) and args.unknown_zero_share == 0.25
    assert parser.parse_args(["train", "--out", "x"]).unknown_fraction_range is None
    args = parser.parse_args(
        ["finetune", "m.zip", "--out", "x", "--unknown-fraction-range", "0,0.5"]
    )
    assert args.unknown_fraction_range == (0.0, 0.5)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["train", "--out", "x", "--unknown-fraction-range", "1"])
    assert exc.value.code == 2 and "LOW,HIGH" in capsys.readouterr().err
    with pytest.raises(ValueError, match="expert"):
        dagger.DaggerConfig(out_dir="", expert="hvff")


def _inner(env: gym.Env) -> Any:
    """The navigation env under the wrappers (typed loosely: its attributes are the
    subclass's)."""
    return env.unwrapped


def _features(known_map: KnownMap, goal: tuple[float, float], pose: Any) -> np.ndarray:
    return KnownMapFeatures(known_map, goal, WINDOW).features(pose)


@pytest.mark.parametrize("family", ["procedural", "staggered"])
def test_the_training_window_shows_the_known_obstacles_only(family: str) -> None:
    """The first labelled state of a training episode on a map with every obstacle unknown:
    its window is that of the known map (the field walls alone), not that of the full map."""
    env = episodes.make_env(0.5, family)
    seed = episodes.train_seed(0, 0, 3)
    batch = collection.collect(
        env, StudentObservation(WINDOW), [seed], max_steps=1, unknown_fractions=[1.0]
    )
    _, info = env.reset(seed=seed)  # collect's first state: the fraction stays set
    inner = _inner(env)
    ws, known = inner.workspace, inner.known_map
    assert len(ws.obstacles) > 0 and known.obstacles == ()
    window = batch.observations[0, SENSOR_DIM:]
    goal = (ws.goal.x, ws.goal.y)
    np.testing.assert_allclose(window, _features(known, goal, info["pose"]), atol=1e-6)
    # the test can fail: the window of the map with every obstacle on it differs
    full = dataclasses.replace(known, obstacles=ws.obstacles)
    assert np.abs(window - _features(full, goal, info["pose"])).max() > 0.05


def test_a_partial_map_keeps_its_known_obstacles_in_the_window_and_the_rest_out() -> None:
    env = episodes.make_env(0.5, "staggered")
    set_unknown_fraction(env, 0.5)
    env.reset(seed=11)
    ws, known = _inner(env).workspace, _inner(env).known_map
    n = len(ws.obstacles)
    assert len(ws.unknown_obstacles) == unknown_count(0.5, n) and 0 < len(known.obstacles) < n
    assert known.obstacles == ws.known_obstacles
    # the staggered walls themselves can be unknown (they are added before the choice)
    base = episodes.make_env(0.5, "procedural")
    base.reset(seed=11)
    assert len(ws.obstacles) > len(_inner(base).workspace.obstacles)


def test_validation_gives_each_episode_its_seeds_fraction() -> None:
    seen: list[int] = []

    def factory(env: gym.Env) -> Policy:
        seen.append(len(_inner(env).workspace.unknown_obstacles))
        oracle: Policy = PathFollowerPolicy.from_env(env)
        return oracle

    fractions = UnknownFractions(1.0, 1.0, 0.5)
    validation.evaluate(factory, 4, 500_000, unknown=fractions)
    hidden = [fractions.for_episode(500_000 + k) == 1.0 for k in range(4)]
    assert [n > 0 for n in seen] == hidden and any(hidden) and not all(hidden)


def test_the_wrapper_draws_a_fraction_per_reset() -> None:
    env = RandomUnknownFraction(episodes.make_env(0.5), UnknownFractions(0.0, 1.0, 0.0), seed=3)
    fractions = []
    for k in range(3):
        _, info = env.reset(seed=k)
        ws = _inner(env).workspace
        assert len(ws.unknown_obstacles) == unknown_count(
            info["unknown_fraction"], len(ws.obstacles)
        )
        fractions.append(info["unknown_fraction"])
    assert len(set(fractions)) == 3


def test_the_sensed_oracle_plans_on_what_is_known_and_met() -> None:
    env = episodes.make_env(0.5, "staggered")
    set_unknown_fraction(env, 1.0)
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 3))
    ws = _inner(env).workspace
    labeller = SensedOracleLabeller(env)
    labeller.reset(obs, info)
    x, y, _ = info["pose"]
    reach = _inner(env).known_map.sensor.max_range_m
    near = {
        i for i, o in enumerate(ws.obstacles) if o.polygon.distance(shapely.Point(x, y)) <= reach
    }
    assert labeller.sensed == near and len(near) < len(ws.obstacles)
    for _ in range(1500):
        obs, _, terminated, truncated, info = env.step(labeller.act(obs, info))
        if terminated or truncated:
            break
    assert info["is_success"] and info["collisions"] == 0
    assert labeller.sensed_replans >= 1 and len(labeller.sensed) > len(near)


def test_the_sensed_oracle_is_the_oracle_on_a_known_map() -> None:
    env = episodes.make_env(0.5)
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 1))
    sensed, oracle = SensedOracleLabeller(env), OracleLabeller(env)
    sensed.reset(obs, info)
    oracle.reset(obs, info)
    for _ in range(200):
        action = oracle.act(obs, info)
        np.testing.assert_array_equal(sensed.act(obs, info), action)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert sensed.sensed_replans == 0
