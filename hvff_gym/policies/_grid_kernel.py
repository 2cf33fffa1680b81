"""Deprecated: moved to :mod:`hvff_gym.policies.vff._grid_kernel`; import it from there."""

from __future__ import annotations

import warnings

from hvff_gym.policies.vff._grid_kernel import update_grid

warnings.warn(
    "hvff_gym.policies._grid_kernel is deprecated: import update_grid from "
    "hvff_gym.policies.vff._grid_kernel",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["update_grid"]
