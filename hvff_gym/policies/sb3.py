"""Saved Stable-Baselines3 models acting deterministically, without ``predict``'s overhead.

- :class:`SB3Policy`: a PPO model on the env's own observation (normalised first by the
  ``VecNormalize`` statistics saved beside it, if any): ``hvff-bench``'s ``ppo``,
  ``ppo-general`` and ``ppo:<model.zip>``.
- :class:`DeterministicActor`: the deterministic action of an SB3 actor-critic policy
  (its Gaussian's mean, clipped to the action space, as ``predict(deterministic=True)``
  returns it) without ``predict``'s per-call overhead, bitwise equal to ``predict``.
- :func:`load_model`: each model loaded once per process (again if its file changes),
  through :mod:`hvff_gym.policies.model_files`: a shipped model is hash-checked and loaded
  without running the pickles in it; any other model only if accepted
  (``hvff-bench --trust-models``, ``HVFF_GYM_TRUST_MODELS=1``).

Importing this module imports neither torch nor stable-baselines3 (the ``rl`` extra):
they are imported when a model is loaded. The students that read the known map are in
:mod:`hvff_gym.policies.learned`.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.model_files import check_file, load_checked, load_normalization
from hvff_gym.policies.normalization import NORMALIZATION_FILE

VECNORMALIZE_FILE = "vecnormalize.pkl"
"""Written beside a model by ``baselines.train`` when it trained with ``VecNormalize``; a
shipped model has its statistics as data too, :data:`NORMALIZATION_FILE`, read instead."""

_MODELS: dict[tuple[str, str], Any] = {}
_MAX_MODELS = 16


def load_model(path: str | Path) -> Any:
    """The PPO model at ``path`` on the CPU (:func:`~hvff_gym.policies.model_files.load_sb3`),
    cached per file and content (one load per process, a new one if the file is rewritten).

    The file is checked on every call (the cache holds only what was accepted before); the
    cached model is shared: its users must not train it.

    Raises:
        FileNotFoundError: if there is no file at ``path``.
        hvff_gym.policies.model_files.ModelFileError: if it may not be loaded (a shipped
            file that changed, or one that is not shipped and was not accepted).
    """
    checked = check_file(path, runs_code=True)
    key = (str(checked.path.resolve()), checked.sha256)
    model = _MODELS.get(key)
    if model is None:
        model = load_checked(checked)
        if len(_MODELS) >= _MAX_MODELS:
            del _MODELS[next(iter(_MODELS))]  # the oldest
        _MODELS[key] = model
    return model


# ------------------------------------------------------------------------------ the actor


class DeterministicActor:
    """An SB3 ``ActorCriticPolicy``'s deterministic action, without ``predict``'s overhead.

    ``model.predict(obs, deterministic=True)`` of a PPO model with a Gaussian policy is the
    Gaussian's mean, ``action_net(mlp_extractor.forward_actor(flatten(obs)))``, clipped to
    the action space; around a forward pass of about 0.05 ms it spends about 0.2 ms
    checking, converting and wrapping (a distribution object, a reshape, two copies). This
    computes the same mean with the same torch kernels (``F.linear`` is what ``nn.Linear``
    runs, ``torch.tanh`` / ``torch.relu`` what ``nn.Tanh`` / ``nn.ReLU`` run) on a
    preallocated input tensor under ``torch.no_grad``, so its actions are **bitwise**
    equal to ``predict``'s (``tests/bench/test_learned.py`` checks it over whole
    episodes of every shipped model).

    It holds the policy's parameter tensors, not copies: training the model in place (as
    an optimiser does) changes its actions too. A policy it cannot reproduce exactly (not
    a flat ``Box`` observation and action, a feature extractor other than
    ``FlattenExtractor``, squashed or state-dependent-noise actions, a non-Gaussian action
    distribution, a layer other than ``Linear``, ``Tanh`` and ``ReLU`` in the actor's
    MLP) falls back to ``model.predict``: :attr:`fast` says which.

    Args:
        model: An SB3 model with an ``ActorCriticPolicy`` (``PPO``, ``A2C``).
    """

    def __init__(self, model: Any) -> None:
        import torch

        # Weakly: actor_for() caches actors by policy, and a strong reference here would
        # keep every model ever acted with alive.
        self._model = weakref.ref(model)
        self._no_grad = torch.no_grad
        space = model.observation_space
        self.obs_dim = int(np.prod(space.shape)) if isinstance(space, spaces.Box) else 0
        self._low = np.asarray(model.action_space.low, dtype=np.float32)
        self._high = np.asarray(model.action_space.high, dtype=np.float32)
        self._layers = _functional_layers(model)
        self.fast = self._layers is not None
        """Whether actions come from the functional forward pass (else ``predict``)."""
        self._input = torch.zeros((1, self.obs_dim), dtype=torch.float32)
        self._input_np = self._input.numpy()  # shares memory with the tensor
        if self.fast:
            model.policy.set_training_mode(False)  # as predict() does; no layer here cares

    @property
    def model(self) -> Any:
        """The model (its users keep it alive)."""
        model = self._model()
        if model is None:
            raise RuntimeError("DeterministicActor: its model no longer exists")
        return model

    def forward(self, observation: np.ndarray) -> Any:
        """The Gaussian's mean for one observation, as a ``(1, action_dim)`` tensor.

        Raises:
            ValueError: if ``observation`` does not hold the model's ``obs_dim`` values.
        """
        obs = np.asarray(observation)
        if obs.size != self.obs_dim:
            raise ValueError(
                f"DeterministicActor: expected an observation of {self.obs_dim} values "
                f"(the model's observation space {self.model.observation_space.shape}), got "
                f"shape {obs.shape}"
            )
        # Rounds a float64 observation to float32 as predict()'s tensor.float() does.
        self._input_np[0] = obs.reshape(-1)
        with self._no_grad():
            h = self._input
            for fn, args in self._layers or ():
                h = fn(h, *args)
        return h

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The deterministic action (``float32``, clipped to the action space)."""
        if not self.fast:
            action, _ = self.model.predict(observation, deterministic=True)
            return np.asarray(action, dtype=np.float32)
        mean = self.forward(observation).numpy()[0]
        # np.clip's value for finite, nonzero bounds (the action space's), without its
        # per-call dtype checks (about 10 us).
        return np.minimum(np.maximum(mean, self._low), self._high)


