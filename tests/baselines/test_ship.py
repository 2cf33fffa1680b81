"""baselines.ship and the shipped models: a smoke run shipped and benchmarked as ``ppo`` /
``ppo-general`` through ``hvff-bench``, and the models under ``baselines/models`` load and
act in every Table 2 workspace."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from _ppo_args import tiny_ppo_args

import hvff_gym  # noqa: F401 - registers the ids
from baselines import ship as sh
from baselines import train as tr
from hvff_gym.bench import registry
from hvff_gym.bench.cli import default_policies, main
from hvff_gym.policies.model_files import load_normalization, read_manifest, sha256_hex

pytest.importorskip("stable_baselines3")

# Under pytest-xdist (``make test``) the module's tests run in one worker: the models fixture
# (two smoke trainings, module scope) is made once, not once per worker.
pytestmark = pytest.mark.xdist_group("ship-models")

SHIPPED = Path(sh.DEFAULT_DEST) / "ppo"


def _smoke(env_id: str, log: Path) -> Path:
    # One evaluation, at the end (128 steps): the run has an evaluations.npz for the card to
    # read. An evaluation episode of a 128-step model lasts to the step limit (2,400 steps on
    # SPSet01): a second one at 64 steps doubled the cost of the run.
    result = tr.main(tiny_ppo_args(env_id, log, 128, eval_freq=128, eval_episodes=1))
    return result.run_dir


@pytest.fixture(scope="module")
def smoke_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Smoke runs (:func:`_smoke`) of a specialist for SPSet01 and of a generalist: {env id:
    run folder}. Made once for the module; ``ship`` only reads a run folder."""
    log = tmp_path_factory.mktemp("runs")
    return {env_id: _smoke(env_id, log) for env_id in ("HVFF-SPSet01-v0", "HVFF-Random-v0")}


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory, smoke_runs: dict[str, Path]) -> Path:
    """A models folder with the smoke specialist for SPSet01 and the smoke generalist."""
    dest = tmp_path_factory.mktemp("models")
    for env_id, run_dir in smoke_runs.items():
        sh.ship(run_dir, dest, command=f"smoke {env_id}")
    return dest


@pytest.mark.slow
def test_ship_copies_the_model_and_writes_a_card_from_the_run(models: Path) -> None:
    out = models / "ppo" / "HVFF-SPSet01-v0"
    assert sorted(p.name for p in out.iterdir()) == [
        "README.md",
        "hyperparams.json",
        "model.zip",
        "vecnormalize.json",
        "vecnormalize.pkl",
    ]
    # The statistics as data are the run's pickle's, and the manifest lists every file.
    with (out / "vecnormalize.pkl").open("rb") as f:
        pickled = pickle.load(f)  # the test's own smoke run
    stats = load_normalization(out / "vecnormalize.json")
    assert np.array_equal(stats.obs_rms.mean, pickled.obs_rms.mean)
    assert np.array_equal(stats.obs_rms.var, pickled.obs_rms.var)
    assert read_manifest(models / "SHA256SUMS") == {
        f"ppo/{env}/{name}": sha256_hex((models / "ppo" / env / name).read_bytes())
        for env in ("HVFF-Random-v0", "HVFF-SPSet01-v0")
        for name in ("model.zip", "vecnormalize.json", "vecnormalize.pkl")
    }
    text = (out / "README.md").read_text()
    assert "- Command: `smoke HVFF-SPSet01-v0`" in text
    assert "- Timesteps: 128 (budget 128)" in text
    assert "specialist" in text and "Not benchmarked yet." in text
    assert "generalist" in (models / "ppo" / "HVFF-Random-v0" / "README.md").read_text()


