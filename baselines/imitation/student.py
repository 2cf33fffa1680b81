"""What the student observes, and the student as a benchmark policy.

A student acts on :class:`StudentObservation`: the env's observation, optionally followed
by the known-map windows of :class:`hvff_gym.envs.observations.KnownMapFeatures` (the
a-priori map HVFF reads), optionally stacked over the last ``frame_stack`` steps (oldest
first, zeros before the episode's first step, as SB3's ``VecFrameStack`` does). Its layout
is saved beside the model as ``observation.json``, so that :class:`ILStudent` rebuilds it.

``hvff-bench`` runs a student that reads only the env's observation as
``ppo:path/to/model.zip``; one that reads the map or stacks frames needs the observation
built here, as the plugin ``baselines.imitation.student:ILStudent`` (run from the
repository root, or with it on ``PYTHONPATH``; the model is ``$HVFF_IL_MODEL``, else the
shipped ``baselines/models/il/HVFF-Random-v0/model.zip``).
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hvff_gym.envs import unwrap
from hvff_gym.envs.observations import (
    KnownMapFeatures,
    KnownMapObservation,
    KnownMapObservationConfig,
    features_for,
    known_map_space,
)
from hvff_gym.policies.base import Info

OBSERVATION_FILE = "observation.json"
"""Written beside a student's ``model.zip``: its :class:`StudentObservation` layout."""

MODEL_ENV = "HVFF_IL_MODEL"
"""Environment variable naming the model that :class:`ILStudent` loads."""

SHIPPED_MODEL = (
    Path(__file__).resolve().parents[1] / "models" / "il" / "HVFF-Random-v0" / "model.zip"
)
"""The shipped imitation generalist (if one is shipped)."""


