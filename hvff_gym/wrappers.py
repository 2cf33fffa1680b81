"""Deprecated: moved to :mod:`hvff_gym.envs.wrappers`; this shim will be removed.

rl-zoo3 hyperparameter files name the wrapper by its path: write
``hvff_gym.envs.wrappers.ExploringStarts``.
"""

from __future__ import annotations

import warnings

from hvff_gym.envs.wrappers import ExploringStarts

__all__ = ["ExploringStarts"]

warnings.warn(
    "hvff_gym.wrappers is deprecated: import ExploringStarts from hvff_gym.envs.wrappers instead",
    DeprecationWarning,
    stacklevel=2,
)
