"""Ship a DAgger run: copy its files into ``baselines/models/il/<env>/`` and write the card.

Everything on the card is read from the run's own files: ``run.json`` and ``progress.csv``
(command, settings, every round, the selected one, wall time, env steps),
``observation.json``, an ``hvff-bench`` ``summary.json`` whose ILStudent column ran this
model, and the ``evaluate --split test`` JSON. ``note`` adds what no file knows (e.g. the
comparison with the model it replaces, measured on the validation split).

A student trained on partially known maps (``--unknown-fraction-range``) also ships the
``hvff-bench --unknown-fraction ...`` summary of its held-out partial maps, and every
training seed of its recipe (:class:`SeedRun`: each seed's run folder and its two
benchmark summaries) is tabled beside it, the selected one marked, so the card shows the
spread over seeds and not only the model chosen.
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import Any

from baselines.imitation.card_seeds import (
    STUDENT_COLUMN,
    SeedRun,
    heldout_figures,
    partial_figures,
    partial_section,
    seed_figures,
    seeds_section,
)
from hvff_gym.policies.model_files import MANIFEST_FILE, write_manifest

SHIPPED_FILES = ("model.zip", "observation.json", "run.json", "progress.csv")
"""Copied from the run folder."""

PARTIAL_FILE = "bench-partial-summary.json"
"""The shipped copy of the held-out partial maps' ``hvff-bench`` summary."""

PARTIAL_KEYS = ("format", "config", "unknown_fraction", "versions")
"""The parts of that summary shipped (not the per-map cells)."""

HELDOUT_FILE = "bench-heldout-summary.json"
"""The shipped copy of the held-out procedural maps' ``hvff-bench`` summary."""

SEEDS_FILE = "seeds.json"
"""What the card's table over seeds was read from (every seed's figures, shipped)."""


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


MAP_TEXT = {
    "known": "the *known map's* geodesic cost-to-go",
    "sensed": (
        "the geodesic cost-to-go on a map it builds from its own ranges and pose (a VFF "
        "certainty grid, `hvff_gym.envs.observations.SensedMapFeatures`; no a-priori "
        "obstacle, so `--hide-map` changes nothing for it)"
    ),
    "known+sensed": (
        "the geodesic cost-to-go on the known map completed by a map it builds from its "
        "own ranges and pose (`SensedMapFeatures`, `map_source` `known+sensed`)"
    ),
}
"""What the window shows, by the layout's ``map_source``."""


def _map_source(obs: dict[str, Any]) -> str:
    """The layout's ``map_source`` (``known`` when absent, as layouts before it)."""
    km = obs.get("known_map") or {}
    return str(km.get("map_source", "known"))


def _sees(obs: dict[str, Any]) -> str:
    """What a student with this ``observation.json`` layout reads."""
    km = obs.get("known_map")
    sees = "The env's observation (24 ranges, goal distance and bearing, velocities)"
    if km:
        sees += (
            f" plus a {km['window_cells']} x {km['window_cells']} egocentric window, "
            f"{km['window_cell_m']} m apart, of {MAP_TEXT[_map_source(obs)]} "
            f"(channels {', '.join(km['channels'])}, margin {km['margin_m']} m)"
        )
    if obs.get("frame_stack", 1) > 1:
        sees += f", stacked over {obs['frame_stack']} steps"
    return sees


def _more_files(
    test: list[dict[str, Any]],
    partial: dict[str, Any] | None,
    seeds: list[dict[str, Any]] | None,
    heldout: dict[str, Any] | None = None,
) -> str:
    """The card's other source files, as its first line names them."""
    files = ["`bench-table2-summary.json` (hvff-bench)"]
    if test:
        files.append("`test-split.json`")
    if partial is not None:
        files.append(f"`{PARTIAL_FILE}` (hvff-bench, held-out partial maps)")
    if heldout is not None:
        files.append(f"`{HELDOUT_FILE}` (hvff-bench, held-out procedural maps)")
    if seeds:
        files.append(f"`{SEEDS_FILE}` (every training seed)")
    return ", ".join(files[:-1]) + " and " + files[-1] if len(files) > 1 else files[0]


def _expert(cfg: dict[str, Any]) -> str:
    """The DAgger run's expert as the card names it."""
    return {
        "oracle": "oracle",
        "sensed-oracle": "sensed oracle",
        "sensed-map": "sensed-map planner",
        "known-sensed-map": "known+sensed-map planner",
    }.get(cfg.get("expert", "oracle"), str(cfg.get("expert")))


