"""Throughput of the env, measured beside LunarLander-v3 in the same run.

    python benchmarks/perf_env.py [--steps 20000] [--workspace SPSet08] [--rounds 3]
    python benchmarks/perf_env.py --calls [--steps 5000]

Prints steps/s of ``gym.make(...)`` envs (with the wrappers gym.make adds, no rendering,
random actions, resets included), reset time, and ``rgb_array`` frame time. The machines are
shared and noisy, so the figure to quote is the ratio to LunarLander-v3 measured alongside,
with the load average (printed). Then ``HVFF-Random-v0`` beside the fixed-workspace env,
steps only (the time of the resets taken out: a procedural reset generates a workspace),
and the two envs' reset times apart. Rounds alternate the envs; each one's best is kept.

``--calls`` counts instead the Python function calls (cProfile's, builtins included) per
``step`` of the fixed env and of ``HVFF-Random-v0``, through ``gym.make``'s wrappers, random
actions, the resets left out: the env's Python overhead, independent of the machine's load.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import os
import platform
import pstats
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import hvff_gym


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
    args = parser.parse_args()
    load_before = os.getloadavg()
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

    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    print("load average (1, 5, 15 min): before " + ", ".join(f"{x:.2f}" for x in load_before)
          + "; after " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))  # fmt: skip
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
