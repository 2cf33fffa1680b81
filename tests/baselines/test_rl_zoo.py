"""baselines/hyperparams/ppo.yml through rl-zoo3 itself: its loader and its training script."""

from __future__ import annotations

import argparse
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
        manager = ExperimentManager(argparse.Namespace(), "ppo", env_id, str(tmp_path),
                                    config=str(PPO_YML))
        hyperparams, saved = manager.read_hyperparameters()
        assert saved == table[env_id]
        assert hyperparams["env_kwargs"] == table[env_id]["env_kwargs"]


@pytest.mark.slow
def test_rl_zoo_trains_an_hvff_env_from_the_file(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "HVFF-SPSet08-v0",
           "--gym-packages", "hvff_gym", "-conf", str(PPO_YML), "-n", "256",
           "--eval-freq", "-1", "--save-freq", "-1", "-f", str(tmp_path), "--seed", "0",
           "--hyperparams", "n_envs:2", "n_steps:128", "batch_size:64",
           "policy_kwargs:dict(net_arch=[16])"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    run = tmp_path / "ppo" / "HVFF-SPSet08-v0_1"
    assert (run / "HVFF-SPSet08-v0.zip").is_file()
    assert (run / "HVFF-SPSet08-v0" / "vecnormalize.pkl").is_file()
    config = (run / "HVFF-SPSet08-v0" / "config.yml").read_text()
    assert "progress_metric: geodesic" in config
