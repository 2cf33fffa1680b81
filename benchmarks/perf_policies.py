"""Decision time of the scripted policies, and env + policy throughput.

    python benchmarks/perf_policies.py [--workspace SPSet08] [--episodes 5]

Prints the median and 99th percentile of ``act()`` for VFF, HVFF, HVFF+ and the oracle, and,
when stable-baselines3 and the shipped models are present, the PPO specialist and generalist
(``hvff-bench``'s ``ppo`` and ``ppo-general``), over whole episodes (seeds
0..episodes-1), and the steps/s of the env and each policy together, beside the env alone
with random actions measured in the same run (quote the ratio: machines are shared and
noisy).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from perf_env import steps_per_s  # beside this script

import hvff_gym
from hvff_gym.bench.registry import SHIPPED_PPO, make_policy, shipped_ppo_available


def time_policy(name: str, ident: str, episodes: int) -> tuple[np.ndarray, float, int]:
    """``act()`` durations [s], env+policy steps/s, and successes over ``episodes``."""
    env = gym.make(ident)
    policy = make_policy(name, env)
    durations: list[float] = []
    steps, successes, wall = 0, 0, 0.0
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        policy.reset(obs, info)
        terminated = truncated = False
        start = time.perf_counter()
        while not (terminated or truncated):
            t0 = time.perf_counter()
            action = policy.act(obs, info)
            durations.append(time.perf_counter() - t0)
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
        wall += time.perf_counter() - start
        successes += bool(info["is_success"])
    return np.asarray(durations), steps / wall, successes


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="SPSet08")
    parser.add_argument("--episodes", type=int, default=5)
    args = parser.parse_args()
    ident = hvff_gym.envs.env_id(args.workspace)
    baseline = steps_per_s(gym.make(ident), 20_000)
    print(f"{ident}, {args.episodes} episodes per policy")
    print(f"{'policy':11s} {'act median':>11s} {'act p99':>9s} {'env+policy':>12s} "
          f"{'ratio to env':>12s} {'success':>8s}")
    names = ["vff", "hvff", "hvff+", "oracle"]
    if shipped_ppo_available():
        names += list(SHIPPED_PPO)
    for name in names:
        durations, rate, ok = time_policy(name, ident, args.episodes)
        median_ms = 1e3 * np.median(durations)
        p99_ms = 1e3 * np.percentile(durations, 99)
        print(f"{name:11s} {median_ms:8.3f} ms {p99_ms:6.3f} ms {rate:8,.0f} st/s "
              f"{rate / baseline:12.2f} {ok:>5d}/{args.episodes}")
    print(f"{'env only':11s} {'':>11s} {'':>9s} {baseline:8,.0f} st/s  (random actions)")


if __name__ == "__main__":
    main()
