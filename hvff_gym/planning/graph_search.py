"""One-source shortest chains on a visibility graph whose edges are tested only when needed.

:class:`~hvff_gym.planning.visibility.VisibilityGraph` used to test every node pair at
construction (``n^2`` segment tests) and then search the dense matrix. A query needs far
fewer: :func:`shortest_chain` tests an edge only when the search could use it, in two passes.

1. **A bound.** A* from the query's start toward its goal (the straight-line distance is the
   heuristic), with the edges into a node tested only when the node is taken from the open
   set, cheapest first: the length ``L`` of a shortest way (or none: then there is none).
2. **The chain.** The Dijkstra that :class:`VisibilityGraph` has always run (settling nodes
   in the order of their distance, lowest node number first among equal ones; ties within
   :data:`TIE_M` broken as the all-pairs Floyd-Warshall before it broke them, see
   :func:`tie_prefers`), on the nodes of the ellipse ``|a - v| + |v - b| <= L +``
   :data:`PRUNE_SLACK_M` only, and again lazily: a node's distance is computed when it is
   first taken from the open set, from the nodes settled before it, cheapest way first.

Why the chain is the same as the dense search's, node for node:

* A node whose every way in is longer than ``L + PRUNE_SLACK_M - |v - b|`` can neither lie
  on a shortest way nor tie with one (a tie is within ``TIE_M``, a million times less than
  the slack); leaving it out changes no distance that the chain or a tie reads.
* The dense search's distance of a node is a fold over the ways in from the nodes settled
  before it, in settle order (a way replaces the current one if shorter by more than
  ``TIE_M``, and a way within ``TIE_M`` is decided by :func:`tie_prefers`). Split the ways
  in at a gap wider than ``2 * TIE_M`` above the shortest visible one: a way above the gap
  never replaces or ties one below it, and any way below replaces one above outright, so the
  fold over the ways below the gap, in settle order, is the whole fold. Only those are
  tested. A node's distance is a lower bound until then (its cheapest way in, visible or
  not), so the node taken next is the one the dense search would settle next.
* A settled node's later ways out are folded into an open node's distance at once (and
  tested) only if they could replace it or tie with it, as the dense search does.

``tests/planning/test_graph_search.py`` compares the chains with the dense search on random
maps, ties included.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

TIE_M = 1e-12
"""Ways to a node whose lengths differ by less than this [m] are ties (float noise)."""

PRUNE_SLACK_M = 1e-6
"""Slack [m] above the bound ``L`` within which a node is kept for the chain's pass: far
above float noise and above ``TIE_M`` times any number of nodes, far below any way that is
really longer."""

_BEST_SLACK_M = 1e-9  # the dense search stops once no open node can beat the best by this

PairsVisible = Callable[[npt.NDArray[np.intp], npt.NDArray[np.intp]], npt.NDArray[np.bool_]]
"""``(us, vs) -> visible``: whether each node pair ``(us[k], vs[k])`` sees each other."""
EndVisible = Callable[[npt.NDArray[np.intp]], npt.NDArray[np.bool_]]
"""``(vs) -> visible``: whether a query's start (or goal) sees each node of ``vs``."""


