"""Deprecated: moved to :mod:`hvff_gym.workspace.procedural`; this shim will be removed."""

from __future__ import annotations

import warnings

from hvff_gym.workspace.procedural import (
    BAR_THICKNESS_M,
    PASSAGE_MARGIN_M,
    GenerationError,
    ProceduralParams,
    generate_workspace,
    is_solvable,
)

__all__ = [
    "BAR_THICKNESS_M",
    "PASSAGE_MARGIN_M",
    "GenerationError",
    "ProceduralParams",
    "generate_workspace",
    "is_solvable",
]

warnings.warn(
    "hvff_gym.procedural is deprecated: import from hvff_gym.workspace.procedural "
    "(or hvff_gym) instead",
    DeprecationWarning,
    stacklevel=2,
)
