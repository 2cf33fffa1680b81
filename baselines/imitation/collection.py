"""Data collection: episodes driven by a beta mixture of the expert and the student, every
visited state labelled with the expert's action (DAgger's aggregate grows from these)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.imitation.expert import DEFAULT_REPLAN_DISTANCE_M, OracleLabeller
from baselines.imitation.partial import set_unknown_fraction
from baselines.imitation.student import StudentObservation, deterministic_action


@dataclass
class Batch:
    """Labelled states from some episodes.

    Attributes:
        observations: The student's observations ``(n, D)``.
        actions: The oracle's action in each ``(n, 2)``.
        student_steps: How many of the ``n`` steps the student drove.
        episodes: Episodes run.
        successes: Episodes that reached the goal without contact.
        collisions: Episodes ended by a contact.
        replans: Oracle re-plans (the driver left the oracle's plan).
    """

    observations: np.ndarray
    actions: np.ndarray
    student_steps: int
    episodes: int
    successes: int
    collisions: int
    replans: int

    @property
    def steps(self) -> int:
        """Labelled steps."""
        return len(self.actions)


def collect(
    env: gym.Env,
    observe: StudentObservation,
    seeds: Sequence[int],
    *,
    model: Any = None,
    beta: float = 1.0,
    max_steps: int = 1500,
    rng: np.random.Generator | None = None,
    replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M,
    turned_start_share: float = 0.0,
    unknown_fractions: Sequence[float] | None = None,
    expert: type[OracleLabeller] = OracleLabeller,
) -> Batch:
    """Run one episode per seed, the expert (the oracle by default) labelling every state.

    At each step the expert drives with probability ``beta``, else the student (its
    deterministic action); without a ``model`` the expert always drives. An episode ends at
    the env's end or after ``max_steps`` steps. A share ``turned_start_share`` of the
    episodes starts at the seed's start position with a uniformly drawn heading
    (procedural starts face roughly the goal; the Table 2 starts often do not). With
    ``unknown_fractions`` (one per seed), episode ``i``'s map has that share of its
    obstacles unknown (:func:`~baselines.imitation.partial.set_unknown_fraction`); else the
    env's own setting holds.
    """
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"collect: beta must be in [0, 1], got {beta!r}")
    if model is None and beta < 1.0:
        raise ValueError("collect: beta < 1 needs a student model")
    if unknown_fractions is not None and len(unknown_fractions) != len(seeds):
        raise ValueError(
            f"collect: need one unknown fraction per seed, got {len(unknown_fractions)} "
            f"for {len(seeds)} seeds"
        )
    rng = rng if rng is not None else np.random.default_rng(0)
    labeller = expert(env, replan_distance_m)
    observations: list[np.ndarray] = []
    actions: list[np.ndarray] = []
    student_steps = successes = collisions = 0
    for i, seed in enumerate(seeds):
        if unknown_fractions is not None:
            set_unknown_fraction(env, unknown_fractions[i])
        obs, info = env.reset(seed=int(seed))
        if turned_start_share > 0 and rng.random() < turned_start_share:
            x, y, _ = info["pose"]
            heading_deg = float(rng.uniform(-180.0, 180.0))
            obs, info = env.reset(seed=int(seed), options={"start": (x, y, heading_deg)})
        labeller.reset(obs, info)
        s = observe.reset(env, obs, info)
        for _ in range(max_steps):
            label = labeller.act(obs, info)
            observations.append(s)
            actions.append(label)
            if beta >= 1.0 or rng.random() < beta:
                action = label
            else:
                action = deterministic_action(model, s)
                student_steps += 1
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
            s = observe(obs, info)
        successes += bool(info["is_success"]) and info["collisions"] == 0
        collisions += bool(info["collision"])
    dim = observe.space(env.observation_space).shape[0]
    return Batch(
        np.asarray(observations, dtype=np.float32).reshape(-1, dim),
        np.asarray(actions, dtype=np.float32).reshape(-1, 2),
        student_steps,
        len(seeds),
        successes,
        collisions,
        labeller.replans,
    )