class StudentObservation:
    """The student's observation from the env's ``obs`` and ``info``.

    Args:
        known_map: Append the known-map windows with this layout (None: do not).
        frame_stack: Stack this many consecutive observations (1: no stacking).
    """

    def __init__(
        self, known_map: KnownMapObservationConfig | None = None, frame_stack: int = 1
    ) -> None:
        if not (isinstance(frame_stack, int) and frame_stack >= 1):
            raise ValueError(
                f"StudentObservation: frame_stack must be an int >= 1, got {frame_stack!r}"
            )
        self.known_map = known_map
        self.frame_stack = frame_stack
        self._features: KnownMapFeatures | None = None
        self._frames: np.ndarray | None = None
        self._env: gym.Env | None = None

    # ------------------------------------------------------------------ layout

    def to_dict(self) -> dict[str, Any]:
        """The layout as JSON (``observation.json``)."""
        return {
            "known_map": None if self.known_map is None else self.known_map.to_dict(),
            "frame_stack": self.frame_stack,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StudentObservation:
        """Inverse of :meth:`to_dict`."""
        km = data.get("known_map")
        return cls(
            None if km is None else KnownMapObservationConfig.from_dict(km),
            int(data.get("frame_stack", 1)),
        )

    def save(self, model_dir: str | Path) -> Path:
        """Write ``observation.json`` into ``model_dir``."""
        path = Path(model_dir) / OBSERVATION_FILE
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def beside(cls, model_path: str | Path) -> StudentObservation:
        """The layout saved beside ``model_path`` (the env's observation if none is)."""
        path = Path(model_path).with_name(OBSERVATION_FILE)
        if not path.is_file():
            return cls()
        return cls.from_dict(json.loads(path.read_text()))

    def wrap(self, env: gym.Env) -> gym.Env:
        """``env`` observing one frame of this layout (``KnownMapObservation`` if it reads
        the map); frame stacking is the ``VecFrameStack`` of the vectorised env."""
        return env if self.known_map is None else KnownMapObservation(env, self.known_map)

    def wrap_space(self, base: gym.Space[Any]) -> spaces.Box:
        """One frame's space given the env's observation space."""
        if not isinstance(base, spaces.Box):
            raise TypeError(f"StudentObservation needs a Box observation, got {base}")
        return base if self.known_map is None else known_map_space(base, self.known_map)

    def space(self, base: gym.Space[Any]) -> spaces.Box:
        """The student's observation space: one frame's, tiled ``frame_stack`` times."""
        frame = self.wrap_space(base)
        k = self.frame_stack
        return spaces.Box(np.tile(frame.low, k), np.tile(frame.high, k), dtype=np.float32)

    # ------------------------------------------------------------------ episode

    def reset(self, env: gym.Env, observation: np.ndarray, info: Info) -> np.ndarray:
        """Start an episode in ``env`` (its current known map and ``info["goal"]``)."""
        self._env = env
        if self.known_map is not None:
            known = unwrap(env).known_map
            self._features = features_for(self._features, known, info["goal"], self.known_map)
        self._frames = None
        return self(observation, info)

    def __call__(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The student's observation now (call once per step, after :meth:`reset`)."""
        frame = np.asarray(observation, dtype=np.float32)
        if self.known_map is not None:
            if self._features is None:
                raise RuntimeError("StudentObservation: call reset() first")
            frame = np.concatenate([frame, self._features.features(info["pose"])])
        if self.frame_stack == 1:
            return frame
        if self._frames is None:
            self._frames = np.zeros((self.frame_stack, frame.shape[0]), dtype=np.float32)
        self._frames[:-1] = self._frames[1:]
        self._frames[-1] = frame
        return self._frames.ravel().copy()


@functools.lru_cache(maxsize=4)
def load_model(path: str) -> Any:
    """``PPO.load(path)`` on the CPU, cached per path (one load per process)."""
    from stable_baselines3 import PPO

    return PPO.load(path, device="cpu")


def deterministic_action(model: Any, observation: np.ndarray) -> np.ndarray:
    """The policy's mean action, clipped to the action space: ``predict(deterministic=True)``
    without SB3's per-call overhead."""
    import torch

    policy = model.policy
    with torch.no_grad():
        obs = torch.as_tensor(observation, dtype=torch.float32).reshape(1, -1)
        features = policy.extract_features(obs, policy.pi_features_extractor)
        latent = policy.mlp_extractor.forward_actor(features)
        mean = policy.action_net(latent).numpy()[0]
    low, high = model.action_space.low, model.action_space.high
    return np.clip(mean, low, high).astype(np.float32)


class StudentPolicy:
    """A student as a :class:`~hvff_gym.policies.base.Policy` (deterministic actions).

    Args:
        model: The SB3 ``PPO`` model.
        observe: What it observes (its own instance: it holds the episode's frames).
        env: The env it acts in (its known map is read at every :meth:`reset`).

    Raises:
        ValueError: if the model's observation shape is not ``observe``'s for ``env``.
    """

    def __init__(self, model: Any, observe: StudentObservation, env: gym.Env) -> None:
        self.model = model
        self.observe = StudentObservation.from_dict(observe.to_dict())
        self.env = env
        expected = self.observe.space(env.observation_space).shape
        if model.observation_space.shape != expected:
            raise ValueError(
                f"StudentPolicy: the model expects observations of shape "
                f"{model.observation_space.shape}, the layout "
                f"{observe.to_dict()} gives {expected}; keep the model's "
                f"{OBSERVATION_FILE} beside it"
            )
        self._obs: np.ndarray | None = None
        self._started = False

    @classmethod
    def load(cls, model_path: str | Path, env: gym.Env) -> StudentPolicy:
        """The ``model.zip`` at ``model_path`` with the ``observation.json`` beside it."""
        return cls(load_model(str(model_path)), StudentObservation.beside(model_path), env)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Start an episode: the env's current known map, empty frame stack."""
        self._obs = self.observe.reset(self.env, observation, info)
        self._started = True

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The student's deterministic action."""
        if self._obs is not None:  # the reset's observation, already in the frame stack
            obs, self._obs = self._obs, None
        else:
            obs = self.observe(observation, info)
        return deterministic_action(self.model, obs)


class ILStudent(StudentPolicy):
    """``hvff-bench`` plugin: ``--policies baselines.imitation.student:ILStudent``.

    Loads ``$HVFF_IL_MODEL`` if set, else :data:`SHIPPED_MODEL`.
    """

    name = "il"

    @classmethod
    def from_env(cls, env: gym.Env) -> ILStudent:
        """The student for ``env``."""
        path = os.environ.get(MODEL_ENV) or str(SHIPPED_MODEL)
        if not Path(path).is_file():
            raise FileNotFoundError(
                f"ILStudent: no model at {path}; set {MODEL_ENV} to a student's model.zip"
            )
        return cls(load_model(path), StudentObservation.beside(path), env)
