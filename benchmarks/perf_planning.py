"""Plan time of the planners against the obstacle count, on clutter and on BARN-like grids.

    python benchmarks/perf_planning.py [--counts 10,30,100,300,1000] [--kinds clutter,barn]
                                       [--episodes 3] [--steps 300]

For each map kind and obstacle count ``n`` a seeded map is drawn in code (no download):

* ``clutter``: ``n`` random convex polygons (3-6 vertices, 0.25-0.55 m in radius), one in
  each of ``n`` cells of a 2 m grid chosen at random, on a square field that grows with
  ``n`` (the density stays put); start and goal in opposite corner cells; robot 0.5 m.
* ``barn``: a BARN-like grid (Perille et al. 2020, "Benchmarking Metric Ground Navigation"):
  0.15 m cells, 30 x 30 of them (more for ``n > 225``, at most a quarter filled), filled at
  random and smoothed by a cellular automaton (4 rounds: a filled cell stays with 3 filled
  neighbours, an empty one fills with 5), a corridor four cells wide kept free from the
  bottom row to the top (so there is a way through, as BARN's worlds have), then trimmed or
  topped up at random to exactly ``n`` filled cells, each a 0.15 m box; 1 m free above and
  below, start below, goal above; robot 0.3 m.

Every obstacle is known. Per policy, over ``--episodes`` resets (seeds 0, 1, ...), it
prints the median and the maximum of

* ``hvff``, ``vgraph-vff``, ``dwa-global``, ``oracle``: the plan at ``reset()`` (``hvff``:
  its first plan, ``plan_ms[0]``);
* ``hvff+``: every re-plan on the a-priori map plus the sensed cells (``plan_ms[1:]``) over
  the first ``--steps`` steps of each episode, and the p99 of its ``act()`` (a decision that
  re-plans included);
* ``tangent-bug``: ``act()`` over the first ``--steps`` steps (it has no plan);

(a policy stops early on a map once it has taken ``--budget-s`` seconds there: the episodes
and steps measured are fewer on the largest maps)

and, per policy, the growth exponent: the slope of log(median) against log(n), least
squares over the counts, and each median as a ratio to the oracle's (a grid search on the
same map, measured in the same run). The machine's load (``os.getloadavg``) is printed
before and after; the machines are shared, so compare figures from one run.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.bench.registry import make_policy
from hvff_gym.workspace import Workspace

POLICIES = ("hvff", "hvff+", "vgraph-vff", "dwa-global", "tangent-bug", "oracle")
"""The policies measured, in the order printed."""

BARN_CELL_M = 0.15
"""BARN's grid cell [m]."""
BARN_SIDE_CELLS = 30
"""BARN's grid side [cells]."""


def clutter_workspace(n: int, seed: int = 0) -> Workspace:
    """``n`` convex obstacles scattered over a field that grows with ``n`` (see above)."""
    rng = np.random.default_rng([seed, n])
    spacing = 2.0
    k = math.ceil(math.sqrt(n + 2))
    side = k * spacing
    free = {(0, 0), (k - 1, k - 1)}  # start and goal
    cells = [(i, j) for i in range(k) for j in range(k) if (i, j) not in free]
    chosen = rng.permutation(len(cells))[:n]
    obstacles = []
    for c in chosen:
        i, j = cells[c]
        cx = (i + 0.5 + rng.uniform(-0.1, 0.1)) * spacing
        cy = (j + 0.5 + rng.uniform(-0.1, 0.1)) * spacing
        r = rng.uniform(0.25, 0.55)
        m = int(rng.integers(3, 7))
        a = rng.uniform(0, 2 * math.pi) + np.arange(m) * 2 * math.pi / m + rng.uniform(-0.3, 0.3, m)
        pts = np.round(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]), 3)
        obstacles.append({"vertices": pts.tolist()})
    return _workspace(
        f"Clutter-{n}",
        (side, side),
        0.5,
        (0.5 * spacing, 0.5 * spacing),
        (side - 0.5 * spacing, side - 0.5 * spacing),
        obstacles,
    )


