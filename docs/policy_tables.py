"""Tables of the Policies page assembled from ``hvff-bench`` runs.

``hvff-bench`` writes one row per (workspace, policy) cell. Two tables of the Policies page
sum runs up per policy, so this script writes them from the runs' ``summary.json`` (or
``summary.json.gz``, the same file gzipped where it is too large to keep as it is), and the
page includes what it wrote, not a copy typed by hand:

- ``escapes``: the local-minimum escapes, one column per run (the shipped workspaces, the
  same ``--hide-map``, held-out procedural maps). A cell pools the run's cells of one
  policy: success over every trial with its 95 % Wilson interval, collision episodes
  (static and moving), path efficiency over the successful episodes, BARN score over every
  trial, and the median over the cells of their median decision time (wall-clock)::

      python docs/policy_tables.py escapes docs/results/escapes-shipped \\
          docs/results/escapes-hidden docs/results/escapes-procedural30 \\
          docs/results/escapes-table.md

- ``families``: a ``--procedural`` run per family: the maps on which a policy failed at
  most one trial, and over every map the success over workspaces and CVaR-10 % (the run's
  own ``procedural`` summary)::

      python docs/policy_tables.py families docs/results/families-procedural90 \\
          docs/results/families-procedural90-table.md
"""

from __future__ import annotations

import argparse
import gzip
import json
import statistics
from pathlib import Path
from typing import Any

from hvff_gym.bench.families import family_of, is_held_out
from hvff_gym.bench.metrics import wilson_interval


def load_summary(run: Path) -> dict[str, Any]:
    """The ``summary.json`` of the run folder ``run`` (``summary.json.gz`` if only that is kept)."""
    plain = run / "summary.json"
    if plain.exists():
        return json.loads(plain.read_text(encoding="utf-8"))
    with gzip.open(run / "summary.json.gz", "rt", encoding="utf-8") as handle:
        return json.loads(handle.read())


def _escape_cell(summary: dict[str, Any], policy: str) -> str:
    """One policy's cells of one run, pooled (see the module notes)."""
    rows = [cells[policy] for cells in summary["workspaces"].values()]
    trials = sum(r["trials"] for r in rows)
    successes = sum(r["successes"] for r in rows)
    collisions = round(
        sum((r["collision_rate"] + r.get("collision_moving_rate", 0.0)) * r["trials"] for r in rows)
    )
    low, high = wilson_interval(successes, trials)
    efficiency = (
        sum(r["path_efficiency"] * r["successes"] for r in rows if r["successes"]) / successes
        if successes
        else None
    )
    barn = sum(r["barn_score"] * r["trials"] for r in rows) / trials
    decision_ms = statistics.median(r["decision_ms_median"] for r in rows)
    return (
        f"{100.0 * successes / trials:.0f} % [{100.0 * low:.0f}-{100.0 * high:.0f}], "
        f"{collisions} coll., eff. {'-' if efficiency is None else f'{efficiency:.2f}'}, "
        f"BARN {barn:.2f}, {decision_ms:.2f} ms"
    )


def _run_label(summary: dict[str, Any]) -> str:
    """The column head of a run: what it ran on and how many trials."""
    config = summary["config"]
    count, trials = len(summary["workspaces"]), config["trials"]
    if config.get("procedural"):
        held_out = all(is_held_out(*family_of(name)) for name in summary["workspaces"])
        kind = "held-out procedural maps" if held_out else "procedural maps"
        return f"{kind} ({count} x {trials} trial{'s' if trials > 1 else ''})"
    kind = "`-Hidden` shipped workspaces" if config.get("hide_map") else "shipped workspaces"
    return f"{kind} ({count} x {trials} trials)"


def escapes_table(summaries: list[dict[str, Any]]) -> str:
    """The Markdown local-minimum escapes table: a row per policy (the first run's order),
    a column per run of ``summaries`` (see the module notes)."""
    policies: list[str] = list(summaries[0]["config"]["policies"])
    for summary in summaries[1:]:
        if list(summary["config"]["policies"]) != policies:
            raise ValueError(
                f"escapes_table: the runs ran different policies: {policies} and "
                f"{summary['config']['policies']}; run each with the same --policies"
            )
    head = ["policy", *(_run_label(s) for s in summaries)]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for policy in policies:
        cells = [_escape_cell(s, policy) for s in summaries]
        lines.append(f"| `{policy}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def families_table(summary: dict[str, Any]) -> str:
    """The Markdown per-family table of a ``--procedural`` run: per family and policy the
    maps with at most one failed trial, and the run's success over workspaces / CVaR-10 %."""
    policies: list[str] = list(summary["config"]["policies"])
    trials: int = summary["config"]["trials"]
    families: dict[str, list[dict[str, Any]]] = {}
    for name, cells in summary["workspaces"].items():
        families.setdefault(family_of(name)[0], []).append(cells)
    head = f"family (maps with >= {trials - 1}/{trials} successes)"
    lines = [f"| {head} | " + " | ".join(policies) + " |", "|---" + "|---:" * len(policies) + "|"]
    for family, maps in families.items():
        counts = [sum(m[p]["successes"] >= trials - 1 for m in maps) for p in policies]
        lines.append(f"| {family} | " + " | ".join(f"{c}/{len(maps)}" for c in counts) + " |")
    robust = summary["procedural"]["policies"]
    scores = [
        f"{100.0 * robust[p]['success_rate']:.1f} / {100.0 * robust[p]['cvar10_success_rate']:.1f}"
        for p in policies
    ]
    lines.append("| success over workspaces / CVaR-10 % [%] | " + " | ".join(scores) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Write the ``escapes`` or ``families`` table of the given run folders to the last path."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", choices=["escapes", "families"])
    parser.add_argument("runs", type=Path, nargs="+", help="hvff-bench --out folders")
    parser.add_argument("out", type=Path, help="the Markdown file to write")
    args = parser.parse_args(argv)
    summaries = [load_summary(run) for run in args.runs]
    if args.table == "escapes":
        text = escapes_table(summaries)
    else:
        if len(summaries) != 1:
            parser.error(f"families takes one run folder, got {len(summaries)}")
        text = families_table(summaries[0])
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
