"""Seeded trap families: one generator per failure class of issue 12, for ``--procedural``.

Each family builds a :class:`~hvff_gym.Workspace` (public API only) around one way in which
HVFF's start-only trap test misses a local minimum of the VFF field, and keeps it only if
the oracle can solve it: a grid path at the oracle's margin
(:data:`hvff_gym.planning.DEFAULT_MARGIN_M`) on the grid that errs toward blocked
(``approx="under"``), so "solvable" is certain. Every obstacle of these families is known:
they measure what the a-priori map lets HVFF do, not sensing (``--unknown-fraction`` hides a
share of it; the partial-map families below are drawn partially known).

Families (the issue's class numbers):

* ``convex`` (1): a long bar met face-on, the goal straight behind it;
* ``gap-wall`` (1, **held out**): a wall across the field whose only gap lies off the line
  of sight;
* ``wall-corner`` (2): a bar touching a side wall (with a lip: a U closed by the field
  wall), the line of sight meeting it near the corner;
* ``split-u`` (3): a U of three separate bars with gaps of 1-1.8 robot diameters at its
  corners;
* ``deflect`` (4): a convex box on the line of sight that deflects VFF into a U beside it;
* ``dead-end`` (5): the robot starts in a dead-end corridor 1.2 m wide closed toward the goal;
* ``frame-clip`` (6): a U whose arm the line of sight clips just below its tip, so it
  enters the pocket without crossing the mouth ``p-p'``;
* ``narrow`` (7): a wall with one narrow opening (2-3 robot diameters), on or off the line of
  sight;
* ``procedural``: :func:`hvff_gym.generate_workspace` at the given difficulty;
* ``mixed``: one of the above (held-out ones only on held-out seeds), drawn per seed;
* ``unknown-clutter`` and ``unknown-trap`` (:mod:`hvff_gym.bench.families_partial`): the
  paper's partially known maps, the structure known and the clutter not, or the reverse.
  Not in :data:`DEFAULT_FAMILIES` nor in ``mixed``, so those draw the maps they always drew.
* ``moving-<family>`` (every family above but ``mixed`` and the partial ones) and ``moving``
  (``mixed``'s map): the static map that family draws for the seed, unchanged, plus
  ``round(1 + 4 * difficulty)`` moving obstacles at 0.15 to ``0.15 + 0.35 * difficulty`` m/s
  (:func:`hvff_gym.workspace.moving_procedural.with_moving_obstacles`, same seed; a lane
  across the start-goal line, a reflecting velocity and a random walk in turn). Not in
  :data:`DEFAULT_FAMILIES` nor in ``mixed`` either. ``hvff-bench --procedural 200
  --procedural-seed 1000000 --families moving`` runs 200 held-out moving maps.

Held-out split (never tune on it): every seed ``>= HELD_OUT_SEED_MIN`` of every family, and
the whole ``gap-wall`` family (:data:`HELD_OUT_FAMILIES`). Tuning uses seeds below it of
:data:`TUNING_FAMILIES`.

Fields are 16 x 16 m or 12 x 10 m (as the maintainers' held-out maps), robot 0.5 m. Each
map is drawn in a canonical frame (start low, goal high) and then mirrored and, on a square
field, transposed at random, so no family has a preferred side.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon, box

from hvff_gym import GenerationError, ProceduralParams, Workspace, generate_workspace
from hvff_gym.planning import DEFAULT_MARGIN_M
from hvff_gym.planning.scene import Scene
from hvff_gym.planning.search import path_exists
from hvff_gym.workspace.partial import base_name

HELD_OUT_SEED_MIN = 10**6
"""Seeds from here on are the held-out split of every family: never tune on them."""

ROBOT_DIAMETER_M = 0.5
"""Robot diameter of every family map [m] (the maintainers' held-out maps use 0.5 m)."""

BAR_M = 0.3
"""Thickness of every bar [m]."""

FIELDS_M: tuple[tuple[float, float], ...] = ((16.0, 16.0), (12.0, 10.0))
"""The two field sizes (W, H) [m]."""

SOLVE_CELL_M = 0.05
"""Grid cell of the solvability check [m]: fine enough for the 1.2 m dead-end corridor."""

MAX_ATTEMPTS = 60
"""Draws per family map before :func:`family_workspace` gives up."""

Box = tuple[float, float, float, float]
Draw = tuple[list[Polygon], tuple[float, float], tuple[float, float], str]
"""Obstacles, start, goal and a one-line note, in the canonical frame."""


def _uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A uniform draw in ``[lo, hi]``; ``lo`` if the range is empty (a small field)."""
    return float(rng.uniform(lo, hi)) if hi > lo else lo


def _bar(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    """An axis-aligned bar over ``[x0, x1] x [y0, y1]`` (either order)."""
    return box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


def _u(
    cx: float,
    y_mouth: float,
    width_m: float,
    depth_m: float,
    gap_m: float = 0.0,
    opening: str = "down",
) -> list[Polygon]:
    """A U of three bars, inner width ``width_m``, arms ``depth_m`` long, opening down (or up)
    at ``y_mouth``; ``gap_m > 0`` leaves that gap at both corners (separate bars)."""
    sign = 1.0 if opening == "down" else -1.0
    half = 0.5 * width_m
    y_back = y_mouth + sign * depth_m
    back = _bar(cx - half - BAR_M + gap_m, y_back, cx + half + BAR_M - gap_m, y_back + sign * BAR_M)
    arm_end = y_back - sign * gap_m
    left = _bar(cx - half - BAR_M, y_mouth, cx - half, arm_end)
    right = _bar(cx + half, y_mouth, cx + half + BAR_M, arm_end)
    return [back, left, right]


def _draw_convex(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    length = _uniform(rng, 5.0, 7.0) + 3.0 * d
    cx = 0.5 * w + _uniform(rng, -1.0, 1.0)
    y = 0.5 * h + _uniform(rng, -0.8, 0.8)
    x0 = min(max(cx - 0.5 * length, 1.2), w - 1.2 - length)
    gx = x0 + 0.5 * length + _uniform(rng, -0.25, 0.25) * length
    start = (gx + _uniform(rng, -0.6, 0.6), _uniform(rng, 1.2, y - 2.5))
    goal = (gx, _uniform(rng, y + 2.0, h - 1.2))
    return [_bar(x0, y, x0 + length, y + BAR_M)], start, goal, f"bar {length:.1f} m face-on"


def _draw_gap_wall(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    y = 0.5 * h + _uniform(rng, -1.0, 1.0)
    gap = _uniform(rng, 1.6, 2.4) - 0.4 * d
    gx = _uniform(rng, 0.5 * w - 1.5, 0.5 * w + 1.5)
    side = rng.choice([-1.0, 1.0])
    off = _uniform(rng, 2.5, 3.5) + 1.0 * d
    g0 = min(max(gx + side * off - 0.5 * gap, 1.0), w - 1.0 - gap)
    walls = [_bar(0.0, y, g0, y + BAR_M), _bar(g0 + gap, y, w, y + BAR_M)]
    start = (gx + _uniform(rng, -0.5, 0.5), _uniform(rng, 1.2, y - 2.5))
    goal = (gx, _uniform(rng, y + 2.0, h - 1.2))
    return walls, start, goal, f"wall with a {gap:.2f} m gap {off:.1f} m off the line of sight"


def _draw_wall_corner(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    length = _uniform(rng, 5.0, 7.0) + 1.5 * d
    length = min(length, w - 2.5)
    y = 0.5 * h + _uniform(rng, -0.8, 0.8)
    obstacles = [_bar(0.0, y, length, y + BAR_M)]
    lip = rng.uniform() < 0.4
    if lip:  # a U closed by the field wall, its lip a separate bar (no group, no pocket)
        depth = _uniform(rng, 1.2, 2.0) + 1.0 * d
        gap = _uniform(rng, 0.55, 0.9)
        obstacles.append(_bar(length - BAR_M, y - depth, length, y - gap))
    start = (_uniform(rng, 0.3, 0.7) * length, _uniform(rng, 1.2, y - 2.8))
    goal = (_uniform(rng, 0.8, 0.3 * length), _uniform(rng, y + 2.0, h - 1.2))
    return (
        obstacles,
        start,
        goal,
        f"bar {length:.1f} m on a side wall" + (" with a lip" if lip else ""),
    )


def _draw_split_u(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    width = _uniform(rng, 2.5, 4.0)
    depth = _uniform(rng, 1.8, 2.5) + 1.0 * d
    gap = ROBOT_DIAMETER_M * _uniform(rng, 1.0, 1.8 - 0.6 * d)
    cx = 0.5 * w + _uniform(rng, -1.5, 1.5)
    y_mouth = 0.5 * h - 0.5 * depth + _uniform(rng, -0.8, 0.8)
    start = (cx + _uniform(rng, -0.4, 0.4) * width, _uniform(rng, 1.2, y_mouth - 1.5))
    goal = (cx + _uniform(rng, -0.3, 0.3) * width, _uniform(rng, y_mouth + depth + 1.5, h - 1.2))
    return _u(cx, y_mouth, width, depth, gap), start, goal, f"U of bars, {gap:.2f} m gaps"


def _draw_deflect(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    cx = 0.5 * w + _uniform(rng, -1.0, 1.0)
    start = (cx, _uniform(rng, 1.2, 2.0))
    goal = (cx + _uniform(rng, -0.3, 0.3), h - _uniform(rng, 1.2, 2.0))
    side = rng.choice([-1.0, 1.0])
    by = start[1] + _uniform(rng, 2.0, 3.0)
    half = _uniform(rng, 0.8, 1.3)
    # The box sits a little off the line toward the U's side, so VFF slides off it that way.
    bx = cx - side * _uniform(rng, 0.15, 0.35)
    blocker = _bar(bx - half, by, bx + half, by + _uniform(rng, 0.6, 1.0))
    width = _uniform(rng, 2.2, 3.0)
    depth = _uniform(rng, 1.8, 2.4) + 0.8 * d
    ux = bx + side * (half + 0.3 + 0.5 * width + _uniform(rng, 0.0, 0.5))
    u = _u(ux, by + _uniform(rng, 1.0, 1.8), width, depth)
    return [blocker, *u], start, goal, "box on the line of sight, U beside it"


def _draw_dead_end(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    inner = 1.2
    length = _uniform(rng, 2.5, 3.5) + 1.0 * d
    cx = 0.5 * w + _uniform(rng, -2.0, 2.0)
    y0 = _uniform(rng, 2.5, 3.5)
    half = 0.5 * inner
    walls = [
        _bar(cx - half - BAR_M, y0, cx - half, y0 + length),
        _bar(cx + half, y0, cx + half + BAR_M, y0 + length),
        _bar(cx - half - BAR_M, y0 + length, cx + half + BAR_M, y0 + length + BAR_M),
    ]
    start = (cx + _uniform(rng, -0.05, 0.05), y0 + length - _uniform(rng, 0.8, 1.2))
    goal = (cx + _uniform(rng, -2.5, 2.5), _uniform(rng, y0 + length + 2.0, h - 1.2))
    return walls, start, goal, f"start in a 1.2 m dead-end corridor {length:.1f} m long"


def _draw_frame_clip(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    width = _uniform(rng, 2.5, 3.5)
    depth = _uniform(rng, 2.0, 2.8) + 0.8 * d
    cx = 0.5 * w + _uniform(rng, -1.0, 1.0)
    y_mouth = 0.5 * h - 0.5 * depth + _uniform(rng, -0.5, 0.5)
    u = _u(cx, y_mouth, width, depth)
    side = rng.choice([-1.0, 1.0])
    # The line of sight passes through the arm, `below` under its tip, and on into the pocket.
    below = _uniform(rng, 0.1, 0.5)
    arm_x = cx + side * (0.5 * width + 0.5 * BAR_M)
    cross = (arm_x, y_mouth + below)
    inside = (cx - side * _uniform(rng, 0.0, 0.3) * width, y_mouth + depth - 0.6)
    ux, uy = inside[0] - cross[0], inside[1] - cross[1]
    norm = math.hypot(ux, uy)
    ux, uy = ux / norm, uy / norm
    back = (cross[1] - 1.2) / max(-uy, 1e-9) if uy < 0 else (cross[1] - 1.2) / uy
    s0 = min(back, _uniform(rng, 3.0, 5.0))
    start = (cross[0] - s0 * ux, cross[1] - s0 * uy)
    s1 = _uniform(rng, depth + 1.5, depth + 3.5)
    goal = (cross[0] + s1 * ux, cross[1] + s1 * uy)
    return u, start, goal, f"line of sight clips an arm {below:.2f} m below its tip"


def _draw_narrow(rng: np.random.Generator, w: float, h: float, d: float) -> Draw:
    y = 0.5 * h + _uniform(rng, -1.0, 1.0)
    gap = ROBOT_DIAMETER_M * _uniform(rng, 2.15, 3.0 - 0.6 * d)
    gx = _uniform(rng, 0.5 * w - 1.5, 0.5 * w + 1.5)
    on_line = rng.uniform() < 0.4
    off = 0.0 if on_line else rng.choice([-1.0, 1.0]) * (_uniform(rng, 1.5, 3.0) + d)
    g0 = min(max(gx + off - 0.5 * gap, 1.0), w - 1.0 - gap)
    walls = [_bar(0.0, y, g0, y + BAR_M), _bar(g0 + gap, y, w, y + BAR_M)]
    start = (gx + _uniform(rng, -0.8, 0.8), _uniform(rng, 1.2, y - 2.0))
    goal = (gx + _uniform(rng, -0.8, 0.8), _uniform(rng, y + 2.0, h - 1.2))
    where = "on" if on_line else f"{abs(off):.1f} m off"
    return walls, start, goal, f"wall with a {gap:.2f} m opening {where} the line of sight"


DRAWS: dict[str, Callable[[np.random.Generator, float, float, float], Draw]] = {
    "convex": _draw_convex,
    "gap-wall": _draw_gap_wall,
    "wall-corner": _draw_wall_corner,
    "split-u": _draw_split_u,
    "deflect": _draw_deflect,
    "dead-end": _draw_dead_end,
    "frame-clip": _draw_frame_clip,
    "narrow": _draw_narrow,
}
"""The geometric families by name (class numbers in the module docstring)."""

HELD_OUT_FAMILIES: tuple[str, ...] = ("gap-wall",)
"""Families never tuned on, at any seed."""

TUNING_FAMILIES: tuple[str, ...] = tuple(f for f in DRAWS if f not in HELD_OUT_FAMILIES)
"""Families whose seeds below :data:`HELD_OUT_SEED_MIN` may be tuned on."""

PARTIAL_FAMILIES: tuple[str, ...] = ("unknown-clutter", "unknown-trap")
"""The partial-map families (:mod:`hvff_gym.bench.families_partial`, imported when drawn)."""

DEFAULT_FAMILIES: tuple[str, ...] = (*DRAWS, "procedural")
"""The families of ``--procedural`` without ``--families``."""

MOVING_PREFIX = "moving-"
"""``moving-<family>`` is ``<family>``'s map plus seeded moving obstacles."""

MOVING_FAMILIES: tuple[str, ...] = (
    "moving",
    *(f"{MOVING_PREFIX}{f}" for f in (*DRAWS, "procedural")),
)
"""The moving families: ``moving`` (``mixed``'s map plus moving obstacles) and
``moving-<family>`` for every geometric family and ``procedural``."""

FAMILIES: tuple[str, ...] = (*DRAWS, "procedural", "mixed", *PARTIAL_FAMILIES, *MOVING_FAMILIES)
"""Every name ``--families`` accepts."""


def static_family(family: str) -> str:
    """The family whose static map a family draws: ``"split-u"`` for ``"moving-split-u"``,
    ``"mixed"`` for ``"moving"``, the family itself otherwise."""
    if family == "moving":
        return "mixed"
    return family.removeprefix(MOVING_PREFIX) if family in MOVING_FAMILIES else family


def is_held_out(family: str, seed: int) -> bool:
    """Whether ``(family, seed)`` belongs to the held-out split (``moving-gap-wall`` is
    held out as ``gap-wall``)."""
    return seed >= HELD_OUT_SEED_MIN or static_family(family) in HELD_OUT_FAMILIES


def _transform(
    rng: np.random.Generator, w: float, h: float
) -> tuple[Callable[[float, float], tuple[float, float]], tuple[float, float]]:
    """A random mirror (and transpose on a square field): canonical -> field frame."""
    fx, fy = bool(rng.integers(2)), bool(rng.integers(2))
    swap = w == h and bool(rng.integers(2))

    def apply(x: float, y: float) -> tuple[float, float]:
        x, y = (w - x if fx else x), (h - y if fy else y)
        return (y, x) if swap else (x, y)

    return apply, ((h, w) if swap else (w, h))


def _solvable(
    size_m: tuple[float, float],
    polygons: list[Polygon],
    start: tuple[float, float],
    goal: tuple[float, float],
) -> bool:
    scene = Scene.of(size_m, polygons, 0.5 * ROBOT_DIAMETER_M)
    try:
        return path_exists(
            scene, start, goal, cell_m=SOLVE_CELL_M, margin_m=DEFAULT_MARGIN_M, approx="under"
        )
    except ValueError:  # start or goal cell blocked at this margin
        return False


def _clear(
    size_m: tuple[float, float], polygons: list[Polygon], p: tuple[float, float], clearance_m: float
) -> bool:
    w, h = size_m
    x, y = p
    if min(x, y, w - x, h - y) < clearance_m:
        return False
    return all(poly.distance(Point(p)) >= clearance_m for poly in polygons)


def _clip(poly: Polygon, size_m: tuple[float, float]) -> Polygon | None:
    clipped = poly.intersection(box(0.0, 0.0, *size_m))
    if not isinstance(clipped, Polygon) or clipped.area < 0.05:
        return None
    return clipped


def family_workspace(family: str, seed: int, difficulty: float = 1.0) -> Workspace:
    """The solvable workspace of ``family`` for ``seed`` (same arguments, same map).

    Args:
        family: One of :data:`FAMILIES`.
        seed: An int ``>= 0``; ``>= HELD_OUT_SEED_MIN`` is the held-out split.
        difficulty: In ``[0, 1]``: longer bars, deeper traps, narrower gaps.

    Raises:
        ValueError: for an unknown family (listing the valid ones), a bad seed or
            difficulty, or if no solvable draw is found in :data:`MAX_ATTEMPTS` attempts.
    """
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; valid: {', '.join(FAMILIES)}")
    if not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        raise ValueError(f"family_workspace(seed=...) takes an int >= 0, got {seed!r}")
    if not 0.0 <= difficulty <= 1.0:
        raise ValueError(f"difficulty must be in [0, 1], got {difficulty!r}")
    name = f"{family}-{seed}"
    if family in MOVING_FAMILIES:
        return _moving_family_workspace(family, int(seed), difficulty)
    if family == "procedural":
        ws = generate_workspace(int(seed), ProceduralParams(difficulty=difficulty))
        return Workspace.from_dict({**ws.to_dict(), "name": name}, source=f"<{name}>")
    rng = np.random.default_rng([int(seed), sum(map(ord, family))])
    chosen = family
    if family == "mixed":
        pool = (
            [*DRAWS, "procedural"]
            if seed >= HELD_OUT_SEED_MIN
            else [*TUNING_FAMILIES, "procedural"]
        )
        chosen = str(pool[int(rng.integers(len(pool)))])
        if chosen == "procedural":
            ws = generate_workspace(int(seed), ProceduralParams(difficulty=difficulty))
            return Workspace.from_dict({**ws.to_dict(), "name": name}, source=f"<{name}>")
    partial = chosen in PARTIAL_FAMILIES
    if partial:  # it imports this module's helpers; hence the late import
        from hvff_gym.bench.families_partial import PARTIAL_DRAWS, meets_unknown
    for attempt in range(1, MAX_ATTEMPTS + 1):
        w, h = FIELDS_M[int(rng.integers(len(FIELDS_M)))]
        if partial:
            polys, known, start, goal, note = PARTIAL_DRAWS[chosen](rng, w, h, difficulty)
        else:
            polys, start, goal, note = DRAWS[chosen](rng, w, h, difficulty)
            known = [True] * len(polys)
        apply, size = _transform(rng, w, h)
        moved = [
            _clip(Polygon([apply(x, y) for x, y in p.exterior.coords[:-1]]), size) for p in polys
        ]
        if any(p is None for p in moved):
            continue
        obstacles = [p for p in moved if p is not None]
        s, g = apply(*start), apply(*goal)
        if not (_clear(size, obstacles, s, 0.55) and _clear(size, obstacles, g, 0.75)):
            continue
        if math.dist(s, g) < 3.0 or not _solvable(size, obstacles, s, g):
            continue
        heading = math.degrees(math.atan2(g[1] - s[1], g[0] - s[0]))
        heading += float(_uniform(rng, -30.0, 30.0))
        split = "held-out" if is_held_out(family, seed) else "tuning"
        unknown = len(known) - sum(known)
        knowledge = (
            f"{len(known) - unknown} obstacles known, {unknown} unknown, the known map's "
            f"shortest path meeting an unknown one"
            if partial
            else "every obstacle known"
        )
        data: dict[str, Any] = {
            "format": "hvff-workspace/1",
            "name": name,
            "description": (
                f"Trap family '{chosen}'"
                + (" (via 'mixed')" if family == "mixed" else "")
                + f" (hvff_gym.bench.families), seed {seed}, attempt {attempt}, "
                f"difficulty {difficulty:g}, {split} split: {note}; {knowledge}; "
                f"solvable at the oracle's margin {DEFAULT_MARGIN_M:g} m."
            ),
            "size_m": list(size),
            "robot_diameter_m": ROBOT_DIAMETER_M,
            "start": {"x": round(s[0], 3), "y": round(s[1], 3), "heading_deg": round(heading, 1)},
            "goal": {"x": round(g[0], 3), "y": round(g[1], 3)},
            "obstacles": [
                {
                    "vertices": [[round(x, 3), round(y, 3)] for x, y in p.exterior.coords[:-1]],
                    "known": k,
                }
                for p, k in zip(obstacles, known, strict=True)
            ],
        }
        try:
            ws = Workspace.from_dict(data, source=f"<{name}>")
        except ValueError:
            continue
        if partial and not meets_unknown(ws):
            continue
        return ws
    raise ValueError(
        f"family_workspace({family!r}, seed={seed}): no solvable draw in "
        f"{MAX_ATTEMPTS} attempts at difficulty {difficulty:g}"
    )


def _moving_family_workspace(family: str, seed: int, difficulty: float) -> Workspace:
    """The static family's map for ``seed`` plus :func:`moving_count` moving obstacles at
    :func:`moving_speed_range_mps` (:func:`~hvff_gym.workspace.moving_procedural.
    with_moving_obstacles` with the same seed: a stream apart from the map's)."""
    from hvff_gym.workspace import moving_procedural as mp

    name = f"{family}-{seed}"
    split = "held-out split" if is_held_out(family, seed) else "tuning split"
    static = family_workspace(static_family(family), seed, difficulty)
    try:
        ws = mp.with_moving_obstacles(
            static, mp.moving_count(difficulty), seed, mp.moving_speed_range_mps(difficulty)
        )
    except GenerationError as exc:  # a ValueError as every other family's failed draw
        raise ValueError(f"family_workspace({family!r}, seed={seed}): {exc}") from None
    description = f"Moving family '{family}', {split}: {ws.description}"
    return Workspace.from_dict(
        {**ws.to_dict(), "name": name, "description": description}, source=f"<{name}>"
    )


def family_of(workspace_name: str) -> tuple[str, int]:
    """``("split-u", 7)`` from ``"split-u-7"`` (or its ``--hide-map`` name
    ``"split-u-7-Hidden"``, or its ``--unknown-fraction`` name ``"split-u-7-u50s0"``): the
    family and seed a map was drawn for."""
    family, _, seed = base_name(workspace_name).rpartition("-")
    if family not in FAMILIES or not seed.isdigit():
        raise ValueError(f"{workspace_name!r} is not a family map name '<family>-<seed>'")
    return family, int(seed)


def procedural_workspaces(
    count: int, families: tuple[str, ...] | list[str], seed: int = 0, difficulty: float = 1.0
) -> list[Workspace]:
    """``count`` maps, the families taken in turn, map ``i`` drawn with seed ``seed + i``."""
    fams = list(families)
    if not fams:
        raise ValueError("procedural_workspaces: give at least one family")
    return [family_workspace(fams[i % len(fams)], seed + i, difficulty) for i in range(count)]
