"""The moving-obstacle tables of the Benchmark page, written from an ``hvff-bench`` run.

``hvff-bench`` writes one row per (workspace, policy) cell; the Benchmark page sums a moving
run up per policy: success per workspace (or over all maps, for a ``--procedural`` run),
collisions with static and with moving obstacles and timeouts over all trials, the mean
over the cells of the cells' mean closest distance to a moving obstacle, and the mean share
of steps within CrowdNav's 0.2 m. This script reads the run's ``summary.json`` and writes
that table, so that the page includes what a command wrote, not a copy typed by hand::

    python docs/moving_tables.py results/moving docs/results/moving-workspaces-table.md
    python docs/moving_tables.py results/moving-proc docs/results/moving-procedural200-table.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def _mean(values: list[float]) -> float:
    """The mean of ``values`` (NaN when there are none)."""
    return sum(values) / len(values) if values else float("nan")


def moving_table(summary: dict[str, Any]) -> str:
    """The Markdown table of a moving-obstacle run's ``summary.json`` (see the module notes).

    A ``--procedural`` run (its config says so) gets one success column over every map;
    any other run one success column per workspace.
    """
    cells: dict[str, dict[str, Any]] = summary["workspaces"]
    config = summary["config"]
    policies: list[str] = list(config["policies"])
    tracks = summary["tracks"]["policies"]
    order = summary["tracks"]["order"]
    policies.sort(key=lambda p: order.index(tracks[p]["information"]))
    procedural = bool(config.get("procedural"))
    workspaces = list(cells)
    if procedural:
        head = ["policy", "track", f"success [%] ({len(workspaces)} maps)"]
    else:
        head = ["policy", "track", *(f"{w} success [%]" for w in workspaces)]
    head += [
        "collision static / moving [%]",
        "timeout [%]",
        "min distance to moving [m] (mean of cells)",
        "danger [% of steps] (mean of cells)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for policy in policies:
        rows = [cells[w][policy] for w in workspaces]
        trials = sum(r["trials"] for r in rows)

        def share(key: str, rows: list[dict[str, Any]] = rows, trials: int = trials) -> float:
            return 100.0 * sum(r[key] * r["trials"] for r in rows) / trials

        if procedural:
            success = [f"{share('success_rate'):.1f}"]
        else:
            success = [f"{100.0 * r['success_rate']:.1f}" for r in rows]
        distance = _mean(
            [r["min_moving_distance_m"] for r in rows if r["min_moving_distance_m"] is not None]
        )
        danger = _mean(
            [r["moving_danger_share"] for r in rows if r["moving_danger_share"] is not None]
        )
        lines.append(
            "| "
            + " | ".join(
                [
                    policy,
                    tracks[policy]["information"],
                    *success,
                    f"{share('collision_rate'):.1f} / {share('collision_moving_rate'):.1f}",
                    f"{share('timeout_rate'):.1f}",
                    f"{distance:.3f}",
                    f"{100.0 * danger:.1f}",
                ]
            )
            + " |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Write the table of the run folder ``run`` (its ``summary.json``) to ``out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="an hvff-bench --out folder")
    parser.add_argument("out", type=Path, help="the Markdown file to write")
    args = parser.parse_args(argv)
    summary = json.loads((args.run / "summary.json").read_text(encoding="utf-8"))
    args.out.write_text(moving_table(summary), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
