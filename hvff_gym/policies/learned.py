"""Learned policies: saved Stable-Baselines3 models acting deterministically.

- :class:`SB3Policy` (:mod:`hvff_gym.policies.sb3`, re-exported here): a PPO model on the
  env's own observation (normalised first by the ``VecNormalize`` statistics saved beside
  it, if any): ``hvff-bench``'s ``ppo``, ``ppo-general`` and ``ppo:<model.zip>``.
- :class:`StudentPolicy`: a model trained on a :class:`StudentObservation` (the env's
  observation, optionally the known-map windows HVFF's a-priori map gives, optionally a
  frame stack), whose layout is saved beside the model as ``observation.json``:
  ``hvff-bench``'s ``il-general``, and the imitation students of ``baselines.imitation``.
- :class:`RecurrentStudentPolicy`: a GRU over the env's observation alone (sensors, goal
  distance and bearing, velocities; no map), one step at a time with its state carried
  and reset at every episode's start: ``hvff-bench``'s ``il-sensors``. Saved as a
  ``state_dict`` (``model.pt``, loaded with ``torch.load(weights_only=True)``) and
  ``architecture.json`` (:mod:`hvff_gym.policies.recurrent_net`); trained by
  ``baselines.imitation.sensors``, which the runtime does not need.
- :class:`DeterministicActor` (:mod:`hvff_gym.policies.sb3`): the deterministic action of
  an SB3 actor-critic policy (its Gaussian's mean, clipped to the action space, as
  ``predict(deterministic=True)`` returns it) without ``predict``'s per-call overhead,
  bitwise equal to ``predict``.

Importing this module imports neither torch nor stable-baselines3 (the ``rl`` extra):
they are imported when a model is loaded.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any, ClassVar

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
from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.model_files import check_file
from hvff_gym.policies.sb3 import (
    VECNORMALIZE_FILE,
    DeterministicActor,
    ObservationNormalizer,
    SB3Policy,
    actor_for,
    deterministic_action,
    load_model,
    vecnormalize_beside,
)

__all__ = [
    "ARCHITECTURE_FILE",
    "OBSERVATION_FILE",
    "VECNORMALIZE_FILE",
    "WEIGHTS_FILE",
    "DeterministicActor",
    "ObservationNormalizer",
    "RecurrentStudentPolicy",
    "SB3Policy",
    "SensedStudentPolicy",
    "StudentObservation",
    "StudentPolicy",
    "actor_for",
    "deterministic_action",
    "load_model",
    "vecnormalize_beside",
]

OBSERVATION_FILE = "observation.json"
"""Written beside a student's ``model.zip``: its :class:`StudentObservation` layout."""

# ------------------------------------------------------------------------------ students


