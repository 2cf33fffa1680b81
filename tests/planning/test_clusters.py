"""Tests of hvff_gym.planning.clusters: the pair search and the groups it feeds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from hvff_gym.planning import clusters


def _scatter(seed: int, n: int = 60) -> list[Polygon]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x, y = rng.uniform(0.0, 10.0, 2)
        w, h = rng.uniform(0.05, 0.6, 2)
        out.append(box(x, y, x + w, y + h))
    return out


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("gap", [0.0, 0.3, 1.0])
def test_near_pairs_holds_every_pair_closer_than_the_gap_in_order(seed: int, gap: float) -> None:
    polys = _scatter(seed)
    pairs = clusters.near_pairs(polys, gap)
    assert pairs == sorted(set(pairs))
    assert all(i < j for i, j in pairs)
    close = {
        (i, j)
        for i, j in itertools.combinations(range(len(polys)), 2)
        if polys[i].distance(polys[j]) <= gap
    }
    assert close <= set(pairs)
    assert len(pairs) < len(polys) * (len(polys) - 1) // 2  # not every pair


def test_near_pairs_of_an_exact_gap_and_of_too_few() -> None:
    # Two unit boxes exactly 0.5 apart are a pair at gap 0.5 (rounding must not drop it).
    a, b = box(0.0, 0.0, 0.1, 0.1), box(0.6, 0.0, 0.7, 0.1)
    assert clusters.near_pairs([a, b], 0.5) == [(0, 1)]
    assert clusters.near_pairs([a, b], 0.49) == []
    assert clusters.near_pairs([a], 1.0) == []
    assert clusters.near_pairs([], 1.0) == []


@pytest.mark.parametrize("seed", range(5))
def test_obstacle_groups_are_those_of_every_pair(seed: int) -> None:
    polys = _scatter(seed)
    every = clusters.linked_components(len(polys), lambda i, j: polys[i].distance(polys[j]) < 0.5)
    assert clusters.obstacle_groups(polys, 0.5) == every
    assert any(len(g) > 1 for g in every)
