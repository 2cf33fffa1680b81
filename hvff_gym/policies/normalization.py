"""A frozen ``VecNormalize``'s statistics as data: ``vecnormalize.json``.

SB3 saves ``VecNormalize`` with ``pickle`` (``vecnormalize.pkl``), and unpickling runs any
code the file holds. The shipped models carry their statistics as JSON instead (written by
``python -m baselines.ship`` from the run's pickle): :class:`NormalizationStats` holds what
acting needs (and the reward statistics, so that nothing of the pickle is lost) and
normalises an observation as ``VecNormalize.normalize_obs`` does, bitwise.

The file (format :data:`NORMALIZATION_FORMAT`)::

    {"format": "hvff-vecnormalize/1", "norm_obs": true, "norm_reward": true,
     "clip_obs": 10.0, "clip_reward": 10.0, "gamma": 0.99, "epsilon": 1e-08,
     "obs_rms": {"mean": [...], "var": [...], "count": 300008.0001},
     "ret_rms": {"mean": 0.2, "var": 1.6, "count": 300000.0001}}

JSON keeps every float64 exactly (Python writes the shortest repr that reads back the same).
Importing this module imports neither torch nor stable-baselines3.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

NORMALIZATION_FILE = "vecnormalize.json"
"""Beside a shipped model: its ``VecNormalize`` statistics as JSON."""

NORMALIZATION_FORMAT = "hvff-vecnormalize/1"
"""The ``format`` of :data:`NORMALIZATION_FILE`."""

_SETTINGS = ("clip_obs", "clip_reward", "gamma", "epsilon")


@dataclass
class NormalizationStats:
    """A ``VecNormalize`` frozen for evaluation, without the pickle.

    Its attributes are ``VecNormalize``'s names, so :class:`~hvff_gym.policies.sb3.
    ObservationNormalizer` reads either.

    Attributes:
        norm_obs: Whether observations are normalised.
        norm_reward: Whether rewards were normalised in training (recorded only).
        clip_obs: Normalised observations are clipped to ``[-clip_obs, clip_obs]``.
        clip_reward: As ``VecNormalize``'s (recorded only).
        gamma: As ``VecNormalize``'s (recorded only).
        epsilon: Added to the variance before its square root.
        obs_rms: The observations' running mean, variance (float64 arrays) and count.
        ret_rms: The returns' running mean, variance and count (recorded only).
        training: Always False: the statistics are frozen (``VecNormalize``'s flag).
    """

    norm_obs: bool
    norm_reward: bool
    clip_obs: float
    clip_reward: float
    gamma: float
    epsilon: float
    obs_rms: RunningStats
    ret_rms: RunningStats
    training: bool = False

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """``VecNormalize.normalize_obs(obs)`` for a flat observation, bitwise: ``clip((obs -
        mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` as ``float32`` (a copy of ``obs``
        if ``norm_obs`` is False)."""
        if not self.norm_obs:
            return np.array(obs, copy=True)
        rms = self.obs_rms
        z = (obs - rms.mean) / np.sqrt(rms.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    # ------------------------------------------------------------------ conversions

    @classmethod
    def from_vecnormalize(cls, vecnormalize: Any) -> NormalizationStats:
        """The statistics of an (unpickled) ``VecNormalize``.

        Raises:
            ValueError: for a dict observation space (per-key statistics), not supported.
        """
        if not hasattr(vecnormalize.obs_rms, "mean"):
            raise ValueError(
                "NormalizationStats: a VecNormalize with per-key statistics (a dict "
                "observation space) is not supported; keep its vecnormalize.pkl"
            )
        return cls(
            norm_obs=bool(vecnormalize.norm_obs),
            norm_reward=bool(vecnormalize.norm_reward),
            clip_obs=float(vecnormalize.clip_obs),
            clip_reward=float(vecnormalize.clip_reward),
            gamma=float(vecnormalize.gamma),
            epsilon=float(vecnormalize.epsilon),
            obs_rms=RunningStats.of(vecnormalize.obs_rms),
            ret_rms=RunningStats.of(vecnormalize.ret_rms),
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON document (see the module docstring)."""
        return {
            "format": NORMALIZATION_FORMAT,
            "norm_obs": self.norm_obs,
            "norm_reward": self.norm_reward,
            **{k: getattr(self, k) for k in _SETTINGS},
            "obs_rms": self.obs_rms.to_dict(),
            "ret_rms": self.ret_rms.to_dict(),
        }

    @classmethod
    def from_dict(cls, doc: Any, where: str) -> NormalizationStats:
        """Inverse of :meth:`to_dict`; ``where`` (the file) prefixes every error.

        Raises:
            ValueError: naming the file, the field, the value and what was expected.
        """
        if not isinstance(doc, dict) or doc.get("format") != NORMALIZATION_FORMAT:
            got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
            raise ValueError(
                f"{where}: format: expected {NORMALIZATION_FORMAT!r}, got {got!r}; write the "
                f"file with NormalizationStats.save (python -m baselines.ship does)"
            )
        missing = [
            k for k in ("norm_obs", "norm_reward", *_SETTINGS, "obs_rms", "ret_rms") if k not in doc
        ]
        if missing:
            raise ValueError(f"{where}: missing field(s) {', '.join(missing)}")
        for key in ("norm_obs", "norm_reward"):
            if not isinstance(doc[key], bool):
                raise ValueError(f"{where}: {key}: expected true or false, got {doc[key]!r}")
        settings = {k: _number(doc[k], f"{where}: {k}") for k in _SETTINGS}
        if not (settings["clip_obs"] > 0 and settings["epsilon"] >= 0):
            raise ValueError(
                f"{where}: clip_obs must be > 0 and epsilon >= 0, got {settings['clip_obs']!r} "
                f"and {settings['epsilon']!r}"
            )
        return cls(
            norm_obs=doc["norm_obs"],
            norm_reward=doc["norm_reward"],
            clip_obs=settings["clip_obs"],
            clip_reward=settings["clip_reward"],
            gamma=settings["gamma"],
            epsilon=settings["epsilon"],
            obs_rms=RunningStats.from_dict(doc["obs_rms"], f"{where}: obs_rms"),
            ret_rms=RunningStats.from_dict(doc["ret_rms"], f"{where}: ret_rms"),
        )

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_dict` as JSON to ``path``."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return path


@dataclass
class RunningStats:
    """SB3's ``RunningMeanStd`` as data: ``mean`` and ``var`` (float64, an array for
    observations, a scalar array for returns) and ``count``."""

    mean: np.ndarray
    var: np.ndarray
    count: float

    @classmethod
    def of(cls, rms: Any) -> RunningStats:
        """The statistics of a ``RunningMeanStd``."""
        return cls(
            np.array(rms.mean, dtype=np.float64), np.array(rms.var, dtype=np.float64), rms.count
        )

    def to_dict(self) -> dict[str, Any]:
        """``{"mean", "var", "count"}`` (arrays as nested lists, scalars as numbers)."""
        return {"mean": self.mean.tolist(), "var": self.var.tolist(), "count": float(self.count)}

    @classmethod
    def from_dict(cls, doc: Any, where: str) -> RunningStats:
        """Inverse of :meth:`to_dict`.

        Raises:
            ValueError: naming ``where``, the field and the value.
        """
        if not isinstance(doc, dict) or sorted(doc) != ["count", "mean", "var"]:
            raise ValueError(f"{where}: expected {{'mean', 'var', 'count'}}, got {doc!r}")
        arrays = {}
        for key in ("mean", "var"):
            try:
                arrays[key] = np.array(doc[key], dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{where}.{key}: expected numbers, got {doc[key]!r}") from None
            if not np.all(np.isfinite(arrays[key])):
                raise ValueError(f"{where}.{key}: not finite: {doc[key]!r}")
        if arrays["mean"].shape != arrays["var"].shape:
            raise ValueError(
                f"{where}: mean has shape {arrays['mean'].shape} but var "
                f"{arrays['var'].shape}; they must match"
            )
        if np.any(arrays["var"] < 0):
            raise ValueError(f"{where}.var: a variance is negative: {doc['var']!r}")
        return cls(arrays["mean"], arrays["var"], _number(doc["count"], f"{where}.count"))


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    return float(value)
