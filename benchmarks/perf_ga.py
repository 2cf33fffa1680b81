"""Median GA planning time and plan feasibility per Table 2 workspace over 15 seeds.

Run: ``python benchmarks/perf_ga.py``. Planning only (no physics); the success in the
simulator is ``hvff-bench --policies ga-geisler,ga-sedighi``.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs import env_id, unwrap
from hvff_gym.policies.ga import monotone_path_exists, plan_geisler, plan_sedighi, planning_grid

WORKSPACES = ("SPSet01", "SPSet02", "SPSet04", "SPSet05", "SPSet06", "SPSet07", "SPSet08")


def main(seeds: int = 15) -> None:
    """Print one row per workspace: feasible plans / seeds and median planning time."""
    print(
        "| workspace | y-monotone path | geisler feasible | geisler median [s] "
        "| sedighi feasible | sedighi median [s] |"
    )
    print("|---|---|---:|---:|---:|---:|")
    for name in WORKSPACES:
        env = gym.make(env_id(name))
        ws = unwrap(env).workspace
        grid = planning_grid(unwrap(env).known_map)
        s, g = grid.cell_of((ws.start.x, ws.start.y)), grid.cell_of((ws.goal.x, ws.goal.y))
        row = [name, str(monotone_path_exists(grid, s, g))]
        for plan in (plan_geisler, plan_sedighi):
            times, found = [], 0
            for k in range(seeds):
                t0 = time.perf_counter()
                found += plan(grid, s, g, np.random.default_rng(k)).feasible
                times.append(time.perf_counter() - t0)
            row += [f"{found}/{seeds}", f"{np.median(times):.3f}"]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
