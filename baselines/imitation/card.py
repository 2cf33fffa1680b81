"""Ship a DAgger run: copy its files into ``baselines/models/il/<env>/`` and write the card.

Everything on the card is read from the run's own files: ``run.json`` and ``progress.csv``
(command, settings, every round, the selected one, wall time, env steps),
``observation.json``, an ``hvff-bench`` ``summary.json`` whose ILStudent column ran this
model, and the ``evaluate --split test`` JSON. ``note`` adds what no file knows (e.g. the
comparison with the model it replaces, measured on the validation split).
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import Any

from hvff_gym.policies.model_files import write_manifest

STUDENT_COLUMN = "baselines.imitation.student:ILStudent"
"""The ``hvff-bench`` column of a student run as a plugin."""

SHIPPED_FILES = ("model.zip", "observation.json", "run.json", "progress.csv")
"""Copied from the run folder."""


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _sees(obs: dict[str, Any]) -> str:
    """What a student with this ``observation.json`` layout reads."""
    km = obs.get("known_map")
    sees = "The env's observation (24 ranges, goal distance and bearing, velocities)"
    if km:
        sees += (
            f" plus a {km['window_cells']} x {km['window_cells']} egocentric window, "
            f"{km['window_cell_m']} m apart, of the *known map's* geodesic cost-to-go "
            f"(channels {', '.join(km['channels'])}, margin {km['margin_m']} m)"
        )
    if obs.get("frame_stack", 1) > 1:
        sees += f", stacked over {obs['frame_stack']} steps"
    return sees


def card_text(
    run: dict[str, Any],
    rows: list[dict[str, str]],
    bench: dict[str, Any],
    test: list[dict[str, Any]],
    note: str = "",
) -> str:
    """The model card's Markdown."""
    cfg = run["config"]
    obs = cfg["observation"]
    best = int(run["best_round"])
    best_row = run["rows"][best]
    sets = run["seeds"].get("training_sets") or [f"procedural:{d}" for d in cfg["difficulties"]]
    vsets = run["seeds"].get("validation_sets") or [
        f"procedural:{d}" for d in cfg["validation_difficulties"]
    ]
    sees = _sees(obs)
    lines = [
        "# Imitation generalist for HVFF-Random-v0 (DAgger of the oracle)",
        "",
        "Written by `python -m baselines.imitation ship` from the files beside it: `run.json`"
        " and `progress.csv` (the training run), `bench-table2-summary.json` (hvff-bench) "
        "and `test-split.json`.",
        "",
        f"**What it sees.** {sees}; layout in `observation.json`. Known obstacles only.",
        "",
        f"**How it was trained.** `{run['command']}` (seed {cfg['seed']}). Training sets: "
        f"{', '.join(sets)}"
        + (
            " (`staggered`: procedural workspaces crossed by 2-4 staggered walls with gaps, "
            "`baselines.imitation.maps`)"
            if any(x.startswith("staggered") for x in sets)
            else ""
        )
        + f"; round 0 behaviour cloning of "
        f"{cfg['bc_episodes']} oracle episodes per set, then DAgger rounds of "
        f"{cfg['episodes_per_round']} episodes per set (beta {cfg['beta0']} halving, 0 "
        f"below 0.05); {_pct(cfg['turned_start_share'])} of the episodes start with a "
        f"uniform heading. Distinct training maps: "
        f"{cfg.get('train_maps') or 'a new one every episode'}. Seeds: "
        f"`{run['seeds']['train']}`; never a Table 2 workspace nor the test split.",
        "",
        f"**Selection.** Round {best} has the best validation success on {', '.join(vsets)} "
        f"({cfg['validation_episodes']} episodes each, seeds "
        f"{run['seeds']['validation_first']} + 1000 * set + episode): "
        f"{best_row['val_success_rate']:.3f}, collisions {best_row['val_collision_rate']:.3f}.",
        "",
        "| round | beta | dataset [steps] | val success | val collisions | run wall time [s] |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        mark = "**" if int(r["round"]) == best else ""
        lines.append(
            f"| {mark}{r['round']}{mark} | {float(r['beta']):.3g} | "
            f"{int(r['dataset_size']):,} | {float(r['val_success_rate']):.3f} | "
            f"{float(r['val_collision_rate']):.3f} | {float(r['wall_time_s']):.0f} |"
        )
    lines += [
        "",
        f"Cost: {int(best_row['env_steps_total']):,} labelled env steps up to the "
        f"selected round ({int(run['env_steps']):,} for the whole run), "
        f"{best_row['wall_time_s']:.0f} s to the selected round, {run['wall_time_s']:.0f}"
        f" s for the whole run ({run['machine']['processor']}, one torch thread, "
        f"`nice -n 10`, the machine shared with other jobs).",
        "",
    ]
    return _results(lines, bench, test, note)


def _results(lines: list[str], bench: dict[str, Any], test: list[dict[str, Any]], note: str) -> str:
    """``lines`` followed by the Table 2 and test-split results, the note and the use."""
    lines += [
        "**Table 2** (`HVFF_IL_MODEL=<model.zip> PYTHONPATH=. hvff-bench --workspaces "
        "SPSet01,SPSet02,SPSet04,SPSet05,SPSet06,SPSet07,SPSet08 --policies "
        f"{STUDENT_COLUMN} --trials 15 --jobs 1`):",
        "",
        "| workspace | successes | collisions | timeouts | path efficiency |",
        "|---|---:|---:|---:|---:|",
    ]
    total = trials = hits = 0
    for ws, cols in bench["workspaces"].items():
        c = cols[STUDENT_COLUMN]
        n = int(c["trials"])
        hit, late = round(c["collision_rate"] * n), round(c["timeout_rate"] * n)
        eff = c.get("path_efficiency")
        lines.append(
            f"| {ws} | {c['successes']}/{n} | {hit} | {late} | "
            f"{'-' if eff is None else f'{eff:.2f}'} |"
        )
        total += int(c["successes"])
        trials += n
        hits += hit
    lines += [
        "",
        f"Mean success {100 * total / trials:.1f} % ({total}/{trials}), {hits} collisions.",
        "",
    ]
    for t in test:
        lines.append(
            f"**Procedural test split** (`{t['command']}`, seeds {t['first_seed']}-"
            f"{t['first_seed'] + t['episodes'] - 1}, difficulty {t['difficulty']}): "
            f"{t['successes']}/{t['episodes']}, {t['collisions']} collisions, "
            f"{t['timeouts']} timeouts, path efficiency {t['path_efficiency']:.3f}."
        )
    if note:
        lines += ["", note]
    lines += [
        "",
        "**Use.** `StudentPolicy.load(path, env)` (`baselines.imitation.student`) "
        "rebuilds the observation from `obs` and `info`; in `hvff-bench` as the plugin "
        f"`{STUDENT_COLUMN}` (`HVFF_IL_MODEL` names the model, default this one).",
    ]
    return "\n".join(lines) + "\n"


def finetune_card_text(
    run: dict[str, Any],
    parent: dict[str, Any],
    bench: dict[str, Any],
    test: list[dict[str, Any]],
    note: str = "",
) -> str:
    """The card of a PPO fine-tuning run (``run.json`` of ``baselines.imitation finetune``)
    of the DAgger run ``parent``."""
    cfg = run["config"]
    pb = parent["rows"][int(parent["best_round"])]
    best = int(run["best_timesteps"])
    row = next(r for r in run["rows"] if int(r["timesteps"]) == best)
    lines = [
        "# Imitation generalist for HVFF-Random-v0 (DAgger of the oracle, then PPO)",
        "",
        "Written by `python -m baselines.imitation ship` from the files beside it: `run.json`"
        " and `progress.csv` (the PPO fine-tuning), `dagger-run.json` (the DAgger run it "
        "started from), `bench-table2-summary.json` (hvff-bench) and `test-split.json`.",
        "",
        f"**What it sees.** {_sees(parent['config']['observation'])}; layout in "
        "`observation.json`. Known obstacles only.",
        "",
        f"**Start.** `{cfg['model']}`: the round-{parent['best_round']} student of "
        f"`{parent['command']}` (validation {pb['val_success_rate']:.3f}, "
        f"{int(pb['env_steps_total']):,} labelled env steps, {pb['wall_time_s']:.0f} s).",
        "",
        f"**Fine-tuning.** `{run['command']}` (seed {cfg['seed']}): SB3 PPO on "
        f"{', '.join(f'{f}:{d}' for f, d in cfg['sets'])} ({cfg['n_envs']} envs), geodesic "
        f"progress reward, learning rate {cfg['learning_rate']:g}, clip {cfg['clip_range']:g},"
        f" entropy {cfg['ent_coef']:g}, {cfg['n_steps']} steps per env and rollout; the actor "
        f"frozen for the first {cfg['value_warmup_steps']:,} steps (DAgger never trained the "
        f"critic). {cfg['timesteps']:,} steps in {run['wall_time_s']:.0f} s (validations "
        f"included; one torch thread, `nice -n 10`, the machine shared with other jobs).",
        "",
        f"**Selection.** Every {cfg['eval_every_steps']:,} steps on "
        f"{', '.join(f'{f}:{d}' for f, d in cfg['validation_sets'])} "
        f"({cfg['validation_episodes']} episodes each, the DAgger run's validation seeds); "
        f"the checkpoint at {best:,} steps is the best: {row['val_success_rate']:.3f}, "
        f"collisions {row['val_collision_rate']:.3f}.",
        "",
        "| PPO steps | val success | val collisions | train success | run wall time [s] |",
        "|---:|---:|---:|---:|---:|",
    ]
    for r in run["rows"]:
        mark = "**" if int(r["timesteps"]) == best else ""
        ts = r["train_success_rate"]
        lines.append(
            f"| {mark}{int(r['timesteps']):,}{mark} | {r['val_success_rate']:.3f} | "
            f"{r['val_collision_rate']:.3f} | "
            f"{'-' if ts != ts else f'{ts:.2f}'} | {r['wall_time_s']:.0f} |"
        )
    lines.append("")
    return _results(lines, bench, test, note)


def ship(
    run_dir: str | Path,
    bench_summary: str | Path,
    test_json: str | Path,
    dest: str | Path,
    note: str = "",
) -> Path:
    """Copy the run's files into ``dest`` and write ``dest/README.md``; returns its path.

    Rewrites the manifest ``SHA256SUMS`` of the models folder holding ``dest``
    (``<models>/il/<env-id>/``; else of ``dest``), as ``baselines.ship`` does.

    Raises:
        ValueError: if the summary has no ILStudent column.
    """
    run_dir, dest = Path(run_dir), Path(dest)
    bench = json.loads(Path(bench_summary).read_text())
    if not all(STUDENT_COLUMN in cols for cols in bench["workspaces"].values()):
        raise ValueError(
            f"{bench_summary}: no {STUDENT_COLUMN} column in every workspace; "
            f"benchmark the run with --policies {STUDENT_COLUMN}"
        )
    run = json.loads((run_dir / "run.json").read_text())
    test = json.loads(Path(test_json).read_text())
    dest.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED_FILES:
        shutil.copyfile(run_dir / name, dest / name)
    stale = dest / "dagger-run.json"
    if run.get("format") == "hvff-imitation-finetune/1":
        # A shipped fine-tuning carries its DAgger run beside it; a run folder points at it.
        parent_path = run_dir / "dagger-run.json"
        if not parent_path.is_file():
            parent_path = Path(run["config"]["model"]).parent / "run.json"
        parent = json.loads(parent_path.read_text())
        if parent_path.resolve() != stale.resolve():
            shutil.copyfile(parent_path, stale)
        text = finetune_card_text(run, parent, bench, test, note)
    else:
        stale.unlink(missing_ok=True)
        rows = list(csv.DictReader((run_dir / "progress.csv").open()))
        text = card_text(run, rows, bench, test, note)
    shutil.copyfile(bench_summary, dest / "bench-table2-summary.json")
    shutil.copyfile(test_json, dest / "test-split.json")
    path = dest / "README.md"
    path.write_text(text)
    # The models folder of the layout <models>/il/<env-id>/ (else dest itself) records the
    # new files' sha256, which the loaders check.
    write_manifest(dest.parents[1] if dest.parent.name == "il" else dest)
    return path