def _functional_layers(model: Any) -> list[tuple[Callable[..., Any], tuple[Any, ...]]] | None:
    """The actor's forward pass as ``[(fn, args), ...]`` applied in turn to the input, or
    None if it cannot be reproduced exactly (see :class:`DeterministicActor`)."""
    import torch
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor

    policy = model.policy
    obs_space, act_space = model.observation_space, model.action_space
    if not (
        isinstance(policy, ActorCriticPolicy)
        and isinstance(obs_space, spaces.Box)
        and len(obs_space.shape) == 1
        and isinstance(act_space, spaces.Box)
        and len(act_space.shape) == 1
        and not policy.squash_output
        and not getattr(policy, "use_sde", False)
        and type(policy.action_dist) is DiagGaussianDistribution
        and type(policy.pi_features_extractor) is FlattenExtractor
        and type(policy.mlp_extractor) is MlpExtractor
        and isinstance(policy.action_net, torch.nn.Linear)
    ):
        return None
    layers: list[tuple[Callable[..., Any], tuple[Any, ...]]] = []
    linear = torch.nn.functional.linear
    for module in [*policy.mlp_extractor.policy_net, policy.action_net]:
        if type(module) is torch.nn.Linear:
            layers.append((linear, (module.weight, module.bias)))
        elif type(module) is torch.nn.Tanh:
            layers.append((torch.tanh, ()))
        elif type(module) is torch.nn.ReLU:
            layers.append((torch.relu, ()))
        else:
            return None
    return layers


_ACTORS: weakref.WeakKeyDictionary[Any, DeterministicActor] = weakref.WeakKeyDictionary()


def actor_for(model: Any) -> DeterministicActor:
    """The :class:`DeterministicActor` of ``model``, built once per policy object."""
    actor = _ACTORS.get(model.policy)
    if actor is None or actor._model() is not model:
        actor = _ACTORS[model.policy] = DeterministicActor(model)
    return actor


def deterministic_action(model: Any, observation: np.ndarray) -> np.ndarray:
    """``model.predict(observation, deterministic=True)`` for one observation, bitwise, at
    a fraction of its cost (:class:`DeterministicActor`)."""
    return actor_for(model)(observation)


# ------------------------------------------------------------------------------ SB3 policy