def _unknown_text(cfg: dict[str, Any], run: dict[str, Any]) -> str:
    """What a DAgger run's config says about partially known maps and its expert ('' for
    fully known maps and the oracle)."""
    text = ""
    rng = cfg.get("unknown_fraction_range")
    if rng is not None and list(rng) == [1.0, 1.0] and not cfg.get("unknown_zero_share"):
        text += (
            " Every obstacle of every training and validation map unknown (`--hide-map`):"
            " the student and the expert see only what the ranges find."
        )
    elif rng is not None:
        drawn = run.get("unknown_drawn", {})
        text += (
            f" Partially known maps: each training and validation map has a random share of "
            f"its obstacles unknown (the window shows the known ones, the sensors the rest): "
            f"0 with probability {cfg['unknown_zero_share']:g}, else uniform in "
            f"[{rng[0]:g}, {rng[1]:g}] (`baselines.imitation.partial`); of the "
            f"{drawn.get('episodes', '?')} training episodes {drawn.get('fully_known', '?')} "
            f"were fully known, mean fraction {drawn.get('mean', '?')}."
        )
    if cfg.get("expert", "oracle") == "sensed-oracle":
        text += (
            " Expert: the *sensed oracle* (`baselines.imitation.expert."
            "SensedOracleLabeller`), the oracle planning on the known obstacles plus each "
            "unknown one once the robot has come within sensor range (4 m) of it, "
            "re-planning when one more does: its labels depend on the known map and on what "
            "lay within reach of the path driven, never on obstacles the student could not "
            "yet have sensed; on a fully known map it is the oracle."
        )
    if cfg.get("expert") in ("sensed-map", "known-sensed-map"):
        start = "the bare field" if cfg["expert"] == "sensed-map" else "the known map"
        text += (
            " Expert: a planner on the map the robot senses (`baselines.imitation.expert."
            f"SensedMapLabeller`; the grid starts from {start}): the search's cell path to "
            "the goal on the same certainty grid the student builds, followed by the "
            "oracle's pure pursuit, a new path whenever the grid is searched again or the "
            "robot is 0.35 m off it; its labels are a function of what the student can "
            "know."
        )
    return text


def card_text(
    run: dict[str, Any],
    rows: list[dict[str, str]],
    bench: dict[str, Any],
    test: list[dict[str, Any]],
    note: str = "",
    partial: dict[str, Any] | None = None,
    seeds: list[dict[str, Any]] | None = None,
    heldout: dict[str, Any] | None = None,
) -> str:
    """The model card's Markdown (``partial``: the held-out partial maps' summary;
    ``seeds``: :func:`seed_figures` of every training seed; ``heldout``: an ``hvff-bench
    --procedural`` summary of held-out maps)."""
    cfg = run["config"]
    obs = cfg["observation"]
    best = int(run["best_round"])
    best_row = run["rows"][best]
    sets = run["seeds"].get("training_sets") or [f"procedural:{d}" for d in cfg["difficulties"]]
    vsets = run["seeds"].get("validation_sets") or [
        f"procedural:{d}" for d in cfg["validation_difficulties"]
    ]
    sees = _sees(obs)
    rng = cfg.get("unknown_fraction_range")
    hidden = rng is not None and list(rng) == [1.0, 1.0] and not cfg.get("unknown_zero_share")
    lines = [
        f"# Imitation generalist for HVFF-Random-v0 (DAgger of the {_expert(cfg)}"
        + (", map hidden)" if hidden else ", partially known maps)" if rng else ")"),
        "",
        "Written by `python -m baselines.imitation ship` from the files beside it: `run.json`"
        " and `progress.csv` (the training run), "
        + _more_files(test, partial, seeds, heldout)
        + ".",
        "",
        f"**What it sees.** {sees}; layout in `observation.json`."
        + (" Known obstacles only." if _map_source(obs) == "known" else ""),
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
        f"{cfg['bc_episodes']} {_expert(cfg)} episodes per set, then DAgger rounds of "
        f"{cfg['episodes_per_round']} episodes per set (beta {cfg['beta0']} halving, 0 "
        f"below 0.05); {_pct(cfg['turned_start_share'])} of the episodes start with a "
        f"uniform heading. Distinct training maps: "
        f"{cfg.get('train_maps') or 'a new one every episode'}. Seeds: "
        f"`{run['seeds']['train']}`; never a Table 2 workspace nor the test split."
        + _unknown_text(cfg, run),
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
        f"the machine shared with other jobs).",
        "",
    ]
    return _results(lines, bench, test, note, partial, seeds, heldout)


