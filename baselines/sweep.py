"""Run a training recipe over seeds, each seed a task: one after another, or as Ray tasks.

```sh
python -m baselines.sweep --recipe baselines/recipes/il-partial-map.yml --seeds 0,1,2 \\
    --out runs/sweeps/partial                                  # one seed after another
python -m baselines.sweep --recipe baselines/recipes/il-partial-map.yml --seeds 0,1,2 \\
    --out runs/sweeps/partial --backend ray [--address auto] [--jobs 2] [--max-retries 3]
```

A recipe (YAML or JSON) names a trainer and its arguments, everything but the seed and
the run folder::

    name: il-partial-map            # optional, default: the file's stem
    trainer: imitation              # imitation | imitation.sensors | ppo
    description: ...                # optional
    args:                           # option -> value: "--option value"
      known-map: cost               # (true: a bare flag; a list: several values)
      rounds: 9
      init-from: "{out}/r1/s{seed}" # {seed}, {out}: the task's seed, the sweep's --out

Seed ``s`` trains into ``<out>/<name>/s<s>`` (:data:`TRAINERS` says how each trainer is
given the seed and the folder; PPO's run is ``s<s>/ppo/<env>_<s>/``), as a subprocess
started in the repository root (a relative path in a recipe is relative to it; ``--out``
is made absolute) with one thread for torch, OpenMP and MKL, its output in
``s<s>/sweep-log.txt`` and one line per attempt in ``s<s>/sweep-attempts.jsonl``. Every
trainer resumes the run it finds in its folder (``baselines.imitation train`` and
``baselines.imitation.sensors`` after their last finished round, ``baselines.train
--resume`` from its latest checkpoint), so a task run again continues where its last
attempt stopped, and a sweep run again skips the finished seeds' work.

Faults: a trainer killed by a signal (the OOM killer, ``kill -9``) makes the task raise
:class:`TrainerKilledError`, which is retried up to ``--max-retries`` times (Ray's
``retry_exceptions``; the local backend likewise); a Ray worker that dies is retried by
Ray (``max_retries``); the trainer is killed with its worker (Linux: ``PR_SET_PDEATHSIG``)
so that no orphan trains beside the retry. A trainer that exits with an error is not
retried (it would fail again): its seed is ``failed``, with the log's last lines.

``<out>/sweep.json`` (rewritten as each seed ends, and printed at the end) holds the
recipe, the command, and per seed: status, attempts, the sweep's wall time over all
attempts, the trainer's own wall time and env steps, and the best validation figures
(:func:`read_run`); then their mean, least and greatest over the finished seeds.

The Ray backend starts or joins Ray as ``hvff-bench --backend ray`` does
(:func:`hvff_gym.bench.ray_backend.session`, :func:`~hvff_gym.bench.ray_backend.runtime_env`:
the driver's ``PYTHONPATH`` and ``HVFF_*`` variables reach the workers); on a cluster every
node needs the repository at the same path, and the run folders on a shared file system.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
"""The repository root (``baselines`` is a folder there); the trainers run from it."""

BACKENDS = ("local", "ray")
"""Where the tasks run: this process, one after another; or Ray tasks."""

DEFAULT_MAX_RETRIES = 3
"""Attempts after a killed trainer or worker, by default."""

FAULT_ENV = "HVFF_SWEEP_FAULT"
"""Fault injection for tests: a file path. While the file exists, the first task to see
its trainer finish a round (or write a checkpoint) deletes it and kills the trainer with
SIGKILL; if the file said ``worker``, then also its own process (under Ray: the worker)."""

THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
"""Set to 1 for every trainer (torch on one thread; the imitation trainers also call
``torch.set_num_threads(1)``, PPO gets ``--torch-threads 1`` unless the recipe says)."""

RECIPE_FIELDS = ("name", "trainer", "description", "args")
"""The fields a recipe may have (``trainer`` and ``args`` required)."""


class RecipeError(ValueError):
    """A recipe file that cannot be run (the message names the file, field, value, fix)."""


class TrainerKilledError(RuntimeError):
    """The trainer of a task died by a signal: the task is retried (it resumes)."""


@dataclass(frozen=True)
class Trainer:
    """How the sweep runs one trainer.

    Attributes:
        module: ``python -m`` module and any leading words (a subcommand).
        out_flag: The option that takes the task's folder.
        extra: Options the sweep always adds (e.g. ``--resume``).
        reserved: Options a recipe may not set (the sweep sets them per task).
    """

    module: tuple[str, ...]
    out_flag: str
    extra: tuple[str, ...] = ()
    reserved: tuple[str, ...] = ("seed",)


TRAINERS: dict[str, Trainer] = {
    "imitation": Trainer(("baselines.imitation", "train"), "--out", reserved=("seed", "out")),
    "imitation.sensors": Trainer(
        ("baselines.imitation.sensors",), "--out", reserved=("seed", "out")
    ),
    "ppo": Trainer(
        ("baselines.train", "--algo", "ppo"),
        "--log-dir",
        extra=("--resume", "--no-progress-bar"),
        reserved=("seed", "log-dir", "algo", "resume"),
    ),
}
"""The trainers a recipe can name."""


# ------------------------------------------------------------------------------ recipes


@dataclass(frozen=True)
class Recipe:
    """A trainer and its arguments, without seed and run folder.

    Attributes:
        name: The recipe's name (its folder under ``--out``).
        trainer: A key of :data:`TRAINERS`.
        args: Option (without ``--``) -> value.
        description: Free text.
        path: The file it came from.
    """

    name: str
    trainer: str
    args: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    path: str = ""

    def argv(self, seed: int | None = None, sweep_out: Path | None = None) -> list[str]:
        """The trainer's options from :attr:`args`: ``--key value``, ``true`` a bare flag,
        ``false`` left out, a list several values; in a string, ``{seed}`` becomes
        ``seed`` and ``{out}`` the sweep's folder (when given)."""

        def word(value: Any) -> str:
            text = str(value)
            if isinstance(value, str):
                if seed is not None:
                    text = text.replace("{seed}", str(seed))
                if sweep_out is not None:
                    text = text.replace("{out}", str(sweep_out))
            return text

        out: list[str] = []
        for key, value in self.args.items():
            flag = "--" + key.replace("_", "-")
            if value is True:
                out.append(flag)
            elif value is False:
                continue
            elif isinstance(value, list):
                out += [flag, *(word(v) for v in value)]
            else:
                out += [flag, word(value)]
        return out

    def command(self, seed: int, folder: Path) -> list[str]:
        """The subprocess command of seed ``seed`` training into ``folder``
        (``<out>/<name>/s<seed>``)."""
        trainer = TRAINERS[self.trainer]
        argv = self.argv(seed, folder.parent.parent)
        extra = list(trainer.extra)
        if self.trainer == "ppo" and "--torch-threads" not in argv:
            extra += ["--torch-threads", "1"]
        return [
            sys.executable,
            "-m",
            *trainer.module,
            *argv,
            "--seed",
            str(seed),
            trainer.out_flag,
            str(folder),
            *extra,
        ]

    def run_dir(self, seed: int, folder: Path) -> Path:
        """Where the trainer writes its run: ``folder`` (PPO: ``folder/ppo/<env>_<seed>``)."""
        if self.trainer == "ppo":
            return folder / "ppo" / f"{self.args['env']}_{seed}"
        return folder


