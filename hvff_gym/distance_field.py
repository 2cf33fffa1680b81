"""Deprecated: use :mod:`hvff_gym.planning.distance_field`, whose
:class:`~hvff_gym.planning.distance_field.GoalDistanceField` takes a
:class:`~hvff_gym.planning.scene.Scene` (``workspace.scene()``) and a goal. This module keeps
the old workspace-taking class for one release and warns on import.
"""

from __future__ import annotations

import warnings

from hvff_gym.planning._compat import GoalDistanceField
from hvff_gym.planning.distance_field import DEFAULT_FIELD_CELL_M

warnings.warn(
    "hvff_gym.distance_field is deprecated; use hvff_gym.planning.distance_field "
    "(GoalDistanceField(workspace.scene(), goal_xy))",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["DEFAULT_FIELD_CELL_M", "GoalDistanceField"]
