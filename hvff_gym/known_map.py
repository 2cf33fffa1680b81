"""Deprecated: moved to :mod:`hvff_gym.envs.known_map`; this shim will be removed."""

from __future__ import annotations

import warnings

from hvff_gym.envs.known_map import KnownMap

__all__ = ["KnownMap"]

warnings.warn(
    "hvff_gym.known_map is deprecated: import KnownMap from hvff_gym.envs.known_map instead",
    DeprecationWarning,
    stacklevel=2,
)
