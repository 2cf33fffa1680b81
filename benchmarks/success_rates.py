"""Success of every scripted policy on every shipped workspace over seeded trials.

    python benchmarks/success_rates.py [--trials 15]

Trial k is ``reset(seed=k)`` with the env's default start jitter. Success means the goal was
reached with no contact during the episode. A stop-gap until ``hvff-bench`` (issue 4).
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym

import hvff_gym
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import rollout

POLICIES = ("vff", "hvff", "hvff+", "oracle")


def hidden(name: str) -> hvff_gym.Workspace:
    """The shipped workspace with every obstacle marked unknown (not on the a-priori map)."""
    data = hvff_gym.load_workspace(name).to_dict()
    for obstacle in data["obstacles"]:
        obstacle["known"] = False
    data["name"] = f"{name}-Hidden"
    data["description"] = f"{name} with every obstacle unknown: " + data["description"]
    return hvff_gym.Workspace.from_dict(data)


def run(job: tuple[str, str, int, bool]) -> tuple[str, str, int, int, int]:
    """(workspace, policy, successes, collisions, timeouts) over the trials."""
    workspace, policy_name, trials, hide_map = job
    if hide_map:
        env = gym.make(hvff_gym.envs.CUSTOM_ENV_ID, workspace=hidden(workspace))
    else:
        env = gym.make(hvff_gym.envs.env_id(workspace))
    policy = SCRIPTED_POLICIES[policy_name].from_env(env)
    ok = collided = timed_out = 0
    for seed in range(trials):
        run = rollout(env, policy, seed=seed)
        ok += run.success
        collided += run.collided
        timed_out += run.truncated
    return workspace, policy_name, ok, collided, timed_out


def main() -> None:
    """Run every (workspace, policy) pair over the trials, in parallel, and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=15)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--hide-map", action="store_true",
                        help="mark every obstacle unknown: no policy gets an a-priori map")
    args = parser.parse_args()
    names = hvff_gym.shipped_workspace_names()
    jobs = [(w, p, args.trials, args.hide_map) for w in names for p in POLICIES]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        results = {(w, p): (ok, c, t) for w, p, ok, c, t in pool.map(run, jobs)}
    print(f"success / {args.trials} (collisions, timeouts); trial k = reset(seed=k)"
          + ("; every obstacle unknown" if args.hide_map else ""))
    print("| workspace | " + " | ".join(POLICIES) + " |")
    print("|---|" + "---|" * len(POLICIES))
    for w in names:
        cells = [f"{results[w, p][0]} ({results[w, p][1]}, {results[w, p][2]})"
                 for p in POLICIES]
        print(f"| {w} | " + " | ".join(cells) + " |")
    print(f"wall time {time.perf_counter() - start:.0f} s with {args.jobs} processes")


if __name__ == "__main__":
    main()