def heldout_section(bench: dict[str, Any]) -> list[str]:
    """The shipped model on held-out procedural maps (an ``hvff-bench --procedural``
    summary, ``--hide-map`` or not): the command and the counts over every map."""
    cfg = bench.get("config", {})
    hide = " --hide-map" if cfg.get("hide_map") else ""
    command = (
        f"HVFF_IL_MODEL=<model.zip> PYTHONPATH=. hvff-bench --trust-models --policies "
        f"{STUDENT_COLUMN} --procedural {cfg.get('procedural_count')} --procedural-seed "
        f"{cfg.get('procedural_seed')}{hide} --trials {cfg.get('trials')} --jobs "
        f"{cfg.get('jobs')}"
    )
    h = heldout_figures(bench)
    return [
        f"**Held-out procedural maps{', map hidden' if hide else ''}** (`{command}`: "
        f"{h['maps']} maps of the families {', '.join(cfg.get('families', []))} at difficulty "
        f"{cfg.get('difficulty')}, seeds from {cfg.get('procedural_seed')}, the held-out "
        f"split, never trained on nor selected by): {h['successes']}/{h['trials']} "
        f"({100 * h['successes'] / max(h['trials'], 1):.1f} %), {h['collisions']} collisions, "
        f"{h['timeouts']} timeouts.",
    ]