def load_recipe(path: str | Path) -> Recipe:
    """Read and check a recipe file (``.yml``/``.yaml`` or ``.json``).

    Checks the fields, the trainer, that ``args`` leaves the seed and the run folder to
    the sweep, the value types, and (``imitation`` and ``ppo``) that the trainer's own
    parser accepts the arguments.

    Raises:
        RecipeError: naming the file, the field, the value and what to do.
    """
    path = Path(path)
    if not path.is_file():
        raise RecipeError(f"{path}: no such recipe file; give --recipe an existing .yml/.json")
    text = path.read_text()
    try:
        if path.suffix in (".yml", ".yaml"):
            import yaml  # type: ignore[import-untyped, unused-ignore]

            data = yaml.safe_load(text)
        elif path.suffix == ".json":
            data = json.loads(text)
        else:
            raise RecipeError(
                f"{path}: unknown recipe format {path.suffix!r}; name it .yml, .yaml or .json"
            )
    except (ValueError, ImportError) as exc:
        if isinstance(exc, RecipeError):
            raise
        raise RecipeError(f"{path}: cannot parse the recipe: {exc}") from None
    except Exception as exc:  # yaml.YAMLError
        raise RecipeError(f"{path}: cannot parse the recipe: {exc}") from None
    if not isinstance(data, dict):
        raise RecipeError(
            f"{path}: a recipe is a mapping with fields {RECIPE_FIELDS}, got "
            f"{type(data).__name__} {data!r}"
        )
    unknown = sorted(set(data) - set(RECIPE_FIELDS))
    if unknown:
        raise RecipeError(
            f"{path}: field {unknown[0]!r} (value {data[unknown[0]]!r}) is not a recipe field; "
            f"valid fields: {RECIPE_FIELDS}"
        )
    trainer = data.get("trainer")
    if trainer not in TRAINERS:
        raise RecipeError(
            f"{path}: field 'trainer': {trainer!r} is not a trainer; set it to one of "
            f"{sorted(TRAINERS)}"
        )
    args = data.get("args", {})
    if args is None:
        args = {}
    if not isinstance(args, dict):
        raise RecipeError(
            f"{path}: field 'args': {args!r} is not a mapping; write option: value lines "
            f"(e.g. rounds: 9)"
        )
    for key, value in args.items():
        where = f"{path}: field 'args.{key}'"
        if not isinstance(key, str) or not key or key.startswith("-"):
            raise RecipeError(f"{where}: write the option without its dashes (e.g. rounds: 9)")
        if key.replace("_", "-") in TRAINERS[trainer].reserved:
            raise RecipeError(
                f"{where}: value {value!r}: the sweep sets --{key.replace('_', '-')} for "
                f"every task (--seeds, --out); remove it from the recipe"
            )
        items = value if isinstance(value, list) else [value]
        bad = [v for v in items if not isinstance(v, str | int | float | bool) or v is None]
        if bad or (isinstance(value, list) and not value):
            raise RecipeError(
                f"{where}: value {value!r}: give a string, number, true/false or a "
                f"non-empty list of those"
            )
    if trainer == "ppo" and not isinstance(args.get("env"), str):
        raise RecipeError(
            f"{path}: field 'args.env': {args.get('env')!r}; a ppo recipe names its env "
            f"(e.g. env: HVFF-SPSet08-v0)"
        )
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise RecipeError(
            f"{path}: field 'name': {name!r} is not a folder name; give a plain name "
            f"(e.g. il-partial-map)"
        )
    recipe = Recipe(name, trainer, dict(args), str(data.get("description", "")), str(path))
    _check_with_parser(recipe)
    return recipe


