"""Print the BARN table (outcomes and BARN's metric per policy) of one or more runs'
``episodes.csv``, and optionally draw their success figure.

    python scripts/barn_table.py RUN/episodes.csv [RUN2/episodes.csv ...] \
        [--policies hvff,hvff+,...] [--figure barn_success.png] [--later-wins]

The same section ``hvff-bench --suite barn`` appends to ``table.md``
(:func:`hvff_gym.bench.suites.barn_summary`); this reads it back from the episodes of a run,
finished or not (``--out/incomplete/episodes.csv`` holds every episode finished so far). A
BARN sweep split into several runs (policies divided between them) is put back together by
giving every run's file: a policy may appear in one file only, and the files must cover the
same worlds (``--later-wins`` takes a policy found in several files from the last of them,
a policy re-run after a change). ``--figure`` draws
:func:`hvff_gym.bench.figures.barn_figure_of_episodes` (the run's
``figures/barn_success.png``) over all of them.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from hvff_gym.bench.figures import barn_figure_of_episodes
from hvff_gym.bench.suites import barn_markdown, barn_summary


def _worlds(rows: list[dict[str, str]]) -> list[int]:
    return sorted(
        {int(r["workspace"].split("-")[1]) for r in rows if r["workspace"].startswith("BARN-")}
    )


def main(argv: list[str] | None = None) -> int:
    """Print the table (and write the figure); 2 on runs that cannot be put together."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("episodes", type=Path, nargs="+")
    parser.add_argument(
        "--policies", default=None, help="comma-separated (default: all, in file order)"
    )
    parser.add_argument("--figure", type=Path, default=None, help="write the success figure")
    parser.add_argument(
        "--later-wins",
        action="store_true",
        help="a policy in several files is taken from the last of them (a re-run after a "
        "change), instead of an error",
    )
    args = parser.parse_args(argv)
    by_policy: dict[str, list[dict[str, str]]] = {}
    owner: dict[str, Path] = {}
    worlds: list[int] | None = None
    for path in args.episodes:
        with path.open(newline="", encoding="utf-8") as f:
            mine = list(csv.DictReader(f))
        for policy in dict.fromkeys(r["policy"] for r in mine):
            if policy in owner and args.later_wins:
                print(
                    f"barn_table: policy '{policy}' taken from {path} (also in {owner[policy]})",
                    file=sys.stderr,
                )
            elif policy in owner:
                print(
                    f"barn_table: policy '{policy}' is in both {owner[policy]} and {path}; "
                    "give each policy's run once (or --later-wins)",
                    file=sys.stderr,
                )
                return 2
            owner[policy] = path
            by_policy[policy] = [r for r in mine if r["policy"] == policy]
        these = _worlds(mine)
        if worlds is not None and these != worlds:
            print(
                f"barn_table: {path} covers other BARN worlds ({len(these)}) than "
                f"{args.episodes[0]} ({len(worlds)}); give runs on the same worlds",
                file=sys.stderr,
            )
            return 2
        worlds = these
    rows = [r for policy_rows in by_policy.values() for r in policy_rows]
    policies = args.policies.split(",") if args.policies else list(owner)
    print(f"{len(worlds or [])} BARN worlds: {', '.join(map(str, worlds or []))}")
    print(barn_markdown(barn_summary(rows, policies)))
    if args.figure is not None:
        barn_figure_of_episodes(args.figure, rows, policies)
    return 0


if __name__ == "__main__":
    sys.exit(main())
