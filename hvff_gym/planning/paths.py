"""Polylines: length and greedy shortcut smoothing in the C-space."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from shapely.geometry import LineString

from hvff_gym.planning.cspace import blocked_region
from hvff_gym.planning.scene import Point2, Scene


def path_length(path: Sequence[Point2]) -> float:
    """Length of a polyline [m]."""
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(path)))


def smooth_path(scene: Scene, path: Sequence[Point2], margin_m: float = 0.0) -> list[Point2]:
    """Shorten a polyline by greedy shortcuts that keep ``margin_m`` of clearance.

    From each kept vertex the path jumps to the farthest later vertex reachable by a
    straight leg outside the C-space region at ``margin_m`` (tried from the end backward, so
    about ``len(path)`` segment tests per kept vertex). The result stays within the input's
    vertices, so it is near, not at, the continuous shortest path (a few per cent longer on
    a 0.05 m grid path). A chord of a monotone polyline is monotone, so monotonicity is
    preserved. Legs of the input that are themselves blocked are kept.
    """
    if len(path) <= 2:
        return list(path)
    region = blocked_region(scene, margin_m)

    def clear(a: Point2, b: Point2) -> bool:
        return not region.intersects(LineString([a, b]))

    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not clear(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return out
