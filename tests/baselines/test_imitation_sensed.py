"""baselines.imitation on a map the student builds from its own sensors: the ``sensed``
window source in a student's layout, the ``sensed-map`` expert (no a-priori map), the
``--map-source``/``--hide-map`` options, and a one-round run of the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from _imitation_args import tiny_train_args

import hvff_gym  # noqa: F401 - registers the ids

pytest.importorskip("stable_baselines3")

from baselines.imitation import episodes
from baselines.imitation.__main__ import build_parser, main
from baselines.imitation.expert import EXPERTS, SensedMapLabeller
from baselines.imitation.partial import set_unknown_fraction
from hvff_gym.envs.observations import KnownMapObservationConfig, SensedMapFeatures
from hvff_gym.policies.learned import StudentObservation, StudentPolicy

SENSED = KnownMapObservationConfig(map_source="sensed")


def test_a_sensed_layout_round_trips_through_observation_json(tmp_path: Path) -> None:
    observe = StudentObservation(SENSED, frame_stack=2)
    observe.save(tmp_path)
    data = json.loads((tmp_path / "observation.json").read_text())
    assert data["known_map"]["map_source"] == "sensed"
    back = StudentObservation.beside(tmp_path / "model.zip")
    assert back.to_dict() == observe.to_dict()
    assert back.known_map is not None and back.known_map.map_source == "sensed"


@pytest.mark.slow
def test_the_student_observation_builds_its_map_from_the_ranges() -> None:
    env = episodes.make_env(0.5)
    set_unknown_fraction(env, 1.0)
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 2))
    observe = StudentObservation(SENSED)
    s = observe.reset(env, obs, info)
    assert observe.space(env.observation_space).contains(s)
    features = observe._features
    assert isinstance(features, SensedMapFeatures)
    for _ in range(100):
        obs, _, terminated, truncated, info = env.step(np.array([0.5, 0.5], dtype=np.float32))
        s = observe(obs, info)
        assert observe.space(env.observation_space).contains(s)
        if terminated or truncated:
            break
    assert features.sensed_cells > 0
    # The next episode starts from an empty map.
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 3))
    observe.reset(env, obs, info)
    assert observe._features is not features


@pytest.mark.slow
@pytest.mark.parametrize(("family", "difficulty"), [("procedural", 0.9), ("staggered", 0.5)])
def test_the_sensed_map_expert_reaches_the_goal_on_a_hidden_map(
    family: str, difficulty: float
) -> None:
    env = episodes.make_env(difficulty, family)
    set_unknown_fraction(env, 1.0)
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 4))
    assert env.unwrapped.known_map.obstacles == ()  # type: ignore[attr-defined]
    labeller = EXPERTS["sensed-map"](env)
    labeller.reset(obs, info)
    for _ in range(2000):
        obs, _, terminated, truncated, info = env.step(labeller.act(obs, info))
        if terminated or truncated:
            break
    assert info["is_success"] and info["collisions"] == 0
    state = labeller.state()
    assert state["sensed_replans"] >= 1 and state["searches"] > 1


@pytest.mark.slow
def test_the_sensed_map_expert_reads_no_obstacle_of_the_map() -> None:
    actions = []
    for fraction in (0.0, 1.0):  # the same map, every obstacle known, then none
        env = episodes.make_env(0.5)
        set_unknown_fraction(env, fraction)
        obs, info = env.reset(seed=episodes.train_seed(0, 0, 5))
        labeller = SensedMapLabeller(env)
        labeller.reset(obs, info)
        run = []
        for _ in range(150):
            action = labeller.act(obs, info)
            run.append(action.tobytes())
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        actions.append(run)
    assert actions[0] == actions[1]


def test_map_source_and_hide_map_options(capsys: pytest.CaptureFixture[str]) -> None:
    parser = build_parser()
    args = parser.parse_args(
        ["train", "--out", "x", "--known-map", "cost", "--map-source", "sensed", "--hide-map"]
    )
    assert args.map_source == "sensed" and args.hide_map
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["train", "--out", "x", "--map-source", "lidar"])
    assert exc.value.code == 2 and "lidar" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="needs the window's channels"):
        main(["train", "--out", "x", "--map-source", "sensed"])
    with pytest.raises(SystemExit, match="pass one or the other"):
        main(["train", "--out", "x", "--hide-map", "--unknown-fraction-range", "0,1"])


@pytest.mark.slow
def test_one_round_of_the_sensed_recipe_trains_and_runs_with_the_map_hidden(
    tmp_path: Path, trusted_models: None
) -> None:
    out = tmp_path / "run"
    record = main(
        tiny_train_args(
            out, "--hide-map", map_source="sensed", expert="sensed-map", bc_epochs="2",
            max_steps="250",
        )
    )  # fmt: skip
    assert record["config"]["expert"] == "sensed-map"
    assert tuple(record["config"]["unknown_fraction_range"]) == (1.0, 1.0)
    assert record["config"]["unknown_zero_share"] == 0.0
    layout = json.loads((out / "observation.json").read_text())
    assert layout["known_map"]["map_source"] == "sensed"
    # The saved student loads and acts on a hidden map, as hvff-bench --hide-map runs it.
    env = episodes.make_env(0.5)
    set_unknown_fraction(env, 1.0)
    obs, info = env.reset(seed=episodes.VALIDATION_FIRST_SEED)
    policy = StudentPolicy.load(out / "model.zip", env)
    policy.reset(obs, info)
    for _ in range(20):
        obs, *_, info = env.step(policy.act(obs, info))
    assert isinstance(policy.observe._features, SensedMapFeatures)
    results = main(
        ["evaluate", str(out / "model.zip"), "--split", "validation", "--episodes", "1",
         "--hide-map"]
    )  # fmt: skip
    assert results[0]["episodes"] == 1


@pytest.mark.slow
def test_the_known_sensed_map_expert_reaches_the_goal_on_a_partly_known_map() -> None:
    env = episodes.make_env(0.9)
    set_unknown_fraction(env, 0.5)
    obs, info = env.reset(seed=episodes.train_seed(0, 0, 4))
    known = env.unwrapped.known_map.obstacles  # type: ignore[attr-defined]
    assert known and len(known) < len(env.unwrapped.workspace.obstacles)  # type: ignore[attr-defined]
    labeller = EXPERTS["known-sensed-map"](env)
    labeller.reset(obs, info)
    assert labeller.map is not None
    # The known obstacles are blocked before anything is sensed: fewer free cells than on
    # the bare field's grid.
    bare = SensedMapFeatures(
        env.unwrapped.known_map,  # type: ignore[attr-defined]
        info["goal"],
        KnownMapObservationConfig(map_source="sensed"),
    )
    assert labeller.map._walls_free.sum() < bare._walls_free.sum()
    for _ in range(2000):
        obs, _, terminated, truncated, info = env.step(labeller.act(obs, info))
        if terminated or truncated:
            break
    assert info["is_success"] and info["collisions"] == 0
