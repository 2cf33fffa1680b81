"""Model cards from fake run folders: every figure comes from this model's own files.

No training and no torch: a run folder is a handful of small files written here, and the
"models" are a few distinct bytes, which is all ``baselines.ship`` compares or copies (the
statistics are a pickled stand-in, which it converts to ``vecnormalize.json``).
"""

from __future__ import annotations

import csv
import json
import pickle
import shutil
import types
from pathlib import Path

import numpy as np
import pytest

from baselines import ship as sh

SHIPPED = Path(sh.DEFAULT_DEST) / "ppo"


def _fake_vecnormalize() -> types.SimpleNamespace:
    """What ship reads of a ``VecNormalize``: its settings and running statistics."""
    rms = types.SimpleNamespace(mean=np.zeros(2), var=np.ones(2), count=1.0)
    return types.SimpleNamespace(
        norm_obs=True,
        norm_reward=True,
        clip_obs=10.0,
        clip_reward=10.0,
        gamma=0.99,
        epsilon=1e-8,
        obs_rms=rms,
        ret_rms=types.SimpleNamespace(mean=0.0, var=1.0, count=1.0),
    )


def _fake_run(
    root: Path,
    env_id: str,
    *,
    model: bytes = b"model A",
    seed: int = 0,
    eval_successes: list[list[float]] | None = None,
    episode_success: list[bool] | None = None,
    timesteps: int = 4096,
    wall_time_s: float = 8.0,
    result_extra: dict | None = None,
    hyperparams: dict | None = None,
    eval_every: int = 2048,
) -> Path:
    """A run folder as ``baselines.train`` writes it, with chosen contents."""
    run = root / "ppo" / f"{env_id}_{seed}"
    run.mkdir(parents=True)
    params = hyperparams or {
        "n_envs": 2,
        "n_timesteps": timesteps,
        "policy": "MlpPolicy",
        "normalize": True,
        "env_kwargs": {},
        "seed": seed,
        "vec": "dummy",
        "algo": "ppo",
        "env_id": env_id,
    }
    (run / "hyperparams.json").write_text(json.dumps(params))
    (run / "model.zip").write_bytes(model)
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(_fake_vecnormalize()))
    (run / "train_result.json").write_text(
        json.dumps({"timesteps": timesteps, "wall_time_s": wall_time_s, **(result_extra or {})})
    )
    with (run / "progress.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time/total_timesteps", "time/time_elapsed"])
        w.writerow([timesteps, int(wall_time_s)])
    episodes = episode_success if episode_success is not None else [False, True, True]
    with (run / "monitor.csv").open("w", newline="") as f:
        f.write('#{"t_start": 0.0, "env_id": null}\n')
        w = csv.writer(f)
        w.writerow(["r", "l", "t", "is_success"])
        for k, s in enumerate(episodes):
            w.writerow([1.0, 10, 0.1 * k, str(s)])
    successes = np.array(eval_successes if eval_successes is not None else [[0.0, 1.0, 1.0]])
    np.savez(
        run / "evaluations.npz",
        timesteps=np.arange(1, len(successes) + 1) * eval_every,
        successes=successes,
        results=np.zeros_like(successes),
        ep_lengths=np.zeros_like(successes),
    )
    return run


def _cell(
    successes: int, trials: int = 5, length: float | None = 20.0, collisions: int = 0
) -> dict:
    return {
        "trials": trials,
        "successes": successes,
        "success_rate": successes / trials,
        "collision_rate": collisions / trials,
        "timeout_rate": (trials - successes - collisions) / trials,
        "path_length_m": length if successes else None,
        "path_efficiency": 0.5 if successes else None,
    }


def _summary(path: Path, cells: dict[str, dict[str, dict]], seed: int = 0) -> Path:
    policies = list(dict.fromkeys(p for row in cells.values() for p in row))
    path.write_text(
        json.dumps(
            {
                "format": "hvff-bench-summary/1",
                "workspaces": cells,
                "config": {"policies": policies, "trials": 5, "seed": seed},
            }
        )
    )
    return path


def _table(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("| SPSet")]


