"""Throughput of the env, measured beside LunarLander-v3 in the same run.

    python benchmarks/perf_env.py [--steps 20000] [--workspace SPSet08] [--rounds 3]
    python benchmarks/perf_env.py --calls [--steps 5000]
    python benchmarks/perf_env.py --moving [--steps 20000] [--rounds 3]
    python benchmarks/perf_env.py --moving --calls [--steps 5000]

Prints steps/s of ``gym.make(...)`` envs (with the wrappers gym.make adds, no rendering,
random actions, resets included), reset time, and ``rgb_array`` frame time. The machines are
shared and noisy, so the figure to quote is the ratio to LunarLander-v3 measured alongside,
with the load average (printed). Then ``HVFF-Random-v0`` beside the fixed-workspace env,
steps only (the time of the resets taken out: a procedural reset generates a workspace),
and the two envs' reset times apart. Rounds alternate the envs; each one's best is kept.

``--calls`` counts instead the Python function calls (cProfile's, builtins included) per
``step`` of the fixed env and of ``HVFF-Random-v0``, through ``gym.make``'s wrappers, random
actions, the resets left out: the env's Python overhead, independent of the machine's load.

``--moving`` measures instead a workspace with five moving obstacles (:func:`moving_workspace`:
``UTrap-MovingBar``'s bar plus two more bars on waypoint paths, a reflecting box and a random
walk) beside the same workspace with the moving obstacles taken out, steps only, alternating
rounds: issue #23's ratio (>= 0.7); with ``--calls``, the two envs' Python calls per step.
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import dataclasses
import math
import os
import platform
import pstats
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym
from hvff_gym.workspace import Workspace, load_workspace


def steps_per_s(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Steps per second over ``steps`` random-action steps, resetting at episode end."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def step_only_rate(env: gym.Env, steps: int, seed: int = 0) -> tuple[float, list[float]]:
    """Steps per second with the resets' time taken out, and each reset's time [ms]."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    clock = time.perf_counter
    resets: list[float] = []
    start = clock()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            t = clock()
            env.reset()
            resets.append(clock() - t)
    elapsed = clock() - start - sum(resets)
    return steps / elapsed, [1e3 * r for r in resets]


