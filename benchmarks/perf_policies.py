"""Decision time of the scripted policies, and env + policy throughput.

    python benchmarks/perf_policies.py [--workspace SPSet08] [--episodes 5]

Prints the median and 99th percentile of ``act()`` for VFF, HVFF, HVFF-literal, HVFF+ and
the oracle, the median and maximum plan time (``reset()``, and for ``hvff`` also every
re-plan along the way, ``policy.plan_ms``), and,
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


def time_policy(name: str, ident: str, episodes: int) -> tuple[np.ndarray, np.ndarray, float, int]:
    """``act()`` durations [s], plan durations [s], env+policy steps/s, and successes over
    ``episodes``."""
    env = gym.make(ident)
    policy = make_policy(name, env)
    durations: list[float] = []
    plans: list[float] = []
    steps, successes, wall = 0, 0, 0.0
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        t0 = time.perf_counter()
        policy.reset(obs, info)
        reset_s = time.perf_counter() - t0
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
        plan_ms = getattr(policy, "plan_ms", None)
        if plan_ms:  # the plan at reset and every re-plan along the way
            plans.extend(1e-3 * np.asarray(plan_ms))
        else:
            plans.append(reset_s)
    return np.asarray(durations), np.asarray(plans), steps / wall, successes


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="SPSet08")
    parser.add_argument("--episodes", type=int, default=5)
    args = parser.parse_args()
    ident = hvff_gym.envs.env_id(args.workspace)
    baseline = steps_per_s(gym.make(ident), 20_000)
    print(f"{ident}, {args.episodes} episodes per policy")
    print(
        f"{'policy':12s} {'act median':>11s} {'act p99':>9s} {'plan median':>12s} "
        f"{'plan max':>10s} {'env+policy':>12s} {'ratio to env':>12s} {'success':>8s}"
    )
    names = ["vff", "hvff", "hvff-literal", "hvff+", "oracle"]
    if shipped_ppo_available():
        names += list(SHIPPED_PPO)
    for name in names:
        durations, plans, rate, ok = time_policy(name, ident, args.episodes)
        median_ms = 1e3 * np.median(durations)
        p99_ms = 1e3 * np.percentile(durations, 99)
        plan_ms, plan_max_ms = 1e3 * np.median(plans), 1e3 * np.max(plans)
        print(
            f"{name:12s} {median_ms:8.3f} ms {p99_ms:6.3f} ms {plan_ms:9.2f} ms "
            f"{plan_max_ms:7.1f} ms {rate:8,.0f} st/s {rate / baseline:12.2f} "
            f"{ok:>5d}/{args.episodes}"
        )
    print(
        f"{'env only':12s} {'':>11s} {'':>9s} {'':>12s} {'':>10s} {baseline:8,.0f} st/s  "
        f"(random actions)"
    )


if __name__ == "__main__":
    main()
