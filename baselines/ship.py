"""Copy a finished training run into ``baselines/models/`` and write its model card.

```sh
python -m baselines.ship runs/ppo/HVFF-SPSet05-v0_0 [--dest baselines/models] \\
    [--bench results/summary.json] [--throughput 9259,5390] [--command "..."]
```

The shipped folder ``<dest>/<algo>/<env-id>/`` holds ``model.zip``, ``vecnormalize.pkl``
(when trained with ``normalize``), ``hyperparams.json`` and ``README.md``, the model card.
Every figure in the card is read from the run's own files: timesteps and wall time from
``train_result.json`` (SB3's ``progress.csv`` for runs without it, or ``--wall-time-s``),
training episodes from ``monitor.csv``, evaluations from ``evaluations.npz``, and, with
``--bench``, the success rates from an ``hvff-bench`` ``summary.json`` (the policy ``ppo``
for a specialist, ``ppo-general`` for the generalist).
Re-running with ``--card-only`` rewrites just the card (e.g. after a new benchmark run).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

DEFAULT_DEST = Path(__file__).resolve().parent / "models"
"""Where shipped models live (``hvff-bench`` reads ``ppo`` and ``ppo-general`` from here)."""

GENERALIST_ENV_ID = "HVFF-Random-v0"
SHIPPED_FILES = ("model.zip", "vecnormalize.pkl", "hyperparams.json")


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
    success = np.array([e.get("is_success") == "True" for e in episodes], dtype=bool)
    facts["train_episodes"] = len(episodes)
    facts["train_success_last100"] = float(success[-100:].mean()) if len(success) else None
    first = np.flatnonzero(success)
    facts["first_success_episode"] = int(first[0]) + 1 if first.size else None
    evals = run_dir / "evaluations.npz"
    if evals.exists():
        data = np.load(evals)
        facts["evaluations"] = [(int(t), float(np.mean(s)))
                                for t, s in zip(data["timesteps"], data["successes"], strict=True)]
    return facts


def bench_rows(summary_path: Path, policy: str) -> list[tuple[str, dict[str, Any]]]:
    """``(workspace, aggregate)`` for ``policy`` from an ``hvff-bench`` ``summary.json``."""
    doc = json.loads(summary_path.read_text())
    return [(w, cells[policy]) for w, cells in doc["workspaces"].items() if policy in cells]


def machine() -> str:
    """A one-line description of this machine."""
    import torch

    model = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.partition(":")[2].strip()
                break
    return (f"{os.cpu_count()} cores ({model}), Python {platform.python_version()}, "
            f"torch {torch.__version__}, {platform.system()}")


def card(env_id: str, facts: dict[str, Any], command: str, rows: list[tuple[str, dict]],
         bench_command: str | None, throughput: tuple[float, float] | None,
         machine_line: str) -> str:
    """The model card's Markdown."""
    generalist = env_id == GENERALIST_ENV_ID
    kind = ("generalist: trained on a new procedural workspace every episode, never on a "
            "benchmark workspace; hvff-bench policy `ppo-general`" if generalist else
            f"specialist: trained on {env_id} alone (with its start jitter); hvff-bench "
            f"policy `ppo`")
    minutes = facts["wall_time_s"] / 60.0
    lines = [
        f"# PPO on {env_id}",
        "",
        f"Stable-Baselines3 PPO, {kind}. Feed-forward MLP on the env's observation (ranges, "
        f"goal distance and bearing, velocities); it never reads the map.",
        "",
        "## Training",
        "",
        f"- Command: `{command}`",
        f"- Timesteps: {facts['timesteps']:,} (budget {facts['n_timesteps']:,}"
        + (", stopped early by `--stop-success-rate`" if facts["timesteps"] <
           facts["n_timesteps"] else "") + ")",
        f"- Wall time: {facts['wall_time_s']:,.0f} s ({minutes:.1f} min), "
        + (f"{facts['timesteps'] / facts['wall_time_s']:,.0f} timesteps/s including PPO's "
           f"updates and evaluations" if facts["wall_time_s"] > 0 else "under a second"),
        f"- Machine: {machine_line}; other training runs shared it (one torch thread each), "
        f"so the wall time is an upper bound",
        f"- Seed {facts['seed']}, `{facts['vec']}` VecEnv with {facts['n_envs']} envs, "
        f"env_kwargs `{json.dumps(facts.get('env_kwargs') or {})}`"
        + (f", env_wrapper `{json.dumps(facts['env_wrapper'])}` (training envs only: the "
           f"training episodes below include its starts, evaluations do not)"
           if facts.get("env_wrapper") else ""),
        *([f"- Shipped: the checkpoint at {facts['shipped_checkpoint']:,} steps, not the "
           f"final model. {facts['selection'] or ''}".rstrip()]
          if facts.get("shipped_checkpoint") else []),
        f"- Training episodes: {facts['train_episodes']:,}; first success in episode "
        f"{facts['first_success_episode']}; success rate of the last 100: "
        + (f"{100 * facts['train_success_last100']:.0f} %"
           if facts["train_success_last100"] is not None else "n/a"),
    ]
    evals = facts.get("evaluations") or []
    if evals:
        shown = evals if len(evals) <= 12 else [*evals[::max(len(evals) // 12, 1)], evals[-1]]
        lines.append("- EvalCallback success rate (10 deterministic episodes, env seeded "
                     "seed + 10000) at steps: "
                     + ", ".join(f"{t // 1000}k {100 * s:.0f} %" for t, s in shown))
    if throughput is not None:
        lines.append(f"- Env throughput on this machine (`python -m baselines.throughput`, 8 "
                     f"envs, random actions): DummyVecEnv {throughput[0]:,.0f} steps/s, "
                     f"SubprocVecEnv {throughput[1]:,.0f} steps/s, hence DummyVecEnv")
    lines += ["", "Hyperparameters: `hyperparams.json` (from `baselines/hyperparams/ppo.yml`).",
              "", "## Benchmark", ""]
    if rows:
        lines += [f"`{bench_command or 'hvff-bench'}`: {rows[0][1]['trials']} trials per "
                  f"workspace (trial k = reset(seed=k), the env's start jitter), deterministic "
                  f"actions; success = goal reached without contact.", "",
                  "| workspace | success | collisions | timeouts | path length [m] | "
                  "path efficiency |", "|---|---:|---:|---:|---:|---:|"]
        for w, a in rows:
            n = a["trials"]
            eff = a.get("path_efficiency")
            length = a.get("path_length_m")
            lines.append(f"| {w} | {a['successes']}/{n} | {round(a['collision_rate'] * n)} | "
                         f"{round(a['timeout_rate'] * n)} | "
                         f"{'' if length is None else f'{length:.1f}'} | "
                         f"{'' if eff is None else f'{eff:.2f}'} |")
    else:
        lines.append("Not benchmarked yet.")
    return "\n".join(lines) + "\n"


def _sources(run_dir: Path, checkpoint: int | None) -> dict[str, Path]:
    """Shipped name -> the run's file: the final model, or checkpoint ``checkpoint``."""
    if checkpoint is None:
        return {name: run_dir / name for name in SHIPPED_FILES if (run_dir / name).exists()}
    ckpt = run_dir / "checkpoints"
    files = {"model.zip": ckpt / f"model_{checkpoint}_steps.zip",
             "vecnormalize.pkl": ckpt / f"model_vecnormalize_{checkpoint}_steps.pkl",
             "hyperparams.json": run_dir / "hyperparams.json"}
    missing = [str(p) for p in files.values() if not p.exists()]
    if missing:
        raise FileNotFoundError(f"ship: checkpoint {checkpoint} is incomplete, missing "
                                f"{', '.join(missing)}; see {ckpt} for the steps saved")
    return files


def ship(run_dir: Path, dest: Path = DEFAULT_DEST, *, command: str,
         bench: Path | None = None, bench_command: str | None = None,
         throughput: tuple[float, float] | None = None, card_only: bool = False,
         checkpoint: int | None = None, selection: str | None = None,
         wall_time_s: float | None = None) -> Path:
    """Copy the run's model into ``dest/<algo>/<env-id>/`` and write ``README.md`` there.

    ``checkpoint`` ships ``checkpoints/model_<checkpoint>_steps.zip`` (and its statistics)
    instead of the final model; ``selection`` says in the card why (e.g. the validation
    results that picked it).
    """
    facts = training_facts(run_dir, wall_time_s)
    facts["shipped_checkpoint"] = checkpoint
    facts["selection"] = selection
    env_id = facts["env_id"]
    out = dest / facts["algo"] / env_id
    out.mkdir(parents=True, exist_ok=True)
    if not card_only:
        for name, source in _sources(run_dir, checkpoint).items():
            shutil.copy2(source, out / name)
    policy = "ppo-general" if env_id == GENERALIST_ENV_ID else "ppo"
    rows = bench_rows(bench, policy) if bench is not None else []
    if policy == "ppo":
        name = env_id.removeprefix("HVFF-").removesuffix("-v0")
        rows = [(w, a) for w, a in rows if w.removesuffix("-Hidden") == name]
    (out / "README.md").write_text(card(env_id, facts, command, rows, bench_command,
                                        throughput, machine()))
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """The command line."""
    p = argparse.ArgumentParser(prog="python -m baselines.ship", description=__doc__.split(
        "\n\n")[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("--dest", type=Path, default=DEFAULT_DEST)
    p.add_argument("--command", required=True, help="the training command, for the card")
    p.add_argument("--bench", type=Path, default=None, help="an hvff-bench summary.json")
    p.add_argument("--bench-command", default=None, help="the hvff-bench command, for the card")
    p.add_argument("--throughput", default=None, metavar="DUMMY,SUBPROC",
                   help="env steps/s of both VecEnv kinds, for the card")
    p.add_argument("--card-only", action="store_true", help="rewrite README.md only")
    p.add_argument("--checkpoint", type=int, default=None, metavar="STEPS",
                   help="ship checkpoints/model_<STEPS>_steps.zip instead of the final model")
    p.add_argument("--selection", default=None, help="why that checkpoint, for the card")
    p.add_argument("--wall-time-s", type=float, default=None,
                   help="the training wall time that baselines.train printed (default: "
                   "train_result.json, else progress.csv's last elapsed time)")
    args = p.parse_args(argv)
    tp = None
    if args.throughput:
        a, b = (float(x) for x in args.throughput.split(","))
        tp = (a, b)
    out = ship(args.run_dir, args.dest, command=args.command, bench=args.bench,
               bench_command=args.bench_command, throughput=tp, card_only=args.card_only,
               checkpoint=args.checkpoint, selection=args.selection,
               wall_time_s=args.wall_time_s)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
