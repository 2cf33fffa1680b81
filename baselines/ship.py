"""Copy a finished training run into ``baselines/models/`` and write its model card.

```sh
python -m baselines.ship runs/ppo/HVFF-SPSet05-v0_0 [--dest baselines/models] \\
    [--bench results/summary.json] [--throughput 9259,5390] [--command "..."]
python -m baselines.ship --hash [--dest baselines/models]      # SHA256SUMS only
```

The shipped folder ``<dest>/<algo>/<env-id>/`` holds ``model.zip``, ``vecnormalize.pkl``
(when trained with ``normalize``) and the same statistics as data, ``vecnormalize.json``
(what ``hvff-bench`` reads; the pickle stays for rl-zoo3's enjoy), ``hyperparams.json`` and
``README.md``, the model card. Shipping rewrites ``<dest>/SHA256SUMS``, the sha256 of every
file that loaders read (:func:`hvff_gym.policies.model_files.write_manifest`), which the
loaders check before they read a shipped file; ``python -m baselines.ship --hash [--dest
DIR]`` rewrites it alone (after replacing a shipped file on purpose).
Every figure in the card is read from the run's own files: timesteps and wall time from
``train_result.json`` (SB3's ``progress.csv`` for runs without it, or ``--wall-time-s``),
the machine, torch threads, load average and evaluation settings from ``train_result.json``
(runs from before ``baselines.train`` recorded them: ``--machine``, or left out), training
episodes from ``monitor.csv``, evaluations from ``evaluations.npz``, and, with ``--bench``,
the results from the column of an ``hvff-bench`` ``summary.json`` that ran *this* model:
``ppo:<path>`` whose file holds the same bytes as the model shipped, or the shipped policy
(``ppo`` for a specialist, on its own workspace only; ``ppo-general`` for the generalist)
when the model already shipped at ``--dest`` is this one (a re-run with ``--card-only``).
A summary without such a column is an error; benchmark a new run with
``hvff-bench --trust-models --policies ppo:<run>/model.zip`` first.
Re-running with ``--card-only`` rewrites just the card (e.g. after a new benchmark run).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import shlex
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.throughput import DEFAULT_N_ENVS as THROUGHPUT_N_ENVS
from baselines.train import EVAL_SEED_OFFSET
from hvff_gym.policies.model_files import load_normalization, write_manifest
from hvff_gym.policies.normalization import NORMALIZATION_FILE, NormalizationStats

DEFAULT_DEST = Path(__file__).resolve().parent / "models"
"""Where shipped models live (``hvff-bench`` reads ``ppo`` and ``ppo-general`` from here)."""

GENERALIST_ENV_ID = "HVFF-Random-v0"
SHIPPED_FILES = ("model.zip", "vecnormalize.pkl", "hyperparams.json")
PPO_PREFIX = "ppo:"
"""An ``hvff-bench`` policy ``ppo:<path>`` runs the model saved at ``<path>``."""

Rows = list[tuple[str, dict[str, Any]]]


def _read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def training_facts(run_dir: Path, wall_time_s: float | None = None) -> dict[str, Any]:
    """What the run's files say about its training (see the module docstring).

    ``wall_time_s`` overrides the wall time (e.g. the one ``baselines.train`` printed).
    """
    facts: dict[str, Any] = json.loads((run_dir / "hyperparams.json").read_text())
    progress = _read_csv(run_dir / "progress.csv")

    def last(column: str) -> float:
        # Rows of evaluations leave the rollout columns empty: the last filled one counts.
        return max(float(row[column]) for row in progress if row.get(column))

    facts["timesteps"] = int(last("time/total_timesteps"))
    facts["wall_time_s"] = last("time/time_elapsed")  # leaves out the last evaluation
    result = run_dir / "train_result.json"
    if result.exists():  # timesteps and the wall time of learn(), evaluations and all
        facts.update(json.loads(result.read_text()))
    if wall_time_s is not None:
        facts["wall_time_s"] = float(wall_time_s)
    episodes = _read_csv(run_dir / "monitor.csv")
    facts["train_episodes"] = len(episodes)
    facts["train_success_last100"] = facts["first_success_episode"] = None
    facts["train_success_window"] = min(len(episodes), 100)
    if episodes and "is_success" in episodes[0]:  # without the column, success is unknown
        success = np.array([e.get("is_success") == "True" for e in episodes], dtype=bool)
        facts["train_success_last100"] = float(success[-100:].mean())
        first = np.flatnonzero(success)
        facts["first_success_episode"] = int(first[0]) + 1 if first.size else None
    evals = run_dir / "evaluations.npz"
    if evals.exists():
        data = np.load(evals)
        successes = np.asarray(data["successes"])
        facts["evaluations"] = [
            (int(t), float(np.mean(s))) for t, s in zip(data["timesteps"], successes, strict=True)
        ]
        recorded = dict(facts.get("evaluation") or {})
        # Runs from before train_result.json recorded "evaluation": baselines.train has
        # always evaluated deterministically on an env seeded seed + EVAL_SEED_OFFSET.
        recorded.setdefault("deterministic", True)
        recorded.setdefault("seed", int(facts["seed"]) + EVAL_SEED_OFFSET)
        recorded["episodes"] = int(successes.shape[1]) if successes.ndim == 2 else None
        facts["evaluation"] = recorded
    return facts


def bench_rows(summary_path: Path, policy: str) -> Rows:
    """``(workspace, aggregate)`` for ``policy`` from an ``hvff-bench`` ``summary.json``."""
    doc = json.loads(summary_path.read_text())
    return [(w, cells[policy]) for w, cells in doc["workspaces"].items() if policy in cells]


def _same_bytes(a: Path, b: Path) -> bool:
    return a.is_file() and b.is_file() and a.read_bytes() == b.read_bytes()


def this_models_rows(
    summary_path: Path, env_id: str, model: Path, shipped: Path
) -> tuple[str, Rows]:
    """The column of ``summary_path`` that ran ``model``, and its rows.

    A column counts when it provably ran these bytes: ``ppo:<path>`` with ``<path>`` (as
    given, relative to the working directory) holding the same bytes as ``model``; or the
    shipped policy (``ppo`` for a specialist, ``ppo-general`` for the generalist), which
    reads ``shipped``, when ``shipped`` (before this model is copied there) holds the same
    bytes. A specialist's ``ppo`` rows are kept for its own workspace only (``X`` or
    ``X-Hidden``): on the others that column ran other specialists. The first such column in
    the summary's policy order wins.

    Raises:
        ValueError: if no column ran this model, naming each candidate and why it does not.
    """
    doc = json.loads(summary_path.read_text())
    cells_by_workspace: dict[str, dict[str, Any]] = doc["workspaces"]
    columns = list(
        dict.fromkeys(
            [
                *doc.get("config", {}).get("policies", []),
                *(p for cells in cells_by_workspace.values() for p in cells),
            ]
        )
    )
    generalist = env_id == GENERALIST_ENV_ID
    own_policy = "ppo-general" if generalist else "ppo"
    name = env_id.removeprefix("HVFF-").removesuffix("-v0")
    why_not = []
    for column in columns:
        if column.startswith(PPO_PREFIX):
            path = Path(column[len(PPO_PREFIX) :])
            if not _same_bytes(path, model):
                reason = "a different model" if path.is_file() else "no such file"
                why_not.append(f"{column} ({reason})")
                continue
            keep = None
        elif column == own_policy:
            if not _same_bytes(shipped, model):
                reason = "a different model" if shipped.is_file() else "absent now"
                why_not.append(f"{column} (ran {shipped}: {reason})")
                continue
            keep = None if generalist else name
        else:
            continue
        rows = [
            (w, cells[column])
            for w, cells in cells_by_workspace.items()
            if column in cells and (keep is None or w.removesuffix("-Hidden") == keep)
        ]
        if rows:
            return column, rows
        why_not.append(f"{column} (not run on {name})")
    raise ValueError(
        f"ship: {summary_path} has no column that ran this model ({model}): "
        f"{'; '.join(why_not) or 'no ppo column at all'}; benchmark it first with "
        f"hvff-bench --trust-models --policies {PPO_PREFIX}{model} (and pass that summary.json)"
    )


def _conf_from_command(command: str, algo: str) -> str:
    """The hyperparameter file a training command line names (``--conf``/``-conf``)."""
    try:
        words = shlex.split(command)
    except ValueError:
        words = []
    for flag, value in itertools.pairwise(words):
        if flag in ("--conf", "-conf", "--conf-file"):
            return value
    return f"baselines/hyperparams/{algo}.yml"


def _machine_line(facts: dict[str, Any], machine: str | None, note: str | None) -> str | None:
    """``- Machine: ...`` from the run's record (else ``machine``) and ``note``; or None."""
    load = []
    if facts.get("torch_threads") is not None:
        n = int(facts["torch_threads"])
        load.append(f"{n} torch thread{'s' if n != 1 else ''}")
    if facts.get("load_average"):
        load.append(f"load average {facts['load_average'][0]:.1f} (1 min) when training ended")
    shown = [p for p in (facts.get("machine") or machine, ", ".join(load), note) if p]
    return "- Machine: " + "; ".join(shown) if shown else None