def barn_grid(n: int, seed: int = 0) -> np.ndarray:
    """A BARN-like occupancy grid ``(rows, cols)`` with exactly ``n`` filled cells."""
    rng = np.random.default_rng([seed, n, 7])
    c = max(BARN_SIDE_CELLS, math.ceil(math.sqrt(n / 0.25)))
    g = rng.random((c, c)) < min(0.9, 1.3 * n / (c * c))
    for _ in range(4):  # the cellular automaton's smoothing rounds
        p = np.pad(g, 1)
        around = sum(
            p[1 + dr : 1 + dr + c, 1 + dq : 1 + dq + c].astype(int)
            for dr in (-1, 0, 1)
            for dq in (-1, 0, 1)
            if dr or dq
        )
        g = np.where(g, around >= 3, around >= 5)
    # A corridor four cells wide wanders from the bottom row to the top one and stays free
    # (BARN keeps only worlds with a way through; this makes one).
    corridor = np.zeros((c, c), dtype=bool)
    col = c // 2
    for r in range(c):
        step = int(rng.integers(-1, 2))
        new = min(max(col + step, 2), c - 2)
        corridor[r, min(col, new) - 2 : max(col, new) + 2] = True
        col = new
    g &= ~corridor
    filled = np.argwhere(g)
    if len(filled) > n:
        filled = filled[rng.permutation(len(filled))[:n]]
    elif len(filled) < n:
        empty = np.argwhere(~g & ~corridor)
        filled = np.concatenate([filled, empty[rng.permutation(len(empty))[: n - len(filled)]]])
    out = np.zeros((c, c), dtype=bool)
    out[filled[:, 0], filled[:, 1]] = True
    return out


def barn_workspace(n: int, seed: int = 0) -> Workspace:
    """A BARN-like grid of ``n`` 0.15 m boxes (see above)."""
    grid = barn_grid(n, seed)
    c, margin = BARN_CELL_M, 1.0
    side = grid.shape[1] * c
    obstacles = [
        {
            "vertices": [
                [q * c, margin + r * c],
                [(q + 1) * c, margin + r * c],
                [(q + 1) * c, margin + (r + 1) * c],
                [q * c, margin + (r + 1) * c],
            ]
        }
        for r, q in np.argwhere(grid)
    ]
    height = grid.shape[0] * c + 2 * margin
    return _workspace(
        f"BARN-{n}",
        (side, height),
        0.3,
        (side / 2, margin / 2),
        (side / 2, height - margin / 2),
        obstacles,
    )


def _workspace(
    name: str,
    size_m: tuple[float, float],
    diameter_m: float,
    start: tuple[float, float],
    goal: tuple[float, float],
    obstacles: list[dict[str, list[list[float]]]],
) -> Workspace:
    heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    return Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": name,
            "description": "perf_planning map",
            "size_m": list(size_m),
            "robot_diameter_m": diameter_m,
            "start": {"x": start[0], "y": start[1], "heading_deg": round(heading, 1)},
            "goal": {"x": goal[0], "y": goal[1]},
            "obstacles": obstacles,
        }
    )


KINDS = {"clutter": clutter_workspace, "barn": barn_workspace}


