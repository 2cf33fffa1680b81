"""The table of the shipped imitation students, written from the files shipped beside them.

Each shipped student's folder under ``baselines/models/`` holds its training run
(``run.json``), its layout (``observation.json``, or ``architecture.json`` for the recurrent
one), its ``hvff-bench`` summaries, and, for a recipe trained over several seeds, the
figures of every seed (``seeds.json``, written by ``python -m baselines.imitation ship
--seed-run ...``). This script reads them and writes one row per student: its track, what
it reads, its recipe, its seeds, its Table 2 and held-out results (the shipped seed's, then
the mean and range over the seeds where more than one was measured) and its training cost.
The Learned baselines page and the README include what it wrote, not a copy typed by hand::

    python docs/learned_tables.py docs/results/learned-table.md
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hvff_gym.bench.registry import policy_track

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "baselines" / "models"


@dataclass(frozen=True)
class Student:
    """Where one shipped student's files are and which of them the table reads.

    Attributes:
        name: Its ``hvff-bench`` name.
        folder: Its folder under ``baselines/models/``.
        recipe: Its recipe under ``baselines/recipes/``.
        table2: Its ``hvff-bench`` summary on Table 2.
        table2_setting: How Table 2 ran (``full map`` or ``map hidden``).
        heldout: Its ``hvff-bench --procedural`` summary of held-out maps, or None.
        partial: Its ``hvff-bench --unknown-fraction ...`` summary, or None.
    """

    name: str
    folder: str
    recipe: str
    table2: str
    table2_setting: str
    heldout: str | None = None
    partial: str | None = None


STUDENTS: tuple[Student, ...] = (
    Student(
        "il-general",
        "il/HVFF-Random-v0",
        "il-general-dagger.yml",
        "bench-table2-summary.json",
        "full map",
    ),
    Student(
        "il-partial-map",
        "il-partial-map",
        "il-partial-map.yml",
        "bench-table2-summary.json",
        "full map",
        partial="bench-partial-summary.json",
    ),
    Student(
        "il-sensed",
        "il-sensed",
        "il-sensed.yml",
        "bench-table2-summary.json",
        "map hidden",
        heldout="bench-heldout-summary.json",
    ),
    Student(
        "il-sensors",
        "il-sensors",
        "il-sensors.yml",
        "bench-table2-hidden-summary.json",
        "map hidden",
        heldout="bench-heldout-hidden-summary.json",
    ),
)
"""The shipped imitation students, in the order of the table."""


def _load(path: Path) -> dict[str, Any]:
    """A JSON file."""
    data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return data


def _pooled(summary: dict[str, Any]) -> tuple[int, int, int]:
    """Successes, trials and collision episodes of a summary's one policy column, pooled
    over every workspace."""
    ok = n = hit = 0
    for cells in summary["workspaces"].values():
        (cell,) = cells.values()
        t = int(cell["trials"])
        ok += int(cell["successes"])
        n += t
        hit += round(cell["collision_rate"] * t)
    return ok, n, hit


def reads(folder: Path) -> str:
    """What the student reads, from its layout file."""
    if (folder / "architecture.json").is_file():
        arch = _load(folder / "architecture.json")
        return (
            f"the env's {arch['obs_dim']} observation values (ranges, goal, velocities) "
            f"through a {arch['kind'].upper()} of {arch['hidden_dim']} units; no map"
        )
    window = _load(folder / "observation.json")["known_map"]
    source = {
        "known": "the a-priori map",
        "known+sensed": "the a-priori map plus the cells its ranges found",
        "sensed": "a grid built from its own ranges (no a-priori obstacle)",
    }[window.get("map_source", "known")]
    n = window["window_cells"]
    return (
        f"the env's observation (ranges, goal, velocities) and a {n} x {n} window, "
        f"{window['window_cell_m']:g} m apart, of the cost-to-go on {source}"
    )


def _rate(ok: int, n: int) -> float:
    """A success rate [%]."""
    return 100.0 * ok / n


def _spread(rates: list[float]) -> str:
    """``; M (A-B) over N seeds`` for more than one rate, else nothing."""
    if len(rates) < 2:
        return ""
    mean = sum(rates) / len(rates)
    return f"; {mean:.1f} ({min(rates):.1f}-{max(rates):.1f}) over {len(rates)} seeds"


def _heldout_cell(student: Student, folder: Path, seeds: list[dict[str, Any]]) -> str:
    """The held-out column: the shipped seed's result, then the spread over the seeds."""
    if student.heldout is not None:
        summary = _load(folder / student.heldout)
        ok, n, hit = _pooled(summary)
        maps = len(summary["workspaces"])
        hidden = ", map hidden" if summary["config"].get("hide_map") else ""
        rates = [_rate(h["successes"], h["trials"]) for s in seeds if (h := s.get("heldout"))]
        return f"{_rate(ok, n):.1f} ({hit} of {n} trials collide) on {maps} maps{hidden}" + _spread(
            rates
        )
    if student.partial is not None:
        by_fraction = _load(folder / student.partial)["unknown_fraction"]
        (entries,) = by_fraction["policies"].values()
        cells = " / ".join(f"{100.0 * e['success_rate']:.1f}" for e in entries)
        fractions = " / ".join(f"{e['unknown_fraction']:g}" for e in entries)
        maps = entries[0]["trials"]
        return f"{cells} on {maps} maps at unknown fractions {fractions}"
    return "not measured"