def calls_per_step(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Python function calls per ``env.step`` (cProfile), resets not counted."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    for action in actions[:100]:  # caches and compiled code warm
        env.step(action)
    env.reset(seed=seed + 1)
    profile = cProfile.Profile()
    profile.enable()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            profile.disable()
            env.reset()
            profile.enable()
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    return sum(row[1] for row in stats.values()) / steps


def moving_workspace() -> Workspace:
    """``UTrap-MovingBar`` with five moving obstacles: its bar, two more bars (waypoints,
    ping-pong, 0.4 and 0.35 m/s, below and above the U), a box at a constant velocity that
    reflects, and a box on a random walk (0.3 m/s, a new heading every 2 s)."""
    d = load_workspace("UTrap-MovingBar").to_dict()
    bar = d["obstacles"][1]

    def shifted_bar(y: float, x0: float, x1: float, speed_mps: float) -> dict[str, Any]:
        b = copy.deepcopy(bar)
        b["vertices"] = [[x0 - 0.5, y - 0.15], [x0 + 0.5, y - 0.15], [x0 + 0.5, y + 0.15],
                         [x0 - 0.5, y + 0.15]]  # fmt: skip
        b["motion"]["waypoints"] = [[x0, y], [x1, y]]
        b["motion"]["speed_mps"] = speed_mps
        return b

    d["name"] = "UTrap-Moving5"
    d["obstacles"] += [
        shifted_bar(3.2, 2.0, 14.0, 0.4),
        shifted_bar(11.0, 14.0, 2.0, 0.35),
        {"vertices": [[12.0, 3.8], [12.6, 3.8], [12.6, 4.4], [12.0, 4.4]], "known": False,
         "motion": {"type": "velocity", "velocity_mps": [0.3, 0.2]}},
        {"vertices": [[3.0, 12.5], [3.6, 12.5], [3.6, 13.1], [3.0, 13.1]], "known": False,
         "motion": {"type": "random-walk", "speed_mps": 0.3, "turn_every_s": 2.0}},
    ]  # fmt: skip
    return Workspace.from_dict(d)


def compare_moving(steps: int, rounds: int) -> None:
    """Print :func:`moving_workspace`'s env beside its static version, steps only."""
    moving = moving_workspace()
    static = dataclasses.replace(moving, name="UTrap-Moving5-static", moving_obstacles=())
    envs = {
        f"{ws.name} ({len(ws.moving_obstacles)} moving)": gym.make("HVFF-Custom-v0", workspace=ws)
        for ws in (static, moving)
    }
    for env in envs.values():  # untimed: numba compiles the kernels once
        step_only_rate(env, 200)
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(rounds):
        for name, env in envs.items():
            rates[name].append(step_only_rate(env, steps)[0])
    for name in envs:
        print(rounds_line(name, rates[name]))
    static_name, moving_name = list(envs)
    print(f"ratio moving / static: {max(rates[moving_name]) / max(rates[static_name]):.2f}")


def machine_line() -> str:
    """``machine: <arch>, <n> cores, Python <version>``."""
    return (
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )


def load_line(before: tuple[float, float, float]) -> str:
    """The load average at the start (``before``) and now, as the output prints it."""
    return (
        "load average (1, 5, 15 min): before "
        + ", ".join(f"{x:.2f}" for x in before)
        + "; after "
        + ", ".join(f"{x:.2f}" for x in os.getloadavg())
    )


def rounds_line(name: str, rates: list[float], unit: str = "steps/s") -> str:
    """``name  best unit  (rounds: ...)``."""
    return (
        f"{name:22s} {max(rates):10,.0f} {unit}  (rounds: "
        + ", ".join(f"{r:,.0f}" for r in rates)
        + ")"
    )


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``fn()`` [ms]."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--workspace", default="SPSet08")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds; best kept")
    parser.add_argument(
        "--no-random", action="store_true", help="skip HVFF-Random-v0 beside the fixed env"
    )
    parser.add_argument(
        "--calls", action="store_true", help="count Python calls per step instead (cProfile)"
    )
    parser.add_argument(
        "--moving",
        action="store_true",
        help="a workspace with five moving obstacles beside its static version instead",
    )
    args = parser.parse_args()
    load_before = os.getloadavg()
    if args.moving and args.calls:
        moving = moving_workspace()
        static = dataclasses.replace(moving, name="UTrap-Moving5-static", moving_obstacles=())
        for ws in (static, moving):
            env = gym.make("HVFF-Custom-v0", workspace=ws)
            count = calls_per_step(env, min(args.steps, 5_000))
            print(f"{ws.name:22s} {count:6.1f} Python calls per step")
        return
    if args.moving:
        print(machine_line())
        compare_moving(args.steps, args.rounds)
        print(load_line(load_before))
        return
    if args.calls:
        for ident in (hvff_gym.envs.env_id(args.workspace), hvff_gym.envs.RANDOM_ENV_ID):
            count = calls_per_step(gym.make(ident), min(args.steps, 5_000))
            print(f"{ident:22s} {count:6.1f} Python calls per step")
        return

    ours_id = hvff_gym.envs.env_id(args.workspace)
    ours = gym.make(ours_id)
    try:
        peer: gym.Env | None = gym.make("LunarLander-v3")
    except gym.error.DependencyNotInstalled:
        peer = None
        print("LunarLander-v3 needs box2d: pip install 'hvff-gym[bench]'")

    # Alternate the two so that both see the same machine load; keep each one's best round.
    ours_rates, peer_rates = [], []
    for _ in range(args.rounds):
        ours_rates.append(steps_per_s(ours, args.steps))
        if peer is not None:
            peer_rates.append(steps_per_s(peer, args.steps))

    reset_ms = median_ms(lambda: ours.reset(), 200)
    render_env = gym.make(ours_id, render_mode="rgb_array")
    render_env.reset(seed=0)
    for _ in range(300):  # a realistic trail behind the robot
        render_env.step(np.array([0.6, 0.5], dtype=np.float32))
    render_env.render()  # first frame builds the cached background
    frame_ms = median_ms(render_env.render, 100)
    frame = render_env.render()
    shape = getattr(frame, "shape", None)

    fixed_only: list[float] = []
    random_only: list[float] = []
    random_reset_ms = math.nan
    if not args.no_random:
        procedural = gym.make(hvff_gym.envs.RANDOM_ENV_ID)
        for _ in range(args.rounds):
            fixed_only.append(step_only_rate(ours, args.steps)[0])
            random_only.append(step_only_rate(procedural, args.steps)[0])
        random_reset_ms = median_ms(lambda: procedural.reset(), 50)

    print(machine_line())
    print(load_line(load_before))
    best = max(ours_rates)
    print(rounds_line(ours_id, ours_rates))
    if peer_rates:
        peer_best = max(peer_rates)
        print(rounds_line("LunarLander-v3", peer_rates))
        print(f"ratio {ours_id} / LunarLander-v3: {best / peer_best:.2f}")
    print(f"reset: {reset_ms:.3f} ms (median of 200)")
    print(f"rgb_array frame {shape}: {frame_ms:.2f} ms (median of 100)")
    if random_only:
        print("steps only (resets' time taken out):")
        print(rounds_line(ours_id, fixed_only))
        print(rounds_line(hvff_gym.envs.RANDOM_ENV_ID, random_only))
        print(
            f"ratio {hvff_gym.envs.RANDOM_ENV_ID} / {ours_id}: "
            f"{max(random_only) / max(fixed_only):.2f}"
        )
        print(
            f"{hvff_gym.envs.RANDOM_ENV_ID} reset: {random_reset_ms:.1f} ms (median of 50; it "
            f"generates a workspace)"
        )


if __name__ == "__main__":
    main()