def _results(
    lines: list[str],
    bench: dict[str, Any],
    test: list[dict[str, Any]],
    note: str,
    partial: dict[str, Any] | None = None,
    seeds: list[dict[str, Any]] | None = None,
    heldout: dict[str, Any] | None = None,
) -> str:
    """``lines`` followed by the Table 2, test-split and (if given) partial-map and
    held-out results, the table over seeds, the note and the use."""
    hide = " --hide-map" if bench["config"].get("hide_map") else ""
    lines += [
        f"**Table 2{', map hidden' if hide else ''}** (`HVFF_IL_MODEL=<model.zip> "
        "PYTHONPATH=. hvff-bench --workspaces "
        "SPSet01,SPSet02,SPSet04,SPSet05,SPSet06,SPSet07,SPSet08 --policies "
        f"{STUDENT_COLUMN}{hide} --trials {bench['config'].get('trials', 15)} --jobs "
        f"{bench['config'].get('jobs', 1)}`):",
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
    if partial is not None:
        lines += ["", *partial_section(partial)]
    if heldout is not None:
        lines += ["", *heldout_section(heldout)]
    if seeds:
        lines += ["", *seeds_section(seeds)]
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
    partial: dict[str, Any] | None = None,
    seeds: list[dict[str, Any]] | None = None,
) -> str:
    """The card of a PPO fine-tuning run (``run.json`` of ``baselines.imitation finetune``)
    of the DAgger run ``parent`` (``partial``, ``seeds``: as :func:`card_text`)."""
    cfg = run["config"]
    pb = parent["rows"][int(parent["best_round"])]
    best = int(run["best_timesteps"])
    row = next(r for r in run["rows"] if int(r["timesteps"]) == best)
    lines = [
        f"# Imitation generalist for HVFF-Random-v0 (DAgger of the "
        f"{_expert(parent['config'])}, then PPO)",
        "",
        "Written by `python -m baselines.imitation ship` from the files beside it: `run.json`"
        " and `progress.csv` (the PPO fine-tuning), `dagger-run.json` (the DAgger run it "
        "started from), " + _more_files(test, partial, seeds) + ".",
        "",
        f"**What it sees.** {_sees(parent['config']['observation'])}; layout in "
        "`observation.json`. Known obstacles only.",
        "",
        f"**Start.** `{cfg['model']}`: the round-{parent['best_round']} student of "
        f"`{parent['command']}` (validation {pb['val_success_rate']:.3f}, "
        f"{int(pb['env_steps_total']):,} labelled env steps, {pb['wall_time_s']:.0f} s)."
        + _unknown_text(parent["config"], parent),
        "",
        f"**Fine-tuning.** `{run['command']}` (seed {cfg['seed']}): SB3 PPO on "
        f"{', '.join(f'{f}:{d}' for f, d in cfg['sets'])} ({cfg['n_envs']} envs), geodesic "
        f"progress reward, learning rate {cfg['learning_rate']:g}, clip {cfg['clip_range']:g},"
        f" entropy {cfg['ent_coef']:g}, {cfg['n_steps']} steps per env and rollout; the actor "
        f"frozen for the first {cfg['value_warmup_steps']:,} steps (DAgger never trained the "
        f"critic). {cfg['timesteps']:,} steps in {run['wall_time_s']:.0f} s (validations "
        f"included; one torch thread, the machine shared with other jobs)."
        + (
            f" Every training and validation episode's map partially known as in the DAgger "
            f"run (0 with probability {cfg['unknown_zero_share']:g}, else uniform in "
            f"[{cfg['unknown_fraction_range'][0]:g}, {cfg['unknown_fraction_range'][1]:g}])."
            if cfg.get("unknown_fraction_range") is not None
            else ""
        ),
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
    return _results(lines, bench, test, note, partial, seeds)


def ship(
    run_dir: str | Path,
    bench_summary: str | Path,
    test_json: str | Path | None,
    dest: str | Path,
    note: str = "",
    partial_summary: str | Path | None = None,
    seeds: list[SeedRun] | None = None,
    heldout_summary: str | Path | None = None,
) -> Path:
    """Copy the run's files into ``dest`` and write ``dest/README.md``; returns its path.

    With ``partial_summary`` (the held-out partial maps' ``hvff-bench`` summary) it is
    shipped as :data:`PARTIAL_FILE` and tabled; with ``seeds`` (every training seed of the
    recipe, this run's included) their figures are shipped as :data:`SEEDS_FILE` and
    tabled; with ``heldout_summary`` (an ``hvff-bench --procedural`` summary of held-out
    maps) it is shipped as :data:`HELDOUT_FILE` and summed up. Rewrites the manifest
    ``SHA256SUMS`` of the models folder holding ``dest`` (``<models>/il/<env-id>/``; else of
    ``dest``), as ``baselines.ship`` does.

    Raises:
        ValueError: if the summary has no ILStudent column, or ``seeds`` lack this run.
    """
    run_dir, dest = Path(run_dir), Path(dest)
    bench = json.loads(Path(bench_summary).read_text())
    if not all(STUDENT_COLUMN in cols for cols in bench["workspaces"].values()):
        raise ValueError(
            f"{bench_summary}: no {STUDENT_COLUMN} column in every workspace; "
            f"benchmark the run with --policies {STUDENT_COLUMN}"
        )
    run = json.loads((run_dir / "run.json").read_text())
    test = [] if test_json is None else json.loads(Path(test_json).read_text())
    partial = None if partial_summary is None else json.loads(Path(partial_summary).read_text())
    heldout = None if heldout_summary is None else json.loads(Path(heldout_summary).read_text())
    if heldout is not None and not all(STUDENT_COLUMN in c for c in heldout["workspaces"].values()):
        raise ValueError(
            f"{heldout_summary}: no {STUDENT_COLUMN} column in every workspace; "
            f"benchmark the run with --policies {STUDENT_COLUMN}"
        )
    if partial is not None:
        partial_figures(partial)  # refuses a summary without the student by fraction
    figures = seed_figures(list(seeds), run_dir) if seeds else None
    if figures is not None and not any(f["shipped"] for f in figures):
        raise ValueError(f"ship: the seeds given do not include the shipped run {run_dir}")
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
        text = finetune_card_text(run, parent, bench, test, note, partial, figures)
    else:
        stale.unlink(missing_ok=True)
        rows = list(csv.DictReader((run_dir / "progress.csv").open()))
        text = card_text(run, rows, bench, test, note, partial, figures, heldout)
    shutil.copyfile(bench_summary, dest / "bench-table2-summary.json")
    if test_json is None:
        (dest / "test-split.json").unlink(missing_ok=True)
    else:
        shutil.copyfile(test_json, dest / "test-split.json")
    # Of the partial maps' summary only what the card reads (its per-map cells run to MBs).
    kept = None if partial is None else {k: partial[k] for k in PARTIAL_KEYS if k in partial}
    for name, content in ((PARTIAL_FILE, kept), (SEEDS_FILE, figures), (HELDOUT_FILE, heldout)):
        if content is None:
            (dest / name).unlink(missing_ok=True)
        else:
            (dest / name).write_text(json.dumps(content, indent=2) + "\n")
    path = dest / "README.md"
    path.write_text(text)
    # The models folder (of <models>/il/<env-id>/, or of <models>/<name>/ when it holds the
    # manifest; else dest itself) records the new files' sha256, which the loaders check.
    if dest.parent.name == "il":
        write_manifest(dest.parents[1])
    elif (dest.parent / MANIFEST_FILE).is_file():
        write_manifest(dest.parent)
    else:
        write_manifest(dest)
    return path
