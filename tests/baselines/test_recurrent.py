"""baselines.imitation.recurrent: the LSTM policy's one-call sequences equal sb3-contrib's
loop, a run trains, saves and reloads, and the policy's memory is dropped at every reset."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the ids

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

import torch
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.imitation import episodes
from baselines.imitation.__main__ import main
from baselines.imitation.recurrent import (
    FastLstmPolicy,
    RLConfig,
    RLStudent,
    algo_beside,
    load_rl_model,
    new_model,
    run_rl,
    save_model,
)
from baselines.imitation.student import StudentObservation
from hvff_gym.envs.observations import KnownMapObservationConfig

SMALL_MAP = KnownMapObservationConfig(window_cells=3, window_cell_m=0.5)
SENSORS = StudentObservation().to_dict()


def _tiny(out: Path, algo: str = "recurrent-ppo", **kw: object) -> RLConfig:
    base: dict[str, object] = {
        "out_dir": str(out),
        "algo": algo,
        "observation": StudentObservation(SMALL_MAP).to_dict(),
        "timesteps": 64,
        "n_envs": 2,
        "n_steps": 32,
        "batch_size": 32,
        "n_epochs": 1,
        "net_arch": (8,),
        "lstm_hidden_size": 8,
        "eval_every_steps": 64,
        "validation_sets": (("procedural", 0.5),),
        "validation_episodes": 1,
    }
    base.update(kw)
    return RLConfig(**base)  # type: ignore[arg-type]


def _model(config: RLConfig) -> object:
    observe = StudentObservation.from_dict(config.observation)
    venv = DummyVecEnv([lambda: observe.wrap(episodes.make_env(0.5))])
    return new_model(config, venv)


@pytest.mark.parametrize("starts_mid_sequence", [False, True])
def test_fast_lstm_sequences_equal_sb3_contribs_per_step_loop(starts_mid_sequence: bool) -> None:
    torch.manual_seed(0)
    lstm = torch.nn.LSTM(5, 7)
    n_seq, length = 4, 6
    features = torch.randn(n_seq * length, 5)
    states = (torch.randn(1, n_seq, 7), torch.randn(1, n_seq, 7))
    starts = torch.zeros(n_seq, length)
    starts[0, 0] = starts[2, 0] = 1.0  # a sequence begins at an episode start
    if starts_mid_sequence:
        starts[1, 3] = 1.0  # not a pattern the buffer makes: the per-step loop runs
    ours = FastLstmPolicy._process_sequence(features, states, starts.reshape(-1), lstm)
    theirs = RecurrentActorCriticPolicy._process_sequence(
        features, states, starts.reshape(-1), lstm
    )
    torch.testing.assert_close(ours[0], theirs[0], rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(ours[1][0], theirs[1][0], rtol=1e-6, atol=1e-6)
    # a reset start must not see its initial state: sequence 0 as if started from zeros
    zero = (torch.zeros(1, 1, 7), torch.zeros(1, 1, 7))
    alone, _ = lstm(features[:length].unsqueeze(1), zero)
    torch.testing.assert_close(ours[0][:length], alone[:, 0], rtol=1e-6, atol=1e-6)


def test_config_rejects_bad_settings(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="algo"):
        RLConfig(out_dir=str(tmp_path), algo="sac")
    with pytest.raises(ValueError, match="n_steps"):
        RLConfig(out_dir=str(tmp_path), n_steps=0)
    with pytest.raises(ValueError, match="family"):
        RLConfig(out_dir=str(tmp_path), sets=(("maze", 0.5),))
    with pytest.raises(ValueError, match="frame stacking"):
        RLConfig(out_dir=str(tmp_path), observation={"known_map": None, "frame_stack": 4})


def test_the_policy_forgets_at_every_episode_start() -> None:
    model = _model(_tiny(Path("unused"), observation=SENSORS))
    env = episodes.make_env(0.5)
    observe = StudentObservation.from_dict(SENSORS)
    student = RLStudent(model, observe, env)
    obs, info = env.reset(seed=3)
    student.reset(obs, info)
    first = student.act(obs, info)
    assert student.state is not None
    for _ in range(20):
        obs, _, terminated, truncated, info = env.step(student.act(obs, info))
        assert not (terminated or truncated)
    carried = student.state
    # the same observation with 20 steps of memory acts differently than from a blank one
    with_memory, _ = model.predict(  # type: ignore[attr-defined]
        obs.reshape(1, -1), state=carried, episode_start=np.zeros(1, bool), deterministic=True
    )
    fresh = RLStudent(model, observe, env)
    fresh.reset(obs, info)
    assert not np.allclose(with_memory.reshape(-1), fresh.act(obs, info))
    # a new episode: the state is dropped, the first action is a fresh student's
    obs, info = env.reset(seed=3)
    student.reset(obs, info)
    assert student.state is None
    np.testing.assert_array_equal(student.act(obs, info), first)
    env.close()


@pytest.mark.parametrize("algo", ["recurrent-ppo", "ppo"])
def test_save_and_load_round_trip_gives_the_same_actions(
    tmp_path: Path, algo: str, trusted_models: None
) -> None:
    config = _tiny(tmp_path, algo, observation=SENSORS)
    model = _model(config)
    path = save_model(model, tmp_path / "m" / "model.zip", algo, StudentObservation())
    assert algo_beside(path) == algo
    loaded = load_rl_model.__wrapped__(str(path))
    if algo == "recurrent-ppo":
        assert isinstance(loaded, RecurrentPPO)
        assert isinstance(loaded.policy, FastLstmPolicy)
    env = episodes.make_env(0.5)
    actions = []
    for m in (model, loaded):
        student = RLStudent(m, StudentObservation(), env)
        obs, info = env.reset(seed=5)
        student.reset(obs, info)
        run = []
        for _ in range(15):
            a = student.act(obs, info)
            run.append(a)
            obs, *_, info = env.step(a)
        actions.append(np.array(run))
    np.testing.assert_array_equal(actions[0], actions[1])
    env.close()


@pytest.mark.slow
def test_a_tiny_run_writes_its_curve_and_a_loadable_model(
    tmp_path: Path, trusted_models: None
) -> None:
    out = tmp_path / "run"
    record = run_rl(_tiny(out, final_validation_episodes=1), "tiny")
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [64]
    run = json.loads((out / "run.json").read_text())
    assert run["command"] == "tiny" and run["best_timesteps"] == 64
    assert run["config"]["algo"] == "recurrent-ppo" and record["wall_time_s"] > 0
    assert run["final_validation"]["episodes"] == 1
    assert (out / "checkpoints" / "step_64.zip").is_file()
    assert algo_beside(out / "model.zip") == "recurrent-ppo"
    results = main(["evaluate", str(out / "model.zip"), "--split", "validation", "--episodes", "1"])
    assert results[0]["episodes"] == 1