@pytest.mark.slow
def test_shipped_policies_run_through_hvff_bench(
    models: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, trusted_models: None
) -> None:
    # Shipped to a folder of its own, not the repository's: its files are not in the
    # committed manifest, so they load as accepted models.
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(models))
    assert registry.specialist_workspaces() == ["SPSet01"]
    out = tmp_path / "out"
    assert (
        main(
            [
                "--workspaces",
                "SPSet01",
                "--policies",
                "ppo,ppo-general",
                "--trials",
                "2",
                "--jobs",
                "1",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    doc = json.loads((out / "summary.json").read_text())
    for policy in ("ppo", "ppo-general"):
        cell = doc["workspaces"]["SPSet01"][policy]
        assert cell["trials"] == 2 and cell["decision_ms_median"] > 0
    assert default_policies()[-2:] == ["ppo", "ppo-general"]
    # By default, ppo runs only where every workspace has a specialist; ppo-general always.
    both = registry.resolve_workspaces(["SPSet01", "SPSet02"])
    assert default_policies(both)[-1] == "ppo-general" and "ppo" not in default_policies(both)
    hidden = registry.hide_maps(registry.resolve_workspaces(["SPSet01"]))
    assert "ppo" in default_policies(hidden)


@pytest.mark.slow
def test_card_reads_the_benchmark_of_this_model(
    smoke_runs: dict[str, Path], tmp_path: Path, trusted_models: None
) -> None:
    run_dir = smoke_runs["HVFF-SPSet01-v0"]  # the module's smoke run: the same as a new one
    out = tmp_path / "out"
    policy = f"ppo:{run_dir / 'model.zip'}"
    assert (
        main(
            [
                "--workspaces",
                "SPSet01,SPSet02",
                "--policies",
                f"hvff,{policy}",
                "--trials",
                "1",
                "--jobs",
                "1",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    card_dir = sh.ship(
        run_dir,
        tmp_path / "dest",
        command="c",
        bench=out / "summary.json",
        bench_command="hvff-bench --policies ppo:...",
    )
    text = (card_dir / "README.md").read_text()
    assert f"`hvff-bench --policies ppo:...`, policy `{policy}`: 1 trials" in text
    rows = [line for line in text.splitlines() if line.startswith("| SPSet")]
    assert [r.split(" | ")[0] for r in rows] == ["| SPSet01", "| SPSet02"]
    assert all("/1 |" in r for r in rows)


def test_missing_specialist_is_a_clear_error(
    models: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(models))
    with pytest.raises(SystemExit) as info:
        main(
            ["--workspaces", "SPSet01,SPSet02", "--policies", "ppo", "--out", str(tmp_path / "out")]
        )
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "policy 'ppo' has no shipped specialist for workspace(s) SPSet02" in err
    assert "specialists exist for SPSet01" in err and "use ppo-general" in err
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path / "empty"))
    assert "ppo" not in default_policies()  # nothing shipped there: defaults stay scripted
    with pytest.raises(SystemExit):
        main(
            ["--workspaces", "SPSet01", "--policies", "ppo-general", "--out", str(tmp_path / "out")]
        )
    assert "no model at" in capsys.readouterr().err


@pytest.mark.slow
def test_validate_counts_every_episode_once(models: Path, trusted_models: None) -> None:
    from baselines.validate import main as validate_main

    v = validate_main([str(models / "ppo" / "HVFF-Random-v0" / "model.zip"), "--episodes", "2"])
    assert v.episodes == 2 and v.successes + v.collisions + v.timeouts == 2
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        validate_main([str(models / "ppo" / "HVFF-Random-v0" / "model.zip"), "--episodes", "0"])


def test_ship_a_checkpoint_instead_of_the_final_model(tmp_path: Path) -> None:
    result = tr.main(tiny_ppo_args("HVFF-SPSet01-v0", tmp_path / "runs", 256, save_freq=128))
    out = sh.ship(
        result.run_dir,
        tmp_path / "dest",
        command="c",
        checkpoint=128,
        selection="Best on validation.",
    )
    ckpt = result.run_dir / "checkpoints"
    assert (out / "model.zip").read_bytes() == (ckpt / "model_128_steps.zip").read_bytes()
    assert (out / "vecnormalize.pkl").read_bytes() == (
        ckpt / "model_vecnormalize_128_steps.pkl"
    ).read_bytes()
    assert (
        "- Shipped: the checkpoint at 128 steps, not the final model. Best on validation."
        in (out / "README.md").read_text()
    )
    with pytest.raises(FileNotFoundError, match="checkpoint 999 is incomplete"):
        sh.ship(result.run_dir, tmp_path / "dest2", command="c", checkpoint=999)


def test_hash_rewrites_the_manifest_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "ppo" / "HVFF-SPSet08-v0"
    folder.mkdir(parents=True)
    shipped = SHIPPED / "HVFF-SPSet08-v0"
    for name in ("model.zip", "vecnormalize.json", "README.md"):
        (folder / name).write_bytes((shipped / name).read_bytes())
    sh.main(["--hash", "--dest", str(tmp_path)])
    assert capsys.readouterr().out == f"wrote {tmp_path / 'SHA256SUMS'}\n"
    committed = read_manifest()
    assert read_manifest(tmp_path / "SHA256SUMS") == {
        f"ppo/HVFF-SPSet08-v0/{name}": committed[f"ppo/HVFF-SPSet08-v0/{name}"]
        for name in ("model.zip", "vecnormalize.json")  # not the card: loaders never read it
    }
    with pytest.raises(SystemExit):
        sh.main(["--hash", "some/run"])
    with pytest.raises(SystemExit):
        sh.main(["some/run"])  # shipping needs --command
