"""The Hybrid Virtual Force Field (HVFF) of the paper's Sections 4-5, one module per step.

- :mod:`~hvff_gym.policies.hvff.survey`: Step II, the areas prone to local minima: the
  pockets of the known obstacles and obstacle groups with their mouths ``p-p'``
  (:func:`find_pockets`), and the narrow openings (:func:`find_narrow_openings`);
- :mod:`~hvff_gym.policies.hvff.line_of_sight`: Step III, the trap test ``I_LS``
  (:func:`line_of_sight_index`, Section 4.1.2) and ``T_nso`` (:func:`narrow_opening_index`,
  Section 4.1.4.1);
- :mod:`~hvff_gym.policies.hvff.voc`: the Virtual Obstacle Concept, Step 5 of Section
  4.1.2.2 (:func:`place_virtual_obstacle`);
- :mod:`~hvff_gym.policies.hvff.vgc_greedy`: the Virtual Goal Concept as Section 4.1.4.2
  places the goals, a greedy chain around the obstacle in the way
  (:func:`greedy_virtual_goal_chain` on :class:`ObstaclePerimeters`);
- :mod:`~hvff_gym.policies.hvff.vgc`: the chain as the shortest path on the visibility
  graph of every known obstacle (:func:`virtual_goal_chain`, ``hvff``'s);
- :mod:`~hvff_gym.policies.hvff.policy`: Step V read literally,
  :class:`HVFFLiteralPolicy` (``"hvff-literal"``), VFF toward the greedy chain's virtual
  goals with the virtual obstacle's push, the trap tests made once at the start;
- :mod:`~hvff_gym.policies.hvff.step3` and :mod:`~hvff_gym.policies.hvff.extended`:
  :class:`HVFFPolicy` (``"hvff"``), Step II as a grid survey of the VFF field's minima,
  Step III re-checked along the way, a virtual obstacle that never seals the way, ``T_nso``
  from the way to the goal;
- :mod:`~hvff_gym.policies.hvff.plus`: :class:`HVFFPlusPolicy` (``"hvff+"``), re-planning
  from a stall with sensed obstacles (beyond the paper).
"""

from __future__ import annotations

from hvff_gym.policies.hvff.extended import HVFFExtensions, HVFFPolicy
from hvff_gym.policies.hvff.line_of_sight import (
    MouthCrossing,
    line_of_sight_index,
    mouth_crossings,
    narrow_opening_crossings,
    narrow_opening_index,
    pocket_containing,
)
from hvff_gym.policies.hvff.plus import HVFFPlusPolicy, StallParams
from hvff_gym.policies.hvff.policy import HVFFLiteralPolicy, HVFFParams, HVFFPlan
from hvff_gym.policies.hvff.survey import (
    NARROW_OPENING_MAX_DIAMETERS,
    NarrowOpening,
    Pocket,
    find_narrow_openings,
    find_pockets,
    obstacle_groups,
)
from hvff_gym.policies.hvff.vgc import VirtualGoalChain, virtual_goal_chain
from hvff_gym.policies.hvff.vgc_greedy import ObstaclePerimeters, greedy_virtual_goal_chain
from hvff_gym.policies.hvff.voc import Placement, VirtualObstacle, place_virtual_obstacle

__all__ = [
    "NARROW_OPENING_MAX_DIAMETERS",
    "HVFFExtensions",
    "HVFFLiteralPolicy",
    "HVFFParams",
    "HVFFPlan",
    "HVFFPlusPolicy",
    "HVFFPolicy",
    "MouthCrossing",
    "NarrowOpening",
    "ObstaclePerimeters",
    "Placement",
    "Pocket",
    "StallParams",
    "VirtualGoalChain",
    "VirtualObstacle",
    "find_narrow_openings",
    "find_pockets",
    "greedy_virtual_goal_chain",
    "line_of_sight_index",
    "mouth_crossings",
    "narrow_opening_crossings",
    "narrow_opening_index",
    "obstacle_groups",
    "place_virtual_obstacle",
    "pocket_containing",
    "virtual_goal_chain",
]