class StudentObservation:
    """The student's observation from the env's ``obs`` and ``info``.

    The env's observation, optionally followed by the known-map windows of
    :class:`hvff_gym.envs.observations.KnownMapFeatures` (the a-priori map HVFF reads) or,
    with the layout's ``map_source`` ``sensed``, the same windows on the map the robot builds
    from its own range readings and ``info["pose"]``
    (:class:`~hvff_gym.envs.observations.SensedMapFeatures`, no a-priori obstacle; with
    ``known+sensed`` that map on top of the a-priori one),
    optionally stacked over the last ``frame_stack`` steps (oldest first, zeros before the
    episode's first step, as SB3's ``VecFrameStack`` does). Its layout is saved beside the
    model as ``observation.json``.

    Args:
        known_map: Append the known-map windows with this layout (None: do not).
        frame_stack: Stack this many consecutive observations (1: no stacking).

    Raises:
        ValueError: if ``frame_stack`` is not an int >= 1.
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
        """The layout saved beside ``model_path`` (the env's observation if none is).

        Raises:
            hvff_gym.policies.model_files.ModelHashError: if it is a shipped model's and
                changed since it was shipped.
        """
        path = Path(model_path).with_name(OBSERVATION_FILE)
        if not path.is_file():
            return cls()
        return cls.from_dict(json.loads(check_file(path, runs_code=False).data))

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

    def check_model(self, model: Any, base: gym.Space[Any], owner: str) -> None:
        """Refuse a model whose observation shape is not :meth:`space`'s for ``base``.

        Raises:
            ValueError: naming ``owner``, both shapes, the layout and the fix.
        """
        expected = self.space(base).shape
        if model.observation_space.shape != expected:
            raise ValueError(
                f"{owner}: the model expects observations of shape "
                f"{model.observation_space.shape}, the layout "
                f"{self.to_dict()} gives {expected}; keep the model's "
                f"{OBSERVATION_FILE} beside it"
            )

    # ------------------------------------------------------------------ episode

    def reset(self, env: gym.Env, observation: np.ndarray, info: Info) -> np.ndarray:
        """Start an episode in ``env`` (its current known map and ``info["goal"]``; with a
        ``sensed`` map source, an empty sensed map, of which only the field's size, the robot
        and the sensor are read; with ``known+sensed`` the known obstacles too)."""
        self._env = env
        if self.known_map is not None:
            known = unwrap(env).known_map
            self._features = features_for(self._features, known, info["goal"], self.known_map)
        self._frames = None
        return self(observation, info)

    def __call__(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The student's observation now (call once per step, after :meth:`reset`: a sensed
        map takes this step's ranges in)."""
        frame = np.asarray(observation, dtype=np.float32)
        if self.known_map is not None:
            if self._features is None:
                raise RuntimeError("StudentObservation: call reset() first")
            self._features.update(observation, info["pose"])
            frame = np.concatenate([frame, self._features.features(info["pose"])])
        if self.frame_stack == 1:
            return frame
        if self._frames is None:
            self._frames = np.zeros((self.frame_stack, frame.shape[0]), dtype=np.float32)
        self._frames[:-1] = self._frames[1:]
        self._frames[-1] = frame
        return self._frames.ravel().copy()


class StudentPolicy:
    """A student as a :class:`~hvff_gym.policies.base.Policy` (deterministic actions).

    The student is an SB3 PPO model trained by behaviour cloning and DAgger of the oracle
    (Ross, Gordon and Bagnell 2011, "A Reduction of Imitation Learning and Structured
    Prediction to No-Regret Online Learning", AISTATS, Algorithm 3.1), optionally
    fine-tuned with PPO (Schulman et al. 2017); see ``baselines.imitation``. It reads the
    env's observation and, if its layout says so, the known map (``info`` and
    ``env.unwrapped.known_map``), never the simulator. Actions are ``model.predict(obs,
    deterministic=True)``'s, bitwise (:class:`DeterministicActor`).

    Args:
        model: The SB3 ``PPO`` model.
        observe: What it observes (copied: the copy holds the episode's frames).
        env: The env it acts in (its known map is read at every :meth:`reset`).

    Raises:
        ValueError: if the model's observation shape is not ``observe``'s for ``env``.
    """

    information: ClassVar[Information] = "known-map"
    """The most a layout may give it: the known map's cost-to-go window (searched over the
    known obstacles) and obstacle raster. A track is a class's, so a student whose layout
    reads no map is still listed here, never below what it may read."""
    planner: ClassVar[Planner] = "global"
    """The cost-to-go window is a global search's result on the known map."""

    def __init__(self, model: Any, observe: StudentObservation, env: gym.Env) -> None:
        self.model = model
        self.observe = StudentObservation.from_dict(observe.to_dict())
        self.env = env
        self.observe.check_model(model, env.observation_space, "StudentPolicy")
        self.actor = actor_for(model)
        self._obs: np.ndarray | None = None

    @classmethod
    def load(cls, model_path: str | Path, env: gym.Env) -> StudentPolicy:
        """The ``model.zip`` at ``model_path`` with the ``observation.json`` beside it."""
        return cls(load_model(str(model_path)), StudentObservation.beside(model_path), env)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Start an episode: the env's current known map, empty frame stack (``seed`` is
        unused: the student acts deterministically)."""
        self._obs = self.observe.reset(self.env, observation, info)

    def model_input(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """What the network reads now (call once per step, after :meth:`reset`)."""
        if self._obs is not None:  # the reset's observation, already in the frame stack
            obs, self._obs = self._obs, None
            return obs
        return self.observe(observation, info)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The student's deterministic action."""
        return self.actor(self.model_input(observation, info))


class SensedStudentPolicy(StudentPolicy):
    """A :class:`StudentPolicy` whose window is the map it builds from its own sensors.

    Its layout's ``map_source`` is ``sensed``
    (:class:`~hvff_gym.envs.observations.SensedMapFeatures`: a certainty grid of the
    robot's own range readings and ``info["pose"]``, the cost-to-go searched on it from
    ``info["goal"]``), so it reads what the sensors-track policies read and no a-priori
    obstacle: its track is ``sensors`` and its result does not change with ``--hide-map``.

    Raises:
        ValueError: if the layout reads the known map (``map_source`` other than
            ``sensed``), or as :class:`StudentPolicy`.
    """

    information: ClassVar[Information] = "sensors"
    """The ranges, the pose and the goal; no a-priori obstacle."""
    planner: ClassVar[Planner] = "global"
    """The window is a global search's result on the map sensed so far."""

    def __init__(self, model: Any, observe: StudentObservation, env: gym.Env) -> None:
        layout = observe.known_map
        if layout is not None and layout.map_source != "sensed":
            raise ValueError(
                f"SensedStudentPolicy: the layout's map_source is {layout.map_source!r}, "
                "which reads the a-priori map; a sensors-track student needs 'sensed' "
                "(or no window); load it as a StudentPolicy instead"
            )
        super().__init__(model, observe, env)


