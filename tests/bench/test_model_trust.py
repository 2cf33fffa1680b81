"""``hvff-bench`` and model files that are not shipped: ``ppo:PATH`` and a
``$HVFF_GYM_MODELS`` of other bytes are refused before anything runs (exit 2, the file and
the flag named); ``--trust-models`` accepts them, with a warning, in every worker."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.bench import registry
from hvff_gym.bench.cli import main
from hvff_gym.envs import env_id
from hvff_gym.policies import model_files as mf

SPECIALIST = "ppo/HVFF-SPSet08-v0"


@pytest.fixture
def tiny_model(tmp_path: Path) -> Path:
    """An untrained PPO model in ``tmp_path/mine/model.zip`` (not shipped)."""
    sb3: Any = pytest.importorskip("stable_baselines3")
    env = gym.make("HVFF-Fig3b-TouchingPair-v0")
    path = tmp_path / "mine" / "model.zip"
    path.parent.mkdir()
    model = sb3.PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [8]},
    )
    model.save(path)
    return path


def _bench(tmp_path: Path, *args: str) -> int:
    return main([*args, "--trials", "2", "--out", str(tmp_path / "out")])


def test_a_model_from_elsewhere_is_refused_before_anything_runs(
    tiny_model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        _bench(tmp_path, "--workspaces", "Fig3b-TouchingPair", "--policies", f"ppo:{tiny_model}")
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"policy 'ppo:{tiny_model}': {tiny_model}: not a shipped model file" in err
    assert "runs code stored in the file" in err and "--trust-models" in err
    assert not (tmp_path / "out" / "episodes.csv").exists()


@pytest.mark.slow
def test_trust_models_accepts_it_in_every_worker_with_a_warning(
    tiny_model: Path, tmp_path: Path
) -> None:
    args = ["--workspaces", "Fig3b-TouchingPair", "--policies", f"ppo:{tiny_model}"]
    with pytest.warns(UserWarning, match=rf"{tiny_model}: loading a model file that is not"):
        # Two workers, one episode each: both loaded the model (an error row would exit 1).
        assert _bench(tmp_path, *args, "--jobs", "2", "--trust-models") == 0
    with (tmp_path / "out" / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and all(r["outcome"] != "error" and not r["error"] for r in rows)


def test_models_dir_elsewhere_loads_the_shipped_bytes_and_refuses_others(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    folder = tmp_path / "models" / SPECIALIST
    folder.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.json"):
        shutil.copy(mf.SHIPPED_MODELS_DIR / SPECIALIST / name, folder / name)
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path / "models"))
    env = gym.make(env_id("SPSet08"))
    registry.make_policy("ppo", env)  # a copy of the shipped bytes is shipped: no flag
    model = folder / "model.zip"
    expected = mf.sha256_hex(model.read_bytes())
    data = bytearray(model.read_bytes())
    data[len(data) // 2] ^= 0x01
    model.write_bytes(bytes(data))
    actual = mf.sha256_hex(bytes(data))
    with pytest.raises(mf.UntrustedModelError) as info:
        registry.make_policy("ppo", env)
    message = str(info.value)
    assert f"{model}: not a shipped model file: its sha256 {actual}" in message
    assert f"(the shipped {SPECIALIST}/model.zip has sha256 {expected})" in message
    with pytest.raises(SystemExit) as exit_info:
        _bench(tmp_path, "--workspaces", "SPSet08", "--policies", "ppo")
    assert exit_info.value.code == 2
    assert f"policy 'ppo': {model}: not a shipped model file" in capsys.readouterr().err