def _check_with_parser(recipe: Recipe) -> None:
    """Let the trainer's own argument parser read the recipe's options (``imitation`` and
    ``ppo``; ``imitation.sensors`` has none to call: its errors come from the task)."""
    parser: argparse.ArgumentParser
    if recipe.trainer == "imitation":
        from baselines.imitation.__main__ import build_parser

        parser, head = build_parser(), ["train", "--out", "x"]
    elif recipe.trainer == "ppo":
        from baselines.train import build_parser as ppo_parser

        parser, head = ppo_parser(), []
    else:
        return
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            parser.parse_args([*head, *recipe.argv()])
    except SystemExit:
        message = err.getvalue().strip().splitlines()
        module = " ".join(TRAINERS[recipe.trainer].module)
        raise RecipeError(
            f"{recipe.path}: field 'args': the {recipe.trainer} trainer refuses the "
            f"arguments {shlex.join(recipe.argv())!r}: {message[-1] if message else '?'}; "
            f"fix the option names and values (python -m {module} --help)"
        ) from None


def parse_seeds(text: str) -> list[int]:
    """``"0,1,2"`` or ``"0-2"`` -> ``[0, 1, 2]`` (distinct, >= 0, in the order given)."""
    seeds: list[int] = []
    try:
        for item in text.split(","):
            low, dash, high = item.strip().partition("-")
            seeds += list(range(int(low), int(high) + 1)) if dash else [int(low)]
    except ValueError:
        raise ValueError(f"--seeds: {text!r}; give seeds like 0,1,2 or 0-2") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds: {text!r}; give distinct seeds >= 0, like 0,1,2 or 0-2")
    return seeds


