"""Deprecated: use :func:`hvff_gym.planning.search.cost_to_go` (the one compiled search core,
:mod:`hvff_gym.planning._search_kernel`). ``dijkstra_8`` stays for one release; this module
warns on import.
"""

from __future__ import annotations

import warnings

from hvff_gym.planning._compat import dijkstra_8

warnings.warn(
    "hvff_gym._field_kernel is deprecated; use hvff_gym.planning.search.cost_to_go",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["dijkstra_8"]
