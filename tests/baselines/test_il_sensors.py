"""``il-sensors``: DAgger over sequences of tangent-bug, the recurrent student, its runtime."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from baselines.imitation import sensors  # noqa: E402
from hvff_gym.bench import registry  # noqa: E402
from hvff_gym.policies.base import Track, declared_track  # noqa: E402
from hvff_gym.policies.learned import (  # noqa: E402
    ARCHITECTURE_FILE,
    WEIGHTS_FILE,
    RecurrentStudentPolicy,
)
from hvff_gym.policies.recurrent_net import RecurrentArch, build_net  # noqa: E402


def _tiny_config(**kwargs: Any) -> sensors.SensorsConfig:
    base: dict[str, Any] = {
        "rounds": 2,
        "episodes_round0": 2,
        "episodes_per_round": 1,
        "families": {"procedural": 1.0, "staggered": 1.0},
        "epochs_per_round": 1,
        "batch_episodes": 2,
        "chunk_steps": 8,
        "embed_dim": 8,
        "hidden_dim": 8,
        "head_dim": 8,
        "validation_maps": 1,
        "max_episode_steps": 30,
        "segment_steps": 5,
    }
    return sensors.SensorsConfig(**{**base, **kwargs})


def _env(name: str = "procedural", seed: int = sensors.TRAIN_MAP_SEED) -> Any:
    return sensors.make_map_env(sensors.family_map(name, seed), max_episode_steps=40)


def test_dagger_over_sequences_runs_and_resumes_on_a_tiny_budget(tmp_path: Path) -> None:
    cfg = _tiny_config()
    record = sensors.run_sensors_dagger(cfg, tmp_path, log=lambda s: None)
    assert [row["round"] for row in record["rows"]] == [0, 1]
    assert record["rows"][0]["beta"] == 1.0 and record["rows"][1]["beta"] == cfg.beta0
    assert record["labelled_steps"] == record["rows"][1]["dataset_steps"] > 0
    for folder in ("round_00", "round_01", "best"):
        assert (tmp_path / folder / WEIGHTS_FILE).is_file()
        assert (tmp_path / folder / ARCHITECTURE_FILE).is_file()
    # A finished run resumes to nothing new; another config is refused.
    again = sensors.run_sensors_dagger(cfg, tmp_path, log=lambda s: None)
    assert again["rows"] == record["rows"]
    with pytest.raises(ValueError, match="another config"):
        sensors.run_sensors_dagger(_tiny_config(seed=1), tmp_path, log=lambda s: None)
    # More rounds extend it: the data and the student of the rounds run are kept.
    longer = sensors.run_sensors_dagger(_tiny_config(rounds=3), tmp_path, log=lambda s: None)
    assert longer["rows"][:2] == record["rows"] and len(longer["rows"]) == 3
    assert (tmp_path / "data" / "round_02.npz").is_file()
    # A new run may start from this one's rounds, with other settings.
    child = tmp_path / "child"
    cfg_child = _tiny_config(rounds=4, takeover_range_m=0.4, init_from=str(tmp_path))
    grown = sensors.run_sensors_dagger(cfg_child, child, log=lambda s: None)
    assert [row["round"] for row in grown["rows"]] == [0, 1, 2, 3]
    assert grown["rows"][2]["run"] == str(tmp_path) and grown["rows"][3]["run"] == str(child)
    assert grown["init"]["rows"] == longer["rows"]


def test_the_expert_labels_every_step_the_student_drives() -> None:
    net = build_net(RecurrentArch(29, 8, 8, 8))
    env = _env()
    rng = np.random.default_rng(0)
    ep = sensors.run_episode(env, sensors.StudentActor(net), 0.0, rng, 5)
    assert ep.expert_steps == 0 and len(ep.obs) == len(ep.action) == len(ep.aux) > 0
    assert set(np.unique(ep.aux)) <= {0, 1, 2}
    expert = sensors.run_episode(env, None, 1.0, rng, 5)
    assert expert.expert_steps == len(expert.obs)
    # Expert intervention: with beta 0 the expert still drives when an obstacle is near.
    takeover = sensors.run_episode(
        env, sensors.StudentActor(net), 0.0, rng, 5, takeover_range_m=9.0
    )
    assert takeover.expert_steps == len(takeover.obs)


def test_held_out_maps_are_refused() -> None:
    with pytest.raises(ValueError, match="held-out"):
        sensors.family_map("procedural", 10**6)
    with pytest.raises(ValueError, match="held out"):
        sensors.family_map("gap-wall", 3)
    with pytest.raises(ValueError, match="gap-wall"):
        sensors.SensorsConfig(families={"gap-wall": 1.0})


def test_the_hidden_state_resets_at_every_episode(tmp_path: Path) -> None:
    torch.manual_seed(0)
    net = build_net(RecurrentArch(29, 8, 8, 8))
    sensors.save_model(net, tmp_path)
    env = _env()
    policy = RecurrentStudentPolicy.load(tmp_path, env)
    obs = [env.observation_space.sample() for _ in range(6)]

    def episode() -> np.ndarray:
        policy.reset(obs[0], {})
        return np.stack([policy.act(o, {}) for o in obs])

    first, second = episode(), episode()
    np.testing.assert_array_equal(first, second)
    carried = np.stack([policy.act(o, {}) for o in obs])  # no reset: the state goes on
    assert not np.array_equal(first, carried)
    # One step of the runtime equals the same step of a whole-sequence forward pass.
    with torch.inference_mode():
        seq, _, _ = net(torch.as_tensor(np.stack(obs), dtype=torch.float32)[None])
    np.testing.assert_allclose(first, seq[0].numpy(), atol=1e-6)


def test_a_wrong_observation_length_or_architecture_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="obs_dim"):
        RecurrentArch(0)
    with pytest.raises(ValueError, match="unknown key"):
        RecurrentArch.from_dict({"kind": "gru", "obs_dim": 29, "layers": 2})
    net = build_net(RecurrentArch(31, 8, 8, 8))
    with pytest.raises(ValueError, match="length 31"):
        RecurrentStudentPolicy(net, _env())
    with pytest.raises(FileNotFoundError, match=r"model\.pt"):
        RecurrentStudentPolicy.load(tmp_path, _env())


def _shipped_episode(workspace: str, hide: bool, steps: int = 60) -> np.ndarray:
    spec = registry.resolve_workspaces([workspace])
    if hide:
        spec = registry.hide_maps(spec)
    env = registry.make_env(spec[0])
    policy = registry.make_policy(registry.IL_SENSORS, env)
    obs, info = env.reset(seed=3)
    policy.reset(obs, info, seed=3)
    actions = []
    for _ in range(steps):
        a = policy.act(obs, info)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            break
    return np.stack(actions)


def test_the_shipped_model_loads_and_acts_deterministically() -> None:
    if not registry.shipped_il_sensors_available():
        pytest.skip("the shipped il-sensors model is not here")
    registry.validate_policy(registry.IL_SENSORS)
    arch = json.loads((registry.il_sensors_dir() / ARCHITECTURE_FILE).read_text())
    assert arch["kind"] == "gru"
    first = _shipped_episode("SPSet05", hide=True)
    second = _shipped_episode("SPSet05", hide=True)
    assert first.shape[0] > 10
    assert first.tobytes() == second.tobytes()  # bitwise


def test_il_sensors_reads_only_the_sensors() -> None:
    if not registry.shipped_il_sensors_available():
        pytest.skip("the shipped il-sensors model is not here")
    assert registry.IL_SENSORS in registry.SENSORS_ONLY_LEARNED
    assert declared_track(RecurrentStudentPolicy) == Track("sensors", "none")
    env = registry.make_env(registry.resolve_workspaces(["SPSet05"])[0])
    policy = registry.make_policy(registry.IL_SENSORS, env)
    assert isinstance(policy, RecurrentStudentPolicy)
    # Its input is the env's observation (rays, goal, velocities), no map window.
    assert policy.net.arch.obs_dim == env.observation_space.shape[0]
    # The known map changes nothing: the same actions with the map shown and hidden.
    shown = _shipped_episode("SPSet05", hide=False)
    hidden = _shipped_episode("SPSet05", hide=True)
    assert shown.tobytes() == hidden.tobytes()


def test_validate_policy_names_the_missing_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path))
    with pytest.raises(registry.BenchInputError, match="il-sensors"):
        registry.validate_policy(registry.IL_SENSORS)


def test_the_card_is_written_from_the_run_and_bench_files(tmp_path: Path) -> None:
    from baselines.imitation import sensors_card

    run = tmp_path / "run"
    sensors.run_sensors_dagger(_tiny_config(rounds=1), run, log=lambda s: None)
    cell = {"trials": 2, "successes": 1, "success_rate": 0.5, "collision_rate": 0.5}
    sha = hashlib.sha256((run / "best" / WEIGHTS_FILE).read_bytes()).hexdigest()
    summary = {
        "config": {"trials": 2, "models": {"il-sensors": {"A": {"sha256": sha}}}},
        "workspaces": {"A": {"il-sensors": {**cell, "timeout_rate": 0.0}}},
    }
    (tmp_path / "t2.json").write_text(json.dumps(summary))
    dest = sensors_card.ship(run, tmp_path / "t2.json", None, tmp_path / "ship")
    text = (dest / "README.md").read_text()
    assert "50.0 %" in text and "1 of 2 trials" in text and "not measured" in text
    assert (dest / WEIGHTS_FILE).is_file() and (dest / "run.json").is_file()
    assert json.loads((dest / "results.json").read_text())["table2_hidden"]["successes"] == 1
    summary["config"]["models"]["il-sensors"]["A"]["sha256"] = "0" * 64
    (tmp_path / "t2.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="not the shipped"):
        sensors_card.ship(run, tmp_path / "t2.json", None, tmp_path / "ship")
