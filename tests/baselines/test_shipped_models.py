"""The models shipped under ``baselines/models``: present, carded, and acting in every
Table 2 workspace through ``hvff-bench``'s ``ppo`` and ``ppo-general``."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from baselines import ship as sh
from hvff_gym.bench import TABLE2_WORKSPACES, registry
from hvff_gym.envs import env_id as registered_id

pytest.importorskip("stable_baselines3")

SHIPPED = Path(sh.DEFAULT_DEST) / "ppo"


def test_shipped_models_are_the_table2_specialists_and_the_generalist() -> None:
    assert registry.models_dir() == Path(sh.DEFAULT_DEST)
    assert registry.specialist_workspaces() == sorted(TABLE2_WORKSPACES)
    assert sorted(p.name for p in SHIPPED.iterdir() if p.is_dir()) == sorted(
        [f"HVFF-{w}-v0" for w in TABLE2_WORKSPACES] + ["HVFF-Random-v0"]
    )
    assert registry.shipped_ppo_available()
    for folder in SHIPPED.iterdir():
        assert sorted(p.name for p in folder.iterdir()) == [
            "README.md",
            "hyperparams.json",
            "model.zip",
            "vecnormalize.json",
            "vecnormalize.pkl",
        ], folder
        card = (folder / "README.md").read_text()
        assert f"- Command: `python -m baselines.train --algo ppo --env {folder.name}" in card
        assert "| workspace | success |" in card and "DummyVecEnv" in card, folder


@pytest.mark.parametrize("workspace", TABLE2_WORKSPACES)
@pytest.mark.parametrize("policy", registry.SHIPPED_PPO)
def test_shipped_models_load_and_act_in_every_table2_workspace(workspace: str, policy: str) -> None:
    env = gym.make(registered_id(workspace))
    agent = registry.make_policy(policy, env)
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    actions = []
    for _ in range(20):
        action = agent.act(obs, info)
        assert action.shape == (2,) and np.all(np.isfinite(action))
        assert np.all(np.abs(action) <= 1.0 + 1e-6)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
    assert np.ptp(np.array(actions), axis=0).max() > 0  # it reacts to what it sees
    env.close()


@pytest.mark.slow
def test_shipped_policies_give_the_same_results_for_any_jobs(tmp_path: Path) -> None:
    import csv

    from hvff_gym.bench import TIMING_KEYS
    from hvff_gym.bench.cli import main

    rows = {}
    for jobs in (1, 2):
        out = tmp_path / f"jobs{jobs}"
        assert (
            main(
                [
                    "--workspaces",
                    "SPSet05",
                    "--policies",
                    "ppo,ppo-general",
                    "--trials",
                    "2",
                    "--jobs",
                    str(jobs),
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
        with (out / "episodes.csv").open() as f:
            rows[jobs] = [
                {k: v for k, v in r.items() if k not in TIMING_KEYS} for r in csv.DictReader(f)
            ]
    assert rows[1] == rows[2] and len(rows[1]) == 4
    assert [r["outcome"] for r in rows[1] if r["policy"] == "ppo"] == ["success", "success"]