def card(
    env_id: str,
    facts: dict[str, Any],
    command: str,
    rows: Rows,
    bench_command: str | None,
    throughput: tuple[float, float] | None,
    machine_line: str | None = None,
    *,
    machine_note: str | None = None,
    column: str | None = None,
    bench_seed: int | None = 0,
    throughput_n_envs: int = THROUGHPUT_N_ENVS,
) -> str:
    """The model card's Markdown.

    ``machine_line`` describes the training machine when the run did not record it;
    ``machine_note`` is appended to that line (e.g. who else used the machine);
    ``column`` and ``bench_seed`` say which ``summary.json`` column ``rows`` are and the
    seed of its trial 0.
    """
    generalist = env_id == GENERALIST_ENV_ID
    kind = (
        "generalist: trained on a new procedural workspace every episode, never on a "
        "benchmark workspace; hvff-bench policy `ppo-general`"
        if generalist
        else f"specialist: trained on {env_id} alone (with its start jitter); hvff-bench "
        f"policy `ppo`"
    )
    net = (
        "Feed-forward MLP"
        if facts.get("policy", "MlpPolicy") == "MlpPolicy"
        else f"`{facts['policy']}`"
    )
    minutes = facts["wall_time_s"] / 60.0
    machine = _machine_line(facts, machine_line, machine_note)
    if facts["first_success_episode"] is not None:
        first = f"first success in episode {facts['first_success_episode']}; "
    elif facts["train_success_last100"] is not None:
        first = "no training episode reached the goal; "
    else:
        first = ""
    lines = [
        f"# PPO on {env_id}",
        "",
        f"Stable-Baselines3 PPO, {kind}. {net} on the env's observation (ranges, "
        f"goal distance and bearing, velocities); it never reads the map.",
        "",
        "## Training",
        "",
        f"- Command: `{command}`",
        f"- Timesteps: {facts['timesteps']:,} (budget {facts['n_timesteps']:,}"
        + (
            ", stopped early by `--stop-success-rate`"
            if facts["timesteps"] < facts["n_timesteps"]
            else ""
        )
        + ")",
        f"- Wall time: {facts['wall_time_s']:,.0f} s ({minutes:.1f} min), "
        + (
            f"{facts['timesteps'] / facts['wall_time_s']:,.0f} timesteps/s including PPO's "
            f"updates and evaluations"
            if facts["wall_time_s"] > 0
            else "under a second"
        ),
        *([machine] if machine else []),
        f"- Seed {facts['seed']}, `{facts['vec']}` VecEnv with {facts['n_envs']} envs, "
        f"env_kwargs `{json.dumps(facts.get('env_kwargs') or {})}`"
        + (
            f", env_wrapper `{json.dumps(facts['env_wrapper'])}` (training envs only: the "
            f"training episodes below include its starts, evaluations do not)"
            if facts.get("env_wrapper")
            else ""
        ),
        *(
            [
                f"- Shipped: the checkpoint at {facts['shipped_checkpoint']:,} steps, not the "
                f"final model. {facts['selection'] or ''}".rstrip()
            ]
            if facts.get("shipped_checkpoint")
            else []
        ),
        f"- Training episodes: {facts['train_episodes']:,}; {first}"
        + (
            f"success rate of the last {facts['train_success_window']}: "
            f"{100 * facts['train_success_last100']:.0f} %"
            if facts["train_success_last100"] is not None
            else "success not logged"
        ),
    ]
    evals = facts.get("evaluations") or []
    if evals:
        shown = evals if len(evals) <= 12 else [*evals[:: max(len(evals) // 12, 1)], evals[-1]]
        how = facts["evaluation"]
        what = [
            f"{how['episodes']}" if how.get("episodes") else "",
            "deterministic" if how.get("deterministic") else "stochastic",
            "episodes",
        ]
        offset = int(how["seed"]) - int(facts["seed"])
        lines.append(
            f"- EvalCallback success rate ({' '.join(w for w in what if w)}, env "
            f"seeded seed + {offset}) at steps: "
            + ", ".join(f"{t // 1000}k {100 * s:.0f} %" for t, s in shown)
        )
    if throughput is not None:
        faster = "DummyVecEnv" if throughput[0] >= throughput[1] else "SubprocVecEnv"
        used = {"dummy": "DummyVecEnv", "subproc": "SubprocVecEnv"}.get(facts["vec"])
        lines.append(
            f"- Env throughput on this machine (`python -m baselines.throughput`, "
            f"{throughput_n_envs} envs, random actions): DummyVecEnv "
            f"{throughput[0]:,.0f} steps/s, SubprocVecEnv {throughput[1]:,.0f} "
            f"steps/s" + (f", hence {used}" if used == faster else "")
        )
    conf = facts.get("conf") or _conf_from_command(command, facts.get("algo", "ppo"))
    lines += ["", f"Hyperparameters: `hyperparams.json` (from `{conf}`).", "", "## Benchmark", ""]
    if rows:
        trials = {a["trials"] for _, a in rows}
        seed = ("k" if not bench_seed else f"{bench_seed}+k") if bench_seed is not None else None
        own = column in (None, "ppo", "ppo-general")
        lines += [
            f"`{bench_command or 'hvff-bench'}`"
            + ("" if own else f", policy `{column}`")
            + ": "
            + (f"{trials.pop()} trials per workspace" if len(trials) == 1 else "the trials below")
            + (f" (trial k = reset(seed={seed}), the env's start jitter)" if seed else "")
            + ", deterministic actions; success = goal reached without contact.",
            "",
            "| workspace | success | collisions | timeouts | path length [m] | path efficiency |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for w, a in rows:
            n = a["trials"]
            eff = a.get("path_efficiency")
            length = a.get("path_length_m")
            lines.append(
                f"| {w} | {a['successes']}/{n} | {round(a['collision_rate'] * n)} | "
                f"{round(a['timeout_rate'] * n)} | "
                f"{'' if length is None else f'{length:.1f}'} | "
                f"{'' if eff is None else f'{eff:.2f}'} |"
            )
    else:
        lines.append("Not benchmarked yet.")
    return "\n".join(lines) + "\n"


def _sources(run_dir: Path, checkpoint: int | None) -> dict[str, Path]:
    """Shipped name -> the run's file: the final model, or checkpoint ``checkpoint``."""
    if checkpoint is None:
        return {name: run_dir / name for name in SHIPPED_FILES if (run_dir / name).exists()}
    ckpt = run_dir / "checkpoints"
    files = {
        "model.zip": ckpt / f"model_{checkpoint}_steps.zip",
        "vecnormalize.pkl": ckpt / f"model_vecnormalize_{checkpoint}_steps.pkl",
        "hyperparams.json": run_dir / "hyperparams.json",
    }
    missing = [str(p) for p in files.values() if not p.exists()]
    if missing:
        raise FileNotFoundError(
            f"ship: checkpoint {checkpoint} is incomplete, missing "
            f"{', '.join(missing)}; see {ckpt} for the steps saved"
        )
    return files


def ship(
    run_dir: Path,
    dest: Path = DEFAULT_DEST,
    *,
    command: str,
    bench: Path | None = None,
    bench_command: str | None = None,
    throughput: tuple[float, float] | None = None,
    card_only: bool = False,
    checkpoint: int | None = None,
    selection: str | None = None,
    wall_time_s: float | None = None,
    machine: str | None = None,
    machine_note: str | None = None,
    throughput_n_envs: int = THROUGHPUT_N_ENVS,
) -> Path:
    """Copy the run's model into ``dest/<algo>/<env-id>/`` and write ``README.md`` there.

    ``checkpoint`` ships ``checkpoints/model_<checkpoint>_steps.zip`` (and its statistics)
    instead of the final model; ``selection`` says in the card why (e.g. the validation
    results that picked it). ``machine`` describes the training machine for runs whose
    ``train_result.json`` does not; ``machine_note`` adds to that line what the files cannot
    know (e.g. that other runs shared the machine). ``bench`` is checked before anything is
    copied (see :func:`this_models_rows`).

    Unless ``card_only``, also writes ``vecnormalize.json`` from the run's statistics and
    rewrites ``dest/SHA256SUMS`` (see the module docstring).

    Raises:
        ValueError: if ``bench`` has no column that ran this model.
    """
    facts = training_facts(run_dir, wall_time_s)
    facts["shipped_checkpoint"] = checkpoint
    facts["selection"] = selection
    env_id = facts["env_id"]
    out = dest / facts["algo"] / env_id
    sources = _sources(run_dir, checkpoint)
    column: str | None = None
    rows: Rows = []
    bench_seed: int | None = 0
    if bench is not None:  # before copying: what lay at dest is what the bench ran
        column, rows = this_models_rows(bench, env_id, sources["model.zip"], out / "model.zip")
        bench_seed = json.loads(bench.read_text()).get("config", {}).get("seed")
    out.mkdir(parents=True, exist_ok=True)
    if not card_only:
        for name, source in sources.items():
            shutil.copy2(source, out / name)
        stale = out / NORMALIZATION_FILE
        stale.unlink(missing_ok=True)
        if "vecnormalize.pkl" in sources:
            # The run being shipped is the shipper's to vouch for: its pickle is read once,
            # here, so that hvff-bench never needs to.
            source = sources["vecnormalize.pkl"]
            try:
                stats = NormalizationStats.from_vecnormalize(
                    load_normalization(source, trusted=True)
                )
            except Exception as exc:  # any unpickling failure: named below
                raise ValueError(
                    f"ship: {source}: cannot read the VecNormalize statistics ({exc!r}); "
                    f"ship the vecnormalize.pkl that baselines.train wrote beside the model"
                ) from None
            stats.save(stale)
        write_manifest(dest)
    (out / "README.md").write_text(
        card(
            env_id,
            facts,
            command,
            rows,
            bench_command,
            throughput,
            machine,
            machine_note=machine_note,
            column=column,
            bench_seed=bench_seed,
            throughput_n_envs=throughput_n_envs,
        )
    )
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """The command line."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.ship", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("run_dir", type=Path, nargs="?", help="the run to ship (not with --hash)")
    p.add_argument("--dest", type=Path, default=DEFAULT_DEST)
    p.add_argument(
        "--hash",
        action="store_true",
        help="only rewrite <dest>/SHA256SUMS from the files there (nothing is loaded)",
    )
    p.add_argument("--command", help="the training command, for the card (required)")
    p.add_argument(
        "--bench",
        type=Path,
        default=None,
        help="an hvff-bench summary.json with a column that ran this model",
    )
    p.add_argument("--bench-command", default=None, help="the hvff-bench command, for the card")
    p.add_argument(
        "--throughput",
        default=None,
        metavar="DUMMY,SUBPROC[,N_ENVS]",
        help="env steps/s of both VecEnv kinds, for the card (N_ENVS default "
        f"{THROUGHPUT_N_ENVS}, baselines.throughput's)",
    )
    p.add_argument("--card-only", action="store_true", help="rewrite README.md only")
    p.add_argument(
        "--checkpoint",
        type=int,
        default=None,
        metavar="STEPS",
        help="ship checkpoints/model_<STEPS>_steps.zip instead of the final model",
    )
    p.add_argument("--selection", default=None, help="why that checkpoint, for the card")
    p.add_argument(
        "--wall-time-s",
        type=float,
        default=None,
        help="the training wall time that baselines.train printed (default: "
        "train_result.json, else progress.csv's last elapsed time)",
    )
    p.add_argument(
        "--machine",
        default=None,
        help="the training machine, for runs whose train_result.json does not "
        "record it (default: left out)",
    )
    p.add_argument(
        "--machine-note",
        default=None,
        help="added to the card's machine line, e.g. 'other training runs shared "
        "it (one torch thread each), so the wall time is an upper bound'",
    )
    args = p.parse_args(argv)
    if args.hash:
        if args.run_dir is not None:
            p.error("--hash rewrites the manifest only: give no run folder")
        print(f"wrote {write_manifest(args.dest)}")
        return
    if args.run_dir is None or args.command is None:
        p.error("the run folder and --command are required (or --hash)")
    tp = None
    n_envs = THROUGHPUT_N_ENVS
    if args.throughput:
        values = args.throughput.split(",")
        if len(values) not in (2, 3):
            p.error(f"--throughput takes DUMMY,SUBPROC[,N_ENVS], got {args.throughput!r}")
        tp = (float(values[0]), float(values[1]))
        if len(values) == 3:
            n_envs = int(values[2])
    try:
        out = ship(
            args.run_dir,
            args.dest,
            command=args.command,
            bench=args.bench,
            bench_command=args.bench_command,
            throughput=tp,
            card_only=args.card_only,
            checkpoint=args.checkpoint,
            selection=args.selection,
            wall_time_s=args.wall_time_s,
            machine=args.machine,
            machine_note=args.machine_note,
            throughput_n_envs=n_envs,
        )
    except (ValueError, FileNotFoundError) as exc:
        p.exit(2, f"error: {exc}\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
