"""Third-party policies by dotted path, and SB3 models by ``ppo:model.zip``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hvff_gym.bench.cli import main


def _bench(tmp_path: Path, policy: str, trials: int = 1) -> Path:
    """``hvff-bench`` on Fig3b-TouchingPair with one policy; the output folder."""
    out = tmp_path / "out"
    args = ["--workspaces", "Fig3b-TouchingPair", "--policies", policy]
    assert main([*args, "--trials", str(trials), "--jobs", "1", "--out", str(out)]) == 0
    return out


def _run(tmp_path: Path, policy: str) -> dict:
    out = _bench(tmp_path, policy)
    return json.loads((out / "summary.json").read_text())["workspaces"]["Fig3b-TouchingPair"]


def _tiny_ppo(sb3: Any, env: Any) -> Any:
    """A PPO model trained for 64 steps on ``env`` (enough to save, load and act)."""
    model = sb3.PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        n_epochs=1,
        seed=0,
        policy_kwargs={"net_arch": [8]},
        device="cpu",
    )
    model.learn(64)
    return model


def test_plugin_with_from_env(tmp_path: Path) -> None:
    cell = _run(tmp_path, "bench_plugin:FromEnvPolicy")["bench_plugin:FromEnvPolicy"]
    assert cell["success_rate"] == 1.0


def test_plugin_built_from_known_map(tmp_path: Path) -> None:
    cell = _run(tmp_path, "bench_plugin:KnownMapPolicy")["bench_plugin:KnownMapPolicy"]
    assert cell["timeout_rate"] == 1.0
    assert cell["path_length_m"] is None  # over successful episodes only: none


def test_plugin_with_the_old_reset_signature_still_runs(tmp_path: Path) -> None:
    # LegacyResetPolicy has reset(obs, info) and seed(s), the contract before reset took
    # seed=: the runner still calls seed(trial's seed) and then reset. It drives ahead only
    # in the trial seeded 0 and spins in place otherwise, so the seed must have reached it.
    import csv

    out = _bench(tmp_path, "bench_plugin:LegacyResetPolicy", trials=2)
    with (out / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["trial"], r["seed"]) for r in rows] == [("0", "0"), ("1", "1")]
    drove, spun = (float(r["path_length_m"]) for r in rows)
    assert drove > 0.5 and spun < 0.05
    assert rows[1]["outcome"] == "timeout"


@pytest.mark.slow
def test_ppo_model(tmp_path: Path, trusted_models: None) -> None:
    gym = pytest.importorskip("gymnasium")
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("HVFF-Fig3b-TouchingPair-v0")
    model = _tiny_ppo(sb3, env)
    path = tmp_path / "tiny.zip"
    model.save(path)
    spec = f"ppo:{path}"
    cell = _run(tmp_path, spec)[spec]
    assert cell["trials"] == 1
    assert cell["success_rate"] == 0.0  # 64 steps of training do not reach a goal 13 m away
    assert cell["decision_ms_median"] > 0


def test_ppo_model_with_vecnormalize_normalises_observations(
    tmp_path: Path, trusted_models: None
) -> None:
    gym = pytest.importorskip("gymnasium")
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from hvff_gym.bench.registry import SB3Policy

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("HVFF-Fig3b-TouchingPair-v0")]))
    model = _tiny_ppo(sb3, venv)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    policy = SB3Policy(str(tmp_path / "model.zip"))
    assert policy.normalizer is not None and policy.normalizer.training is False
    obs, info = gym.make("HVFF-Fig3b-TouchingPair-v0").reset(seed=0)
    expected = np.clip(
        (obs - venv.obs_rms.mean) / np.sqrt(venv.obs_rms.var + venv.epsilon),
        -venv.clip_obs,
        venv.clip_obs,
    )
    np.testing.assert_allclose(policy.normalizer.normalize_obs(obs), expected, rtol=1e-6)
    want, _ = model.predict(expected.astype(np.float32), deterministic=True)
    np.testing.assert_allclose(policy.act(obs, info), want, rtol=1e-6)


@pytest.mark.slow
def test_summary_identifies_the_models_and_their_libraries(
    tmp_path: Path, trusted_models: None
) -> None:
    import hashlib
    from importlib import metadata

    gym = pytest.importorskip("gymnasium")
    sb3 = pytest.importorskip("stable_baselines3")
    from hvff_gym.bench import registry

    if not registry.shipped_ppo_available():
        pytest.skip("the shipped PPO models are not here")
    model = sb3.PPO(
        "MlpPolicy",
        gym.make("HVFF-Fig3b-TouchingPair-v0"),
        n_steps=64,
        batch_size=32,
        n_epochs=1,
        seed=0,
        policy_kwargs={"net_arch": [8]},
        device="cpu",
    )
    model.learn(64)
    mine = tmp_path / "mine" / "model.zip"
    mine.parent.mkdir()
    model.save(mine)
    out = tmp_path / "out"
    policies = f"ppo:{mine},ppo-general,ppo,oracle"
    assert (
        main(
            [
                "--workspaces",
                "SPSet01,SPSet05",
                "--policies",
                policies,
                "--trials",
                "1",
                "--jobs",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["versions"]["stable-baselines3"] == metadata.version("stable-baselines3")
    assert summary["versions"]["torch"] == metadata.version("torch")

    def sha256(path: Path) -> str:
        return hashlib.sha256(path.read_bytes()).hexdigest()

    models = summary["config"]["models"]
    assert sorted(models) == sorted([f"ppo:{mine}", "ppo-general", "ppo"])  # not oracle
    for workspace in ("SPSet01", "SPSet05"):
        assert models[f"ppo:{mine}"][workspace] == {
            "path": str(mine),
            "sha256": sha256(mine),
            "vecnormalize": None,
        }
        specialist = f"baselines/models/ppo/HVFF-{workspace}-v0"
        for policy, folder in (
            ("ppo-general", "baselines/models/ppo/HVFF-Random-v0"),
            ("ppo", specialist),
        ):
            root = registry.models_dir().parents[1]
            assert models[policy][workspace] == {
                "path": f"{folder}/model.zip",
                "sha256": sha256(root / folder / "model.zip"),
                "vecnormalize": {  # the statistics as data, not the pickle beside them
                    "path": f"{folder}/vecnormalize.json",
                    "sha256": sha256(root / folder / "vecnormalize.json"),
                },
            }
