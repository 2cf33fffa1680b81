"""The Dynamic Window Approach of Fox, Burgard and Thrun (1997) on the robot's real limits.

- :mod:`~hvff_gym.policies.dwa.params`: :class:`DWAParams`, :class:`CarrotParams`;
- :mod:`~hvff_gym.policies.dwa.window`: the dynamic window of a differential drive, the
  free arc length ``dist(v, omega)`` and the stopping distance (admissibility);
- :mod:`~hvff_gym.policies.dwa.policy`: :class:`DWAPolicy` (``"dwa"``, sensors only) and
  :class:`DWAGlobalPolicy` (``"dwa-global"``, heading aimed at the known map's path);
- :mod:`~hvff_gym.policies.dwa.vo`: :class:`DWAVOPolicy` (``"dwa-vo"``, sensors only), DWA
  with a velocity-obstacle test on the moving clusters a
  :class:`~hvff_gym.policies.range_tracker.RangeTracker` follows in the ranges.
"""

from __future__ import annotations

from hvff_gym.policies.dwa.params import CarrotParams, DWAParams
from hvff_gym.policies.dwa.policy import DWAGlobalPolicy, DWAPolicy, DWAState
from hvff_gym.policies.dwa.vo import DWAVOPolicy, VOParams, VOState

__all__ = [
    "CarrotParams",
    "DWAGlobalPolicy",
    "DWAParams",
    "DWAPolicy",
    "DWAState",
    "DWAVOPolicy",
    "VOParams",
    "VOState",
]