def student_row(student: Student, models: Path = MODELS) -> str:
    """One Markdown row of the table (see the module notes)."""
    folder = models / student.folder
    run = _load(folder / "run.json")
    seeds_file = folder / "seeds.json"
    seeds: list[dict[str, Any]] = (
        json.loads(seeds_file.read_text(encoding="utf-8")) if seeds_file.is_file() else []
    )
    shipped = run["config"]["seed"]
    if seeds:
        seed_cell = ", ".join(f"**{s['seed']}**" if s["shipped"] else str(s["seed"]) for s in seeds)
    else:
        seed_cell = f"**{shipped}** (one seed)"
    ok, n, hit = _pooled(_load(folder / student.table2))
    rates = [_rate(s["table2"]["successes"], s["table2"]["trials"]) for s in seeds]
    table2 = (
        f"{_rate(ok, n):.1f} ({hit} of {n} trials collide), {student.table2_setting}"
        + _spread(rates)
    )
    if run.get("format") == "hvff-imitation-finetune/1":
        parent = _load(folder / "dagger-run.json")
        steps_cell = (
            f"{int(parent['env_steps']):,} labelled + {int(run['config']['timesteps']):,} PPO"
        )
        wall_s = float(parent["wall_time_s"]) + float(run["wall_time_s"])
    else:
        steps_cell = f"{int(run['env_steps']):,}"
        wall_s = float(run["wall_time_s"])
        if run.get("init"):  # a second stage, started from another run's rounds
            steps_cell += " (this stage; it started from another run)"
    track = policy_track(student.name).information  # the registry's, not typed here
    return (
        f"| `{student.name}` | {track} | {reads(folder)} | "
        f"`baselines/recipes/{student.recipe}` | "
        f"{seed_cell} | {table2} | {_heldout_cell(student, folder, seeds)} | "
        f"{steps_cell} | {wall_s / 60:.0f} |"
    )


def learned_table(models: Path = MODELS) -> str:
    """The Markdown table of every shipped student (:data:`STUDENTS`)."""
    head = [
        "student",
        "track",
        "reads",
        "recipe",
        "seeds (shipped in bold)",
        "Table 2 success [%], shipped seed",
        "held-out success [%], shipped seed",
        "env steps (shipped run)",
        "wall time [min] (shipped run)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    lines += [student_row(s, models) for s in STUDENTS]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Write the table to the path given."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the Markdown file to write")
    args = parser.parse_args(argv)
    args.out.write_text(learned_table(), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
