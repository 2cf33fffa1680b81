"""The Virtual Goal Concept (Sections 4.1.3-4.1.4.2) as a shortest path: ``hvff``'s chain.

:func:`virtual_goal_chain` reads a :class:`~hvff_gym.planning.visibility.VisibilityGraph` of the
inflated known obstacles (walls included). A shortest path on it meets every condition of
Section 4.1.4.2's chain at once: each virtual goal is next to an obstacle vertex at
clearance ``d`` (a node of the graph), each sees the one before it, the first sees the real
goal (``V_rg``, the path's edges), and the robot sees the last one placed (``V_mr = 0``, the
path's first edge). Being shortest, it needs no virtual goal that could be skipped. But it
is a global plan over every known obstacle, not the paper's construction, which backtracks
greedily around the obstacle in the way
(:func:`~hvff_gym.policies.hvff.vgc_greedy.greedy_virtual_goal_chain`, ``hvff-literal``'s);
``hvff`` uses this one with ``HVFFExtensions.shortest_chain`` (the default).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from hvff_gym.planning.visibility import Point2, VisibilityGraph


@dataclass(frozen=True)
class VirtualGoalChain:
    """Virtual goals leading the robot around the known obstacles (Section 4.1.4.2).

    Attributes:
        robot: The robot position the chain starts from [m].
        goal: The real goal [m].
        virtual_goals: The virtual goals in the order the robot visits them (the last one
            placed by the paper's backtracking first); empty if the goal is in sight.
        clearance_m: The clearance ``d`` every virtual goal keeps from every known obstacle
            and wall [m].
    """

    robot: Point2
    goal: Point2
    virtual_goals: tuple[Point2, ...]
    clearance_m: float

    @property
    def path(self) -> tuple[Point2, ...]:
        """``(robot, *virtual_goals, goal)``."""
        return (self.robot, *self.virtual_goals, self.goal)

    @property
    def length_m(self) -> float:
        """Length of :attr:`path` [m]."""
        return float(sum(math.dist(a, b) for a, b in itertools.pairwise(self.path)))


def virtual_goal_chain(
    graph: VisibilityGraph, robot: Sequence[float], goal: Sequence[float]
) -> VirtualGoalChain | None:
    """The virtual goals of Section 4.1.4.2 from ``robot`` to ``goal``, or ``None``.

    Backtracking from the goal (Step 3), each virtual goal is placed next to a vertex of the
    obstacle in the way at clearance ``d`` (Step 4), visible from the one before it (``V_rg``),
    until the robot sees the last one placed (``V_mr = 0``). The shortest path on ``graph``
    meets each condition (see the module docstring). ``None`` if the graph joins no path,
    e.g. the goal is walled off at the graph's clearance; a graph with a smaller
    ``clearance_m`` (down to the robot radius) may then find one.
    """
    path = graph.shortest_path(robot, goal)
    if path is None:
        return None
    return VirtualGoalChain(
        robot=path[0], goal=path[-1], virtual_goals=tuple(path[1:-1]), clearance_m=graph.clearance_m
    )
