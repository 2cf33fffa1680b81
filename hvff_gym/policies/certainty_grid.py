"""Deprecated: moved to :mod:`hvff_gym.policies.vff.certainty_grid`; import it from there."""

from __future__ import annotations

import warnings

from hvff_gym.policies.vff.certainty_grid import CertaintyGrid

warnings.warn(
    "hvff_gym.policies.certainty_grid is deprecated: import CertaintyGrid from "
    "hvff_gym.policies.vff (or hvff_gym.policies.vff.certainty_grid)",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["CertaintyGrid"]
