"""Decision time of the scripted and learned policies, and env + policy throughput.

    python benchmarks/perf_policies.py [--workspace SPSet08] [--episodes 5] [--learned-only]

Prints the median and 99th percentile of ``act()`` for every scripted policy
(:data:`hvff_gym.policies.SCRIPTED_POLICIES`: VFF, HVFF and its readings, the oracle, the
GAs, VFH+, DWA, Bug2, TangentBug), the median and maximum plan time (``reset()``, and for
``hvff`` and ``hvff+`` also every re-plan along the way, ``policy.plan_ms``), and, when
stable-baselines3 and the shipped models are present, the learned policies
(``hvff-bench``'s ``ppo``, ``ppo-general`` and ``il-general``), over whole episodes (seeds
0..episodes-1), and the steps/s of the env and each policy together, beside the env alone
with random actions measured in the same run (quote the ratio: machines are shared and noisy).
Each policy first drives a few untimed steps (:func:`warm_up`), so a first run after an
install does not time numba's compilation.

For each learned policy a second table splits a decision, step by step on the same
observations, into SB3's ``model.predict(x, deterministic=True)`` (the path before
:class:`hvff_gym.policies.learned.DeterministicActor`), the actor that replaced it, and the
bare forward pass they wrap (``action_net(mlp_extractor.forward_actor(extract_features(x)))``
under ``torch.no_grad`` on a preallocated tensor), each as a ratio to that forward pass;
and the whole decision before (SB3's ``VecNormalize.normalize_obs`` or the student's
observation, then ``predict``) and after (``act()``). It counts the steps where the actor's
action is not ``predict``'s bitwise (expected: 0).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from perf_env import steps_per_s  # beside this script

import hvff_gym
from hvff_gym.bench.registry import (
    SHIPPED_LEARNED,
    SHIPPED_PPO,
    make_policy,
    shipped_il_available,
    shipped_ppo_available,
)
from hvff_gym.policies import SCRIPTED_POLICIES

WARM_UP_STEPS = 20
"""Untimed steps each policy drives first (:func:`warm_up`)."""


def warm_up(name: str, ident: str, steps: int = WARM_UP_STEPS) -> None:
    """Drive ``steps`` untimed steps of an episode the timing does not use (seed 10**6), so
    that numba's first-use compilation of the kernels the policy calls (seconds, once per
    install and cache) is not counted in its figures."""
    env = gym.make(ident)
    policy = make_policy(name, env)
    obs, info = env.reset(seed=10**6)
    policy.reset(obs, info)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        if terminated or truncated:
            break
    env.close()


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


def learned_policies() -> list[str]:
    """The shipped learned policies that can run here."""
    names = list(SHIPPED_PPO) if shipped_ppo_available() else []
    return names + [p for p in SHIPPED_LEARNED if p not in SHIPPED_PPO and shipped_il_available()]


def _forward_pass(policy: Any) -> Callable[[np.ndarray], Any]:
    """The bare forward pass of ``policy``'s actor: SB3's own modules, no grad, on a
    preallocated input tensor."""
    import torch

    net = policy.model.policy
    x_t = torch.zeros((1, policy.actor.obs_dim), dtype=torch.float32)

    def forward(x: np.ndarray) -> Any:
        with torch.no_grad():
            x_t.copy_(torch.from_numpy(np.asarray(x, dtype=np.float32)).reshape(1, -1))
            features = net.extract_features(x_t, net.pi_features_extractor)
            return net.action_net(net.mlp_extractor.forward_actor(features))

    return forward


def time_learned(name: str, ident: str, episodes: int) -> tuple[dict[str, np.ndarray], int]:
    """Per-step durations [s] of a learned policy's parts (see the module docstring), and
    the number of steps where its actor and ``model.predict`` disagree."""
    env = gym.make(ident)
    policy: Any = make_policy(name, env)
    model, actor, forward = policy.model, policy.actor, _forward_pass(policy)
    vecnormalize = getattr(policy, "normalizer", None)
    parts: dict[str, list[float]] = {
        k: [] for k in ("forward", "predict", "actor", "input", "input_before")
    }
    mismatches, step = 0, 0

    def predict(x: np.ndarray) -> np.ndarray:
        return model.predict(x, deterministic=True)[0]

    calls: dict[str, Callable[[np.ndarray], Any]] = {
        "forward": forward,
        "predict": predict,
        "actor": actor,
    }
    keys = list(calls)
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        policy.reset(obs, info)
        done = False
        while not done:
            t0 = time.perf_counter()
            x = policy.model_input(obs, info)
            parts["input"].append(time.perf_counter() - t0)
            if vecnormalize is not None:
                t0 = time.perf_counter()
                vecnormalize.normalize_obs(obs)
                parts["input_before"].append(time.perf_counter() - t0)
            else:  # the student's observation: the same code before and after
                parts["input_before"].append(parts["input"][-1])
            results = {}
            for k in keys[step % 3 :] + keys[: step % 3]:  # rotated: no order favoured
                t0 = time.perf_counter()
                results[k] = calls[k](x)
                parts[k].append(time.perf_counter() - t0)
            mismatches += not np.array_equal(results["actor"], results["predict"])
            obs, _, terminated, truncated, info = env.step(results["actor"])
            done = terminated or truncated
            step += 1
    return {k: np.asarray(v) for k, v in parts.items()}, mismatches


def print_learned(names: list[str], ident: str, episodes: int) -> None:
    """The decision-time breakdown of the learned policies (see the module docstring)."""
    print(
        f"\nLearned policies, per step on {ident} (median / p99 [ms], and each as a ratio to "
        f"the forward pass's median / p99 measured beside it)"
    )
    print(
        f"{'policy':12s} {'forward':>15s} {'predict':>26s} {'actor':>26s} "
        f"{'act before':>15s} {'act after':>15s} {'mismatches':>10s}"
    )
    for name in names:
        parts, mismatches = time_learned(name, ident, episodes)
        fwd = parts["forward"]
        before = parts["input_before"] + parts["predict"]
        after = parts["input"] + parts["actor"]
        print(
            f"{name:12s} {_cell(fwd):>15s} {_cell(parts['predict'], fwd):>26s} "
            f"{_cell(parts['actor'], fwd):>26s} {_cell(before):>15s} "
            f"{_cell(after):>15s} {mismatches:>4d}/{len(after)}"
        )


def _cell(durations: np.ndarray, reference: np.ndarray | None = None) -> str:
    """``median / p99`` [ms], with both as ratios to ``reference``'s if given."""
    med, p99 = 1e3 * np.median(durations), 1e3 * np.percentile(durations, 99)
    text = f"{med:.3f} / {p99:.3f}"
    if reference is None:
        return text
    ref_med, ref_p99 = 1e3 * np.median(reference), 1e3 * np.percentile(reference, 99)
    return f"{text} ({med / ref_med:.1f}x / {p99 / ref_p99:.1f}x)"


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="SPSet08")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument(
        "--learned-only", action="store_true", help="only the learned policies' tables"
    )
    args = parser.parse_args()
    ident = hvff_gym.envs.env_id(args.workspace)
    steps_per_s(gym.make(ident), 200)  # untimed: numba compiles the env's kernels once
    baseline = steps_per_s(gym.make(ident), 20_000)
    print(f"{ident}, {args.episodes} episodes per policy")
    print(
        f"{'policy':12s} {'act median':>11s} {'act p99':>9s} {'plan median':>12s} "
        f"{'plan max':>10s} {'env+policy':>12s} {'ratio to env':>12s} {'success':>8s}"
    )
    learned = learned_policies()
    names = [] if args.learned_only else list(SCRIPTED_POLICIES)
    for name in names + learned:
        warm_up(name, ident)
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
    if learned:
        print_learned(learned, ident, args.episodes)


if __name__ == "__main__":
    main()
