"""The envs and seeds of the imitation runs: the map families and the disjoint seed splits.

Seeds (``reset(seed=...)`` of ``HVFF-Random-v0``, each drawing its own workspace):
training episodes ``>= TRAIN_SEED_BASE`` (:func:`train_seed`), validation (model
selection) ``VALIDATION_FIRST_SEED + k``, test ``TEST_FIRST_SEED + k``; the test split is
never used for training or selection.
"""

from __future__ import annotations

import gymnasium as gym

import hvff_gym  # noqa: F401 - registers the ids

TRAIN_SEED_BASE = 1_000_000
"""Training episode seeds are ``TRAIN_SEED_BASE * (1 + seed) + 10_000 * round + episode``."""

VALIDATION_FIRST_SEED = 500_000
"""Validation episode k (model selection) is ``reset(seed=VALIDATION_FIRST_SEED + k)``."""

TEST_FIRST_SEED = 900_000
"""Test episode k is ``reset(seed=TEST_FIRST_SEED + k)``; never trained on nor selected by."""

FAMILIES = ("procedural", "staggered")
"""Map families: ``HVFF-Random-v0``'s workspaces, and those crossed by staggered walls with
gaps (:class:`baselines.imitation.maps.StaggeredNavigationEnv`)."""

STAGGERED_OBSTACLES = (2, 6)
"""``ProceduralParams.obstacle_count`` of the base workspaces of the staggered family (the
walls take much of the field)."""


def make_env(difficulty: float = 0.5, family: str = "procedural") -> gym.Env:
    """``HVFF-Random-v0`` at ``difficulty`` with the geodesic progress reward (as PPO trains),
    or (``family="staggered"``) the same crossed by staggered walls."""
    reward = {"progress_metric": "geodesic"}
    if family == "procedural":
        return gym.make("HVFF-Random-v0", procedural={"difficulty": difficulty}, reward=reward)
    if family == "staggered":
        from baselines.imitation.maps import StaggeredNavigationEnv

        return StaggeredNavigationEnv(
            procedural={"difficulty": difficulty, "obstacle_count": STAGGERED_OBSTACLES},
            reward=reward,
        )
    raise ValueError(f"make_env: unknown family {family!r}; valid: {FAMILIES}")


def train_seed(seed: int, round_index: int, episode: int) -> int:
    """The ``reset`` seed of a training episode (disjoint from validation and test)."""
    if not (0 <= round_index < 100 and 0 <= episode < 10_000 and seed >= 0):
        raise ValueError(
            f"train_seed: need seed >= 0, round in [0, 100), episode in "
            f"[0, 10000), got {seed}, {round_index}, {episode}"
        )
    return TRAIN_SEED_BASE * (1 + seed) + 10_000 * round_index + episode
