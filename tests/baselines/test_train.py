"""baselines: the hyperparameter file, its safe parsing, and a smoke run of the training."""

from __future__ import annotations

import csv
import inspect
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from _ppo_args import TINY_HYPERPARAMS, tiny_ppo_args

import hvff_gym  # noqa: F401 - registers the ids
from baselines import hyperparams as hp
from baselines import train as tr

# baselines imports stable_baselines3 only inside functions: skip here, not on import.
pytest.importorskip("stable_baselines3")

PPO_YML = Path(tr.DEFAULT_CONF_DIR) / "ppo.yml"
TABLE2_IDS = [f"HVFF-SPSet0{k}-v0" for k in (1, 2, 4, 5, 6, 7, 8)]


# ------------------------------------------------------------------------------ the file


def test_ppo_yml_has_the_table2_specialists_and_the_generalist() -> None:
    table = hp.load_file(PPO_YML)
    assert set(table) == {*TABLE2_IDS, "HVFF-Random-v0"}
    assert all(gym.spec(env_id) is not None for env_id in table)
    geodesic = {"reward": {"progress_metric": "geodesic"}}
    for env_id in TABLE2_IDS:
        assert table[env_id]["n_timesteps"] == 1_500_000
        assert table[env_id]["env_kwargs"] == geodesic
        gym.make(env_id, **table[env_id]["env_kwargs"]).close()  # the kwargs are valid
    assert table["HVFF-SPSet08-v0"]["env_wrapper"] == [
        {"hvff_gym.envs.wrappers.ExploringStarts": {"probability": 0.5}}
    ]
    assert all("env_wrapper" not in table[e] for e in TABLE2_IDS if e != "HVFF-SPSet08-v0")
    assert table["HVFF-Random-v0"]["gamma"] == 0.999
    assert table["HVFF-Random-v0"]["n_timesteps"] == 3_000_000
    assert table["HVFF-Random-v0"]["env_kwargs"] == {"procedural": {"difficulty": 0.5}, **geodesic}
    from stable_baselines3 import PPO

    valid = set(inspect.signature(PPO.__init__).parameters)
    for env_id, entry in table.items():
        assert {"n_envs", "policy", "policy_kwargs", "normalize"} <= set(entry), env_id
        assert set(entry) - set(hp.SPECIAL_KEYS) <= valid, env_id
        kwargs = hp.parse_kwargs_string(entry["policy_kwargs"])
        assert kwargs["net_arch"] == {"pi": [128, 128], "vf": [128, 128]}
        assert entry["n_steps"] * entry["n_envs"] % entry["batch_size"] == 0


# ------------------------------------------------------------------------------ safe parsing


def test_policy_kwargs_strings_parse_without_eval() -> None:
    import torch.nn

    out = hp.parse_kwargs_string(
        "dict(net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.Tanh,"
        " log_std_init=-0.5, ortho_init=False)"
    )
    assert out == {
        "net_arch": {"pi": [64], "vf": [64]},
        "activation_fn": torch.nn.Tanh,
        "log_std_init": -0.5,
        "ortho_init": False,
    }
    assert hp.parse_kwargs_string("{'norm_obs': True}") == {"norm_obs": True}
    for bad in (
        "__import__('os').system('true')",
        "dict(x=open('f'))",
        "dict(**{'a': 1})",
        "nn.Module.__subclasses__()",
        "[1, 2]",
        "dict(x=os.sep)",
    ):
        with pytest.raises(hp.HyperparamsError):
            hp.parse_kwargs_string(bad)