# ------------------------------------------------------------------------------ one task


@dataclass(frozen=True)
class SeedTask:
    """One seed of a recipe: what a worker needs (picklable, no open files).

    Attributes:
        seed: The training seed.
        command: The trainer's command line.
        folder: The task's folder (``<out>/<recipe>/s<seed>``).
        run_dir: Where the trainer writes its run (``run.json`` or ``train_result.json``).
        trainer: The recipe's trainer.
        cwd: The working directory of the trainer.
    """

    seed: int
    command: tuple[str, ...]
    folder: str
    run_dir: str
    trainer: str
    cwd: str


def make_tasks(recipe: Recipe, seeds: Sequence[int], out: str | Path) -> list[SeedTask]:
    """One :class:`SeedTask` per seed, in ``<out>/<recipe.name>/s<seed>``."""
    base = Path(out).resolve() / recipe.name
    return [
        SeedTask(
            s,
            tuple(recipe.command(s, base / f"s{s}")),
            str(base / f"s{s}"),
            str(recipe.run_dir(s, base / f"s{s}")),
            recipe.trainer,
            str(ROOT),
        )
        for s in seeds
    ]


def _die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the trainer get SIGKILL when the task's process dies
    (Linux ``PR_SET_PDEATHSIG``), or None elsewhere. The C function is looked up here, in
    the parent: the forked child only calls it (no import, no lock)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None

    def set_death_signal() -> None:
        prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG

    return set_death_signal


def _progressed(task: SeedTask) -> bool:
    """Whether the trainer has finished a round (imitation) or written a checkpoint (PPO)."""
    run_dir = Path(task.run_dir)
    if task.trainer == "ppo":  # a whole checkpoint, not one being written
        from baselines.train import latest_checkpoint

        return latest_checkpoint(run_dir) is not None
    with contextlib.suppress(OSError, ValueError):
        return bool(json.loads((run_dir / "run.json").read_text()).get("rows"))
    return False


def _claim_fault() -> str | None:
    """The injected fault's kind (``trainer`` or ``worker``) if this task claims it."""
    path = os.environ.get(FAULT_ENV)
    if not path:
        return None
    try:
        kind = Path(path).read_text().strip() or "trainer"
        os.remove(path)  # only one task succeeds
    except OSError:
        return None
    return kind


