"""Tests of hvff_gym.planning.graph_search and the VisibilityGraph queries built on it: the
lazy search and the dense one give the chain of a brute-force reference (every node pair
tested with shapely, then the dense Dijkstra), node for node, on random maps with and
without exact ties."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from hvff_gym.planning import visibility
from hvff_gym.planning.graph_search import dense_shortest_chain, shortest_chain
from hvff_gym.planning.visibility import VisibilityGraph


def lattice_boxes(rng: np.random.Generator, k: int) -> list[Polygon]:
    """``k`` unit-ish boxes on a 1 m lattice: symmetric layouts, so equal-length ways abound."""
    cells = rng.permutation(64)[:k]
    return [box(1.5 + c % 8, 1.5 + c // 8, 2.0 + c % 8, 2.0 + c // 8) for c in cells]


def random_polygons(rng: np.random.Generator, k: int) -> list[Polygon]:
    """``k`` random convex polygons (they may overlap)."""
    out = []
    for _ in range(k):
        cx, cy = rng.uniform(1.0, 9.0, 2)
        m = int(rng.integers(3, 7))
        a = np.sort(rng.uniform(0.0, 2.0 * math.pi, m))
        r = rng.uniform(0.2, 0.8)
        hull = shapely.convex_hull(
            shapely.multipoints(np.column_stack((cx + r * np.cos(a), cy + r * np.sin(a))))
        )
        if isinstance(hull, Polygon) and hull.area > 0.01:
            out.append(hull)
    return out


class Reference:
    """Brute force: every node pair and every end-node segment tested with shapely, then the
    dense search (the code that ran before the lazy one)."""

    def __init__(self, graph: VisibilityGraph) -> None:
        self.graph = graph
        nodes = graph.nodes
        n = len(nodes)
        self.weights = np.full((n, n), np.inf)
        np.fill_diagonal(self.weights, 0.0)
        i, j = np.triu_indices(n, k=1)
        segments = shapely.linestrings(np.stack((nodes[i], nodes[j]), axis=1))
        ok = ~shapely.intersects(graph.free_space.blocked, segments)
        lengths = np.hypot(*(nodes[i[ok]] - nodes[j[ok]]).T)
        self.weights[i[ok], j[ok]] = lengths
        self.weights[j[ok], i[ok]] = lengths

    def path(
        self, a: tuple[float, float], b: tuple[float, float]
    ) -> tuple[tuple[float, float], ...] | None:
        fs, nodes = self.graph.free_space, self.graph.nodes
        if fs.is_visible(a, b):
            return (a, b)
        if len(nodes) == 0:
            return None
        ia = np.flatnonzero(fs.visible_from(a, nodes, targets_clear=True))
        ib = np.flatnonzero(fs.visible_from(b, nodes, targets_clear=True))
        if len(ia) == 0 or len(ib) == 0:
            return None
        len_a = np.hypot(*(nodes[ia] - np.asarray(a)).T)
        len_b = np.hypot(*(nodes[ib] - np.asarray(b)).T)
        chain = dense_shortest_chain(self.weights, ia, len_a, ib, len_b)
        if chain is None:
            return None
        return (a, *((float(nodes[c, 0]), float(nodes[c, 1])) for c in chain), b)


def queries(
    rng: np.random.Generator, count: int
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Random start-goal pairs in the 10 m field, some on the lattice's symmetric points."""
    out = []
    for k in range(count):
        if k % 3 == 0:  # lattice points: ways around boxes tie exactly
            a = (float(rng.integers(1, 10)), float(rng.integers(1, 10)))
            b = (float(rng.integers(1, 10)), float(rng.integers(1, 10)))
        else:
            a = (float(rng.uniform(0.3, 9.7)), float(rng.uniform(0.3, 9.7)))
            b = (float(rng.uniform(0.3, 9.7)), float(rng.uniform(0.3, 9.7)))
        out.append((a, b))
    return out


@pytest.mark.parametrize("lazy", [False, True], ids=["dense", "lazy"])
@pytest.mark.parametrize("seed", range(6))
def test_chains_match_the_brute_force_reference(
    seed: int, lazy: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if lazy:
        monkeypatch.setattr(visibility, "DENSE_NODES", 0)
    rng = np.random.default_rng(seed)
    polys = (
        lattice_boxes(rng, 8 + 2 * seed) if seed % 2 == 0 else random_polygons(rng, 6 + 2 * seed)
    )
    radius = 0.15 if seed % 3 else 0.2
    found = ties = 0
    for d in (2.0 * radius, radius):
        graph = VisibilityGraph(polys, (10.0, 10.0), radius, clearance_m=d)
        reference = Reference(graph)
        for a, b in queries(rng, 20):
            want = reference.path(a, b)
            got = graph.shortest_path(a, b)
            assert got == want, (seed, d, a, b)
            found += want is not None and len(want) > 2
            ties += a[0].is_integer()
    assert found >= 8  # the maps make the search work: chains through nodes, not only (a, b)
    assert ties >= 8


def test_lazy_search_tests_a_fraction_of_the_pairs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(visibility, "DENSE_NODES", 0)
    rng = np.random.default_rng(7)
    graph = VisibilityGraph(random_polygons(rng, 30), (10.0, 10.0), 0.1, clearance_m=0.2)
    n = len(graph.nodes)
    path = graph.shortest_path((0.3, 0.3), (9.7, 9.7))
    assert path is not None and len(path) > 2
    assert graph._pairs_matrix is not None
    tested = int((graph._pairs_matrix != 0).sum())
    assert 0 < tested < 0.5 * n * (n - 1) / 2


def test_edge_lengths_match_shapely_on_every_pair() -> None:
    rng = np.random.default_rng(3)
    graph = VisibilityGraph(lattice_boxes(rng, 20), (10.0, 10.0), 0.25)
    nodes = graph.nodes
    i, j = np.triu_indices(len(nodes), k=1)
    want = ~shapely.intersects(
        graph.free_space.blocked, shapely.linestrings(np.stack((nodes[i], nodes[j]), axis=1))
    )
    got = np.isfinite(graph.edge_lengths()[i, j])
    np.testing.assert_array_equal(got, want)
    assert graph.num_edges == int(want.sum())


def test_shortest_chain_without_nodes_or_way() -> None:
    nodes = np.zeros((0, 2))
    never = lambda *args: np.zeros(len(args[0]), dtype=bool)  # noqa: E731
    assert shortest_chain(nodes, (0.0, 0.0), (1.0, 1.0), never, never, never) is None
    two = np.array([[1.0, 0.0], [2.0, 0.0]])
    assert shortest_chain(two, (0.0, 0.0), (3.0, 0.0), never, never, never) is None
