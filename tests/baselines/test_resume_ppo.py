"""``python -m baselines.train --resume``: a PPO run continues from its latest checkpoint."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from _ppo_args import TINY_HYPERPARAMS, tiny_ppo_args

from baselines import train as tr

pytest.importorskip("stable_baselines3")


def _argv(log: Path, steps: int, *extra: str) -> list[str]:
    return tiny_ppo_args(
        "HVFF-SPSet01-v0", log, steps, *extra, seed=2, eval_freq=128, eval_episodes=1,
        save_freq=128,
    )  # fmt: skip


def test_a_killed_run_resumes_from_its_latest_checkpoint(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    tr.main(_argv(tmp_path, 256))
    run = tmp_path / "ppo" / "HVFF-SPSet01-v0_2"
    # What a kill after the 128-step checkpoint leaves: no final model, no result.
    for name in ("train_result.json", "model.zip", "vecnormalize.pkl"):
        (run / name).unlink()
    for p in (run / "checkpoints").glob("*_256_steps*"):
        p.unlink()
    at_128 = PPO.load(run / "checkpoints" / "model_128_steps.zip", device="cpu")
    result = tr.main(_argv(tmp_path, 384, "--resume"))
    assert result.timesteps == 384
    done = json.loads((run / "train_result.json").read_text())
    assert done["resumed_from_timesteps"] == 128 and done["timesteps"] == 384
    # Evaluations: the one at 128 kept, the killed attempt's at 256 replaced by the new.
    evals = np.load(run / "evaluations.npz")
    assert list(evals["timesteps"]) == [128, 256, 384]
    assert (run / "monitor-1.csv").is_file() and (run / "monitor.csv").is_file()
    assert (run / "progress-1.csv").is_file()
    assert (run / "checkpoints" / "model_384_steps.zip").is_file()
    # It went on from the checkpoint: a rollout is 128 steps and 2 Adam steps (2 minibatches
    # of 64, 1 epoch); the checkpoint at 128 comes before the update on the first rollout,
    # so the resumed run made 2 updates (4 Adam steps) for its 256 new steps, where a fresh
    # 384-step run makes 3 (6).
    final = PPO.load(result.model_path, device="cpu")

    def adam_steps(model: PPO) -> int:
        state = model.policy.optimizer.state_dict()["state"]
        return int(next(iter(state.values()))["step"]) if state else 0

    assert final.num_timesteps == 384 and adam_steps(at_128) == 0 and adam_steps(final) == 4
    # A finished run is left as it is.
    again = tr.main(_argv(tmp_path, 384, "--resume"))
    assert again.timesteps == 384 and not (run / "monitor-2.csv").exists()


def test_resume_refuses_other_settings_naming_them(tmp_path: Path) -> None:
    tr.main(_argv(tmp_path, 128))
    run = tmp_path / "ppo" / "HVFF-SPSet01-v0_2"
    (run / "train_result.json").unlink()
    argv = _argv(tmp_path, 256, "--resume")
    argv[argv.index("n_epochs:1")] = "n_epochs:2"
    with pytest.raises(SystemExit):
        tr.main(argv)
    with pytest.raises(tr.HyperparamsError, match=r"n_epochs: run 1, given 2"):
        tr.train(
            "HVFF-SPSet01-v0",
            n_timesteps=256,
            seed=2,
            log_dir=tmp_path,
            overrides={**dict(tr._parse_override(t) for t in TINY_HYPERPARAMS), "n_epochs": 2},
            eval_freq=128,
            n_eval_episodes=1,
            save_freq=128,
            progress_bar=False,
            verbose=0,
            resume=True,
        )


def test_a_run_killed_after_its_last_checkpoint_only_saves(tmp_path: Path) -> None:
    tr.main(_argv(tmp_path, 256))
    run = tmp_path / "ppo" / "HVFF-SPSet01-v0_2"
    (run / "train_result.json").unlink()
    (run / "model.zip").unlink()
    result = tr.main(_argv(tmp_path, 256, "--resume"))
    assert result.timesteps == 256 and result.model_path.is_file()
    done = json.loads((run / "train_result.json").read_text())
    assert done["resumed_from_timesteps"] == 256 and done["timesteps"] == 256


def test_a_checkpoint_cut_short_is_not_the_latest(tmp_path: Path) -> None:
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    with zipfile.ZipFile(folder / "model_128_steps.zip", "w") as z:
        z.writestr("data", "{}")
    whole = (folder / "model_128_steps.zip").read_bytes()
    (folder / "model_256_steps.zip").write_bytes(whole[: len(whole) // 2])  # killed mid-write
    found = tr.latest_checkpoint(tmp_path)
    assert found is not None and found[0] == 128 and found[1].name == "model_128_steps.zip"
    (folder / "model_128_steps.zip").write_bytes(b"")
    assert tr.latest_checkpoint(tmp_path) is None
