"""Validation and evaluation on the procedural splits: a policy (a student, or any policy
rebuilt from each episode's env) over seeded episodes, counted as ``hvff-bench`` counts them;
what model selection and ``python -m baselines.imitation evaluate`` read."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.imitation.episodes import VALIDATION_FIRST_SEED, make_env
from baselines.imitation.partial import UnknownFractions, set_unknown_fraction
from baselines.imitation.student import StudentObservation, StudentPolicy
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.policies.base import Info, Policy
from hvff_gym.policies.rollout import rollout


@dataclass(frozen=True)
class Evaluation:
    """Outcomes on a procedural split.

    Attributes:
        episodes: Episodes run.
        successes: Goal reached without contact.
        collisions: Ended by a contact.
        timeouts: Truncated.
        path_efficiency: Mean over successes of (oracle's shortest feasible length at
            0.25 m margin - goal radius) / path length, as ``hvff-bench`` measures it; nan
            without successes.
        steps: Env steps run.
        first_seed: Seed of episode 0.
        difficulty: ``ProceduralParams.difficulty``.
        family: The map family (:data:`FAMILIES`).
    """

    episodes: int
    successes: int
    collisions: int
    timeouts: int
    path_efficiency: float
    steps: int
    first_seed: int
    difficulty: float
    family: str = "procedural"

    @property
    def success_rate(self) -> float:
        """``successes / episodes``."""
        return self.successes / self.episodes

    @property
    def collision_rate(self) -> float:
        """``collisions / episodes``."""
        return self.collisions / self.episodes


class _PerEpisode:
    """A policy rebuilt from the env at every reset (a scripted policy's map changes with
    each procedural workspace)."""

    def __init__(self, env: gym.Env, factory: Callable[[gym.Env], Policy]) -> None:
        self.env = env
        self.factory = factory
        self.policy: Policy | None = None

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        self.policy = self.factory(self.env)
        self.policy.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        assert self.policy is not None
        return self.policy.act(observation, info)


def evaluate(
    factory: Callable[[gym.Env], Policy],
    episodes: int,
    first_seed: int,
    difficulty: float = 0.5,
    family: str = "procedural",
    unknown: UnknownFractions | None = None,
) -> Evaluation:
    """Run ``factory(env)``'s policy on ``reset(seed=first_seed + k)``, k < ``episodes``.

    With ``unknown``, episode ``k``'s map has ``unknown.for_episode(first_seed + k)`` of its
    obstacles unknown (the same maps for every run of the same settings).
    """
    if episodes < 1:
        raise ValueError(f"evaluate: episodes must be >= 1, got {episodes}")
    env = make_env(difficulty, family)
    policy = _PerEpisode(env, factory)
    ok = hit = late = steps = 0
    effs: list[float] = []
    try:
        for k in range(episodes):
            if unknown is not None:
                set_unknown_fraction(env, unknown.for_episode(first_seed + k))
            run = rollout(env, policy, seed=first_seed + k)
            steps += len(run.actions)
            hit += run.collided
            late += run.truncated and not run.collided
            if run.success:
                ok += 1
                x0, y0 = float(run.poses[0, 0]), float(run.poses[0, 1])
                inner: Any = env.unwrapped
                try:
                    ws = inner.workspace
                    ref = shortest_feasible_length_m(ws.scene(), (x0, y0), (ws.goal.x, ws.goal.y))
                    effs.append((ref - inner.goal_radius_m) / run.info["path_length_m"])
                except ValueError:
                    pass
    finally:
        env.close()
    eff = float(np.mean(effs)) if effs else math.nan
    return Evaluation(episodes, ok, hit, late, eff, steps, first_seed, difficulty, family)


StudentMaker = Callable[[Any, StudentObservation, gym.Env], Policy]
"""How a model becomes a policy in an env: ``StudentPolicy``, ``recurrent.RLStudent``."""


def student_factory(
    model: Any, observe: StudentObservation, policy: StudentMaker = StudentPolicy
) -> Callable[[gym.Env], Policy]:
    """A factory of ``policy(model, observe, env)`` for :func:`evaluate`, built once per env
    (:class:`StudentPolicy` by default)."""
    cache: dict[int, Policy] = {}

    def make(env: gym.Env) -> Policy:
        if id(env) not in cache:
            cache[id(env)] = policy(model, observe, env)
        return cache[id(env)]

    return make


def validate_student(
    model: Any,
    observe: StudentObservation,
    sets: Sequence[tuple[str, float]],
    episodes: int,
    policy: StudentMaker = StudentPolicy,
    unknown: UnknownFractions | None = None,
) -> list[Evaluation]:
    """The student ``model`` (as ``policy``, :class:`StudentPolicy` by default) on each
    validation set ``(family, difficulty)``: set i is ``reset(seed=VALIDATION_FIRST_SEED +
    1000 * i + k)``, k < ``episodes``, with ``unknown``'s fractions if given
    (:func:`evaluate`)."""
    return [
        evaluate(
            student_factory(model, observe, policy),
            episodes,
            VALIDATION_FIRST_SEED + 1000 * i,
            d,
            family,
            unknown,
        )
        for i, (family, d) in enumerate(sets)
    ]
