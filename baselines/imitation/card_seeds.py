"""What a model card says about more than one run: every training seed, and the held-out
partial maps.

:func:`seed_figures` reads each seed's run folder and its ``hvff-bench`` summaries
(Table 2, and the held-out maps: at every ``--unknown-fraction``, or ``--procedural`` ones
with or without ``--hide-map``) into the figures that ``seeds.json`` ships and
:func:`seeds_section` tables; :func:`partial_section` tables the
shipped model's held-out partial maps. Everything is read from those files, nothing typed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

STUDENT_COLUMN = "baselines.imitation.student:ILStudent"
"""The ``hvff-bench`` column of a student run as a plugin."""


@dataclass(frozen=True)
class SeedRun:
    """One training seed of a recipe, as the card tables it.

    Attributes:
        run: The run folder (``run.json``; a fine-tuning run's or a DAgger run's).
        table2: Its ``hvff-bench`` summary on Table 2 (an ILStudent column).
        partial: Its ``hvff-bench --unknown-fraction ...`` summary, or None.
        heldout: Its ``hvff-bench --procedural N`` summary of held-out maps (one fraction:
            the full map or ``--hide-map``), or None.
    """

    run: str
    table2: str
    partial: str | None = None
    heldout: str | None = None

    @classmethod
    def parse(cls, text: str) -> SeedRun:
        """``RUN,TABLE2[,HELDOUT]``: the third file is ``partial`` if its summary has an
        ``unknown_fraction`` section (``--unknown-fraction``), else ``heldout``.

        Raises:
            ValueError: for another number of parts, or a third file that is not JSON.
        """
        parts = text.split(",")
        if len(parts) not in (2, 3) or not all(parts):
            raise ValueError(
                f"seed run {text!r}: give RUN,TABLE2[,HELDOUT] (a run folder and its "
                f"hvff-bench summary.json files)"
            )
        if len(parts) == 2:
            return cls(parts[0], parts[1])
        try:
            by_fraction = "unknown_fraction" in json.loads(Path(parts[2]).read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(
                f"seed run {text!r}: {parts[2]} is not a readable hvff-bench summary.json ({exc})"
            ) from None
        if by_fraction:
            return cls(parts[0], parts[1], partial=parts[2])
        return cls(parts[0], parts[1], heldout=parts[2])


def table2_figures(bench: dict[str, Any]) -> dict[str, Any]:
    """Successes, trials, collisions and per-workspace successes of the ILStudent column."""
    out: dict[str, Any] = {"successes": 0, "trials": 0, "collisions": 0, "by_workspace": {}}
    for ws, cols in bench["workspaces"].items():
        c = cols[STUDENT_COLUMN]
        n = int(c["trials"])
        hit = round(c["collision_rate"] * n)
        out["successes"] += int(c["successes"])
        out["trials"] += n
        out["collisions"] += hit
        out["by_workspace"][ws] = [int(c["successes"]), n, hit]
    return out


def partial_figures(bench: dict[str, Any]) -> list[dict[str, Any]]:
    """Per unknown fraction of the ILStudent column: fraction, successes, trials,
    collisions, timeouts (from ``summary.json``'s ``unknown_fraction`` section)."""
    entries = bench.get("unknown_fraction", {}).get("policies", {}).get(STUDENT_COLUMN)
    if not entries:
        raise ValueError(
            f"no {STUDENT_COLUMN} column by unknown fraction; benchmark the model with "
            f"--policies {STUDENT_COLUMN} --unknown-fraction ..."
        )
    return [
        {
            "unknown_fraction": e["unknown_fraction"],
            "successes": int(e["successes"]),
            "trials": int(e["trials"]),
            "collisions": round(e["collision_rate"] * e["trials"]),
            "timeouts": round(e["timeout_rate"] * e["trials"]),
        }
        for e in entries
    ]


def heldout_figures(bench: dict[str, Any]) -> dict[str, int]:
    """Successes, trials, collisions, timeouts and maps of the ILStudent column over every
    workspace of an ``hvff-bench --procedural`` summary."""
    out = {"successes": 0, "trials": 0, "collisions": 0, "timeouts": 0}
    for cols in bench["workspaces"].values():
        c = cols[STUDENT_COLUMN]
        t = int(c["trials"])
        out["trials"] += t
        out["successes"] += int(c["successes"])
        out["collisions"] += round(c["collision_rate"] * t)
        out["timeouts"] += round(c["timeout_rate"] * t)
    return {**out, "maps": len(bench["workspaces"])}


def _run_cost(run_dir: Path) -> dict[str, Any]:
    """Seed, command, validation of the selected model, labelled and PPO steps and wall time
    of a run folder (a fine-tuning run adds its DAgger run's)."""
    run = json.loads((run_dir / "run.json").read_text())
    if run.get("format") == "hvff-imitation-finetune/1":
        parent_path = run_dir / "dagger-run.json"
        if not parent_path.is_file():
            parent_path = Path(run["config"]["model"]).parent / "run.json"
        parent = json.loads(parent_path.read_text())
        row = next(r for r in run["rows"] if int(r["timesteps"]) == int(run["best_timesteps"]))
        return {
            "seed": run["config"]["seed"],
            "commands": [parent["command"], run["command"]],
            "val_success_rate": row["val_success_rate"],
            "val_collision_rate": row["val_collision_rate"],
            "labelled_steps": int(parent["env_steps"]),
            "ppo_steps": int(run["config"]["timesteps"]),
            "dagger_rounds": len(parent["rows"]) - 1,
            "wall_time_s": float(parent["wall_time_s"]) + float(run["wall_time_s"]),
        }
    row = run["rows"][int(run["best_round"])]
    return {
        "seed": run["config"]["seed"],
        "commands": [run["command"]],
        "val_success_rate": row["val_success_rate"],
        "val_collision_rate": row["val_collision_rate"],
        "labelled_steps": int(run["env_steps"]),
        "ppo_steps": 0,
        "dagger_rounds": len(run["rows"]) - 1,
        "wall_time_s": float(run["wall_time_s"]),
    }


EXTENDED_VALIDATION = "extval-*.json"
"""``evaluate --split validation --first-episode N --json`` outputs in a run folder: more
validation episodes of the same sets, beyond the run's own (the tie-break between seeds)."""


def extended_validation(run_dir: Path) -> dict[str, int] | None:
    """Successes, collisions and episodes over the run folder's :data:`EXTENDED_VALIDATION`
    files; None without any."""
    entries = [
        e for p in sorted(run_dir.glob(EXTENDED_VALIDATION)) for e in json.loads(p.read_text())
    ]
    if not entries:
        return None
    return {k: sum(int(e[k]) for e in entries) for k in ("successes", "collisions", "episodes")}


def seed_figures(seeds: list[SeedRun], shipped: Path) -> list[dict[str, Any]]:
    """Every seed's cost, validation, Table 2 and partial-map figures (``seeds.json``);
    ``shipped`` (a run folder) marks the selected one."""
    out = []
    for s in seeds:
        entry = {
            "run": s.run,
            "shipped": Path(s.run).resolve() == shipped.resolve(),
            **_run_cost(Path(s.run)),
            "extended_validation": extended_validation(Path(s.run)),
            "table2": table2_figures(json.loads(Path(s.table2).read_text())),
            "partial": (
                None
                if s.partial is None
                else partial_figures(json.loads(Path(s.partial).read_text()))
            ),
            "heldout": (
                None
                if s.heldout is None
                else heldout_figures(json.loads(Path(s.heldout).read_text()))
            ),
        }
        out.append(entry)
    return out


def seeds_section(seeds: list[dict[str, Any]]) -> list[str]:
    """The card's table over training seeds (from :func:`seed_figures`)."""
    fractions = [p["unknown_fraction"] for p in (seeds[0]["partial"] or [])]
    extended = any(s["extended_validation"] for s in seeds)
    heldout = any(s.get("heldout") for s in seeds)
    head = (
        "| seed | validation | "
        + ("more validation |" if extended else "")
        + " Table 2 | collisions |"
        + (" held-out maps | collisions |" if heldout else "")
    ) + "".join(f" unknown {f:g} |" for f in fractions)
    lines = [
        f"**Every training seed** ({len(seeds)}; the model was chosen on validation "
        "success alone, ties to fewer collisions"
        + (
            ", then to the success on more validation episodes of the same sets (`python -m "
            "baselines.imitation evaluate <model.zip> --split validation --first-episode "
            "<the run's --validation-episodes> ...`, the `extval-*.json` of each run folder: "
            "successes/episodes (collisions))"
            if extended
            else ""
        )
        + "; Table 2 and the held-out maps were measured after the choice and "
        "selected nothing):",
        "",
        head + " labelled steps | PPO steps | wall time [min] |",
        "|---:|---:|---:|---:|"
        + "---:|" * (len(fractions) + extended + 2 * heldout)
        + "---:|---:|---:|",
    ]
    for s in seeds:
        t = s["table2"]
        mark = "**" if s["shipped"] else ""
        cells = "".join(
            f" {100 * p['successes'] / p['trials']:.1f} ({p['collisions']}) |"
            for p in (s["partial"] or [])
        )
        ev = s["extended_validation"]
        more = (
            ""
            if not extended
            else (
                " - |" if not ev else f" {ev['successes']}/{ev['episodes']} ({ev['collisions']}) |"
            )
        )
        h = s.get("heldout")
        held = "" if not heldout else (" - | - |" if not h else _heldout_cells(h))
        lines.append(
            f"| {mark}{s['seed']}{mark} | {s['val_success_rate']:.3f} |{more} "
            f"{t['successes']}/{t['trials']} | {t['collisions']} |{held}{cells} "
            f"{s['labelled_steps']:,} | {s['ppo_steps']:,} | {s['wall_time_s'] / 60:.1f} |"
        )
    table2 = [100 * s["table2"]["successes"] / s["table2"]["trials"] for s in seeds]
    measured = [s["heldout"] for s in seeds if s.get("heldout")]
    held_rates = [100 * h["successes"] / h["trials"] for h in measured]
    lines += [
        "",
        f"Table 2 over the seeds: {_spread(table2)}"
        + (
            f"; held-out maps over the {len(held_rates)} seeds measured there: "
            f"{_spread(held_rates)}"
            if held_rates
            else ""
        )
        + ("; unknown-fraction cells: success [%] (collisions)" if fractions else "")
        + ". Commands of each seed:",
        "",
    ]
    for s in seeds:
        lines += [f"- seed {s['seed']}: " + "; then ".join(f"`{c}`" for c in s["commands"])]
    return lines


def _spread(rates: list[float]) -> str:
    """``mean M %, range A-B %`` of success rates [%]."""
    return f"mean {sum(rates) / len(rates):.1f} %, range {min(rates):.1f}-{max(rates):.1f} %"


def _heldout_cells(h: dict[str, int]) -> str:
    """A seed's held-out cells: successes/trials (success [%]) and collisions."""
    rate = 100 * h["successes"] / h["trials"]
    return f" {h['successes']}/{h['trials']} ({rate:.1f} %) | {h['collisions']} |"


def partial_section(bench: dict[str, Any]) -> list[str]:
    """The shipped model's held-out partial maps (from its ``hvff-bench`` summary)."""
    cfg = bench.get("config", {})
    rows = partial_figures(bench)
    fractions = ",".join(f"{f:g}" for f in cfg.get("unknown_fractions", []))
    command = (
        f"HVFF_IL_MODEL=<model.zip> PYTHONPATH=. hvff-bench --trust-models --policies "
        f"{STUDENT_COLUMN} --unknown-fraction {fractions} --procedural "
        f"{cfg.get('procedural_count')} --procedural-seed {cfg.get('procedural_seed')} "
        f"--trials {cfg.get('trials')} --jobs {cfg.get('jobs')}"
    )
    lines = [
        f"**Held-out partial maps** (`{command}`: {cfg.get('procedural_count')} maps of the "
        f"families {', '.join(cfg.get('families', []))} at difficulty "
        f"{cfg.get('difficulty')}, seeds from {cfg.get('procedural_seed')}, the held-out "
        "split, never trained on nor selected by; each map at every fraction, the choice "
        "of unknown obstacles nested):",
        "",
        "| unknown fraction | successes | collisions | timeouts | success [%] |",
        "|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['unknown_fraction']:g} | {r['successes']}/{r['trials']} | "
            f"{r['collisions']} | {r['timeouts']} | {100 * r['successes'] / r['trials']:.1f} |"
        )
    return lines
