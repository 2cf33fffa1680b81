"""``python -m baselines.sweep``: a recipe over seeds, locally or as Ray tasks; a killed
trainer or worker is retried and its run resumes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from baselines import sweep as sw

RECIPES = Path(sw.__file__).resolve().parent / "recipes"
TINY = RECIPES / "tiny-imitation.yml"

pytestmark = pytest.mark.slow  # each seed is a trainer subprocess (a few seconds)


def _rows(run_dir: str | Path) -> str:
    """run.json's rows without the wall time, as JSON (nan equal to nan)."""
    rows = json.loads((Path(run_dir) / "run.json").read_text())["rows"]
    return json.dumps([{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows])


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The tiny recipe over seeds 0 and 1 on the local backend, by the command line."""
    out = tmp_path_factory.mktemp("local")
    code = sw.main(["--recipe", str(TINY), "--seeds", "0,1", "--out", str(out)])
    assert code == 0
    summary: dict[str, Any] = json.loads((out / "sweep.json").read_text())
    summary["out"] = out
    return summary


def test_the_local_backend_trains_each_seed_into_its_folder(local_sweep: dict[str, Any]) -> None:
    out = local_sweep["out"]
    assert local_sweep["backend"] == "local" and local_sweep["recipe"]["name"] == "tiny-imitation"
    assert [s["seed"] for s in local_sweep["seeds"]] == [0, 1]
    for s in local_sweep["seeds"]:
        folder = out / "tiny-imitation" / f"s{s['seed']}"
        assert s["status"] == "done" and s["attempts"] == 1 and s["killed_attempts"] == 0
        assert s["run_dir"] == str(folder.resolve())
        run = json.loads((folder / "run.json").read_text())
        assert run["config"]["seed"] == s["seed"] and len(run["rows"]) == 3  # rounds 0-2
        assert s["env_steps"] == run["env_steps"] > 0 and s["rounds"] == 3
        best = run["rows"][run["best_round"]]
        assert s["val_success"] == best["val_success_rate"]
        assert f"--seed {s['seed']}" in s["command"] and (folder / "sweep-log.txt").is_file()
    over = local_sweep["over_seeds"]
    assert over["seeds_done"] == 2 and over["env_steps"]["n"] == 2
    steps = [s["env_steps"] for s in local_sweep["seeds"]]
    assert over["env_steps"]["min"] == min(steps) and over["env_steps"]["max"] == max(steps)
    assert over["env_steps"]["mean"] == sum(steps) / 2
    # The seeds differ (their own training episodes and networks).
    assert _rows(out / "tiny-imitation/s0") != _rows(out / "tiny-imitation/s1")


def test_a_sweep_run_again_finds_its_seeds_finished(
    local_sweep: dict[str, Any], tmp_path: Path
) -> None:
    out = local_sweep["out"]
    before = _rows(out / "tiny-imitation/s1")
    recipe = sw.load_recipe(TINY)
    again = sw.sweep(recipe, [1], out, log=lambda s: None)
    assert again["seeds"][0]["status"] == "done" and again["seeds"][0]["attempts"] == 2
    assert _rows(out / "tiny-imitation/s1") == before  # resumed: nothing left to train


def test_a_killed_trainer_is_retried_and_resumes_locally(
    local_sweep: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fault = tmp_path / "fault"
    fault.write_text("trainer")
    monkeypatch.setenv(sw.FAULT_ENV, str(fault))
    summary = sw.sweep(sw.load_recipe(TINY), [0], tmp_path / "sw", log=lambda s: None)
    seed = summary["seeds"][0]
    assert not fault.exists()  # the fault happened
    assert seed["status"] == "done" and seed["attempts"] == 2 and seed["killed_attempts"] == 1
    run = json.loads((Path(seed["run_dir"]) / "run.json").read_text())
    assert len(run["commands"]) == 2  # the retry resumed the run
    # ... to the rows of the seed's uninterrupted run, bit for bit.
    assert _rows(seed["run_dir"]) == _rows(local_sweep["out"] / "tiny-imitation/s0")


def test_without_retries_a_killed_trainer_is_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fault = tmp_path / "fault"
    fault.write_text("trainer")
    monkeypatch.setenv(sw.FAULT_ENV, str(fault))
    summary = sw.sweep(
        sw.load_recipe(TINY), [3], tmp_path / "sw", max_retries=0, log=lambda s: None
    )
    seed = summary["seeds"][0]
    assert seed["status"] == "killed" and "signal 9" in seed["error"]
    assert summary["over_seeds"]["seeds_done"] == 0


# One local Ray cluster at a time: with the bench's Ray tests in their worker (a Ray driver
# beside another cluster's on the same machine once took its pytest worker down with it).
@pytest.mark.xdist_group("bench-tiny-runs")
def test_ray_runs_the_seeds_and_retries_a_killed_worker(
    local_sweep: dict[str, Any], tmp_path: Path
) -> None:
    pytest.importorskip("ray")
    fault = tmp_path / "fault"
    fault.write_text("worker")  # kill the trainer, then the Ray worker running it
    out = tmp_path / "sw"
    argv = ["--recipe", str(TINY), "--seeds", "0,1", "--out", str(out), "--backend", "ray"]
    # The driver in its own process, as a user runs it: whatever Ray does to its driver
    # when a worker is killed, this test sees the exit code and the output.
    done = subprocess.run(
        [sys.executable, "-m", "baselines.sweep", *argv, "--jobs", "1", "--max-retries", "2"],
        env={**os.environ, sw.FAULT_ENV: str(fault)},
        cwd=str(RECIPES.parents[1]),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert not fault.exists()
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["backend"] == "ray"
    seeds = {s["seed"]: s for s in summary["seeds"]}
    assert all(s["status"] == "done" for s in seeds.values())
    assert sorted(s["killed_attempts"] for s in seeds.values()) == [0, 1]
    killed = next(s for s in seeds.values() if s["killed_attempts"])
    assert killed["attempts"] == 2
    pids = [
        json.loads(line)["pid"]
        for line in (Path(killed["run_dir"]) / "sweep-attempts.jsonl").read_text().splitlines()
    ]
    assert pids[0] != pids[1]  # the retry ran in another worker: the first one died
    for s, rec in seeds.items():  # each seed's rows are its uninterrupted local run's
        assert _rows(rec["run_dir"]) == _rows(local_sweep["out"] / f"tiny-imitation/s{s}")


# ------------------------------------------------------------------------------ bad input


def _recipe(tmp_path: Path, text: str, name: str = "r.yml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("trainer: dagger\nargs: {}\n", r"field 'trainer': 'dagger' is not a trainer.*imitation"),
        ("trainer: imitation\nargs:\n  seed: 3\n", r"'args.seed': value 3: the sweep sets --seed"),
        ("trainer: imitation\nargs:\n  out: x\n", r"'args.out': value 'x'.*remove it"),
        ("trainer: ppo\nargs:\n  env: HVFF-SPSet01-v0\n  log-dir: x\n", r"'args.log-dir'"),
        ("trainer: ppo\nargs:\n  verbose: 0\n", r"'args.env': None; a ppo recipe names its env"),
        ("trainer: imitation\nseeds: [1]\n", r"field 'seeds' \(value \[1\]\) is not a recipe"),
        ("trainer: imitation\nargs: [rounds, 2]\n", r"field 'args': \['rounds', 2\] is not a"),
        ("trainer: imitation\nargs:\n  rounds: {a: 1}\n", r"'args.rounds': value \{'a': 1\}"),
        (
            "trainer: imitation\nargs:\n  roundz: 2\n",
            r"field 'args': the imitation trainer refuses.*--roundz.*--help",
        ),
        (
            "trainer: imitation\nargs:\n  rounds: many\n",
            r"refuses the arguments '--rounds many'.*invalid int value",
        ),
        ("- a\n- b\n", r"a recipe is a mapping"),
        ("trainer: imitation\nname: a/b\n", r"field 'name': 'a/b' is not a folder name"),
    ],
)
def test_bad_recipes_name_the_file_field_value_and_fix(
    tmp_path: Path, text: str, match: str
) -> None:
    path = _recipe(tmp_path, text)
    with pytest.raises(sw.RecipeError, match=match) as info:
        sw.load_recipe(path)
    assert str(path) in str(info.value)


def test_bad_files_and_seeds_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(sw.RecipeError, match="no such recipe file"):
        sw.load_recipe(tmp_path / "none.yml")
    with pytest.raises(sw.RecipeError, match=r"unknown recipe format '\.toml'"):
        sw.load_recipe(_recipe(tmp_path, "x", "r.toml"))
    with pytest.raises(sw.RecipeError, match="cannot parse"):
        sw.load_recipe(_recipe(tmp_path, "{", "r.json"))
    assert sw.parse_seeds("0,1,2") == [0, 1, 2] == sw.parse_seeds("0-2")
    for bad in ("", "a", "1,1", "-1"):
        with pytest.raises(ValueError, match="--seeds"):
            sw.parse_seeds(bad)
    assert sw.main(["--recipe", str(TINY), "--seeds", "x", "--out", str(tmp_path)]) == 2
    assert "--seeds: 'x'" in capsys.readouterr().err


def test_every_shipped_recipe_loads_and_builds_its_commands(tmp_path: Path) -> None:
    recipes = sorted(RECIPES.glob("*.yml"))
    assert {"il-partial-map", "il-sensors", "il-sensors-r1"} <= {p.stem for p in recipes}
    for path in recipes:
        recipe = sw.load_recipe(path)
        assert recipe.name == path.stem
        task = sw.make_tasks(recipe, [4], tmp_path)[0]
        assert "--seed" in task.command and task.folder.endswith(f"{recipe.name}/s4")
    for name in ("il-partial-map", "il-sensed"):
        recipe = sw.load_recipe(RECIPES / f"{name}.yml")
        shipped = RECIPES.parent / "models" / name
        card = (shipped / "README.md").read_text()
        seed = json.loads((shipped / "run.json").read_text())["config"]["seed"]
        # The card's command is the recipe's, --out and --seed aside.
        assert f"--seed {seed} {' '.join(recipe.argv())}`" in card, name
    sensors = sw.make_tasks(sw.load_recipe(RECIPES / "il-sensors.yml"), [2], tmp_path)[0]
    assert f"--init-from {tmp_path.resolve()}/il-sensors-r1/s2" in " ".join(sensors.command)
    ppo = sw.make_tasks(sw.load_recipe(RECIPES / "ppo-general.yml"), [1], tmp_path)[0]
    assert ppo.run_dir.endswith("ppo-general/s1/ppo/HVFF-Random-v0_1")
    assert "--resume" in ppo.command


def test_a_killed_ppo_seed_resumes_from_its_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("stable_baselines3")
    recipe = _recipe(
        tmp_path,
        "trainer: ppo\nargs:\n  env: HVFF-SPSet01-v0\n  n-timesteps: 384\n  eval-freq: 128\n"
        "  eval-episodes: 1\n  save-freq: 128\n  verbose: 0\n"
        "  hyperparams: [n_envs:2, n_steps:64, batch_size:64, n_epochs:1,"
        " 'policy_kwargs:\"dict(net_arch=[8])\"']\n",
        "tiny-ppo.yml",
    )
    fault = tmp_path / "fault"
    fault.write_text("trainer")
    monkeypatch.setenv(sw.FAULT_ENV, str(fault))
    summary = sw.sweep(sw.load_recipe(recipe), [5], tmp_path / "sw", log=lambda s: None)
    seed = summary["seeds"][0]
    assert not fault.exists() and seed["status"] == "done", seed
    assert seed["attempts"] == 2 and seed["killed_attempts"] == 1
    assert seed["run_dir"].endswith("tiny-ppo/s5/ppo/HVFF-SPSet01-v0_5")
    result = json.loads((Path(seed["run_dir"]) / "train_result.json").read_text())
    assert result["resumed_from_timesteps"] in (128, 256) and result["timesteps"] == 384
    assert seed["env_steps"] == 384 and 0.0 <= seed["val_success"] <= 1.0


def test_the_summary_reads_a_sensors_run(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    from baselines.imitation import sensors

    cfg = sensors.SensorsConfig(
        rounds=2,
        episodes_round0=1,
        episodes_per_round=1,
        families={"procedural": 1.0},
        epochs_per_round=1,
        batch_episodes=1,
        chunk_steps=8,
        embed_dim=8,
        hidden_dim=8,
        head_dim=8,
        validation_maps=1,
        max_episode_steps=20,
        segment_steps=5,
    )
    record = sensors.run_sensors_dagger(cfg, tmp_path / "s0", log=lambda s: None)
    task = sw.SeedTask(
        0, ("x",), str(tmp_path / "s0"), str(tmp_path / "s0"), "imitation.sensors", ""
    )
    got = sw.read_run(task)
    best = record["rows"][record["best_round"]]
    assert got["rounds"] == 2 and got["best_round"] == record["best_round"]
    assert got["val_success"] == best["val_success"] and got["env_steps"] == record["env_steps"]
    assert sw.seed_record(task, "done")["sweep_wall_time_s"] == 0  # run outside a sweep


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_trainer_dies_with_its_task_process() -> None:
    # A task process (here a small Python) starts a child as run_task does, then is killed.
    code = (
        "import subprocess, sys, time; from baselines import sweep; "
        "p = subprocess.Popen(['sleep', '60'], preexec_fn=sweep._die_with_parent()); "
        "print(p.pid, flush=True); time.sleep(60)"
    )
    parent = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, cwd=sw.ROOT
    )
    assert parent.stdout is not None
    child = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.time() + 10
    while time.time() < deadline and Path(f"/proc/{child}").exists():
        if Path(f"/proc/{child}/stat").read_text().split()[2] == "Z":
            break  # a zombie: dead, waiting for init to reap it
        time.sleep(0.05)
    alive = Path(f"/proc/{child}").exists() and (
        Path(f"/proc/{child}/stat").read_text().split()[2] != "Z"
    )
    if alive:
        os.kill(child, signal.SIGKILL)
    assert not alive
