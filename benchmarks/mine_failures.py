"""Mine failures of a policy on the trap families and keep each as a regression workspace.

    python benchmarks/mine_failures.py [--policy hvff] [--families convex,split-u,...]
        [--seed 0] [--count 50] [--difficulty 1.0] [--trials 3] [--jobs 2]
        [--out tests/regressions]

Runs the policy on ``count`` seeded maps of every family (seeds ``seed .. seed+count-1``,
through the benchmark's own runner, ``hvff_gym.bench.runner``) and writes every map on which
a trial failed to ``<out>/<family>-<seed>.json``, its description saying that it is a mined
failure, of which policy, family, seed and difficulty, and the trials' outcomes.
``tests/regressions/test_regressions.py`` then runs ``hvff`` on every file there. Mine on
the tuning split only (seeds below ``families.HELD_OUT_SEED_MIN``, not the held-out
families) unless you mean to spend the held-out split.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hvff_gym import Workspace
from hvff_gym.bench import runner
from hvff_gym.bench.families import TUNING_FAMILIES, family_workspace
from hvff_gym.bench.registry import WorkspaceSpec


def main() -> None:
    """Mine and write; print one line per failure found."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="hvff")
    parser.add_argument("--families", default=",".join(TUNING_FAMILIES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--count", type=int, default=50)
    parser.add_argument("--difficulty", type=float, default=1.0)
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("tests/regressions"))
    args = parser.parse_args()
    specs = [
        WorkspaceSpec(key=ws.name, workspace=ws, shipped=False)
        for family in args.families.split(",")
        for ws in (
            family_workspace(family, s, args.difficulty)
            for s in range(args.seed, args.seed + args.count)
        )
    ]
    tasks = runner.make_tasks(specs, [args.policy], args.trials, 0)
    runs = runner.run_tasks(tasks, args.jobs)
    outcomes: dict[str, list[str]] = {}
    for run in runs:
        outcomes.setdefault(run.episode.workspace, []).append(run.episode.outcome)
    args.out.mkdir(parents=True, exist_ok=True)
    for spec in specs:
        got = outcomes[spec.key]
        if all(o == "success" for o in got):
            continue
        ws = spec.workspace
        family, _, seed = ws.name.rpartition("-")
        note = (
            f"Mined failure of {args.policy} (benchmarks/mine_failures.py): family "
            f"{family}, seed {seed}, difficulty {args.difficulty:g}; trials "
            f"reset(seed=0..{args.trials - 1}) gave {', '.join(got)}. "
        )
        data = {**ws.to_dict(), "description": note + ws.description}
        Workspace.from_dict(data)  # still valid
        path = args.out / f"{ws.name}.json"
        path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        print(f"{path}: {', '.join(got)}")
    failed = sum(any(o != "success" for o in outcomes[s.key]) for s in specs)
    print(
        f"{failed} of {len(specs)} maps with a failed trial ({args.policy}, "
        f"{args.trials} trials each)"
    )


if __name__ == "__main__":
    main()
