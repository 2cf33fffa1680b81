"""The one line-of-sight trap definition: what certifies a trap workspace and what the
procedural generator demands of the trap it places.

This is the paper's index ``I_LS = 1`` (Section 4.1.2.1) made objective: the robot (a disc)
drives the start-goal segment until it touches an obstacle; it is trapped if at that moment
its centre is inside the convex hull of the touched cluster of obstacles
(:func:`~hvff_gym.planning.clusters.obstacle_clusters`), i.e. in a concavity that an
attractive-repulsive potential cannot slide out of sideways. Field walls are not part of a
cluster, so pockets closed only by a wall are not seen (the test errs toward "no trap").

HVFF's own ``I_LS``
(:func:`hvff_gym.policies.hvff.line_of_sight.line_of_sight_index`) asks a related
but different question of the robot's current position: does the segment to the goal cross
the mouth of a known pocket (a group of obstacles closer than a robot diameter)?
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely.geometry import LineString, Point

from hvff_gym.planning.clusters import obstacle_clusters
from hvff_gym.planning.scene import Point2, Scene


@dataclass(frozen=True)
class LineOfSightTrap:
    """A concave trap on the line of sight, as the robot would meet it driving straight.

    Attributes:
        contact_xy: Where the robot centre is when the robot, driving the straight
            start-goal segment, first touches an obstacle [m].
        travel_in_pocket_m: Length of that straight drive inside the convex hull of the
            touched cluster of obstacles [m]: how deep into the concavity the robot has gone
            when it is stopped (0 would mean a convex face).
        obstacle_indices: Indices (into ``scene.obstacles``) of the touched cluster.
    """

    contact_xy: Point2
    travel_in_pocket_m: float
    obstacle_indices: tuple[int, ...]


def line_of_sight_trap(scene: Scene, start_xy: Point2, goal_xy: Point2) -> LineOfSightTrap | None:
    """The concave trap a robot driving straight from ``start_xy`` to ``goal_xy`` runs into.

    Returns:
        ``None`` if the straight drive is collision-free or ends against a convex face.
    """
    start = (float(start_xy[0]), float(start_xy[1]))
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    line = LineString([start, goal])
    r = scene.robot_radius_m
    clusters = obstacle_clusters(scene.obstacles)
    best_s = math.inf
    best_k = -1
    for k, (poly, _) in enumerate(clusters):
        hit = line.intersection(poly.buffer(r))
        if hit.is_empty:
            continue
        s = min(line.project(Point(c)) for g in getattr(hit, "geoms", [hit]) for c in g.coords)
        if s < best_s:
            best_s, best_k = s, k
    if best_k < 0:
        return None
    contact = line.interpolate(best_s)
    poly, members = clusters[best_k]
    hull = poly.convex_hull
    if not hull.contains(contact):
        return None
    approach = LineString([start, (contact.x, contact.y)])
    return LineOfSightTrap(
        contact_xy=(contact.x, contact.y),
        travel_in_pocket_m=approach.intersection(hull).length,
        obstacle_indices=members,
    )