class ObservationNormalizer:
    """A frozen ``VecNormalize``'s ``normalize_obs`` for one flat observation.

    ``VecNormalize.normalize_obs`` deep-copies its input and recomputes the standard
    deviation on every call; this computes ``clip((obs - mean) / sqrt(var + eps), -c, c)``
    as ``float32`` with the same numpy operations (the square root taken once), so its
    output is bitwise the same.

    Args:
        vecnormalize: The unpickled ``VecNormalize`` (``training`` is set to False), or the
            :class:`~hvff_gym.policies.normalization.NormalizationStats` of a
            ``vecnormalize.json``.
    """

    def __init__(self, vecnormalize: Any) -> None:
        self.vecnormalize = vecnormalize
        vecnormalize.training = False
        rms: Any = getattr(vecnormalize, "obs_rms", None)
        self._exact = bool(vecnormalize.norm_obs) and hasattr(rms, "mean")
        if self._exact:
            self._mean = rms.mean
            self._std = np.sqrt(rms.var + vecnormalize.epsilon)
            # np.clip(z, -c, c) as numpy computes it for c > 0, without its per-call checks.
            clip = float(vecnormalize.clip_obs)
            if not clip > 0:
                self._exact = False
            self._low, self._high = np.float64(-clip), np.float64(clip)

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The normalised observation."""
        if not self._exact:  # a dict observation, or no normalisation: SB3's own
            return np.asarray(self.vecnormalize.normalize_obs(observation))
        z = (observation - self._mean) / self._std
        return np.minimum(np.maximum(z, self._low), self._high).astype(np.float32)


def vecnormalize_beside(model_path: Path) -> Path | None:
    """The statistics beside a model, if any: its ``vecnormalize.json`` (a shipped model's,
    data), else its ``vecnormalize.pkl`` (as ``baselines.train`` writes it, a pickle)."""
    for name in (NORMALIZATION_FILE, VECNORMALIZE_FILE):
        stats = model_path.with_name(name)
        if stats.exists():
            return stats
    return None


class SB3Policy:
    """A saved Stable-Baselines3 PPO model as a benchmark policy (deterministic actions).

    PPO: Schulman, Wolski, Dhariwal, Radford and Klimov (2017), "Proximal Policy
    Optimization Algorithms", arXiv:1707.06347; the implementation is Stable-Baselines3
    (Raffin et al. 2021, JMLR 22(268)). It acts on the env's observation alone.

    A model trained with ``normalize`` (``VecNormalize``) acts on normalised observations:
    when a ``vecnormalize.json`` (a shipped model's) or ``vecnormalize.pkl`` (as
    ``baselines.train`` writes it) lies beside the ``.zip``, its statistics normalise every
    observation first, frozen, as at evaluation. Both files are checked as the model is
    (:mod:`hvff_gym.policies.model_files`). Actions are
    ``model.predict(obs, deterministic=True)``'s, bitwise, computed by
    :class:`DeterministicActor` and :class:`ObservationNormalizer`.

    Args:
        path: The ``.zip`` written by ``model.save``.
        vecnormalize_path: The statistics to use instead of those beside the model (e.g. a
            checkpoint's ``model_vecnormalize_<steps>_steps.pkl``).

    Raises:
        FileNotFoundError: if ``vecnormalize_path`` is given but is not a file.
        hvff_gym.policies.model_files.ModelFileError: if a file may not be loaded.
    """

    information: ClassVar[Information] = "sensors"
    """It acts on the env's observation alone: the ranges, the goal, its own speeds."""
    planner: ClassVar[Planner] = "none"

    def __init__(self, path: str, vecnormalize_path: str | None = None) -> None:
        self.model = load_model(str(path))
        self.actor = actor_for(self.model)
        self.normalizer: Any = None
        """The ``VecNormalize`` (or ``NormalizationStats``) that normalises observations, or
        None."""
        self._normalize: ObservationNormalizer | None = None
        stats = (
            Path(vecnormalize_path)
            if vecnormalize_path is not None
            else vecnormalize_beside(Path(path))
        )
        if stats is not None and vecnormalize_path is not None and not stats.is_file():
            raise FileNotFoundError(f"SB3Policy: no VecNormalize statistics at {stats}")
        if stats is not None:
            self.normalizer = load_normalization(stats)
            self._normalize = ObservationNormalizer(self.normalizer)

    def model_input(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """What the network reads: the observation, normalised if the model trained so."""
        return observation if self._normalize is None else self._normalize(observation)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Nothing to forget: the model is feed-forward, and acts deterministically (``seed``
        is unused)."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """``model.predict(observation, deterministic=True)``, normalised first if trained so."""
        return self.actor(self.model_input(observation, info))
