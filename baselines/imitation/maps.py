"""Training maps beyond ``HVFF-Random-v0``: procedural workspaces crossed by staggered walls.

``hvff_gym.generate_workspace`` draws at most one wall with gaps per workspace; a student
trained on those alone passes one gap and then stalls between the third and fourth of
SPSet04's staggered walls. :func:`add_staggered_walls` composes a harder family from a
procedural workspace: 2-4 parallel walls from field wall to field wall between start and
goal, each with 1-2 gaps (1.1-1.5 m), the gaps of consecutive walls at least
``min_gap_offset_m`` apart along the wall (so every corridor between two walls must be
driven along), corridors 1.8-4 m wide, a few blocks in the corridors. The base
workspace's obstacles that come too close to a wall are dropped. A draw is kept only if it
passes the shipped workspaces' solvability check (a grid path at 0.25 m margin on the grid
that errs toward blocked, as ``hvff_gym.workspace.procedural`` checks its own draws).

:class:`StaggeredNavigationEnv` is ``HVFF-Random-v0`` whose every workspace is so composed
(deterministic per ``reset(seed=...)``, like the base env). Nothing here was tuned on a
Table 2 workspace: the ranges above are the procedural generator's own (gap widths from
its ``min_gap_m`` upward, bar thickness 0.3 m) widened to thicker walls and more of them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from hvff_gym import Workspace
from hvff_gym.envs.random_nav import RandomNavigationEnv
from hvff_gym.planning.search import path_exists

PASSAGE_MARGIN_M = 0.25
"""Clearance beyond the robot radius of the solvability check [m] (the procedural
generator's and the shipped workspaces' own)."""

CHECK_CELL_M = 0.1
"""Grid cell of the solvability check [m] (the procedural generator's)."""


@dataclass(frozen=True)
class StaggeredParams:
    """What :func:`add_staggered_walls` draws.

    Attributes:
        walls: ``(min, max)`` walls, inclusive; fewer when start and goal are too close
            along the axis across the walls.
        gaps: ``(min, max)`` gaps per wall, inclusive.
        gap_width_m: ``(min, max)`` gap width [m].
        thickness_m: ``(min, max)`` wall thickness [m].
        corridor_m: ``(min, max)`` clear width between consecutive walls [m].
        min_gap_offset_m: Least distance along the wall between a gap and every gap of the
            previous wall [m].
        blocks_per_corridor: ``(min, max)`` convex blocks in each corridor.
        endpoint_clearance_m: Least distance from start and goal to a wall [m].
        obstacle_clearance_m: Base obstacles closer than this to a wall are dropped [m].
        max_attempts: Wall draws before giving up (the base workspace is then returned).
    """

    walls: tuple[int, int] = (2, 4)
    gaps: tuple[int, int] = (1, 2)
    gap_width_m: tuple[float, float] = (1.1, 1.5)
    thickness_m: tuple[float, float] = (0.3, 0.4)
    corridor_m: tuple[float, float] = (1.8, 4.0)
    min_gap_offset_m: float = 3.0
    blocks_per_corridor: tuple[int, int] = (0, 2)
    endpoint_clearance_m: float = 0.75
    obstacle_clearance_m: float = 1.0
    max_attempts: int = 30

    def __post_init__(self) -> None:
        for name in ("walls", "gaps", "blocks_per_corridor"):
            lo, hi = getattr(self, name)
            if not (isinstance(lo, int) and isinstance(hi, int) and 0 <= lo <= hi):
                raise ValueError(
                    f"StaggeredParams.{name} must be (min, max) ints with "
                    f"0 <= min <= max, got {getattr(self, name)!r}"
                )
        if self.gaps[0] < 1 or self.walls[0] < 1:
            raise ValueError(
                f"StaggeredParams: walls and gaps need min >= 1, got walls "
                f"{self.walls!r}, gaps {self.gaps!r}"
            )
        for name in ("gap_width_m", "thickness_m", "corridor_m"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
                raise ValueError(
                    f"StaggeredParams.{name} must be (min, max) with "
                    f"0 < min <= max, got {getattr(self, name)!r}"
                )
        if not self.max_attempts >= 1:
            raise ValueError(
                f"StaggeredParams.max_attempts must be >= 1, got {self.max_attempts!r}"
            )


def _wall_positions(
    rng: np.random.Generator, lo: float, hi: float, n: int, p: StaggeredParams
) -> list[float] | None:
    """``n`` wall centre lines in ``[lo, hi]``, corridors within ``p.corridor_m``."""
    t_max = p.thickness_m[1]
    for _ in range(20):
        widths = rng.uniform(*p.corridor_m, n - 1) + t_max
        span = float(widths.sum())
        if span > hi - lo:
            continue
        first = rng.uniform(lo, hi - span)
        return [float(first)] + [float(first + w) for w in np.cumsum(widths)]
    return None


def _gaps(
    rng: np.random.Generator, length_m: float, previous: list[float], p: StaggeredParams
) -> list[tuple[float, float]] | None:
    """Gap intervals along a wall of ``length_m``, away from the ``previous`` wall's gaps."""
    n = int(rng.integers(p.gaps[0], p.gaps[1] + 1))
    for _ in range(30):
        centres = np.sort(rng.uniform(1.0, length_m - 1.0, n))
        widths = rng.uniform(*p.gap_width_m, n)
        if n > 1 and np.min(np.diff(centres)) < 2.0 + widths.max():
            continue
        if previous and min(abs(c - q) for c in centres for q in previous) < p.min_gap_offset_m:
            continue
        return [
            (float(c - 0.5 * w), float(c + 0.5 * w)) for c, w in zip(centres, widths, strict=True)
        ]
    return None


def _draw_walls(
    rng: np.random.Generator, ws: Workspace, p: StaggeredParams
) -> list[Polygon] | None:
    """One draw of walls (and corridor blocks) for ``ws``; None if it does not fit."""
    w, h = ws.size_m
    s, g = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    horizontal = abs(g[1] - s[1]) >= abs(g[0] - s[0])  # walls across the longer leg
    axis = 1 if horizontal else 0
    length = w if horizontal else h
    clear = p.endpoint_clearance_m + 0.5 * p.thickness_m[1]
    lo = min(s[axis], g[axis]) + clear
    hi = max(s[axis], g[axis]) - clear
    n = int(rng.integers(p.walls[0], p.walls[1] + 1))
    positions = None
    while n >= 1 and positions is None:
        positions = _wall_positions(rng, lo, hi, n, p) if hi > lo else None
        n -= 1 if positions is None else 0
    if positions is None:
        return None
    polys: list[Polygon] = []
    previous: list[float] = []
    for pos in positions:
        gaps = _gaps(rng, length, previous, p)
        if gaps is None:
            return None
        previous = [0.5 * (a + b) for a, b in gaps]
        half = 0.5 * rng.uniform(*p.thickness_m)
        edges = [0.0] + [e for gap in gaps for e in gap] + [length]
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a < 0.3:
                return None
            polys.append(
                box(a, pos - half, b, pos + half)
                if horizontal
                else box(pos - half, a, pos + half, b)
            )
    for a, b in itertools.pairwise(positions):
        for _ in range(int(rng.integers(p.blocks_per_corridor[0], p.blocks_per_corridor[1] + 1))):
            along = rng.uniform(1.0, length - 1.0)
            across = 0.5 * (a + b) + rng.uniform(-0.15, 0.15) * (b - a)
            bw, bd = rng.uniform(0.6, 1.0), min(rng.uniform(0.5, 0.8), 0.3 * (b - a))
            polys.append(
                box(along - 0.5 * bw, across - 0.5 * bd, along + 0.5 * bw, across + 0.5 * bd)
                if horizontal
                else box(across - 0.5 * bd, along - 0.5 * bw, across + 0.5 * bd, along + 0.5 * bw)
            )
    return polys


def _vertices(poly: Polygon) -> list[list[float]]:
    coords = np.round(shapely.get_coordinates(poly.exterior)[:-1], 3)
    return [[float(x), float(y)] for x, y in coords]


def add_staggered_walls(
    base: Workspace, rng: np.random.Generator | int, params: StaggeredParams | None = None
) -> Workspace:
    """``base`` crossed by staggered walls with gaps between its start and goal.

    Args:
        base: A workspace (a procedural one: ``hvff_gym.generate_workspace``).
        rng: A generator to draw from, or an int seed.
        params: What to draw.

    Returns:
        A solvable workspace named ``<base>-staggered``, or ``base`` itself when no draw in
        ``params.max_attempts`` is solvable (or start and goal leave no room for a wall).
    """
    p = params if params is not None else StaggeredParams()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    base_polys = [o.polygon for o in base.obstacles]
    for attempt in range(1, p.max_attempts + 1):
        walls = _draw_walls(gen, base, p)
        if walls is None:
            continue
        union = shapely.union_all(walls)
        kept = [q for q in base_polys if q.distance(union) >= p.obstacle_clearance_m]
        description = (
            f"{base.name} (baselines.imitation.maps.add_staggered_walls, attempt "
            f"{attempt}): {len(walls)} wall pieces and blocks added, "
            f"{len(base_polys) - len(kept)} of the base obstacles dropped. "
            f"{base.description}"
        )
        data: dict[str, Any] = base.to_dict()
        data.update(
            name=f"{base.name}-staggered",
            description=description,
            obstacles=[{"vertices": _vertices(q), "known": True} for q in kept + walls],
        )
        try:
            ws = Workspace.from_dict(data, source=f"<{base.name}-staggered>")
            if path_exists(
                ws.scene(),
                (ws.start.x, ws.start.y),
                (ws.goal.x, ws.goal.y),
                cell_m=CHECK_CELL_M,
                margin_m=PASSAGE_MARGIN_M,
                approx="under",
            ):
                return ws
        except ValueError:  # a block on the start or goal, or no free cell there
            continue
    return base


class StaggeredNavigationEnv(RandomNavigationEnv):
    """``HVFF-Random-v0`` on procedural workspaces crossed by staggered walls.

    Every ``reset`` draws the procedural workspace as ``RandomNavigationEnv`` does, then
    :func:`add_staggered_walls` with a generator seeded by ``info["workspace_seed"]``; so
    ``reset(seed=k)`` always gives the same map. Arguments are ``RandomNavigationEnv``'s
    plus ``staggered`` (a :class:`StaggeredParams`).

    Notes:
        Overrides ``RandomNavigationEnv._next_workspace`` (the one hook that chooses the
        next workspace), so that everything derived from it (known map, world, distance
        field, failed-reset restore) follows as for the base env. ``unknown_fraction``
        applies to the composed map, walls included (chosen with the map's seed, as the
        base env chooses).
    """

    def __init__(self, *args: Any, staggered: StaggeredParams | None = None, **kwargs: Any) -> None:
        self.staggered = staggered if staggered is not None else StaggeredParams()
        self.composed = 0
        """Workspaces that received walls (the rest kept the base map)."""
        super().__init__(*args, **kwargs)

    def _next_workspace(self) -> Workspace:
        # The walls are added to the fully known base map and the env's unknown fraction is
        # applied to the composed one (walls included): add_staggered_walls rebuilds every
        # obstacle as known, so a partial base map would lose its unknown ones.
        fraction, self.unknown_fraction = self.unknown_fraction, 0.0
        try:
            workspace = super()._next_workspace()
        finally:
            self.unknown_fraction = fraction
        ws = add_staggered_walls(
            workspace, np.random.default_rng([self.workspace_seed, 0x57A6]), self.staggered
        )
        self.composed += ws is not workspace
        return self._partial_map(ws, self.workspace_seed)
