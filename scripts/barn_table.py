"""Print the BARN table (outcomes and BARN's metric per policy) of an ``episodes.csv``.

    python scripts/barn_table.py results/episodes.csv [--policies hvff,hvff+,...]

The same section ``hvff-bench --suite barn`` appends to ``table.md``
(:func:`hvff_gym.bench.suites.barn_summary`); this reads it back from the episodes of a run,
finished or not (``--out/incomplete/episodes.csv`` holds every episode finished so far).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from hvff_gym.bench.suites import barn_markdown, barn_summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("episodes", type=Path)
    parser.add_argument(
        "--policies", default=None, help="comma-separated (default: all, in file order)"
    )
    args = parser.parse_args()
    with args.episodes.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    policies = (
        args.policies.split(",")
        if args.policies
        else list(dict.fromkeys(r["policy"] for r in rows))
    )
    worlds = sorted(
        {int(r["workspace"].split("-")[1]) for r in rows if r["workspace"].startswith("BARN-")}
    )
    print(f"{len(worlds)} BARN worlds: {', '.join(map(str, worlds))}")
    print(barn_markdown(barn_summary(rows, policies)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