# ------------------------------------------------------------------------------ recurrent

WEIGHTS_FILE = "model.pt"
"""A recurrent student's weights: a ``state_dict`` saved with ``torch.save``."""

ARCHITECTURE_FILE = "architecture.json"
"""Beside :data:`WEIGHTS_FILE`: the :class:`~hvff_gym.policies.recurrent_net.RecurrentArch`."""


class RecurrentStudentPolicy:
    """A recurrent (GRU) student that reads the env's observation only: sensors-only.

    The network (:class:`hvff_gym.policies.recurrent_net.RecurrentStudentNet`) reads the
    env's observation vector (the ranges, goal distance and bearing, velocities; see
    ``NavigationEnv``'s Observation Space) and nothing else: not ``info``, not the known
    map, not the simulator. Its GRU state is zeroed at every :meth:`reset` and carried
    from step to step, so its action depends on the episode's observations so far. Actions
    are the network's output in ``(-1, 1)`` (no sampling): deterministic.

    Args:
        net: The network (:func:`~hvff_gym.policies.recurrent_net.build_net`).
        env: The env it acts in (only its observation shape is checked).

    Raises:
        ValueError: if the network's ``obs_dim`` is not the env's observation length.
    """

    name = "il-sensors"
    information: ClassVar[Information] = "sensors"
    """It reads the env's observation alone: nothing of the a-priori map, nor ``info``."""
    planner: ClassVar[Planner] = "none"
    """A recurrent network: no search."""

    def __init__(self, net: Any, env: gym.Env) -> None:
        import torch

        space = env.observation_space
        shape = getattr(space, "shape", None)
        if shape is None or len(shape) != 1 or int(shape[0]) != net.arch.obs_dim:
            raise ValueError(
                f"RecurrentStudentPolicy: the network reads observations of length "
                f"{net.arch.obs_dim}, the env gives {shape}; use the env (sensor layout) "
                f"the model was trained on"
            )
        self.net = net
        self.env = env
        self._torch = torch
        self._state: Any = None

    @classmethod
    def load(cls, model_dir: str | Path, env: gym.Env) -> RecurrentStudentPolicy:
        """The student saved in ``model_dir`` (:data:`WEIGHTS_FILE`, :data:`ARCHITECTURE_FILE`).

        Raises:
            FileNotFoundError: naming the missing file.
        """
        import torch

        from hvff_gym.policies.recurrent_net import RecurrentArch, build_net

        folder = Path(model_dir)
        weights, arch_file = folder / WEIGHTS_FILE, folder / ARCHITECTURE_FILE
        for path in (weights, arch_file):
            if not path.is_file():
                raise FileNotFoundError(
                    f"RecurrentStudentPolicy: no {path.name} in {folder}; a recurrent "
                    f"student is the folder holding {WEIGHTS_FILE} and {ARCHITECTURE_FILE}"
                )
        # Checked as every model file is (a shipped one against baselines/models/SHA256SUMS);
        # neither runs code (a weights-only load and a JSON), so one from elsewhere needs no
        # trust. The hashed bytes are the ones loaded.
        arch_bytes = check_file(arch_file, runs_code=False).data
        weight_bytes = check_file(weights, runs_code=False).data
        arch = RecurrentArch.from_dict(json.loads(arch_bytes))
        state_dict = torch.load(io.BytesIO(weight_bytes), map_location="cpu", weights_only=True)
        return cls(build_net(arch, state_dict), env)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Start an episode: the GRU state back to zeros (``seed`` is unused)."""
        self._state = None

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The student's action for this step (call once per step, after :meth:`reset`)."""
        torch = self._torch
        with torch.inference_mode():
            x = torch.as_tensor(np.asarray(observation, dtype=np.float32)).view(1, 1, -1)
            action, _, self._state = self.net(x, self._state)
        return np.clip(action.view(-1).numpy().astype(np.float64), -1.0, 1.0)
