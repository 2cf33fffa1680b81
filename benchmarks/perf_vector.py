"""Throughput of the batched vector env beside make_vec "sync" and CartPole's batched env.

    python benchmarks/perf_vector.py [--env HVFF-SPSet08-v0] [--n 1 8 64 256] [--steps 20000] \\
        [--threads 1 2]
    python benchmarks/perf_vector.py --spaces [--n 64]
    python benchmarks/perf_vector.py --train [--n 8] [--steps 8192]
    python benchmarks/perf_vector.py --moving [--n 64] [--threads 1 2]

Prints env-steps/s (all sub-envs together, random actions, autoresets included) of
``gym.make_vec(id, N, vectorization_mode="vector_entry_point", threads=t)`` for each ``t`` of
``--threads`` (default 1 and 2: one core, both cores of a 2-core machine), of
``gym.make_vec(id, N, vectorization_mode="sync")`` and of CartPole-v1's vector_entry_point,
at each N, in one run, with the ratios. The machines are shared and noisy: quote the ratios,
and the load (printed from ``os.getloadavg``) beside any absolute figure. Rounds alternate
between the envs and the best of each is kept; the ratios take the fastest batched column.
The last column, the single-threaded batched env's env-steps per second of this process's
CPU time, is what a single-threaded run gets on an idle core
(on a loaded machine wall-clock rates fall with the share of a core the process gets).

``--spaces`` measures the design choice of :mod:`hvff_gym.sim.batch`: N robots in N pymunk
Spaces (as the batched env steps them) against one Space holding all N (robots filtered so
that they touch walls, not each other), stepped by the same compiled loop, with the same
forward-biased commands that press robots into walls; it prints the time per robot-step and
how many robot-steps differ, bitwise, between the two (the shared Space is
:class:`hvff_gym.sim.shared_space.SharedSpace`).

``--moving`` measures the batched env on ``perf_env.py``'s workspace with five moving
obstacles (:func:`perf_env.moving_workspace`) beside the same workspace without them, at each
N and thread count, alternating rounds: env-steps/s of each and their ratio.

``--train`` measures SB3 PPO training (``MlpPolicy``, 64x64, one torch thread, ``n_steps``
256 per env) on ``baselines.vec_env.BatchedVecEnv`` against SB3's ``DummyVecEnv`` over
``gym.make``: timesteps/s of ``learn``, rollouts and gradient steps together. Run it from
the repository root (``baselines`` is a folder there).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym  # noqa: F401 - registers the ids

REQUIRED_KWARGS: dict[str, dict[str, Any]] = {"HVFF-Custom-v0": {"workspace": "Fig2-UTrap"}}


def env_steps_per_s(envs: gym.vector.VectorEnv, steps: int, seed: int = 0) -> tuple[float, float]:
    """Env-steps per second of ``envs`` over about ``steps`` env-steps of random actions:
    per wall-clock second, and per second of this process's CPU time."""
    envs.reset(seed=seed)
    envs.action_space.seed(seed)
    calls = max(steps // envs.num_envs, 10)
    actions = [envs.action_space.sample() for _ in range(calls)]
    for action in actions[:3]:  # compiled code and caches warm
        envs.step(action)
    start, cpu = time.perf_counter(), time.process_time()
    for action in actions:
        envs.step(action)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return calls * envs.num_envs / wall, calls * envs.num_envs / max(cpu, 1e-9)


def measure(
    env_id: str, sizes: list[int], steps: int, rounds: int, threads: tuple[int, ...] = (1, 2)
) -> None:
    """Print the table of env-steps/s and ratios: the batched env with each of ``threads``,
    make_vec "sync" and CartPole-v1's batched env; the ratios take the best batched one."""
    kwargs = REQUIRED_KWARGS.get(env_id, {})
    batched_cols = " | ".join(f"batched, {t} thread{'s' if t > 1 else ''}" for t in threads)
    print(f"{env_id}, {steps} env-steps, best of {rounds}:\n")
    print(
        f"| N | {batched_cols} [env-steps/s] | sync [env-steps/s] | CartPole-v1 batched | "
        f"batched / sync | batched / CartPole | batched, 1 thread [env-steps per CPU-s] |"
    )
    print("|---" * (6 + len(threads)) + "|")
    for n in sizes:
        makers: dict[str, Any] = {
            f"batched{t}": lambda n=n, t=t: gym.make_vec(
                env_id, n, vectorization_mode="vector_entry_point", threads=t, **kwargs
            )
            for t in threads
        }
        makers["sync"] = lambda n=n: gym.make_vec(env_id, n, vectorization_mode="sync", **kwargs)
        makers["cartpole"] = lambda n=n: gym.make_vec(
            "CartPole-v1", n, vectorization_mode="vector_entry_point"
        )
        built = {name: make() for name, make in makers.items()}
        best = dict.fromkeys(built, 0.0)
        best_cpu = 0.0
        for _ in range(rounds):
            for name, envs in built.items():
                # sync is slow: a quarter of the steps keeps the run short, the rate is per step
                budget = steps // 4 if name == "sync" else steps
                wall, cpu = env_steps_per_s(envs, budget)
                best[name] = max(best[name], wall)
                if name == "batched1":
                    best_cpu = max(best_cpu, cpu)
        for envs in built.values():
            envs.close()
        b = max(best[f"batched{t}"] for t in threads)
        s, c = best["sync"], best["cartpole"]
        cols = " | ".join(f"{best[f'batched{t}']:,.0f}" for t in threads)
        print(
            f"| {n} | {cols} | {s:,.0f} | {c:,.0f} | {b / s:.1f} | {b / c:.2f} | {best_cpu:,.0f} |",
            flush=True,
        )


def compare_spaces(n: int, steps: int, seed: int = 0) -> None:
    """Time N separate Spaces against one shared Space; count bitwise differences."""
    from hvff_gym.sim.batch import WorldBatch
    from hvff_gym.sim.shared_space import SharedSpace

    envs = [gym.make("HVFF-SPSet08-v0").unwrapped for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    worlds = [env.world for env in envs]  # type: ignore[attr-defined]
    shared = SharedSpace(worlds)  # before the batch steps them: each robot at its start
    batch = WorldBatch(worlds)
    active = np.ones(n, dtype=np.bool_)
    rng = np.random.default_rng(seed)
    calls = max(steps // n, 10)
    # Forward-biased: most robots reach a wall and press on (collision is not simulated away).
    cmds = np.clip(rng.normal(0.6, 0.5, (calls, n, 2)), -1, 1) * worlds[0].drive.max_wheel_speed_mps
    # One untimed step of each first: compiles the shared loop (both see the same command).
    batch.step(cmds[0], active)
    shared.step(cmds[0])
    differ = 0
    t_separate = t_shared = 0.0
    for cmd in cmds[1:]:
        start = time.perf_counter()
        batch.step(cmd, active)
        t_separate += time.perf_counter() - start
        start = time.perf_counter()
        shared.step(cmd)
        t_shared += time.perf_counter() - start
        same = (batch.pose == shared.pose).all(axis=1)
        same &= (batch.velocity == shared.velocity).all(axis=1)
        differ += int((~same).sum())
    total = (calls - 1) * n
    print(f"{calls} control steps:\n")
    print(
        "| N | separate Spaces [us/robot-step] | one shared Space [us/robot-step] | "
        "shared / separate | robot-steps that differ bitwise |"
    )
    print("|---|---|---|---|---|")
    print(
        f"| {n} | {1e6 * t_separate / total:.2f} | {1e6 * t_shared / total:.2f} | "
        f"{t_shared / t_separate:.2f} | {differ} of {total} |"
    )


def compare_training(env_id: str, n: int, steps: int, rounds: int) -> None:
    """Print PPO timesteps/s of ``learn`` on BatchedVecEnv and on DummyVecEnv."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from baselines.vec_env import BatchedVecEnv

    torch.set_num_threads(1)
    kwargs = REQUIRED_KWARGS.get(env_id, {})
    makers = {
        "BatchedVecEnv": lambda: BatchedVecEnv(env_id, n, kwargs),
        "DummyVecEnv": lambda: DummyVecEnv([lambda: gym.make(env_id, **kwargs)] * n),
    }
    best = dict.fromkeys(makers, 0.0)
    for _ in range(rounds):
        for name, make in makers.items():
            venv = make()
            model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, seed=0, device="cpu")
            start = time.perf_counter()
            model.learn(steps)
            best[name] = max(best[name], model.num_timesteps / (time.perf_counter() - start))
            venv.close()
    b, d = best["BatchedVecEnv"], best["DummyVecEnv"]
    print(
        f"| PPO training, {env_id}, {n} envs | BatchedVecEnv {b:,.0f} timesteps/s | "
        f"DummyVecEnv {d:,.0f} timesteps/s | ratio {b / d:.2f} |  ({steps} timesteps, best "
        f"of {rounds})"
    )


def compare_moving(sizes: list[int], steps: int, rounds: int, threads: tuple[int, ...]) -> None:
    """Print the batched env's env-steps/s on :func:`perf_env.moving_workspace` and on its
    static version (the moving obstacles taken out), and their ratio."""
    import dataclasses

    from perf_env import moving_workspace  # the same folder: run as a script

    moving = moving_workspace()
    static = dataclasses.replace(moving, name="UTrap-Moving5-static", moving_obstacles=())
    print(f"HVFF-Custom-v0, {steps} env-steps, best of {rounds}:\n")
    print("| N | threads | static [env-steps/s] | 5 moving [env-steps/s] | moving / static |")
    print("|---" * 5 + "|")
    for n in sizes:
        for t in threads:
            built = {
                name: gym.make_vec(
                    "HVFF-Custom-v0", n, vectorization_mode="vector_entry_point", threads=t,
                    workspace=ws,
                )
                for name, ws in (("static", static), ("moving", moving))
            }  # fmt: skip
            best = dict.fromkeys(built, 0.0)
            for _ in range(rounds):
                for name, envs in built.items():
                    best[name] = max(best[name], env_steps_per_s(envs, steps)[0])
            for envs in built.values():
                envs.close()
            ratio = best["moving"] / best["static"]
            print(
                f"| {n} | {t} | {best['static']:,.0f} | {best['moving']:,.0f} | {ratio:.2f} |",
                flush=True,
            )


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HVFF-SPSet08-v0")
    parser.add_argument("--n", type=int, nargs="+", default=[1, 8, 64, 256])
    parser.add_argument("--steps", type=int, default=20_000, help="env-steps per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds; best kept")
    parser.add_argument("--spaces", action="store_true", help="separate vs one shared Space")
    parser.add_argument("--train", action="store_true", help="PPO on BatchedVecEnv vs Dummy")
    parser.add_argument(
        "--moving", action="store_true", help="five moving obstacles vs none, batched"
    )
    parser.add_argument(
        "--threads", type=int, nargs="+", default=[1, 2], help="the batched env's threads"
    )
    args = parser.parse_args()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load average {load}, Python {platform.python_version()}"
    )
    if args.spaces:
        for n in args.n:
            compare_spaces(n, args.steps)
    elif args.train:
        for n in args.n:
            compare_training(args.env, n, args.steps, args.rounds)
    elif args.moving:
        compare_moving(args.n, args.steps, args.rounds, tuple(args.threads))
    else:
        measure(args.env, args.n, args.steps, args.rounds, tuple(args.threads))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"# load average after the run {load}")


if __name__ == "__main__":
    main()
