"""Build and reset time of an env on SPSet08 and on workspaces at the format's limits.

    python benchmarks/perf_build.py [--resets 7] [--steps 200]

For each workspace: parsing its JSON, ``gym.make`` (the static geometry built), the first
``reset``, the median of the later ones, a step, and a second ``gym.make`` of an equal
workspace (the static geometry shared, only the space built). Wall-clock and CPU seconds of
this process: the machines are shared and noisy, and the CPU time is what an idle core gives.

The workspaces at the limits (``hvff_gym.workspace.MAX_TOTAL_VERTICES`` vertices, and
``MAX_TOTAL_EDGE_LENGTH_M`` of edges) are the three worst cases for the three costs: one
round obstacle of every vertex (pymunk's index of the edges, rebuilt at every reset),
triangles of every vertex (many obstacles), and a comb of every vertex across a 1,000 m
field whose edges add up to just under the length limit (the range sensor's bucket grid).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym
from hvff_gym.workspace import (
    FORMAT_TAG,
    MAX_TOTAL_EDGE_LENGTH_M,
    MAX_TOTAL_VERTICES,
    Workspace,
)


def _room(name: str, size_m: float, obstacles: list[list[list[float]]]) -> dict[str, Any]:
    return {
        "format": FORMAT_TAG,
        "name": name,
        "size_m": [size_m, size_m],
        "start": {"x": 1.0, "y": 1.0, "heading_deg": 45.0},
        "goal": {"x": size_m - 1.5, "y": size_m - 1.5},
        "obstacles": [{"vertices": v} for v in obstacles],
    }


def at_the_limits() -> list[dict[str, Any]]:
    """The three workspaces at the limits (see the module docstring), as dicts."""
    n = MAX_TOTAL_VERTICES
    ring = [
        [8.0 + 3.0 * math.cos(2 * math.pi * k / n), 8.0 + 3.0 * math.sin(2 * math.pi * k / n)]
        for k in range(n)
    ]
    side = math.ceil(math.sqrt(n // 3))
    step = 12.0 / side
    corners = [(2.0 + (k // side) * step, 2.0 + (k % side) * step) for k in range(n // 3)]
    triangles = [[[x, y], [x + 0.5 * step, y], [x, y + 0.5 * step]] for x, y in corners]
    # A comb: teeth of width w and height h, 4 vertices each, edges ~2 h a tooth.
    teeth, w = (n - 2) // 4, 0.1
    h = (0.999 * MAX_TOTAL_EDGE_LENGTH_M - 2 * teeth * w) / (2 * teeth)
    comb: list[list[float]] = []
    for t in range(teeth):
        x = 100.0 + 2 * w * t
        comb += [[x, 100.0 + h], [x + w, 100.0 + h], [x + w, 101.0], [x + 2 * w, 101.0]]
    comb += [[100.0 + 2 * w * teeth, 100.0], [100.0, 100.0]]
    return [
        _room("limit-one-polygon", 16.0, [ring]),
        _room("limit-triangles", 16.0, triangles),
        _room("limit-long-edges", 1000.0, [comb]),
    ]


def timed(fn: Callable[[], Any]) -> tuple[Any, tuple[float, float]]:
    """``fn()`` and its ``(wall-clock, CPU)`` time [s]."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, (time.perf_counter() - wall, time.process_time() - cpu)


def measure(text: str, resets: int, steps: int) -> dict[str, tuple[float, float]]:
    """The figures of one workspace given as JSON text: name -> (wall, CPU) [s]."""
    out: dict[str, tuple[float, float]] = {}
    ws, out["parse"] = timed(lambda: Workspace.from_json(text))
    env, out["make"] = timed(lambda: gym.make("HVFF-Custom-v0", workspace=ws))
    _, out["first reset"] = timed(lambda: env.reset(seed=0))
    later = [timed(partial(env.reset, seed=s))[1] for s in range(1, resets + 1)]
    out["reset (median)"] = (
        statistics.median(t[0] for t in later),
        statistics.median(t[1] for t in later),
    )
    action = np.array([1.0, 0.9], dtype=np.float32)

    def run() -> None:
        for _ in range(steps):
            *_, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

    _, (wall, cpu) = timed(run)
    out["step"] = (wall / steps, cpu / steps)
    again = Workspace.from_json(text)
    _, out["make again"] = timed(lambda: gym.make("HVFF-Custom-v0", workspace=again))
    env.close()
    return out


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resets", type=int, default=7)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    gym.make("HVFF-SPSet01-v0").reset(seed=0)  # imports and compiled kernels loaded
    texts = [hvff_gym.load_workspace("SPSet08").to_json()]
    texts += [Workspace.from_dict(d).to_json() for d in at_the_limits()]
    print(f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; seconds: wall / cpu")
    for text in texts:
        ws = Workspace.from_json(text)
        vertices = sum(len(o.vertices) for o in ws.obstacles)
        edges_m = sum(math.dist(a, b) for o in ws.obstacles for a, b in o.edges())
        figures = measure(text, args.resets, args.steps)
        print(
            f"{ws.name} ({len(ws.obstacles):,} obstacles, {vertices:,} vertices, "
            f"{edges_m:,.0f} m of edges, {len(text) / 1e6:.2f} MB of JSON):"
        )
        for name, (wall, cpu) in figures.items():
            scale, unit = (1e3, "ms") if name in ("step", "reset (median)") else (1.0, "s")
            print(f"  {name:15s} {scale * wall:9.3f} / {scale * cpu:9.3f} {unit}")


if __name__ == "__main__":
    main()