def measure(
    name: str, env: gym.Env, episodes: int, steps: int, budget_s: float
) -> tuple[list[float], float]:
    """The plan (or act) durations [ms] of ``name`` on ``env`` (see the module docstring),
    and the p99 of its ``act()`` [ms] (``nan`` where no step is taken). After ``budget_s``
    seconds no new episode starts and a running one stops stepping (at least one plan is
    measured)."""
    policy: Any = make_policy(name, env)  # hvff's plan_ms is not on the Policy protocol
    plans: list[float] = []
    acts: list[float] = []
    stepping = name in ("hvff+", "tangent-bug")
    began = time.perf_counter()
    for seed in range(episodes):
        if seed and time.perf_counter() - began > budget_s:
            break
        obs, info = env.reset(seed=seed)
        t0 = time.perf_counter()
        try:
            policy.reset(obs, info)
        except ValueError as exc:  # e.g. the oracle finds no way on this map
            print(f"  {name}: {exc}", file=sys.stderr)
            continue
        reset_ms = 1e3 * (time.perf_counter() - t0)
        if not stepping:
            plan_ms = getattr(policy, "plan_ms", None)
            plans.append(plan_ms[0] if plan_ms else reset_ms)
            continue
        for _ in range(steps):
            t0 = time.perf_counter()
            action = policy.act(obs, info)
            acts.append(1e3 * (time.perf_counter() - t0))
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated or time.perf_counter() - began > budget_s:
                break
        if name == "hvff+":
            plans.extend(policy.plan_ms[1:])
    if name == "tangent-bug":
        plans = acts
    p99 = float(np.percentile(acts, 99)) if acts else math.nan
    return plans, p99


def slope(counts: list[int], medians: list[float]) -> float:
    """Least-squares slope of log(median) against log(count) (``nan`` with fewer than two)."""
    ok = [(c, m) for c, m in zip(counts, medians, strict=True) if m > 0 and math.isfinite(m)]
    if len(ok) < 2:
        return math.nan
    x = np.log([c for c, _ in ok])
    y = np.log([m for _, m in ok])
    return float(np.polyfit(x, y, 1)[0])


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="10,30,100,300,1000")
    parser.add_argument("--kinds", default="clutter,barn")
    parser.add_argument("--policies", default=",".join(POLICIES))
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300, help="steps of hvff+/tangent-bug")
    parser.add_argument(
        "--budget-s", type=float, default=300.0, help="time per policy and map, at most"
    )
    args = parser.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    policies = args.policies.split(",")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} cores, "
        f"load {load} (1, 5, 15 min) at the start"
    )
    for kind in args.kinds.split(","):
        print(
            f"\n{kind}: plan time [ms] median / max ({args.episodes} episodes; hvff+: its "
            f"re-plans and act p99 over {args.steps} steps; tangent-bug: act)"
        )
        head = f"{'policy':<12}" + "".join(f"{'n=' + str(n):>18}" for n in counts)
        print(head + f"{'exponent':>10}")
        table: dict[str, list[tuple[float, float, float]]] = {p: [] for p in policies}
        for n in counts:
            ws = KINDS[kind](n)
            env = gym.make("HVFF-Custom-v0", workspace=ws, max_episode_steps=args.steps)
            for name in policies:
                plans, p99 = measure(name, env, args.episodes, args.steps, args.budget_s)
                med = float(np.median(plans)) if plans else math.nan
                top = float(np.max(plans)) if plans else math.nan
                table[name].append((med, top, p99))
                print(
                    f"  {kind} n={n} {name}: {med:.1f} / {top:.1f} ms", file=sys.stderr, flush=True
                )
            env.close()
        for name in policies:
            cells = "".join(f"{m:>9.1f} /{t:>7.1f}" for m, t, _ in table[name])
            exp = slope(counts, [m for m, _, _ in table[name]])
            print(f"{name:<12}{cells}{exp:>10.2f}")
            if name == "hvff+":
                print(f"{'  act p99':<12}" + "".join(f"{p:>18.1f}" for _, _, p in table[name]))
        if "oracle" in table:  # the grid search on the same map, measured in the same run
            print("median as a ratio to the oracle's on the same map")
            peer = [m for m, _, _ in table["oracle"]]
            for name in policies:
                if name != "oracle":
                    ratios = [m / o for (m, _, _), o in zip(table[name], peer, strict=True)]
                    print(f"{name:<12}" + "".join(f"{r:>18.2f}" for r in ratios))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\nload {load} at the end")


if __name__ == "__main__":
    main()