def shortest_chain(
    nodes: npt.NDArray[np.float64],
    a: tuple[float, float],
    b: tuple[float, float],
    pairs_visible: PairsVisible,
    a_visible: EndVisible,
    b_visible: EndVisible,
) -> list[int] | None:
    """The node chain of the shortest way from ``a`` through ``nodes`` ``(n, 2)`` to ``b``,
    or None if there is none (see the module docstring).

    ``pairs_visible``, ``a_visible`` and ``b_visible`` test the edges; the caller caches
    them (each is asked about a pair at most a few times).
    """
    n = len(nodes)
    if n == 0:
        return None
    len_a = np.hypot(*(nodes - np.asarray(a)).T)
    to_b = np.hypot(*(nodes - np.asarray(b)).T)
    bound = _astar_length(nodes, len_a, to_b, pairs_visible, a_visible, b_visible)
    if not math.isfinite(bound):
        return None
    limit = bound + PRUNE_SLACK_M
    keep = np.flatnonzero(len_a + to_b <= limit)  # ascending: node order is kept

    def sub_pairs(us: npt.NDArray[np.intp], vs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
        return pairs_visible(keep[us], keep[vs])

    def sub_a(vs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
        return a_visible(keep[vs])

    def sub_b(vs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
        return b_visible(keep[vs])

    chain = _dijkstra(nodes[keep], len_a[keep], to_b[keep], limit, sub_pairs, sub_a, sub_b)
    return None if chain is None else [int(keep[c]) for c in chain]


def dense_shortest_chain(
    weights: npt.NDArray[np.float64],
    sources: npt.NDArray[np.intp],
    source_m: npt.NDArray[np.float64],
    targets: npt.NDArray[np.intp],
    target_m: npt.NDArray[np.float64],
) -> list[int] | None:
    """The same chain as :func:`shortest_chain`, on a graph whose edges are all known: the
    dense edge lengths ``weights`` (``inf``: no edge), the nodes the start sees
    (``sources``, at ``source_m``) and those the goal sees (``targets``, at ``target_m``).

    Dijkstra from the one source, stopped once no open node can beat the best way found,
    ties broken by :func:`tie_prefers`; then, among the targets whose ways are exactly as
    long, the lowest first node, then the lowest last node (Floyd-Warshall's ``argmin``).
    """
    n = weights.shape[0]
    dist = np.full(n, np.inf)
    dist[sources] = source_m
    pred = np.full(n, -1, dtype=np.int64)
    root = np.full(n, -1, dtype=np.int64)
    root[sources] = sources
    exit_m = np.full(n, np.inf)
    exit_m[targets] = target_m
    pick = dist.copy()  # the open nodes' distances, inf once closed (what argmin reads)
    beat = dist.copy()  # the same, -inf once closed (what a relaxation must beat)
    best = np.inf
    while True:
        u = int(np.argmin(pick))
        du = float(pick[u])
        if du == np.inf or du > best + _BEST_SLACK_M:
            break
        pick[u] = np.inf
        beat[u] = -np.inf
        best = min(best, du + float(exit_m[u]))
        alt = du + weights[u]
        better = alt < beat - TIE_M
        tied = np.flatnonzero((alt < beat + TIE_M) & ~better)
        for v in tied:
            better[v] = tie_prefers(float(alt[v]), u, int(v), dist, pred, root)
        if better.any():
            dist[better] = alt[better]
            pick[better] = alt[better]
            beat[better] = alt[better]
            pred[better] = u
            root[better] = root[u]
    total = dist[targets] + target_m
    if not np.isfinite(total).any():
        return None
    tied = targets[total == total.min()]
    last = int(min(tied, key=lambda j: (int(root[j]), int(j))))
    chain = [last]
    while pred[chain[-1]] >= 0:
        chain.append(int(pred[chain[-1]]))
    return chain[::-1]


def _cheapest_visible(
    values: npt.NDArray[np.float64],
    visible: Callable[[npt.NDArray[np.intp]], npt.NDArray[np.bool_]],
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.bool_], int]:
    """Test ``values``' ways cheapest first until one is visible and every way within
    ``2 * TIE_M`` steps above it is tested too (the fold's "below the gap").

    Returns ``(order, seen, stop)``: ``order`` sorts ``values`` ascending; ``seen[k]`` is
    whether way ``order[k]`` is visible, for ``k < stop`` (the ways tested); ``stop`` is 0
    if none is visible.
    """
    order = np.argsort(values, kind="stable")
    seen = np.zeros(len(order), dtype=bool)
    lo, chunk = 0, 4
    first = -1
    while lo < len(order):
        hi = min(lo + chunk, len(order))
        seen[lo:hi] = visible(order[lo:hi])
        hit = np.flatnonzero(seen[lo:hi])
        if hit.size:
            first = lo + int(hit[0])
            lo = hi
            break
        lo, chunk = hi, 2 * chunk
    if first < 0:
        return order, seen, 0
    stop = first + 1
    sorted_values = values[order]
    while stop < len(order) and sorted_values[stop] - sorted_values[stop - 1] <= 2.0 * TIE_M:
        stop += 1
    if stop > lo:
        seen[lo:stop] = visible(order[lo:stop])
    return order, seen, stop


def _ways_visible(
    k: npt.NDArray[np.intp],
    w: int,
    done: npt.NDArray[np.intp],
    with_start: bool,
    pairs_visible: PairsVisible,
    a_visible: EndVisible,
) -> npt.NDArray[np.bool_]:
    """Whether ways ``k`` into node ``w`` are visible: way 0 from the start if
    ``with_start``, the others from the settled nodes ``done`` in order."""
    if with_start:
        out = np.zeros(len(k), dtype=bool)
        init = k == 0
        if init.any():
            out[init] = a_visible(np.array([w], dtype=np.intp))
        rest = k[~init] - 1
        if rest.size:
            out[~init] = pairs_visible(done[rest], np.full(rest.size, w, dtype=np.intp))
        return out
    return pairs_visible(done[k], np.full(len(k), w, dtype=np.intp))


def _astar_length(
    nodes: npt.NDArray[np.float64],
    len_a: npt.NDArray[np.float64],
    to_b: npt.NDArray[np.float64],
    pairs_visible: PairsVisible,
    a_visible: EndVisible,
    b_visible: EndVisible,
) -> float:
    """The length of a shortest way from the start to the goal, or ``inf``: lazy A*."""
    n = len(nodes)
    g = np.full(n, np.inf)
    key = len_a.copy()  # a lower bound of g until verified
    verified = np.zeros(n, dtype=bool)
    closed = np.zeros(n, dtype=bool)
    f = key + to_b
    settled = np.empty(n, dtype=np.intp)
    scanned = np.zeros(n, dtype=np.intp)  # settled nodes whose ways in to a node are known
    count = 0
    best = np.inf
    while True:
        w = int(np.argmin(f))
        if not f[w] < best:
            break
        if not verified[w]:
            # The ways in from nodes settled before an earlier, failed look are all hidden.
            first = int(scanned[w])
            done = settled[first:count]
            values = g[done] + np.hypot(*(nodes[done] - nodes[w]).T)
            if first == 0:
                values = np.concatenate(([len_a[w]], values))
            scanned[w] = count

            def visible(
                k: npt.NDArray[np.intp],
                w: int = w,
                done: npt.NDArray[np.intp] = done,
                with_start: bool = first == 0,
            ) -> npt.NDArray[np.bool_]:
                return _ways_visible(k, w, done, with_start, pairs_visible, a_visible)

            order, seen, stop = _cheapest_visible(values, visible)
            if stop:
                g[w] = key[w] = values[order[int(np.argmax(seen))]]
                verified[w] = True
            else:
                key[w] = np.inf
            f[w] = key[w] + to_b[w]
            continue
        closed[w] = True
        f[w] = np.inf
        settled[count] = w
        count += 1
        if g[w] + to_b[w] < best and b_visible(np.array([w], dtype=np.intp))[0]:
            best = g[w] + to_b[w]
        alt = g[w] + np.hypot(*(nodes[w] - nodes).T)
        unverified = ~closed & ~verified
        key[unverified] = np.minimum(key[unverified], alt[unverified])
        cand = np.flatnonzero(~closed & verified & (alt < g))
        if cand.size:
            up = cand[pairs_visible(np.full(cand.size, w, dtype=np.intp), cand)]
            g[up] = key[up] = alt[up]
        f[unverified] = key[unverified] + to_b[unverified]
        if cand.size:
            f[cand] = key[cand] + to_b[cand]
    return float(best)


def _dijkstra(
    nodes: npt.NDArray[np.float64],
    len_a: npt.NDArray[np.float64],
    to_b: npt.NDArray[np.float64],
    limit: float,
    pairs_visible: PairsVisible,
    a_visible: EndVisible,
    b_visible: EndVisible,
) -> list[int] | None:
    """The dense search's chain (see the module docstring), on the nodes given."""
    n = len(nodes)
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    root = np.full(n, -1, dtype=np.int64)
    key = np.where(len_a + to_b <= limit, len_a, np.inf)  # lower bounds until verified
    verified = np.zeros(n, dtype=bool)
    closed = np.zeros(n, dtype=bool)
    pick = key.copy()  # key, inf once closed
    settled = np.empty(n, dtype=np.intp)
    scanned = np.zeros(n, dtype=np.intp)  # as in _astar_length
    count = 0
    exits: dict[int, bool] = {}
    best = np.inf
    while True:
        w = int(np.argmin(pick))
        kw = float(pick[w])
        if kw == np.inf or kw > best + _BEST_SLACK_M:
            break
        if not verified[w]:
            # A failed fold found every way in hidden: only the nodes settled since count.
            first = int(scanned[w])
            scanned[w] = count
            if _fold(
                w,
                first,
                nodes,
                len_a,
                to_b,
                limit,
                settled[:count],
                dist,
                pred,
                root,
                pairs_visible,
                a_visible,
            ):
                verified[w] = True
                key[w] = dist[w]
            else:
                key[w] = np.inf
            pick[w] = key[w]
            continue
        closed[w] = True
        pick[w] = np.inf
        settled[count] = w
        count += 1
        dw = float(dist[w])
        out = dw + float(to_b[w])
        if out <= best:
            exits[w] = bool(b_visible(np.array([w], dtype=np.intp))[0])
            if exits[w]:
                best = min(best, out)
        alt = dw + np.hypot(*(nodes[w] - nodes).T)
        ok = ~closed & (alt + to_b <= limit)
        unverified = ok & ~verified
        key[unverified] = np.minimum(key[unverified], alt[unverified])
        pick[unverified] = key[unverified]
        cand = np.flatnonzero(ok & verified & (alt < dist + TIE_M))
        if cand.size:
            seen = pairs_visible(np.full(cand.size, w, dtype=np.intp), cand)
            for v in cand[seen].tolist():
                av = float(alt[v])
                if av < dist[v] - TIE_M or tie_prefers(av, w, v, dist, pred, root):
                    dist[v] = key[v] = pick[v] = av
                    pred[v] = w
                    root[v] = root[w]
    if best == np.inf:
        return None
    targets = np.array([u for u, ok in exits.items() if ok], dtype=np.intp)
    total = dist[targets] + to_b[targets]
    tied = targets[total == total.min()]
    last = int(min(tied.tolist(), key=lambda j: (int(root[j]), int(j))))
    chain = [last]
    while pred[chain[-1]] >= 0:
        chain.append(int(pred[chain[-1]]))
    return chain[::-1]


def _fold(
    w: int,
    first: int,
    nodes: npt.NDArray[np.float64],
    len_a: npt.NDArray[np.float64],
    to_b: npt.NDArray[np.float64],
    limit: float,
    settled: npt.NDArray[np.intp],
    dist: npt.NDArray[np.float64],
    pred: npt.NDArray[np.int64],
    root: npt.NDArray[np.int64],
    pairs_visible: PairsVisible,
    a_visible: EndVisible,
) -> bool:
    """Set node ``w``'s distance, predecessor and first node to the dense search's fold over
    the ways in from the start and from the ``settled`` nodes (in settle order); False if no
    way in is visible (``w`` then stays unreached). ``first > 0``: an earlier fold over the
    start and ``settled[:first]`` found every way hidden, so only the later ones are looked at.
    """
    done = settled[first:]
    values = dist[done] + np.hypot(*(nodes[done] - nodes[w]).T)
    if first == 0:
        values = np.concatenate(([len_a[w]], values))
    ways = np.flatnonzero(values + to_b[w] <= limit)  # with the start: 0 is its way
    dist[w], pred[w], root[w] = np.inf, -1, -1
    if ways.size == 0:
        return False

    def visible(k: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
        return _ways_visible(ways[k], w, done, first == 0, pairs_visible, a_visible)

    order, seen, stop = _cheapest_visible(values[ways], visible)
    if stop == 0:
        return False
    below = np.sort(ways[order[:stop][seen[:stop]]])  # settle order; the start's way first
    for k in below.tolist():
        value = float(values[k])
        if first == 0 and k == 0:  # the start's way is the state before any relaxation
            dist[w], pred[w], root[w] = value, -1, w
            continue
        u = int(done[k - 1 if first == 0 else k])
        if value < dist[w] - TIE_M or tie_prefers(value, u, w, dist, pred, root):
            dist[w], pred[w], root[w] = value, u, root[u]
    return True


def tie_prefers(
    alt_m: float,
    u: int,
    v: int,
    dist: npt.NDArray[np.float64],
    pred: npt.NDArray[np.int64],
    root: npt.NDArray[np.int64],
) -> bool:
    """Whether the way to ``v`` through ``u`` (``alt_m`` long) beats ``v``'s current way,
    their lengths within :data:`TIE_M`, as Floyd-Warshall decided: between ways from the
    same first node, the one whose highest-numbered node not shared with the other is lower
    wins (Floyd-Warshall keeps the way found first, i.e. through the lowest intermediate
    nodes); ways from different first nodes compare by length, then by the first node's
    number."""
    if alt_m >= dist[v] + TIE_M:
        return False
    if root[u] != root[v]:
        return bool((alt_m, int(root[u])) < (float(dist[v]), int(root[v])))

    def inner(k: int) -> set[int]:
        out = set()
        while k >= 0 and k != root[v]:
            out.add(k)
            k = int(pred[k])
        return out

    new, old = inner(u), inner(int(pred[v]))
    differ = new ^ old
    return bool(differ) and max(differ) in old