def test_env_wrappers_parse_in_rl_zoo_format_and_only_from_trusted_modules() -> None:
    from gymnasium.wrappers import ClipAction

    from hvff_gym.envs.wrappers import ExploringStarts

    assert hp.parse_env_wrappers(None) == []
    assert hp.parse_env_wrappers("gymnasium.wrappers.ClipAction") == [(ClipAction, {})]
    assert hp.parse_env_wrappers(
        [
            {"hvff_gym.envs.wrappers.ExploringStarts": {"probability": 0.2}},
            "gymnasium.wrappers.ClipAction",
        ]
    ) == [(ExploringStarts, {"probability": 0.2}), (ClipAction, {})]
    for bad, match in (
        ("os.system", "is not under"),
        ([{"a": 1, "b": 2}], "each entry"),
        ("hvff_gym.envs.wrappers.Nope", "cannot import"),
        ("hvff_gym.envs.wrappers.math", "cannot import|is not a class"),
    ):
        with pytest.raises(hp.HyperparamsError, match=match):
            hp.parse_env_wrappers(bad)


def test_make_vec_env_applies_the_env_wrappers() -> None:
    from hvff_gym.envs.wrappers import ExploringStarts

    wrapper = [{"hvff_gym.envs.wrappers.ExploringStarts": {"probability": 1.0}}]
    venv = tr.make_vec_env("HVFF-SPSet08-v0", 2, 0, {}, env_wrapper=wrapper)
    assert all(isinstance(e, ExploringStarts) for e in venv.venv.envs)
    venv.reset()
    assert all(info["exploring_start"] for info in venv.venv.reset_infos)
    venv.close()
    with pytest.raises(hp.HyperparamsError, match="is not under"):
        tr.make_vec_env("HVFF-SPSet08-v0", 1, 0, {}, env_wrapper="builtins.print")


def test_linear_schedules() -> None:
    lin = hp.schedule("lin_3.0e-4", "learning_rate")
    assert callable(lin) and lin(1.0) == pytest.approx(3e-4) and lin(0.5) == pytest.approx(1.5e-4)
    assert hp.schedule("3e-4", "learning_rate") == pytest.approx(3e-4)
    with pytest.raises(hp.HyperparamsError, match="learning_rate"):
        hp.schedule("fast", "learning_rate")


def test_unknown_entries_and_hyperparameters_are_reported(tmp_path: Path) -> None:
    with pytest.raises(hp.HyperparamsError, match="no entry for 'HVFF-Nope-v0'"):
        tr.load_hyperparams("HVFF-Nope-v0")
    with pytest.raises(hp.HyperparamsError, match=r"unknown hyperparameter\(s\) \['n_step'\]"):
        tr.train(
            "HVFF-SPSet08-v0",
            n_timesteps=64,
            log_dir=tmp_path,
            overrides={"n_step": 64},
            progress_bar=False,
            verbose=0,
        )


# ------------------------------------------------------------------------------ training


@pytest.mark.slow
def test_smoke_training_saves_a_model_that_loads_and_acts(tmp_path: Path) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    args = tiny_ppo_args(
        "HVFF-SPSet08-v0", tmp_path, 256, seed=3, eval_freq=128, eval_episodes=1, save_freq=128,
        progress_bar=True,
    )  # fmt: skip
    result = tr.main(["--algo", "ppo", *args])
    run = tmp_path / "ppo" / "HVFF-SPSet08-v0_3"
    assert result.run_dir == run and result.timesteps == 256
    assert result.model_path == run / "model.zip" and result.model_path.exists()
    assert result.vecnormalize_path == run / "vecnormalize.pkl"
    done = json.loads((run / "train_result.json").read_text())
    assert done["timesteps"] == 256 and done["wall_time_s"] == result.seconds
    # What the model card reads instead of assuming it (baselines.ship).
    assert done["conf"] == "baselines/hyperparams/ppo.yml"
    assert done["evaluation"] == {
        "episodes": 1,
        "deterministic": True,
        "seed": 3 + tr.EVAL_SEED_OFFSET,
        "every_steps": 128,
    }
    assert done["torch_threads"] >= 1 and done["machine"] == tr.machine()
    assert done["stop_success_rate"] is None
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "model_128_steps.zip",
        "model_256_steps.zip",
        "model_vecnormalize_128_steps.pkl",
        "model_vecnormalize_256_steps.pkl",
    ]
    # EvalCallback recorded success (from info["is_success"]), the monitor logs it too.
    evals = np.load(run / "evaluations.npz")
    assert evals["successes"].shape == (2, 1)
    with (run / "monitor.csv").open() as f:
        next(f)  # the JSON header line
        assert "is_success" in next(csv.reader(f))

    model = PPO.load(result.model_path, device="cpu")
    assert model.policy.mlp_extractor.policy_net[0].out_features == 16
    venv = VecNormalize.load(
        str(result.vecnormalize_path), DummyVecEnv([lambda: gym.make("HVFF-SPSet08-v0")])
    )
    venv.training = False
    obs = venv.reset()
    for _ in range(5):
        action, _ = model.predict(obs, deterministic=True)
        assert action.shape == (1, 2) and np.all(np.abs(action) <= 1.0)
        obs, _, _, _ = venv.step(action)
    venv.close()


