"""The Virtual Force Field (VFF) of the paper's Section 3.1, after Borenstein and Koren.

- :mod:`~hvff_gym.policies.vff.certainty_grid`: the certainty (histogram) grid the range
  readings build (Section 3.1.1), with its compiled beam traversal in
  :mod:`~hvff_gym.policies.vff._grid_kernel`;
- :mod:`~hvff_gym.policies.vff.params`: :class:`VFFParams`, on :class:`GridSteeringParams`
  (the certainty grid and steering limits VFH+ shares);
- :mod:`~hvff_gym.policies.vff.policy`: :class:`VFFPolicy` (``"vff"``), attraction (Models
  20-21), repulsion from the active window (Models 22-25) and the resultant that steers
  (Models 26-27), and the :class:`VFFState` of its last step.
"""

from __future__ import annotations

from hvff_gym.policies.vff.certainty_grid import CertaintyGrid
from hvff_gym.policies.vff.params import GridSteeringParams
from hvff_gym.policies.vff.policy import Vector, VFFParams, VFFPolicy, VFFState

__all__ = ["CertaintyGrid", "GridSteeringParams", "VFFParams", "VFFPolicy", "VFFState", "Vector"]
