"""baselines/hyperparams/ppo.yml through rl-zoo3 itself: its loader, its training script and
its enjoy script (on a zoo run, and on the shipped models through ``baselines.enjoy``)."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import hvff_gym  # noqa: F401 - registers the ids, as --gym-packages hvff_gym does
from baselines import hyperparams as hp
from baselines import train as tr

PPO_YML = Path(tr.DEFAULT_CONF_DIR) / "ppo.yml"
ROOT = Path(__file__).resolve().parents[2]


def test_rl_zoo_reads_the_file_as_baselines_does(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    from rl_zoo3.exp_manager import ExperimentManager

    table = hp.load_file(PPO_YML)
    for env_id in ("HVFF-SPSet08-v0", "HVFF-Random-v0"):
        manager = ExperimentManager(
            argparse.Namespace(), "ppo", env_id, str(tmp_path), config=str(PPO_YML)
        )
        hyperparams, saved = manager.read_hyperparameters()
        assert saved == table[env_id]
        assert hyperparams["env_kwargs"] == table[env_id]["env_kwargs"]


@pytest.mark.slow
def test_rl_zoo_trains_an_hvff_env_from_the_file(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "HVFF-SPSet08-v0",
        "--gym-packages",
        "hvff_gym",
        "-conf",
        str(PPO_YML),
        "-n",
        "256",
        "--eval-freq",
        "-1",
        "--save-freq",
        "-1",
        "-f",
        str(tmp_path),
        "--seed",
        "0",
        "--hyperparams",
        "n_envs:2",
        "n_steps:128",
        "batch_size:64",
        "policy_kwargs:dict(net_arch=[16])",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    run = tmp_path / "ppo" / "HVFF-SPSet08-v0_1"
    assert (run / "HVFF-SPSet08-v0.zip").is_file()
    assert (run / "HVFF-SPSet08-v0" / "vecnormalize.pkl").is_file()
    config = (run / "HVFF-SPSet08-v0" / "config.yml").read_text()
    assert "progress_metric: geodesic" in config
    # The zoo's own enjoy script loads that run (it needs requests, which the zoo extra
    # installs: huggingface_hub no longer does).
    enjoy = [
        sys.executable,
        "-m",
        "rl_zoo3.enjoy",
        "--algo",
        "ppo",
        "--env",
        "HVFF-SPSet08-v0",
        "--gym-packages",
        "hvff_gym",
        "-f",
        str(tmp_path),
        "--exp-id",
        "1",
        "--no-render",
        "-n",
        "50",
    ]
    out = subprocess.run(enjoy, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert f"Loading {run / 'HVFF-SPSet08-v0.zip'}" in out.stdout
    assert "Loading running average" in out.stdout  # VecNormalize statistics applied


def test_enjoy_reads_the_shipped_layout_settings() -> None:
    from baselines import enjoy

    shipped = Path(enjoy.DEFAULT_FOLDER) / "ppo" / "HVFF-SPSet08-v0"
    settings = enjoy.zoo_hyperparams(shipped / "hyperparams.json")
    assert settings["normalize"] is True
    assert settings["normalize_kwargs"] == {"norm_obs": True, "norm_reward": False}
    assert settings["env_kwargs"] == {"reward": {"progress_metric": "geodesic"}}
    assert "env_wrapper" not in settings  # exploring starts shape training only
    params = json.loads((shipped / "hyperparams.json").read_text())
    assert params["env_wrapper"]  # ... and the run did use one


def test_rl_zoo_enjoy_runs_a_shipped_model(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("rl_zoo3")
    from baselines import enjoy

    # -f baselines/models, the zoo's folder argument, is the default.
    enjoy.main(
        [
            "--algo",
            "ppo",
            "--env",
            "HVFF-SPSet01-v0",
            "--no-render",
            "-n",
            "800",
            "--num-threads",
            "1",
        ]
    )
    out = capsys.readouterr().out
    model = Path(enjoy.DEFAULT_FOLDER) / "ppo" / "HVFF-SPSet01-v0" / "model.zip"
    assert f"Loading {model}" in out
    assert "Loading running average" in out
    # Normalised as in training, the specialist reaches its goal (it would not on raw
    # observations).
    assert "Success rate: 100.00%" in out


def test_enjoy_names_both_places_it_looked(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    from baselines import enjoy

    assert enjoy._has_folder(["--env", "X", "-f", "a"]) and enjoy._has_folder(["--folder=a"])
    assert not enjoy._has_folder(["--env", "X", "-n", "5"])
    with pytest.raises(
        ValueError,
        match=r"folder was not found; nor a shipped model at "
        r".*HVFF-SPSet01-v0/model\.zip",
    ):
        enjoy.main(["--env", "HVFF-SPSet01-v0", "-f", str(tmp_path), "--no-render"])


def test_enjoy_checks_what_the_zoo_unpickles(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("rl_zoo3")
    from baselines import enjoy
    from hvff_gym.policies.model_files import TRUST_MODELS_ENV, UntrustedModelError

    shipped = Path(enjoy.DEFAULT_FOLDER) / "ppo" / "HVFF-SPSet01-v0"
    enjoy.check_zoo_files(shipped / "model.zip", shipped)  # shipped bytes: nothing to accept
    folder = tmp_path / "ppo" / "HVFF-SPSet01-v0"
    folder.mkdir(parents=True)
    (folder / "model.zip").write_bytes(b"a model from elsewhere")
    (folder / "hyperparams.json").write_bytes((shipped / "hyperparams.json").read_bytes())
    with pytest.raises(UntrustedModelError, match=r"HVFF-SPSet01-v0/model\.zip: not a shipped"):
        enjoy.main(["--env", "HVFF-SPSet01-v0", "-f", str(tmp_path), "--no-render"])
    (folder / "vecnormalize.pkl").write_bytes(b"a pickle from elsewhere")
    with pytest.raises(UntrustedModelError, match=r"vecnormalize\.pkl: not a shipped"):
        enjoy.check_zoo_files(shipped / "model.zip", folder)
    monkeypatch.setenv(TRUST_MODELS_ENV, "1")
    with pytest.warns(UserWarning, match=r"vecnormalize\.pkl: loading a model file"):
        enjoy.check_zoo_files(shipped / "model.zip", folder)