def _record_attempt(task: SeedTask, returncode: int, seconds: float) -> dict[str, Any]:
    """Append an attempt's line to ``sweep-attempts.jsonl``; returns it."""
    attempt = {
        "seed": task.seed,
        "pid": os.getpid(),
        "returncode": returncode,
        "wall_time_s": round(seconds, 1),
        "ended": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    with (Path(task.folder) / "sweep-attempts.jsonl").open("a") as f:
        f.write(json.dumps(attempt) + "\n")
    return attempt


def run_task(task: SeedTask, in_worker: bool = False) -> dict[str, Any]:
    """Run (or resume) one seed's trainer to its end; its attempt's record.

    ``in_worker``: this process is a Ray worker (an injected ``worker`` fault kills it;
    elsewhere only the trainer).

    Returns ``{"seed", "status": "done"|"failed", "returncode", "wall_time_s", ...}``.

    Raises:
        TrainerKilledError: if the trainer died by a signal (retry: it resumes).
    """
    folder = Path(task.folder)
    folder.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    for name in THREAD_VARIABLES:
        env[name] = "1"
    paths = [str(ROOT), *[p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    log_path = folder / "sweep-log.txt"
    t0 = time.time()
    with log_path.open("a") as log:
        log.write(f"\n=== attempt at {time.strftime('%Y-%m-%d %H:%M:%S')}, pid {os.getpid()}\n")
        log.write(shlex.join(task.command) + "\n")
        log.flush()
        proc = subprocess.Popen(
            task.command,
            cwd=task.cwd,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            preexec_fn=_die_with_parent(),
        )
        watching = bool(os.environ.get(FAULT_ENV))
        while True:
            try:
                returncode = proc.wait(timeout=0.5 if watching else None)
                break
            except subprocess.TimeoutExpired:
                if _progressed(task) and (kind := _claim_fault()) is not None:
                    log.write(f"=== fault injected ({FAULT_ENV}): killing the {kind}\n")
                    log.flush()
                    proc.kill()
                    proc.wait()
                    if kind == "worker" and in_worker:
                        _record_attempt(task, -signal.SIGKILL, time.time() - t0)
                        log.close()
                        os.kill(os.getpid(), signal.SIGKILL)
                    watching = False
    seconds = time.time() - t0
    attempt = _record_attempt(task, returncode, seconds)
    if returncode < 0:
        raise TrainerKilledError(
            f"seed {task.seed}: the trainer died by signal {-returncode} after {seconds:.0f} s "
            f"(log: {log_path})"
        )
    tail = log_path.read_text().splitlines()[-5:] if returncode else []
    return {**attempt, "status": "done" if returncode == 0 else "failed", "log_tail": tail}


def run_remote(task: SeedTask) -> dict[str, Any]:
    """:func:`run_task` in a Ray worker."""
    return run_task(task, in_worker=True)


# ------------------------------------------------------------------------------ summaries


def read_run(task: SeedTask) -> dict[str, Any]:
    """What the trainer's own files say about its run: ``rounds`` or ``timesteps``, the
    trainer's ``wall_time_s`` and ``env_steps``, and the best validation figures.

    ``imitation``: ``run.json``'s best round (validation success, ties to fewer
    collisions), ``val_success_rate`` and ``val_collision_rate``, labelled ``env_steps``;
    ``imitation.sensors``: its best round's ``val_success``; ``ppo``:
    ``train_result.json`` and ``evaluations.npz``'s best mean success. Missing files give
    an empty record.
    """
    run_dir = Path(task.run_dir)
    if task.trainer == "ppo":
        out: dict[str, Any] = {}
        result = run_dir / "train_result.json"
        if result.is_file():
            r = json.loads(result.read_text())
            out.update(timesteps=r["timesteps"], env_steps=r["timesteps"])
            out["wall_time_s"] = r["wall_time_s"]
        evals = run_dir / "evaluations.npz"
        if evals.is_file():
            import numpy as np

            with np.load(evals) as z:
                if "successes" in z.files and len(z["successes"]):
                    rates = z["successes"].mean(axis=1)
                    k = int(np.argmax(rates))
                    out.update(best_timesteps=int(z["timesteps"][k]), val_success=float(rates[k]))
        return out
    path = run_dir / "run.json"
    if not path.is_file():
        return {}
    run = json.loads(path.read_text())
    rows, best = run.get("rows", []), run.get("best_round")
    out = {
        "rounds": len(rows),
        "wall_time_s": run.get("wall_time_s"),
        "env_steps": run.get("env_steps"),
        "best_round": best,
    }
    if run.get("stopped"):
        out["stopped"] = run["stopped"]
    if best is not None and rows:
        row = rows[best]
        if task.trainer == "imitation":
            out["val_success"] = row["val_success_rate"]
            out["val_collision_rate"] = row["val_collision_rate"]
        else:
            out["val_success"] = row["val_success"]
    return out


def _attempts(task: SeedTask) -> list[dict[str, Any]]:
    path = Path(task.folder) / "sweep-attempts.jsonl"
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def seed_record(task: SeedTask, status: str, error: str = "") -> dict[str, Any]:
    """One seed's line of ``sweep.json``: status, attempts (every sweep's, as
    ``sweep-attempts.jsonl`` lists them), the wall time over them, and :func:`read_run`'s
    figures."""
    attempts = _attempts(task)
    record: dict[str, Any] = {
        "seed": task.seed,
        "status": status,
        "attempts": len(attempts),
        "killed_attempts": sum(1 for a in attempts if a["returncode"] < 0),
        "sweep_wall_time_s": round(sum(a["wall_time_s"] for a in attempts), 1),
        "run_dir": task.run_dir,
        "command": shlex.join(task.command),
        **read_run(task),
    }
    if error:
        record["error"] = error
    return record


def aggregate(seeds: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean, least and greatest of each figure over the seeds that finished."""
    done = [s for s in seeds if s["status"] == "done"]
    out: dict[str, Any] = {"seeds_done": len(done), "seeds": len(seeds)}
    for key in ("val_success", "val_collision_rate", "wall_time_s", "env_steps"):
        values = [float(s[key]) for s in done if isinstance(s.get(key), int | float)]
        values = [v for v in values if not math.isnan(v)]
        if values:
            out[key] = {
                "mean": sum(values) / len(values),
                "min": min(values),
                "max": max(values),
                "n": len(values),
            }
    return out


# ------------------------------------------------------------------------------ backends


def _local(tasks: Sequence[SeedTask], max_retries: int) -> Iterator[tuple[int, str, str]]:
    """Each task in turn, retried after a killed trainer; ``(index, status, error)``."""
    for i, task in enumerate(tasks):
        for attempt in range(max_retries + 1):
            try:
                result = run_task(task)
            except TrainerKilledError as exc:
                if attempt == max_retries:
                    yield i, "killed", f"{exc} (gave up after {max_retries} retries)"
                continue
            error = "" if result["status"] == "done" else "\n".join(result["log_tail"])
            yield i, result["status"], error
            break


def _ray(
    tasks: Sequence[SeedTask], max_retries: int, jobs: int | None, address: str | None
) -> Iterator[tuple[int, str, str]]:
    """Every task a Ray task (one CPU each), as they finish; ``(index, status, error)``."""
    from hvff_gym.bench.ray_backend import runtime_env, session

    with session(jobs, address) as ray:
        remote = ray.remote(
            num_cpus=1, max_retries=max_retries, retry_exceptions=[TrainerKilledError]
        )(run_remote).options(runtime_env=runtime_env())
        refs = {remote.remote(task): i for i, task in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    result = ray.get(ref)
                except (ray.exceptions.RayError, TrainerKilledError) as exc:
                    yield refs[ref], "killed", f"Ray gave up after {max_retries} retries: {exc}"
                    continue
                error = "" if result["status"] == "done" else "\n".join(result["log_tail"])
                yield refs[ref], result["status"], error


def sweep(
    recipe: Recipe,
    seeds: Sequence[int],
    out: str | Path,
    *,
    backend: str = "local",
    address: str | None = None,
    max_retries: int = DEFAULT_MAX_RETRIES,
    jobs: int | None = None,
    command: str = "",
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Train ``recipe`` once per seed into ``<out>/<recipe.name>/s<seed>``; writes and
    returns ``<out>/sweep.json`` (see the module docstring).

    Args:
        recipe: What to train (:func:`load_recipe`).
        seeds: Training seeds.
        out: The sweep's folder.
        backend: ``local`` (one seed after another in subprocesses) or ``ray``.
        address: With ``ray``, the cluster to join (None: a local instance of ``jobs``
            CPUs, or the one this process has initialised).
        max_retries: Attempts after a killed trainer (or Ray worker) per seed.
        jobs: With ``ray`` and no ``address``, the local instance's CPUs (None: all).
        command: The command line, for the record.
        log: Where progress lines go.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend: {backend!r}; valid: {BACKENDS}")
    if address is not None and backend != "ray":
        raise ValueError("address: only with backend 'ray'")
    if max_retries < 0:
        raise ValueError(f"max_retries: {max_retries}; give 0 or more")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(recipe, seeds, out)
    started = time.time()
    records: list[dict[str, Any]] = [
        {"seed": t.seed, "status": "pending", "run_dir": t.run_dir} for t in tasks
    ]
    summary: dict[str, Any] = {
        "format": "hvff-sweep/1",
        "command": command,
        "recipe": asdict(recipe),
        "backend": backend,
        "address": address,
        "max_retries": max_retries,
        "started": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(started)) + " UTC",
        "seeds": records,
    }

    def write() -> None:
        summary["wall_time_s"] = round(time.time() - started, 1)
        summary["over_seeds"] = aggregate(records)
        tmp = out / "sweep.json.tmp"
        tmp.write_text(json.dumps(summary, indent=2, default=float) + "\n")
        tmp.replace(out / "sweep.json")

    write()
    log(f"sweep {recipe.name}: seeds {list(seeds)} on {backend}, into {out / recipe.name}")
    finished = (
        _local(tasks, max_retries)
        if backend == "local"
        else _ray(tasks, max_retries, jobs, address)
    )
    for i, status, error in finished:
        records[i] = seed_record(tasks[i], status, error)
        write()
        r = records[i]
        log(
            f"seed {r['seed']}: {status} after {r['attempts']} attempt(s), "
            f"{r['sweep_wall_time_s']:.0f} s, env steps {r.get('env_steps')}, "
            f"val success {r.get('val_success')}" + (f"\n{error}" if error else "")
        )
    write()
    return summary


def format_summary(summary: Mapping[str, Any]) -> str:
    """``sweep.json`` as a short Markdown table, then the mean and range over seeds."""
    lines = [
        "| seed | status | attempts | val success | env steps | trainer wall time [s] |",
        "|---:|---|---:|---:|---:|---:|",
    ]
    for r in summary["seeds"]:
        lines.append(
            f"| {r['seed']} | {r['status']} | {r.get('attempts', 0)} | "
            f"{r.get('val_success', '')} | {r.get('env_steps', '')} | {r.get('wall_time_s', '')} |"
        )
    agg = summary.get("over_seeds", {})
    if "val_success" in agg:
        v = agg["val_success"]
        lines.append(
            f"\nval success over {v['n']} seeds: mean {v['mean']:.3f}, "
            f"range {v['min']:.3f}-{v['max']:.3f}"
        )
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.sweep",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--recipe", required=True, help="a recipe file (.yml or .json)")
    p.add_argument("--seeds", required=True, help="e.g. 0,1,2 or 0-2")
    p.add_argument("--out", required=True, help="the sweep's folder (runs/sweeps/<name>)")
    p.add_argument("--backend", choices=BACKENDS, default="local")
    p.add_argument(
        "--address",
        default=None,
        help="with --backend ray, the running Ray cluster (auto, or <head-ip>:6379); "
        "default: a local instance",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="with --backend ray and no --address: the local instance's CPUs, i.e. seeds "
        "at once (default: all cores)",
    )
    p.add_argument(
        "--max-retries",
        type=int,
        default=DEFAULT_MAX_RETRIES,
        help=f"attempts after a killed trainer or worker (default {DEFAULT_MAX_RETRIES})",
    )
    p.add_argument("--dry-run", action="store_true", help="print each seed's command and stop")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; 0 if every seed finished, 1 otherwise, 2 for bad input."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.address is not None and args.backend != "ray":
        parser.error("--address: only with --backend ray")
    if args.max_retries < 0:
        parser.error(f"--max-retries: {args.max_retries}; give 0 or more")
    try:
        seeds = parse_seeds(args.seeds)
        recipe = load_recipe(args.recipe)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.dry_run:
        for task in make_tasks(recipe, seeds, args.out):
            print(shlex.join(task.command))
        return 0
    summary = sweep(
        recipe,
        seeds,
        args.out,
        backend=args.backend,
        address=args.address,
        max_retries=args.max_retries,
        jobs=args.jobs,
        command="python -m baselines.sweep " + shlex.join(argv),
        log=lambda s: print(s, flush=True),
    )
    print(format_summary(summary))
    print(f"wrote {Path(args.out) / 'sweep.json'}")
    return 0 if all(r["status"] == "done" for r in summary["seeds"]) else 1


if __name__ == "__main__":
    sys.exit(main())
