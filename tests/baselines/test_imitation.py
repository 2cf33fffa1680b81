"""baselines.imitation: oracle labels, BC reduces the imitation loss, DAgger aggregates the
states the student visits, and the student saves, loads and runs as an SB3 PPO model."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from _imitation_args import tiny_train_args

import hvff_gym  # noqa: F401 - registers the ids

pytest.importorskip("stable_baselines3")

from baselines.imitation import collection, dagger, episodes, fit
from baselines.imitation.expert import OracleLabeller
from hvff_gym.envs.observations import KnownMapObservationConfig
from hvff_gym.policies.learned import (
    StudentObservation,
    StudentPolicy,
    deterministic_action,
)
from hvff_gym.policies.oracle import PathFollowerPolicy

SMALL_MAP = KnownMapObservationConfig(window_cells=3, window_cell_m=0.5)


def test_oracle_labels_are_the_oracles_actions_in_range_and_replan_off_path() -> None:
    env = gym.make("HVFF-SPSet05-v0")
    obs, info = env.reset(seed=0)
    labeller = OracleLabeller(env)
    labeller.reset(obs, info)
    oracle = PathFollowerPolicy.from_env(env)
    oracle.reset(obs, info)
    for _ in range(30):  # while the oracle drives, the labels are its own actions
        label = labeller.act(obs, info)
        np.testing.assert_array_equal(label, oracle.act(obs, info))
        assert env.action_space.contains(label)
        obs, *_, info = env.step(label)
    assert labeller.replans == 0
    for _ in range(40):  # someone else drives it off the plan: the labeller re-plans
        labeller.act(obs, info)
        obs, _, terminated, _, info = env.step(np.array([1.0, 0.2], dtype=np.float32))
        if terminated:
            break
    assert labeller.replans >= 1


def test_collect_with_the_oracle_driving_reaches_the_goal_and_labels_every_step() -> None:
    env = episodes.make_env(0.5)
    observe = StudentObservation(SMALL_MAP)
    batch = collection.collect(env, observe, [episodes.train_seed(0, 0, 0)], max_steps=3000)
    assert batch.successes == 1 and batch.collisions == 0 and batch.student_steps == 0
    assert batch.observations.shape == (batch.steps, 29 + 9)
    assert np.all(np.abs(batch.actions) <= 1.0)
    assert batch.steps > 100


def test_turned_starts_keep_the_position_and_draw_the_heading() -> None:
    env = episodes.make_env(0.5)
    observe = StudentObservation()
    seed = episodes.train_seed(0, 0, 0)
    plain = collection.collect(env, observe, [seed], max_steps=1)
    turned = collection.collect(env, observe, [seed], max_steps=1, turned_start_share=1.0)
    # Same workspace and start position (the goal distance), another heading (bearing).
    assert turned.observations[0, 24] == pytest.approx(plain.observations[0, 24], abs=1e-6)
    assert abs(turned.observations[0, 26] - plain.observations[0, 26]) > 0.01


def test_bc_reduces_the_imitation_loss_and_the_model_loads_with_ppo(
    tmp_path: Path, trusted_models: None
) -> None:
    from stable_baselines3 import PPO

    env = episodes.make_env(0.5)
    observe = StudentObservation(SMALL_MAP)
    batch = collection.collect(
        env, observe, [episodes.train_seed(0, 0, k) for k in range(2)], max_steps=400
    )
    model = fit.new_student(observe, seed=0, net_arch=[32])
    before = fit.imitation_loss(model, batch.observations, batch.actions)
    losses = fit.bc_fit(
        model, batch.observations, batch.actions, epochs=15, batch_size=128, learning_rate=3e-3
    )
    after = fit.imitation_loss(model, batch.observations, batch.actions)
    assert after < 0.5 * before
    assert losses[-1] < losses[0]
    # log_std follows the residual (clipped), so PPO would start near the clone.
    assert np.all(model.policy.log_std.detach().numpy() <= fit.LOG_STD_MAX)
    path = tmp_path / "model.zip"
    model.save(path)
    observe.save(tmp_path)
    loaded = PPO.load(path, device="cpu")
    obs = batch.observations[:5]
    action, _ = loaded.predict(obs, deterministic=True)
    assert action.shape == (5, 2) and np.all(np.abs(action) <= 1.0)
    # The fast path is SB3's deterministic predict.
    np.testing.assert_allclose(deterministic_action(loaded, obs[0]), action[0], atol=1e-6)
    # ... and the policy rebuilds the observation from obs and info alone.
    policy = StudentPolicy.load(path, env)
    o, info = env.reset(seed=episodes.train_seed(0, 0, 0))
    policy.reset(o, info)
    np.testing.assert_allclose(policy.act(o, info), action[0], atol=1e-6)


def test_dagger_collect_grows_the_dataset_with_student_states() -> None:
    env = episodes.make_env(0.5)
    observe = StudentObservation()
    model = fit.new_student(observe, seed=0, net_arch=[16])  # untrained: drives badly
    seeds = [episodes.train_seed(0, 1, 0)]
    mixed = collection.collect(
        env, observe, seeds, model=model, beta=0.0, max_steps=200, rng=np.random.default_rng(0)
    )
    expert = collection.collect(env, observe, seeds, max_steps=200)
    assert mixed.student_steps == mixed.steps > 0  # beta 0: the student drove every step
    assert not np.array_equal(mixed.observations[-1], expert.observations[-1])
    # Labels are the oracle's: in range, and not the student's own actions.
    assert np.all(np.abs(mixed.actions) <= 1.0)
    own = np.array([deterministic_action(model, o) for o in mixed.observations[:20]])
    assert not np.allclose(own, mixed.actions[:20], atol=0.05)
    with pytest.raises(ValueError, match="needs a student"):
        collection.collect(env, observe, seeds, beta=0.5)


def test_frame_stack_matches_vecframestack_layout() -> None:
    env = gym.make("HVFF-SPSet01-v0")
    observe = StudentObservation(None, frame_stack=3)
    o0, info = env.reset(seed=0)
    s0 = observe.reset(env, o0, info)
    assert s0.shape == (87,)
    np.testing.assert_array_equal(s0[:58], 0.0)  # zeros before the first step
    np.testing.assert_array_equal(s0[58:], o0)
    o1, *_, info = env.step(np.array([0.5, 0.5], dtype=np.float32))
    s1 = observe(o1, info)
    np.testing.assert_array_equal(s1[29:58], o0)
    np.testing.assert_array_equal(s1[58:], o1)
    assert observe.space(env.observation_space).contains(s1)


def test_seeds_of_the_splits_are_disjoint() -> None:
    train = {episodes.train_seed(s, r, e) for s in (0, 5) for r in (0, 99) for e in (0, 9999)}
    assert min(train) >= episodes.TRAIN_SEED_BASE > episodes.TEST_FIRST_SEED + 10_000
    assert episodes.VALIDATION_FIRST_SEED + 10_000 < episodes.TEST_FIRST_SEED


@pytest.mark.slow
def test_run_dagger_writes_a_run_folder_and_the_cli_evaluates_it(
    tmp_path: Path, trusted_models: None
) -> None:
    from baselines.imitation.__main__ import main

    out = tmp_path / "run"
    record = main(
        tiny_train_args(out, bc_episodes="2", bc_epochs="2", max_steps="300", train_maps="1")
    )
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert [int(r["round"]) for r in rows] == [0, 1]
    assert float(rows[0]["beta"]) == 1.0 and float(rows[1]["beta"]) == 0.5
    assert int(rows[1]["dataset_size"]) > int(rows[0]["dataset_size"])
    assert int(rows[1]["student_steps"]) > 0
    run = json.loads((out / "run.json").read_text())
    assert run == json.loads(json.dumps(record, default=float))
    assert run["command"].startswith("python -m baselines.imitation train")
    assert "10000 * 99" in run["seeds"]["train"]  # --train-maps: one fixed map, replayed
    assert (out / "model.zip").is_file() and (out / "observation.json").is_file()
    results = main(["evaluate", str(out / "model.zip"), "--split", "validation", "--episodes", "1"])
    assert results[0]["episodes"] == 1 and results[0]["first_seed"] == 500_000


def test_staggered_walls_cross_the_start_goal_leg_and_stay_solvable() -> None:
    from shapely.geometry import LineString

    from baselines.imitation.maps import StaggeredParams, add_staggered_walls
    from hvff_gym import ProceduralParams, generate_workspace
    from hvff_gym.planning.search import path_exists

    params = ProceduralParams(difficulty=0.5, obstacle_count=episodes.STAGGERED_OBSTACLES)
    composed = 0
    for seed in range(4):
        base = generate_workspace(seed, params)
        ws = add_staggered_walls(base, seed)
        assert ws == add_staggered_walls(base, seed)  # deterministic per seed
        if ws is base:
            continue
        composed += 1
        assert path_exists(
            ws.scene(),
            (ws.start.x, ws.start.y),
            (ws.goal.x, ws.goal.y),
            cell_m=0.1,
            margin_m=0.25,
            approx="under",
        )
        leg = LineString([(ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)])
        added = [o for o in ws.obstacles if o not in base.obstacles]
        assert len(added) >= 3  # at least one wall with a gap: two pieces, and more
        assert any(o.polygon.intersects(leg) for o in added)
    assert composed >= 3
    with pytest.raises(ValueError, match="gaps"):
        StaggeredParams(gaps=(0, 2))


def test_staggered_env_is_deterministic_per_seed_and_dagger_validates_on_it() -> None:
    env = episodes.make_env(0.5, "staggered")
    env.reset(seed=7)
    first = env.unwrapped.workspace
    env.reset(seed=8)
    env.reset(seed=7)
    assert env.unwrapped.workspace == first and first.name.endswith("-staggered")
    config = dagger.DaggerConfig(
        out_dir="", staggered_difficulties=(0.7,), validation_staggered_difficulties=(0.5,)
    )
    assert config.training_sets() == [("procedural", 0.5), ("procedural", 0.9), ("staggered", 0.7)]
    assert config.validation_sets()[-1] == ("staggered", 0.5)
    with pytest.raises(ValueError, match="unknown family"):
        episodes.make_env(0.5, "mazes")


@pytest.mark.slow
def test_finetune_keeps_the_actor_during_the_value_warmup_and_writes_a_run(
    tmp_path: Path, trusted_models: None
) -> None:
    import torch
    from stable_baselines3 import PPO

    from baselines.imitation.finetune import FinetuneConfig, run_finetune

    observe = StudentObservation(SMALL_MAP)
    student = fit.new_student(observe, seed=0, net_arch=[16])
    student.save(tmp_path / "student.zip")
    observe.save(tmp_path)
    out = tmp_path / "ft"
    record = run_finetune(
        FinetuneConfig(
            model=str(tmp_path / "student.zip"),
            out_dir=str(out),
            timesteps=128,
            value_warmup_steps=128,
            n_envs=1,
            n_steps=64,
            eval_every_steps=128,
            sets=(("procedural", 0.5),),
            validation_sets=(("staggered", 0.5),),
            validation_episodes=1,
        )
    )
    assert [r["timesteps"] for r in record["rows"]] == [0, 128]
    tuned = PPO.load(out / "checkpoints" / "step_128.zip", device="cpu")
    before = dict(student.policy.named_parameters())
    for name, p in tuned.policy.named_parameters():  # warm-up only: the actor is unchanged
        same = torch.equal(p, before[name])
        assert same if not name.startswith(("value_net", "mlp_extractor.value")) else True
    assert not torch.equal(tuned.policy.value_net.weight, student.policy.value_net.weight)
    assert (out / "model.zip").is_file() and (out / "observation.json").is_file()


def test_ship_copies_the_run_and_writes_the_card_from_its_files(tmp_path: Path) -> None:
    from baselines.imitation.card import STUDENT_COLUMN, ship
    from baselines.imitation.student import SHIPPED_MODEL

    shipped = SHIPPED_MODEL.parent
    bench = shipped / "bench-table2-summary.json"
    card = ship(shipped, bench, shipped / "test-split.json", tmp_path / "il").read_text()
    summary = json.loads(bench.read_text())
    total = sum(c[STUDENT_COLUMN]["successes"] for c in summary["workspaces"].values())
    assert (
        f"({total}/105)" in card
        and json.loads((shipped / "run.json").read_text())["command"] in card
    )
    assert (tmp_path / "il" / "model.zip").read_bytes() == SHIPPED_MODEL.read_bytes()
    broken = tmp_path / "other.json"
    broken.write_text(json.dumps({"workspaces": {"SPSet01": {"hvff": {}}}}))
    with pytest.raises(ValueError, match=r"no baselines\.imitation\.student:ILStudent"):
        ship(shipped, broken, shipped / "test-split.json", tmp_path / "x")


def test_the_plugins_refuse_a_model_from_elsewhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("sb3_contrib")
    from baselines.imitation import recurrent, student
    from hvff_gym.policies.model_files import UntrustedModelError

    model = tmp_path / "model.zip"
    model.write_bytes(b"whatever it holds, it is not the shipped bytes")
    env = episodes.make_env(0.5)
    for variable, plugin in (
        (student.MODEL_ENV, student.ILStudent),
        (recurrent.MODEL_ENV, recurrent.RLStudent),
    ):
        monkeypatch.setenv(variable, str(model))
        with pytest.raises(UntrustedModelError, match=r"model\.zip: not a shipped model file"):
            plugin.from_env(env)


@pytest.mark.slow
def test_run_dagger_stopped_by_its_wall_time_says_so_in_run_json(tmp_path: Path) -> None:
    from baselines.imitation.__main__ import main

    out = tmp_path / "run"
    record = main(tiny_train_args(out, rounds="3", train_maps="1", max_wall_time_min="0"))
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert [int(r["round"]) for r in rows] == [0]  # no round after the limit
    run = json.loads((out / "run.json").read_text())
    assert run["stopped"] == "wall time limit before round 1" == record["stopped"]