def test_specialist_card_reads_the_column_that_ran_this_model(tmp_path: Path) -> None:
    run = _fake_run(tmp_path / "runs", "HVFF-SPSet01-v0", model=b"new specialist")
    dest = tmp_path / "models"
    (dest / "ppo" / "HVFF-SPSet01-v0").mkdir(parents=True)
    # The specialist shipped before: what the summary's `ppo` column ran.
    (dest / "ppo" / "HVFF-SPSet01-v0" / "model.zip").write_bytes(b"old specialist")
    column = f"ppo:{run / 'model.zip'}"
    summary = _summary(
        tmp_path / "summary.json",
        {
            "SPSet01": {"ppo": _cell(1), "ppo-general": _cell(0), column: _cell(4)},
            "SPSet02": {"ppo": _cell(2), "ppo-general": _cell(0), column: _cell(3)},
        },
    )
    out = sh.ship(run, dest, command="c", bench=summary)
    text = (out / "README.md").read_text()
    # This model ran on both workspaces: both rows are its own; none is the old model's.
    assert _table(text) == [
        "| SPSet01 | 4/5 | 0 | 1 | 20.0 | 0.50 |",
        "| SPSet02 | 3/5 | 0 | 2 | 20.0 | 0.50 |",
    ]
    assert f"policy `{column}`" in text


def test_the_shipped_policy_column_counts_only_for_the_model_it_ran(tmp_path: Path) -> None:
    run = _fake_run(tmp_path / "runs", "HVFF-SPSet01-v0", model=b"the specialist")
    dest = tmp_path / "models"
    summary = _summary(
        tmp_path / "summary.json",
        {
            "SPSet01": {"ppo": _cell(5), "hvff": _cell(5)},
            "SPSet02": {"ppo": _cell(2), "hvff": _cell(5)},
        },
    )
    # Nothing shipped yet: the `ppo` column ran some other specialist, never this run.
    with pytest.raises(ValueError, match=r"no column that ran this model.*ppo:"):
        sh.ship(run, dest, command="c", bench=summary)
    assert not (dest / "ppo" / "HVFF-SPSet01-v0" / "README.md").exists()
    # Shipped (the same bytes now lie at dest), then re-carded: the ppo column is its own,
    # on its own workspace only (SPSet02's row ran the SPSet02 specialist).
    sh.ship(run, dest, command="c")
    text = (
        sh.ship(run, dest, command="c", bench=summary, card_only=True) / "README.md"
    ).read_text()
    assert _table(text) == ["| SPSet01 | 5/5 | 0 | 0 | 20.0 | 0.50 |"]


def test_generalist_card_does_not_take_another_generalists_column(tmp_path: Path) -> None:
    run = _fake_run(tmp_path / "runs", "HVFF-Random-v0", model=b"new generalist")
    dest = tmp_path / "models"
    (dest / "ppo" / "HVFF-Random-v0").mkdir(parents=True)
    (dest / "ppo" / "HVFF-Random-v0" / "model.zip").write_bytes(b"old generalist")
    column = f"ppo:{run / 'model.zip'}"
    summary = _summary(
        tmp_path / "summary.json",
        {"SPSet01": {"ppo": _cell(5), "ppo-general": _cell(0), column: _cell(2)}},
        seed=7,
    )
    text = (sh.ship(run, dest, command="c", bench=summary) / "README.md").read_text()
    assert _table(text) == ["| SPSet01 | 2/5 | 0 | 3 | 20.0 | 0.50 |"]
    assert "reset(seed=7+k)" in text  # the summary's seed, not a hard-coded 0


def test_card_counts_evaluation_episodes_and_claims_nothing_unrecorded(tmp_path: Path) -> None:
    run = _fake_run(
        tmp_path / "runs",
        "HVFF-SPSet02-v0",
        eval_successes=[[0, 0, 0]] * 2,
        episode_success=[False] * 7,
    )
    text = (sh.ship(run, tmp_path / "models", command="c") / "README.md").read_text()
    assert "(3 deterministic episodes, env seeded seed + 10000)" in text
    assert "10 deterministic" not in text
    assert "None" not in text
    assert "no training episode reached the goal" in text
    assert "success rate of the last 7: 0 %" in text
    # Neither who else used the machine nor which machine it was is in these files.
    assert "shared" not in text and "Machine" not in text