def test_same_seed_same_model(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    def run(log: Path) -> dict:
        r = tr.main(tiny_ppo_args("HVFF-SPSet01-v0", log, 128, seed=1))
        return PPO.load(r.model_path, device="cpu").policy.state_dict()

    a, b = run(tmp_path / "a"), run(tmp_path / "b")
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


@pytest.mark.slow
def test_training_stops_early_once_evaluations_succeed(tmp_path: Path) -> None:
    # SPSet01 with the goal 0.5 m ahead of the start: every evaluation episode succeeds.
    from unittest import mock

    import hvff_gym.envs.navigation as nav

    real_reset = nav.NavigationEnv.reset

    def near_goal_reset(
        self: nav.NavigationEnv, *, seed: int | None = None, options: dict | None = None
    ) -> tuple:
        real_reset(self, seed=seed)  # the jittered start, drawn as usual
        x, y, heading = self.world.pose
        return real_reset(
            self,
            options={
                "start": (x, y, math.degrees(heading)),
                "goal": (x + 0.4 * math.cos(heading), y + 0.4 * math.sin(heading)),
            },
        )

    with mock.patch.object(nav.NavigationEnv, "reset", near_goal_reset):
        result = tr.train(
            "HVFF-SPSet01-v0",
            n_timesteps=4096,
            log_dir=tmp_path,
            overrides=dict(tr._parse_override(t) for t in TINY_HYPERPARAMS),
            eval_freq=128,
            n_eval_episodes=2,
            save_freq=0,
            progress_bar=False,
            verbose=0,
            stop_success_rate=1.0,
            stop_after_evals=2,
        )
    assert result.timesteps < 4096
    evals = np.load(result.run_dir / "evaluations.npz")["successes"]
    assert evals[-2:].all()
    with pytest.raises(ValueError, match="stop_success_rate"):
        tr.train(
            "HVFF-SPSet01-v0",
            n_timesteps=64,
            log_dir=tmp_path,
            eval_freq=0,
            stop_success_rate=1.0,
            progress_bar=False,
            verbose=0,
        )


@pytest.mark.slow
def test_generalist_trains_with_subprocess_envs(tmp_path: Path) -> None:
    result = tr.main(tiny_ppo_args("HVFF-Random-v0", tmp_path, 256, "--vec", "subproc"))
    assert result.timesteps == 256 and result.model_path.exists()


def test_throughput_builds_the_envs_as_training_does() -> None:
    from baselines import throughput

    assert throughput.measure("HVFF-SPSet08-v0", "dummy", 2, 64) > 0
    assert throughput.measure("HVFF-SPSet08-v0", "dummy", 2, 64, bare=True) > 0


def test_stop_on_success_rate_refuses_bad_arguments() -> None:
    from baselines.callbacks import StopOnSuccessRate

    with pytest.raises(ValueError, match=r"rate must be in \(0, 1\], got 0"):
        StopOnSuccessRate(0.0)
    with pytest.raises(ValueError, match="evals must be an int >= 1, got 0"):
        StopOnSuccessRate(1.0, 0)
