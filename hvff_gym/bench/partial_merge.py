"""One unknown-fraction table and figure from several ``hvff-bench --unknown-fraction`` runs.

A sweep of every policy at every fraction on hundreds of maps is long; it can run as several
``hvff-bench`` runs (policies split between them, or one policy re-run after a change) on
the same maps. This puts their ``summary.json`` ``unknown_fraction`` tables together::

    python -m hvff_gym.bench.partial_merge RUN_DIR [RUN_DIR ...] \\
        [--figure unknown_fraction.png] [--markdown table.md] [--metrics metrics.md] \\
        [--later-wins]

It prints (or writes) ``table.md``'s "By unknown fraction" section
(:func:`hvff_gym.bench.partial.table_section`) over every run's policies, in the order the
runs list them, and draws :func:`hvff_gym.bench.figures.unknown_fraction_figure`. Nothing is
recomputed or filled in: a policy run at fewer fractions has the cells it was run at and
``-`` elsewhere. The runs must describe the same maps: the same workspaces before the
fraction (``config.procedural`` or ``config.workspaces``), ``unknown_seed``, ``seed`` and
``trials``; and no policy may appear in two runs, unless ``--later-wins`` takes it from the
last run that has it (one policy re-run after a change). ``--metrics`` also writes
``metrics.md``'s section (:func:`hvff_gym.bench.partial.markdown`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hvff_gym.bench.figures import unknown_fraction_figure
from hvff_gym.bench.partial import markdown, table_section
from hvff_gym.workspace.partial import base_name

SAME_FIELDS: tuple[str, ...] = ("unknown_seed", "seed", "trials", "procedural")
"""``config`` fields every merged run must share (and the base workspaces, see
:func:`base_workspaces`)."""


class MergeError(ValueError):
    """The runs cannot be merged; the message names the file, the field and the values."""


def base_workspaces(config: dict[str, Any]) -> list[str]:
    """The run's workspaces before the fraction (:func:`hvff_gym.workspace.partial.base_name`
    of each), duplicates removed, in order."""
    return list(dict.fromkeys(base_name(str(name)) for name in config.get("workspaces", [])))


def load_run(folder: Path) -> dict[str, Any]:
    """``folder/summary.json``, checked to hold an unknown-fraction table.

    Raises:
        MergeError: the file is missing, not JSON, or has no ``unknown_fraction`` table.
    """
    path = folder / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MergeError(f"{path}: no such file; give hvff-bench run folders") from None
    except json.JSONDecodeError as exc:
        raise MergeError(f"{path}: not JSON ({exc})") from None
    if not isinstance(summary, dict) or "unknown_fraction" not in summary:
        raise MergeError(
            f"{path}: no 'unknown_fraction' table; was the run made with --unknown-fraction?"
        )
    summary["_path"] = str(path)
    return summary


def merge(
    runs: Sequence[dict[str, Any]], *, later_wins: bool = False
) -> tuple[dict[str, Any], list[str], dict[str, Any]]:
    """The merged ``unknown_fraction`` table, its policies in order, and the first run's
    ``config`` (for the section's text).

    Args:
        runs: :func:`load_run` of each folder, in order.
        later_wins: A policy in several runs is taken from the last of them (a policy
            re-run after a change; each replacement is reported on stderr), keeping its
            place in the order; without it, a policy in two runs is an error.

    Raises:
        MergeError: fewer than one run, runs on different maps (naming the field and both
            values), or (without ``later_wins``) a policy in two runs.
    """
    if not runs:
        raise MergeError("give at least one run folder")
    first = runs[0]
    fractions: list[float] = []
    policies: dict[str, Any] = {}
    owner: dict[str, str] = {}
    for run in runs:
        config = run.get("config", {})
        for field in SAME_FIELDS:
            if config.get(field) != first["config"].get(field):
                raise MergeError(
                    f"{run['_path']}: config.{field} is {config.get(field)!r} but "
                    f"{first['_path']} has {first['config'].get(field)!r}; merge runs on "
                    "the same maps only"
                )
        if base_workspaces(config) != base_workspaces(first["config"]):
            raise MergeError(
                f"{run['_path']}: config.workspaces are not those of {first['_path']} (before "
                "the fraction); merge runs on the same maps only"
            )
        table = run["unknown_fraction"]
        for fraction in table["fractions"]:
            if fraction not in fractions:
                fractions.append(fraction)
        for policy, entries in table["policies"].items():
            if policy in policies and later_wins:
                print(
                    f"partial_merge: policy {policy!r} taken from {run['_path']} "
                    f"(also in {owner[policy]})",
                    file=sys.stderr,
                )
            elif policy in policies:
                raise MergeError(
                    f"{run['_path']}: policy {policy!r} is also in {owner[policy]}; "
                    "each policy must come from one run (or give --later-wins)"
                )
            policies[policy] = entries
            owner[policy] = run["_path"]
    merged = {"fractions": sorted(fractions), "policies": policies}
    return merged, list(policies), dict(first["config"])


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; exit 0, or 2 with a one-line error."""
    parser = argparse.ArgumentParser(
        prog="python -m hvff_gym.bench.partial_merge",
        description="Merge hvff-bench --unknown-fraction runs on the same maps into one "
        "table section and figure.",
    )
    parser.add_argument("runs", nargs="+", type=Path, help="hvff-bench --out folders")
    parser.add_argument("--figure", type=Path, default=None, help="write the figure here")
    parser.add_argument("--markdown", type=Path, default=None, help="write the section here")
    parser.add_argument(
        "--metrics",
        type=Path,
        default=None,
        help="also write metrics.md's section (a row per policy and fraction) here",
    )
    parser.add_argument(
        "--later-wins",
        action="store_true",
        help="a policy in several runs is taken from the last of them (a re-run after a "
        "change), instead of an error",
    )
    args = parser.parse_args(argv)
    try:
        table, policies, config = merge(
            [load_run(folder) for folder in args.runs], later_wins=args.later_wins
        )
    except MergeError as exc:
        print(f"partial_merge: error: {exc}", file=sys.stderr)
        return 2
    text = table_section(table, policies, config)
    if args.markdown is None:
        print(text, end="")
    else:
        args.markdown.write_text(text, encoding="utf-8")
    if args.metrics is not None:
        args.metrics.write_text(markdown(table, config), encoding="utf-8")
    if args.figure is not None:
        unknown_fraction_figure(args.figure, table, policies)
    return 0


if __name__ == "__main__":
    sys.exit(main())