def test_card_reads_what_train_recorded(tmp_path: Path) -> None:
    run = _fake_run(
        tmp_path / "runs",
        "HVFF-SPSet02-v0",
        seed=3,
        result_extra={
            "machine": "2 cores (Test CPU), Python 3.11.7, torch 0.0, Linux",
            "torch_threads": 1,
            "load_average": [2.6, 2.4, 2.1],
            "evaluation": {"episodes": 3, "deterministic": True, "seed": 10003},
        },
    )
    text = (
        sh.ship(run, tmp_path / "models", command="c", machine_note="two other runs shared it")
        / "README.md"
    ).read_text()
    assert (
        "- Machine: 2 cores (Test CPU), Python 3.11.7, torch 0.0, Linux; 1 torch thread, "
        "load average 2.6 (1 min) when training ended; two other runs shared it"
    ) in text
    assert "(3 deterministic episodes, env seeded seed + 10000)" in text


@pytest.mark.parametrize("env_id", ["HVFF-SPSet01-v0", "HVFF-SPSet08-v0"])
def test_a_shipped_card_regenerates_from_its_own_facts(env_id: str, tmp_path: Path) -> None:
    """The shipped cards keep their text when made again from the files that held it."""
    shipped = SHIPPED / env_id
    lines = (shipped / "README.md").read_text().splitlines()

    def after(prefix: str) -> str:
        return next(line for line in lines if line.startswith(prefix))[len(prefix) :]

    facts = {
        "HVFF-SPSet01-v0": (
            200_000,
            145.66,
            203,
            52,
            95,
            [0.0, 0.1, 1.0, 1.0],
            (7949, 5076),
            (20.9, 1.00),
        ),
        "HVFF-SPSet08-v0": (
            300_000,
            316.55,
            358,
            15,
            85,
            [0, 0, 0, 0, 1.0, 1.0],
            (7705, 4894),
            (22.7, 0.92),
        ),
    }[env_id]
    steps, wall, n_episodes, first, last100, evals, throughput, (length, eff) = facts
    episodes = [False] * n_episodes
    episodes[first - 1] = True
    for k in range(n_episodes - 100, n_episodes - 100 + last100):
        episodes[k] = True
    hyperparams = json.loads((shipped / "hyperparams.json").read_text())
    run = _fake_run(
        tmp_path / "runs",
        env_id,
        model=(shipped / "model.zip").read_bytes(),
        timesteps=steps,
        wall_time_s=wall,
        episode_success=episodes,
        eval_successes=[[1.0] * round(10 * s) + [0.0] * (10 - round(10 * s)) for s in evals],
        hyperparams=hyperparams,
        eval_every=50_000,
    )
    dest = tmp_path / "models"
    shutil.copytree(shipped, dest / "ppo" / env_id)
    name = env_id.removeprefix("HVFF-").removesuffix("-v0")
    cell = {
        "trials": 15,
        "successes": 15,
        "success_rate": 1.0,
        "collision_rate": 0.0,
        "timeout_rate": 0.0,
        "path_length_m": length,
        "path_efficiency": eff,
    }
    summary = _summary(
        tmp_path / "summary.json",
        {
            name: {"hvff": _cell(5), "ppo": cell, "ppo-general": _cell(0)},
            "SPSet05": {"ppo": _cell(1, trials=15)},
        },
    )
    machine, _, note = after("- Machine: ").partition("; ")
    out = sh.ship(
        run,
        dest,
        command=after("- Command: ")[1:-1],
        bench=summary,
        throughput=throughput,
        card_only=True,
        machine=machine,
        machine_note=note,
    )
    assert (out / "README.md").read_text() == (shipped / "README.md").read_text()


def test_the_command_line_refuses_a_summary_without_this_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _fake_run(tmp_path / "runs", "HVFF-SPSet01-v0")
    summary = _summary(tmp_path / "summary.json", {"SPSet01": {"ppo": _cell(5)}})
    with pytest.raises(SystemExit) as info:
        sh.main(
            [
                str(run),
                "--dest",
                str(tmp_path / "models"),
                "--command",
                "c",
                "--bench",
                str(summary),
            ]
        )
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "has no column that ran this model" in err and "ppo (ran " in err
    assert f"hvff-bench --trust-models --policies ppo:{run / 'model.zip'}" in err
    assert not (tmp_path / "models").exists()  # nothing copied
