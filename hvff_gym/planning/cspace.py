"""Configuration space of the robot centre: inflated obstacles, clearance, segment tests.

:func:`inflated_obstacles` is the C-space obstacle region: every obstacle and wall grown by
the robot radius (plus a margin). A robot centre strictly outside it keeps more than the
margin of clearance to everything.
"""

from __future__ import annotations

import functools

import shapely
from shapely.geometry import LineString, Point, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from hvff_gym.planning.scene import Point2, Scene


def inflated_obstacles(scene: Scene, margin_m: float = 0.0) -> BaseGeometry:
    """The C-space obstacle region for the robot centre.

    The union of every obstacle buffered by ``robot_radius_m + margin_m`` and of the band
    within that distance of the four walls (extended one metre outside the field, so the
    region also covers everything outside it).

    Args:
        scene: The scene.
        margin_m: Extra clearance beyond the robot radius [m]; may be negative down to minus
            the robot radius (a smaller robot).

    Raises:
        ValueError: if ``robot_radius_m + margin_m`` is negative.
    """
    grow = scene.robot_radius_m + margin_m
    if grow < 0.0:
        raise ValueError(
            f"margin_m={margin_m!r} shrinks the robot below zero radius "
            f"(robot radius {scene.robot_radius_m:g} m); use margin_m >= "
            f"{-scene.robot_radius_m:g}"
        )
    w, h = scene.size_m
    outer = box(-grow - 1.0, -grow - 1.0, w + grow + 1.0, h + grow + 1.0)
    parts: list[BaseGeometry] = []
    if 2.0 * grow < min(w, h):
        parts.append(outer.difference(box(grow, grow, w - grow, h - grow)))
    else:
        parts.append(outer)
    parts.extend(p.buffer(grow) if grow > 0.0 else p for p in scene.obstacles)
    return unary_union(parts)


@functools.lru_cache(maxsize=64)
def blocked_region(scene: Scene, margin_m: float = 0.0) -> BaseGeometry:
    """:func:`inflated_obstacles`, prepared for fast repeated queries and cached per
    ``(scene, margin_m)``. Do not modify it."""
    region = inflated_obstacles(scene, margin_m)
    shapely.prepare(region)
    return region


def segment_clear(scene: Scene, a: Point2, b: Point2, margin_m: float = 0.0) -> bool:
    """Whether the robot centre can drive the segment ``a -> b`` keeping ``margin_m`` beyond
    its radius from every obstacle and wall (outside :func:`blocked_region`)."""
    return not blocked_region(scene, margin_m).intersects(LineString([a, b]))


def clearance_m(scene: Scene, point: Point2) -> float:
    """Distance from ``point`` to the nearest obstacle or wall [m] (0 inside an obstacle)."""
    x, y = point
    w, h = scene.size_m
    best = min(x, y, w - x, h - y)
    p = Point(x, y)
    for poly in scene.obstacles:
        best = min(best, poly.distance(p))
    return max(best, 0.0)


def segment_crosses_obstacle(scene: Scene, p0: Point2, p1: Point2, inflate_m: float = 0.0) -> bool:
    """Whether the straight segment ``p0 -> p1`` meets an obstacle (touching counts).

    Args:
        scene: The scene.
        p0: Segment start ``(x, y)`` [m].
        p1: Segment end ``(x, y)`` [m].
        inflate_m: Grow the obstacles by this much first [m]; ``0`` tests the bare polygons
            (the paper's line of sight), ``scene.robot_radius_m`` tests whether the robot
            could drive the segment. Walls are not included.
    """
    seg = LineString([p0, p1]) if p0 != p1 else Point(p0)
    return any(
        (poly.buffer(inflate_m) if inflate_m > 0.0 else poly).intersects(seg)
        for poly in scene.obstacles
    )
