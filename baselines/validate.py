"""Success of a saved model, or a scripted policy, on a fixed set of procedural workspaces.

```sh
python -m baselines.validate runs/ppo/HVFF-Random-v0_0/model.zip [--episodes 50] \\
    [--first-seed 20000] [--difficulty 0.5] [--vecnormalize checkpoints/...pkl]
python -m baselines.validate hvff          # a scripted policy on the same workspaces
```

Episode k is ``reset(seed=first_seed + k)`` of ``HVFF-Random-v0``: a workspace drawn from
that seed, different from every training episode's (training envs are seeded 0..n_envs-1
and evaluation ``seed + 10000``, and each reset draws a fresh workspace seed from them).
This is how the generalist is chosen among training runs, so that the Table 2 workspaces,
which it never saw, are not used to pick it. Observations are normalised with the
statistics beside the model, as ``hvff-bench`` does; a model that is not shipped (a
run's) loads only with ``HVFF_GYM_TRUST_MODELS=1`` (:mod:`hvff_gym.policies.model_files`).
A scripted policy (``hvff``, ``vff``, ``oracle``, ...) is rebuilt for every episode's
workspace, with all of its obstacles on the a-priori map.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.bench.registry import SB3Policy
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import Info, Policy, ScriptedPolicy
from hvff_gym.policies.rollout import rollout


@dataclass(frozen=True)
class Validation:
    """Outcomes over the episodes.

    Attributes:
        episodes: Episodes run.
        successes: Goal reached without contact.
        collisions: Ended by a contact.
        timeouts: Truncated.
    """

    episodes: int
    successes: int
    collisions: int
    timeouts: int

    @property
    def success_rate(self) -> float:
        """``successes / episodes``."""
        return self.successes / self.episodes if self.episodes else float("nan")


class _PerEpisode:
    """A scripted policy rebuilt at every reset from the env's workspace of that episode
    (``HVFF-Random-v0`` draws a new one each time, and it is the policy's a-priori map).

    The episode's seed is not passed on: validation has always run each policy with its
    own default seed (a GA's 0), and its figures stay comparable.
    """

    def __init__(self, env: gym.Env, cls: type[ScriptedPolicy]) -> None:
        self.env = env
        self.cls = cls
        self.policy: ScriptedPolicy | None = None

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Build the policy from this episode's workspace and reset it."""
        self.policy = self.cls.from_env(self.env)
        self.policy.reset(observation, info)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The rebuilt policy's action."""
        assert self.policy is not None
        return self.policy.act(observation, info)


def validate(
    model_path: str,
    episodes: int = 50,
    first_seed: int = 20_000,
    difficulty: float = 0.5,
    vecnormalize_path: str | None = None,
) -> Validation:
    """Run the model (deterministically) or scripted policy on ``episodes`` workspaces.

    Args:
        model_path: A ``model.zip``, or a name of :data:`hvff_gym.policies.SCRIPTED_POLICIES`.
        episodes: Episodes, k = 0 .. episodes - 1 on ``reset(seed=first_seed + k)``.
        first_seed: Seed of the first episode.
        difficulty: ``ProceduralParams.difficulty``.
        vecnormalize_path: Replaces the ``vecnormalize.pkl`` beside the model (for a
            checkpoint, its ``model_vecnormalize_<steps>_steps.pkl``).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    scripted = SCRIPTED_POLICIES.get(model_path)
    env = gym.make("HVFF-Random-v0", procedural={"difficulty": difficulty})
    ok = hit = late = 0
    try:
        policy: Policy = (
            _PerEpisode(env, scripted)
            if scripted is not None
            else SB3Policy(model_path, vecnormalize_path)
        )
        for k in range(episodes):
            run = rollout(env, policy, seed=first_seed + k, record=False)
            ok += run.outcome == "success"
            hit += bool(run.info["collision"])  # the last step's contact, as before
            late += run.truncated
    finally:
        env.close()
    return Validation(episodes, ok, hit, late)


def main(argv: Sequence[str] | None = None) -> Validation:
    """The command line."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.validate", description=__doc__.split("\n\n")[0]
    )
    p.add_argument(
        "model",
        help="a model.zip (vecnormalize.pkl beside it is used), or a scripted policy's name",
    )
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--first-seed", type=int, default=20_000)
    p.add_argument("--difficulty", type=float, default=0.5)
    p.add_argument(
        "--vecnormalize",
        default=None,
        help="statistics to use instead of the vecnormalize.pkl beside the model",
    )
    args = p.parse_args(argv)
    v = validate(args.model, args.episodes, args.first_seed, args.difficulty, args.vecnormalize)
    print(
        f"{args.model}: {v.successes}/{v.episodes} successes ({100 * v.success_rate:.1f} %), "
        f"{v.collisions} collisions, {v.timeouts} timeouts (HVFF-Random-v0 seeds "
        f"{args.first_seed}..{args.first_seed + args.episodes - 1}, difficulty "
        f"{args.difficulty:g})"
    )
    return v


if __name__ == "__main__":
    main()
