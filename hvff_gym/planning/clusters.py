"""The one union-find: obstacles joined into clusters (touching) or groups (within a gap)."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union


def linked_components(
    n: int,
    linked: Callable[[int, int], bool],
    pairs: Iterable[tuple[int, int]] | None = None,
) -> list[tuple[int, ...]]:
    """The connected components of ``range(n)`` under the symmetric relation ``linked``.

    Union-find with path halving over every pair ``i < j`` (or only over ``pairs``, pairs
    ``i < j`` that include every linked one, e.g. :func:`near_pairs`). Components are sorted
    tuples, listed by their smallest member.
    """
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in itertools.combinations(range(n), 2) if pairs is None else pairs:
        if linked(i, j):
            parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted((tuple(sorted(g)) for g in groups.values()), key=min)


def near_pairs(polygons: Sequence[Polygon], gap_m: float) -> list[tuple[int, int]]:
    """The pairs ``(i, j)``, ``i < j``, of polygons whose bounding boxes, grown by ``gap_m``
    [m], overlap: a superset of the pairs closer than ``gap_m``, in
    ``itertools.combinations`` order (an STR tree of the boxes, not every pair). The boxes
    grow by a hair more than ``gap_m`` so that rounding cannot drop a pair."""
    if len(polygons) < 2:
        return []
    boxes = shapely.bounds(np.asarray(polygons, dtype=object))
    g = gap_m * (1.0 + 1e-9) + 1e-9
    grown = shapely.box(*(boxes + np.array([-g, -g, g, g])).T)
    near, other = shapely.STRtree(shapely.box(*boxes.T)).query(grown)
    keep = near < other
    return sorted(zip(near[keep].tolist(), other[keep].tolist(), strict=True))


def obstacle_groups(polygons: Sequence[Polygon], gap_m: float) -> list[tuple[int, ...]]:
    """Polygons grouped by gaps narrower than ``gap_m`` [m] (indices into ``polygons``).

    With ``gap_m`` the robot diameter, the robot cannot pass between members of a group.
    """
    return linked_components(
        len(polygons),
        lambda i, j: polygons[i].distance(polygons[j]) < gap_m,
        near_pairs(polygons, gap_m),
    )


def obstacle_clusters(polygons: Sequence[Polygon]) -> list[tuple[Polygon, tuple[int, ...]]]:
    """Groups of touching or overlapping polygons, each as ``(union polygon, indices)``.

    Indices refer to ``polygons``; clusters are sorted by their smallest index. Two bars that
    touch (the V of Fig. 3b) form one cluster. If members touch in single points only, their
    union is not one polygon; it is then taken after growing each member by 1 um.
    """
    out: list[tuple[Polygon, tuple[int, ...]]] = []
    for members in linked_components(
        len(polygons), lambda i, j: polygons[i].intersects(polygons[j])
    ):
        union = unary_union([polygons[i] for i in members])
        if union.geom_type != "Polygon":  # touching in one point only: keep it whole
            union = unary_union([polygons[i].buffer(1e-6) for i in members])
        out.append((union, members))
    return out
