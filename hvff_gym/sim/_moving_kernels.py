"""Compiled planning of moving obstacles (numba, ``cache=True``): geometry, motion rules, draws.

:class:`~hvff_gym.sim.moving.MovingObstacles` keeps every moving obstacle's geometry and
state in the arrays laid out below and plans a control step with :func:`plan_step`, then
takes it with :func:`commit_step`; :func:`advance_moving_world` does a whole control step of
a world with moving obstacles in one compiled call (plan, the bodies' velocities, the robot's
substeps, the bodies set on their planned poses, commit, the scan over the moving edges).
No ``fastmath``: every result is reproducible bitwise.

Layout: everything one world's moving obstacles need, fixed or not, is in two flat arrays,
``fa`` (float64) and ``ia`` (int64), whose header (``ia[:HEADER]``, the ``H_*`` indices)
holds the counts and where each block starts; the ``P_*``, ``F_*``, ``I_*``, ``C_*`` and
``K_*`` indices are the fields of a block's rows. Two arrays and not a dozen: numba's
dispatcher and every call between compiled functions pay per array argument (measured
about 0.1 us an array from Python and 50 ns between kernels on the development machine,
which made a plan of five obstacles 10 us with 17 arrays and under 2 us with these two).

Geometry (all exact up to :data:`CONTACT_EPS_M`, see :func:`hull_meets_polygon`):

* the region a convex polygon sweeps when translated from offset ``a`` to ``b`` is the convex
  hull of its two poses (:func:`swept_hull`, Andrew's monotone chain over ``2 n`` points);
* a hull meets a simple (possibly concave) static polygon when their boundaries come within
  :data:`CONTACT_EPS_M` of each other (segment distance, after a bounding-box test of each
  static edge), or one contains a vertex of the other (half-planes of the hull, the crossing
  number of the polygon). Once the boundaries are that far apart, the containment tests are
  far from any rounding, so a region this accepts is clear of the polygon by at least
  ``CONTACT_EPS_M``: never touching, never inside.

Random draws: a random walk's headings come from a counter-based stream, splitmix64's output
function of ``key + counter * golden`` (``key`` per obstacle from the reset seed,
:func:`walk_key`), a uniform double in [0, 1) from its top 53 bits: the k-th draw of an
obstacle depends on nothing but its key and k.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from hvff_gym.sim import _kernels, _stepping
from hvff_gym.sim._native import (
    GET_POSITION,
    REINDEX_BODY,
    SET_POSITION,
    SET_VELOCITY,
    call_get_vect,
    call_ptr_ptr,
    call_ptr_vect,
)

CONTACT_EPS_M = 1e-9
"""Gap [m] below which a swept region counts as meeting a static polygon (touching included)."""
SNAP_M = 1e-9
"""A waypoint step that ends this near [m] a waypoint ends on it (a path's legs are not
multiples of a step in floating point: without it, the last step of a leg may stop 1e-16 m
short and the next reach it, a step late)."""
JOINT_MARGIN_M = 0.05
"""Slack [m] of :func:`want_joints`' reach, beyond what robot and obstacles can cover in a
step."""
SETTLE_STEPS = 40
"""Halvings with which :func:`settle` finds where a pushed obstacle meets a wall (a step's
2^-40: below 1e-13 m)."""
REDRAWS = 8
"""Headings a random walk tries when its next step would meet a wall or static obstacle."""

# Motion codes of the params table.
WAYPOINTS, VELOCITY, RANDOM_WALK = 0, 1, 2
LOOP, PING_PONG = 0, 1
WAIT, REVERSE, PUSH = 0, 1, 2

# params (n, PARAMS): each obstacle's fixed motion and geometry.
P_TYPE, P_SPEED, P_MODE, P_DELAY, P_ON_BLOCK, P_TURN_STEPS, P_VX, P_VY, P_DWELL_STEPS = range(9)
P_BOX_X0, P_BOX_Y0, P_BOX_X1, P_BOX_Y1, P_CX, P_CY = range(9, 15)
"""The vertices' bounding box at offset 0 and the centroid [m]."""
PARAMS = 15

# fstate (n, FSTATE): float state.
F_OX, F_OY, F_NX, F_NY, F_VX, F_VY, F_HEADING = range(7)
"""Offset now, planned offset, current velocity [m/s], random walk's heading [rad]."""
FSTATE = 7

# istate (n, ISTATE): integer state.
I_LEG, I_DIR, I_TURN_IN, I_DRAWS, I_DWELL, I_HELD, I_WANT, I_JOINED = range(8)
"""Waypoint it heads to, direction along the path, steps to the next heading draw, headings
drawn so far, steps still to dwell at a waypoint, 1 if a contact held or pushed its body off
its last plan (then only its joint drives it: :func:`bodies_before`), 1 if its joint should
be on for the next step (:func:`want_joints`), 1 if the world has it on."""
ISTATE = 8

# cfg (CFG,): the world's constants.
C_W, C_H, C_DT, C_RADIUS, C_NEAR = range(5)
"""Field size [m], control step [s], robot radius [m], radius + on_block margin [m]."""
CFG = 5

# counters (COUNTERS,) int64.
K_STEPS, K_TRAIL_HEAD, K_TRAIL_LEN, K_JOINTS = range(4)
"""Control steps since the reset; the trails' ring buffer: next slot, positions held; 1 if
some obstacle's joint is to be turned on or off before the next step (:func:`want_joints`)."""
COUNTERS = 4

# The packed layout: one float64 and one int64 array per world (see the module notes).
(
    H_N,
    H_M,
    H_K,
    H_TRAIL,
    H_CFG,
    H_PARAMS,
    H_VERTS,
    H_EDGE_E,
    H_EDGE_P,
    H_WPS,
    H_SVERTS,
    H_SBOX,
    H_FSTATE,
    H_TRAILS,
    H_COUNTERS,
    H_VFIRST,
    H_WFIRST,
    H_SFIRST,
    H_ISTATE,
    H_KEYS,
    H_BODIES,
    H_S,
    H_WN,
    H_CENTRES,
) = range(24)
"""Header of the int array ``ia``: counts (moving obstacles, static polygons, moving vertices,
trail length), then where each block starts, in ``fa`` (float) or in ``ia`` (int), and the
counts of static vertices and of waypoints."""
HEADER = 24

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_MASK64 = (1 << 64) - 1


@njit(cache=True)
def _mix64(z: np.uint64) -> np.uint64:  # pragma: no cover - compiled
    """splitmix64's output function (a bijection of uint64)."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def mix64(z: int) -> int:
    """:func:`_mix64` in Python integers (what :func:`walk_key` and the tests use)."""
    z &= _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def walk_key(seed: int, tag: int, i: int) -> int:
    """The stream key of obstacle ``i`` for the reset seed ``seed`` (uint64 as an int)."""
    return mix64(mix64(seed & _MASK64) ^ mix64((tag << 16) + i))


@njit(cache=True)
def uniform01(key: np.uint64, counter: int) -> float:  # pragma: no cover - compiled
    """The ``counter``-th draw (from 0) of the stream ``key``: a double in [0, 1)."""
    z = _mix64(key + np.uint64(counter + 1) * _GOLDEN)
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


# ------------------------------------------------------------------ geometry


@njit(cache=True)
def _push_hull_point(
    out: np.ndarray, k: int, floor: int, x: float, y: float
) -> int:  # pragma: no cover - compiled
    """Andrew's monotone chain: drop the points of ``out[:k]`` (not below ``floor``) that
    ``(x, y)`` makes a right turn or a straight line after, append it; the new count."""
    while (
        k >= floor
        and (
            (out[k - 1, 0] - out[k - 2, 0]) * (y - out[k - 2, 1])
            - (out[k - 1, 1] - out[k - 2, 1]) * (x - out[k - 2, 0])
        )
        <= 0.0
    ):
        k -= 1
    out[k, 0] = x
    out[k, 1] = y
    return k + 1


@njit(cache=True)
def swept_hull(
    verts: np.ndarray, lo: int, hi: int, ax: float, ay: float, bx: float, by: float
) -> np.ndarray:  # pragma: no cover - compiled
    """Convex hull, counter-clockwise and without repeated or collinear points, of the
    polygon ``verts[lo:hi]`` shifted by ``(ax, ay)`` and by ``(bx, by)``: ``(h, 2)``."""
    n = hi - lo
    m = 2 * n
    px = np.empty(m)
    py = np.empty(m)
    for k in range(n):
        px[k] = verts[lo + k, 0] + ax
        py[k] = verts[lo + k, 1] + ay
        px[n + k] = verts[lo + k, 0] + bx
        py[n + k] = verts[lo + k, 1] + by
    # Insertion sort by (x, y): a few points.
    for k in range(1, m):
        x = px[k]
        y = py[k]
        j = k - 1
        while j >= 0 and (px[j] > x or (px[j] == x and py[j] > y)):
            px[j + 1] = px[j]
            py[j + 1] = py[j]
            j -= 1
        px[j + 1] = x
        py[j + 1] = y
    out = np.empty((2 * m, 2))
    k = 0
    for s in range(m):
        k = _push_hull_point(out, k, 2, px[s], py[s])
    t = k + 1
    for s in range(m - 2, -1, -1):
        k = _push_hull_point(out, k, t, px[s], py[s])
    return out[: k - 1]


@njit(cache=True)
def _point_segment_d2(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> float:  # pragma: no cover - compiled
    """Squared distance from ``p`` to the segment ``ab``."""
    return _kernels.offset_segment_d2(px - ax, py - ay, bx - ax, by - ay)


@njit(cache=True)
def segment_d2(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, dx: float, dy: float
) -> float:  # pragma: no cover - compiled
    """Squared distance between segments ``ab`` and ``cd`` (0 where they cross)."""
    d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and (
        (d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)
    ):
        return 0.0
    return min(
        min(_point_segment_d2(ax, ay, cx, cy, dx, dy), _point_segment_d2(bx, by, cx, cy, dx, dy)),
        min(_point_segment_d2(cx, cy, ax, ay, bx, by), _point_segment_d2(dx, dy, ax, ay, bx, by)),
    )


@njit(cache=True)
def inside_convex(hull: np.ndarray, x: float, y: float) -> bool:  # pragma: no cover
    """Whether ``(x, y)`` is in the counter-clockwise convex polygon ``hull`` (rim included)."""
    h = hull.shape[0]
    for k in range(h):
        j = k + 1 if k + 1 < h else 0
        c = (hull[j, 0] - hull[k, 0]) * (y - hull[k, 1]) - (hull[j, 1] - hull[k, 1]) * (
            x - hull[k, 0]
        )
        if c < 0.0:
            return False
    return True


@njit(cache=True)
def inside_polygon(
    verts: np.ndarray, lo: int, hi: int, x: float, y: float
) -> bool:  # pragma: no cover
    """Crossing-number test of ``(x, y)`` against the simple polygon ``verts[lo:hi]``."""
    inside = False
    j = hi - 1
    for k in range(lo, hi):
        xk, yk = verts[k, 0], verts[k, 1]
        xj, yj = verts[j, 0], verts[j, 1]
        if (yk > y) != (yj > y):
            xc = xk + (y - yk) * (xj - xk) / (yj - yk)
            if x < xc:
                inside = not inside
        j = k
    return inside


@njit(cache=True)
def hull_distance(hull: np.ndarray, x: float, y: float) -> float:  # pragma: no cover
    """Distance from ``(x, y)`` to the convex polygon ``hull`` [m] (0 inside)."""
    if inside_convex(hull, x, y):
        return 0.0
    h = hull.shape[0]
    best = math.inf
    for k in range(h):
        j = k + 1 if k + 1 < h else 0
        d2 = _point_segment_d2(x, y, hull[k, 0], hull[k, 1], hull[j, 0], hull[j, 1])
        if d2 < best:
            best = d2
    return math.sqrt(best)


@njit(cache=True)
def hull_meets_polygon(
    hull: np.ndarray,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    verts: np.ndarray,
    lo: int,
    hi: int,
) -> bool:  # pragma: no cover - compiled
    """Whether the convex ``hull`` (bounding box ``x0..x1, y0..y1``) meets the simple
    polygon ``verts[lo:hi]`` or comes within :data:`CONTACT_EPS_M` of it."""
    eps = CONTACT_EPS_M
    eps2 = eps * eps
    h = hull.shape[0]
    j = hi - 1
    for k in range(lo, hi):
        cx, cy = verts[j, 0], verts[j, 1]
        dx, dy = verts[k, 0], verts[k, 1]
        j = k
        if (
            min(cx, dx) > x1 + eps
            or max(cx, dx) < x0 - eps
            or min(cy, dy) > y1 + eps
            or max(cy, dy) < y0 - eps
        ):
            continue
        for s in range(h):
            t = s + 1 if s + 1 < h else 0
            if segment_d2(hull[s, 0], hull[s, 1], hull[t, 0], hull[t, 1], cx, cy, dx, dy) < eps2:
                return True
    # The rims are apart: one inside the other, or apart.
    if inside_convex(hull, verts[lo, 0], verts[lo, 1]):
        return True
    return inside_polygon(verts, lo, hi, hull[0, 0], hull[0, 1])


@njit(cache=True)
def _mat(a: np.ndarray, start: int, rows: int, cols: int) -> np.ndarray:  # pragma: no cover
    """``a[start:start + rows * cols]`` as a ``(rows, cols)`` view."""
    return a[start : start + rows * cols].reshape((rows, cols))


@njit(cache=True)
def _meets_static(
    fa: np.ndarray,
    ia: np.ndarray,
    i: int,
    first: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
) -> bool:  # pragma: no cover - compiled
    """Whether obstacle ``i`` swept from ``a`` to ``b`` (box ``x0..x1, y0..y1``) meets a
    static polygon from ``first`` on (``first``'s box known to come near)."""
    eps = CONTACT_EPS_M
    verts = _mat(fa, ia[H_VERTS], ia[H_K], 2)
    m = ia[H_M]
    sverts = _mat(fa, ia[H_SVERTS], ia[H_S], 2)
    sbox = _mat(fa, ia[H_SBOX], m, 4)
    vf = ia[H_VFIRST]
    sf = ia[H_SFIRST]
    hull = swept_hull(verts, ia[vf + i], ia[vf + i + 1], ax, ay, bx, by)
    for j in range(first, m):
        if j > first and (
            sbox[j, 0] > x1 + eps
            or sbox[j, 2] < x0 - eps
            or sbox[j, 1] > y1 + eps
            or sbox[j, 3] < y0 - eps
        ):
            continue
        if hull_meets_polygon(hull, x0, y0, x1, y1, sverts, ia[sf + j], ia[sf + j + 1]):
            return True
    return False


@njit(cache=True)
def fits(
    fa: np.ndarray, ia: np.ndarray, i: int, ax: float, ay: float, bx: float, by: float
) -> bool:  # pragma: no cover - compiled
    """Whether obstacle ``i`` may sweep from offset ``a`` to ``b``: inside the field and
    clear of every static polygon.

    The swept region's box is the vertices' box plus the offsets (its hull's vertices are
    among the two poses' vertices); only a static polygon whose box comes within
    :data:`CONTACT_EPS_M` of it builds the hull (:func:`_meets_static`).
    """
    p = ia[H_PARAMS] + i * PARAMS
    c = ia[H_CFG]
    x0 = min(fa[p + P_BOX_X0] + ax, fa[p + P_BOX_X0] + bx)
    x1 = max(fa[p + P_BOX_X1] + ax, fa[p + P_BOX_X1] + bx)
    y0 = min(fa[p + P_BOX_Y0] + ay, fa[p + P_BOX_Y0] + by)
    y1 = max(fa[p + P_BOX_Y1] + ay, fa[p + P_BOX_Y1] + by)
    if x0 < 0.0 or y0 < 0.0 or x1 > fa[c + C_W] or y1 > fa[c + C_H]:
        return False
    eps = CONTACT_EPS_M
    sb = ia[H_SBOX]
    for j in range(ia[H_M]):
        q = sb + 4 * j
        if not (
            fa[q] > x1 + eps or fa[q + 2] < x0 - eps or fa[q + 1] > y1 + eps or fa[q + 3] < y0 - eps
        ):
            return not _meets_static(fa, ia, i, j, ax, ay, bx, by, x0, y0, x1, y1)
    return True


# ------------------------------------------------------------------ motion rules


@njit(cache=True)
def _next_leg(leg: int, direction: int, n: int, mode: int) -> tuple[int, int]:  # pragma: no cover
    if mode == LOOP:
        return (leg + direction) % n, direction
    if not 0 <= leg + direction < n:
        direction = -direction
    return leg + direction, direction


@njit(cache=True)
def along_path(
    fa: np.ndarray,
    w_at: int,
    n: int,
    mode: int,
    ox: float,
    oy: float,
    leg: int,
    direction: int,
    distance_m: float,
    to_corner: bool,
) -> tuple[float, float, int, int, bool]:  # pragma: no cover - compiled
    """The offset ``distance_m`` further along the ``n`` waypoints at ``fa[w_at:]`` (x, y
    pairs; no farther than the next waypoint if ``to_corner``) from offset ``(ox, oy)``
    heading to waypoint ``leg``: ``(x, y, leg, direction, reached)``, ``reached`` if it got
    to a waypoint (or within :data:`SNAP_M` of it: then on it)."""
    w0x = fa[w_at]
    w0y = fa[w_at + 1]
    x = w0x + ox
    y = w0y + oy
    remaining = distance_m
    reached = False
    for _ in range(4 * n + 4):  # a step longer than the whole path: stop at a corner
        tx = fa[w_at + 2 * leg]
        ty = fa[w_at + 2 * leg + 1]
        if tx == x and ty == y:  # already there (a reversed leg, a loop back to its start)
            leg, direction = _next_leg(leg, direction, n, mode)
            continue
        d = math.hypot(tx - x, ty - y)
        if d > remaining + SNAP_M:
            x += (tx - x) * (remaining / d)
            y += (ty - y) * (remaining / d)
            break
        x, y = tx, ty
        remaining = max(remaining - d, 0.0)
        leg, direction = _next_leg(leg, direction, n, mode)
        reached = True
        if to_corner:
            break
    return x - w0x, y - w0y, leg, direction, reached


@njit(cache=True)
def _draw_heading(fa: np.ndarray, ia: np.ndarray, i: int) -> None:  # pragma: no cover
    """A new random-walk heading for obstacle ``i`` from its stream."""
    s = ia[H_ISTATE] + i * ISTATE
    key = np.uint64(ia[ia[H_KEYS] + i])
    fa[ia[H_FSTATE] + i * FSTATE + F_HEADING] = 2.0 * math.pi * uniform01(key, ia[s + I_DRAWS])
    ia[s + I_DRAWS] += 1


@njit(cache=True)
def _propose(
    fa: np.ndarray, ia: np.ndarray, i: int
) -> tuple[float, float, int, int, bool]:  # pragma: no cover - compiled
    """Obstacle ``i``'s move by its motion alone (walls and static obstacles, not the
    robot): ``(bx, by, leg, direction, reached)``; velocity, heading, draws and dwell
    updated."""
    p = ia[H_PARAMS] + i * PARAMS
    f = ia[H_FSTATE] + i * FSTATE
    s = ia[H_ISTATE] + i * ISTATE
    ax = fa[f + F_OX]
    ay = fa[f + F_OY]
    leg = ia[s + I_LEG]
    direction = ia[s + I_DIR]
    dt = fa[ia[H_CFG] + C_DT]
    kind = int(fa[p + P_TYPE])
    if kind == WAYPOINTS:
        if ia[s + I_DWELL] > 0:
            ia[s + I_DWELL] -= 1
            return ax, ay, leg, direction, False
        wf = ia[H_WFIRST]
        w_lo = ia[wf + i]
        n = ia[wf + i + 1] - w_lo
        w_at = ia[H_WPS] + 2 * w_lo
        mode = int(fa[p + P_MODE])
        step_m = fa[p + P_SPEED] * dt
        dwell = fa[p + P_DWELL_STEPS] > 0.0  # with a dwell, every waypoint reached ends the step
        bx, by, nleg, ndir, reached = along_path(
            fa, w_at, n, mode, ax, ay, leg, direction, step_m, dwell
        )
        if not fits(fa, ia, i, ax, ay, bx, by):
            # A step round a corner cuts it (validation checks the legs, not the chord):
            # go to the corner this step, along the validated leg.
            bx, by, nleg, ndir, reached = along_path(
                fa, w_at, n, mode, ax, ay, leg, direction, step_m, True
            )
            if not fits(fa, ia, i, ax, ay, bx, by):
                return ax, ay, leg, direction, False
        return bx, by, nleg, ndir, reached
    if kind == VELOCITY:
        vx = fa[f + F_VX]
        vy = fa[f + F_VY]
        for c in range(4):  # as it is, x reflected, y reflected, both
            cx = -vx if c & 1 else vx
            cy = -vy if c & 2 else vy
            bx = ax + cx * dt
            by = ay + cy * dt
            if fits(fa, ia, i, ax, ay, bx, by):
                fa[f + F_VX] = cx
                fa[f + F_VY] = cy
                return bx, by, leg, direction, False
        return ax, ay, leg, direction, False
    if ia[s + I_TURN_IN] <= 0:
        _draw_heading(fa, ia, i)
        ia[s + I_TURN_IN] = int(fa[p + P_TURN_STEPS])
    ia[s + I_TURN_IN] -= 1
    step_m = fa[p + P_SPEED] * dt
    for _ in range(REDRAWS + 1):
        heading = fa[f + F_HEADING]
        bx = ax + step_m * math.cos(heading)
        by = ay + step_m * math.sin(heading)
        if fits(fa, ia, i, ax, ay, bx, by):
            return bx, by, leg, direction, False
        _draw_heading(fa, ia, i)
    return ax, ay, leg, direction, False


@njit(cache=True)
def _robot_rule(
    fa: np.ndarray,
    ia: np.ndarray,
    i: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    rx: float,
    ry: float,
) -> bool:  # pragma: no cover - compiled
    """Whether obstacle ``i``, its swept region known to come near the robot's box, may go
    from ``a`` to ``b`` with the robot at ``(rx, ry)``: ``on_block`` where it would come
    within ``C_NEAR`` of the robot's centre (a ``"reverse"`` turns its motion round here)."""
    near = fa[ia[H_CFG] + C_NEAR]
    p = ia[H_PARAMS] + i * PARAMS
    verts = _mat(fa, ia[H_VERTS], ia[H_K], 2)
    vf = ia[H_VFIRST]
    lo = ia[vf + i]
    hi = ia[vf + i + 1]
    if hull_distance(swept_hull(verts, lo, hi, ax, ay, bx, by), rx, ry) >= near:
        return True
    before = hull_distance(swept_hull(verts, lo, hi, ax, ay, ax, ay), rx, ry)
    if before < near and hull_distance(swept_hull(verts, lo, hi, bx, by, bx, by), rx, ry) > before:
        return True  # already near and moving away: free to go
    on_block = int(fa[p + P_ON_BLOCK])
    if on_block == PUSH:
        return True  # shoves the robot, with the bounded force of its joint (the world's)
    if on_block == REVERSE:
        kind = int(fa[p + P_TYPE])
        f = ia[H_FSTATE] + i * FSTATE
        if kind == WAYPOINTS:
            # Head back to the waypoint it came from (the advance _propose found is dropped).
            s = ia[H_ISTATE] + i * ISTATE
            n = ia[ia[H_WFIRST] + i + 1] - ia[ia[H_WFIRST] + i]
            leg = ia[s + I_LEG]
            direction = ia[s + I_DIR]
            ia[s + I_LEG] = (leg - direction) % n
            ia[s + I_DIR] = -direction
        elif kind == VELOCITY:
            fa[f + F_VX] = -fa[f + F_VX]
            fa[f + F_VY] = -fa[f + F_VY]
        else:
            h = fa[f + F_HEADING] + math.pi
            fa[f + F_HEADING] = h - 2.0 * math.pi if h > math.pi else h
    return False


@njit(cache=True)
def plan_step(rx: float, ry: float, fa: np.ndarray, ia: np.ndarray) -> None:  # pragma: no cover
    """Plan every obstacle's move of this control step into its planned offset
    (``F_NX``, ``F_NY``), the robot at ``(rx, ry)`` before the step (see
    :mod:`hvff_gym.sim.moving`)."""
    c = ia[H_CFG]
    elapsed_s = ia[ia[H_COUNTERS] + K_STEPS] * fa[c + C_DT]
    near = fa[c + C_NEAR]
    for i in range(ia[H_N]):
        p = ia[H_PARAMS] + i * PARAMS
        f = ia[H_FSTATE] + i * FSTATE
        ax = fa[f + F_OX]
        ay = fa[f + F_OY]
        fa[f + F_NX] = ax
        fa[f + F_NY] = ay
        if elapsed_s < fa[p + P_DELAY]:
            continue
        bx, by, leg, direction, reached = _propose(fa, ia, i)
        if bx == ax and by == ay:
            continue
        # The swept region's bounding box first: most steps are nowhere near the robot.
        if not (
            rx + near < fa[p + P_BOX_X0] + min(ax, bx)
            or rx - near > fa[p + P_BOX_X1] + max(ax, bx)
            or ry + near < fa[p + P_BOX_Y0] + min(ay, by)
            or ry - near > fa[p + P_BOX_Y1] + max(ay, by)
        ) and not _robot_rule(fa, ia, i, ax, ay, bx, by, rx, ry):
            continue  # not moving: a waypoint path stays on its leg (or its reversed one)
        fa[f + F_NX] = bx
        fa[f + F_NY] = by
        s = ia[H_ISTATE] + i * ISTATE
        ia[s + I_LEG] = leg
        ia[s + I_DIR] = direction
        if reached:
            ia[s + I_DWELL] = int(fa[p + P_DWELL_STEPS])


@njit(cache=True)
def commit_step(fa: np.ndarray, ia: np.ndarray) -> None:  # pragma: no cover - compiled
    """Take the planned step: offsets, centroids, step count, trails (a ring buffer), edge
    starts."""
    k = ia[H_COUNTERS]
    ia[k + K_STEPS] += 1
    head = ia[k + K_TRAIL_HEAD]
    size = ia[H_TRAIL]
    vf = ia[H_VFIRST]
    for i in range(ia[H_N]):
        p = ia[H_PARAMS] + i * PARAMS
        f = ia[H_FSTATE] + i * FSTATE
        ox = fa[f + F_NX]
        oy = fa[f + F_NY]
        fa[f + F_OX] = ox
        fa[f + F_OY] = oy
        cx = fa[p + P_CX] + ox
        cy = fa[p + P_CY] + oy
        fa[ia[H_CENTRES] + 2 * i] = cx
        fa[ia[H_CENTRES] + 2 * i + 1] = cy
        t = ia[H_TRAILS] + 2 * (i * size + head)
        fa[t] = cx
        fa[t + 1] = cy
        for v in range(ia[vf + i], ia[vf + i + 1]):
            fa[ia[H_EDGE_P] + 2 * v] = fa[ia[H_VERTS] + 2 * v] + ox
            fa[ia[H_EDGE_P] + 2 * v + 1] = fa[ia[H_VERTS] + 2 * v + 1] + oy
    ia[k + K_TRAIL_HEAD] = head + 1 if head + 1 < size else 0
    if ia[k + K_TRAIL_LEN] < size:
        ia[k + K_TRAIL_LEN] += 1


@njit(cache=True)
def bodies_before(table: np.ndarray, fa: np.ndarray, ia: np.ndarray) -> None:  # pragma: no cover
    """Give each obstacle's kinematic guide the velocity that covers its planned move in one
    control step (chipmunk's ``cpBodySetVelocity``; the pointers are in ``ia``'s ``bodies``
    block: the ``n`` bodies, then the ``n`` guides), and its body the same velocity unless a
    contact held it off its last plan (``I_HELD``): a held body keeps its own velocity and only
    its joint's bounded force drives it, so that a blocked obstacle is never given momentum
    into what blocks it."""
    inv_dt = 1.0 / fa[ia[H_CFG] + C_DT]
    bodies = ia[H_BODIES]
    n = ia[H_N]
    for i in range(n):
        f = ia[H_FSTATE] + i * FSTATE
        vx = (fa[f + F_NX] - fa[f + F_OX]) * inv_dt
        vy = (fa[f + F_NY] - fa[f + F_OY]) * inv_dt
        if ia[ia[H_ISTATE] + i * ISTATE + I_HELD] == 0:
            call_ptr_vect(table[SET_VELOCITY], np.uint64(ia[bodies + i]), vx, vy)
        call_ptr_vect(table[SET_VELOCITY], np.uint64(ia[bodies + n + i]), vx, vy)


@njit(cache=True)
def settle(
    fa: np.ndarray, ia: np.ndarray, i: int, x: float, y: float
) -> tuple[float, float, bool]:  # pragma: no cover - compiled
    """Where obstacle ``i``, pushed by a contact from its committed offset to ``(x, y)``,
    may end: ``(x, y)`` itself when the region it swept fits (:func:`fits`), else the farthest
    point toward it whose swept region does (bisection, :data:`SETTLE_STEPS` halvings), and
    whether it was cut short.

    pymunk lets a contact sink by its slop (1 mm) before it pushes back, so a robot that
    shoves an obstacle into a wall would leave it that deep in the wall, where no swept
    region of its own fits again: it would never move on. Cut short, it ends touching, not
    inside, and goes on when its way is free."""
    f = ia[H_FSTATE] + i * FSTATE
    ox = fa[f + F_OX]
    oy = fa[f + F_OY]
    if fits(fa, ia, i, ox, oy, x, y):
        return x, y, False
    lo = 0.0
    hi = 1.0
    for _ in range(SETTLE_STEPS):
        mid = 0.5 * (lo + hi)
        if fits(fa, ia, i, ox, oy, ox + mid * (x - ox), oy + mid * (y - oy)):
            lo = mid
        else:
            hi = mid
    return ox + lo * (x - ox), oy + lo * (y - oy), True


@njit(cache=True)
def bodies_after(
    table: np.ndarray, space: int, fa: np.ndarray, ia: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Read where each body went, then commit the step (:func:`commit_step`).

    A body that ended within :data:`SNAP_M` of its planned pose (nothing pushed it: only the
    substeps' rounding moved it off) is set exactly on it, its shapes reindexed in ``space``;
    one that a contact pushed off its plan ends where pymunk put it, or short of it where that
    would leave it inside a wall or static obstacle (:func:`settle`: then at rest, set there),
    and that is its new offset (and it is ``I_HELD`` for the next step)."""
    bodies = ia[H_BODIES]
    for i in range(ia[H_N]):
        f = ia[H_FSTATE] + i * FSTATE
        body = np.uint64(ia[bodies + i])
        x, y = call_get_vect(table[GET_POSITION], body)
        nx = fa[f + F_NX]
        ny = fa[f + F_NY]
        held = ia[H_ISTATE] + i * ISTATE + I_HELD
        if abs(x - nx) <= SNAP_M and abs(y - ny) <= SNAP_M:
            call_ptr_vect(table[SET_POSITION], body, nx, ny)
            call_ptr_ptr(table[REINDEX_BODY], space, body)
            ia[held] = 0
        else:
            x, y, cut = settle(fa, ia, i, x, y)
            if cut:
                call_ptr_vect(table[SET_POSITION], body, x, y)
                call_ptr_vect(table[SET_VELOCITY], body, 0.0, 0.0)
                call_ptr_ptr(table[REINDEX_BODY], space, body)
            fa[f + F_NX] = x
            fa[f + F_NY] = y
            ia[held] = 1
    commit_step(fa, ia)


@njit(cache=True)
def want_joints(rx: float, ry: float, fa: np.ndarray, ia: np.ndarray) -> bool:  # pragma: no cover
    """Which obstacles need their joint (and their collisions with the static world) in the
    next step, the robot at ``(rx, ry)`` after this one: ``I_WANT``; whether that differs
    from ``I_JOINED`` anywhere (also into the ``K_JOINTS`` counter).

    A joint does nothing to a body that nothing touches: the body moves on its plan at the
    velocity it is given, and its plan never meets a wall or static obstacle. So only an
    obstacle that could meet the robot during the next step (its box within the robot's
    radius, the on_block margin, its own step, the fastest obstacle's step, which bounds a
    shoved robot's, and :data:`JOINT_MARGIN_M`), or one a contact still holds off its plan
    (``I_HELD``), keeps its joint: the other joints would cost the solver's 20 iterations a
    substep for nothing."""
    c = ia[H_CFG]
    dt = fa[c + C_DT]
    n = ia[H_N]
    fastest = 0.0
    for i in range(n):
        fastest = max(fastest, fa[ia[H_PARAMS] + i * PARAMS + P_SPEED])
    base = fa[c + C_NEAR] + fastest * dt + JOINT_MARGIN_M
    changed = False
    for i in range(n):
        p = ia[H_PARAMS] + i * PARAMS
        f = ia[H_FSTATE] + i * FSTATE
        s = ia[H_ISTATE] + i * ISTATE
        ox = fa[f + F_OX]
        oy = fa[f + F_OY]
        r = base + fa[p + P_SPEED] * dt
        near = not (
            rx + r < fa[p + P_BOX_X0] + ox
            or rx - r > fa[p + P_BOX_X1] + ox
            or ry + r < fa[p + P_BOX_Y0] + oy
            or ry - r > fa[p + P_BOX_Y1] + oy
        )
        want = 1 if near or ia[s + I_HELD] != 0 else 0
        ia[s + I_WANT] = want
        if want != ia[s + I_JOINED]:
            changed = True
    ia[ia[H_COUNTERS] + K_JOINTS] = 1 if changed else 0
    return changed


# fmt: off
@njit(cache=True)
def advance_moving_world(
    table: np.ndarray, handles: np.ndarray, state: np.ndarray, contact: np.ndarray,
    ray_angles: np.ndarray, offsets: np.ndarray, cell_p: np.ndarray, cell_e: np.ndarray,
    all_p: np.ndarray, all_e: np.ndarray, ranges: np.ndarray, rx: float, ry: float,
    moving_contact: np.ndarray, fa: np.ndarray, ia: np.ndarray,
) -> tuple[tuple[float, float, float], tuple[float, float], float, bool]:  # pragma: no cover
    """:func:`._stepping.advance_world` with moving obstacles (one world, one call).

    Plans the step (the robot at ``(rx, ry)``), gives each obstacle's body and guide
    (chipmunk pointers in ``ia``) the velocity that covers its move, runs the robot's
    substeps and scan, reads where each body went (:func:`bodies_after`), commits, takes
    the moving edges into ``ranges`` and the nearest distance, and decides which joints the
    next step needs (:func:`want_joints`: the world turns them on or off).
    ``moving_contact[0]`` is cleared first (the compiled pre-solve callback sets it during
    the substeps).
    """
    plan_step(rx, ry, fa, ia)
    bodies_before(table, fa, ia)
    moving_contact[0] = 0
    pose, velocity, nearest, touched = _stepping.advance_world(
        table, handles, state, contact, ray_angles, offsets, cell_p, cell_e, all_p, all_e,
        ranges,
    )
    bodies_after(table, handles[_stepping.SPACE], fa, ia)
    x, y, heading = pose
    want_joints(x, y, fa, ia)
    nearest = sense_moving(
        x, y, heading, ray_angles, state[_stepping.MAX_RANGE], fa, ia, ranges, nearest
    )
    return pose, velocity, nearest, touched
# fmt: on


@njit(cache=True)
def sense_moving(
    x: float,
    y: float,
    heading: float,
    ray_angles: np.ndarray,
    max_range_m: float,
    fa: np.ndarray,
    ia: np.ndarray,
    ranges: np.ndarray,
    nearest: float,
) -> float:  # pragma: no cover - compiled
    """The moving edges taken into a scan at ``(x, y, heading)``: ``ranges`` lowered where
    they are nearer, and ``min(nearest, their distance)`` returned (Python's ``min``:
    ``nearest`` unless strictly greater).

    An obstacle whose bounding box is beyond both ``max_range_m`` and ``nearest`` is
    skipped (no ray reaches it, none of its edges is nearer). The others' edges meet each
    ray with :func:`._kernels.cast_rays`' operations (directions computed once), starting
    from the ray's range so far, and :func:`._kernels.min_distance`'s: bitwise the minimum
    of the scan and one cast over every moving edge.
    """
    vf = ia[H_VFIRST]
    ep = ia[H_EDGE_P]
    ee = ia[H_EDGE_E]
    n = ray_angles.shape[0]
    dxs = np.empty(n)
    dys = np.empty(n)
    dirs = False
    best2 = math.inf
    for i in range(ia[H_N]):
        p = ia[H_PARAMS] + i * PARAMS
        f = ia[H_FSTATE] + i * FSTATE
        ox = fa[f + F_OX]
        oy = fa[f + F_OY]
        dx = max(fa[p + P_BOX_X0] + ox - x, 0.0, x - (fa[p + P_BOX_X1] + ox))
        dy = max(fa[p + P_BOX_Y0] + oy - y, 0.0, y - (fa[p + P_BOX_Y1] + oy))
        box_m = math.sqrt(dx * dx + dy * dy)
        if box_m > max_range_m and box_m > nearest:
            continue
        if box_m <= max_range_m and not dirs:
            for k in range(n):
                a = heading + ray_angles[k]
                dxs[k] = math.cos(a)
                dys[k] = math.sin(a)
            dirs = True
        for s in range(ia[vf + i], ia[vf + i + 1]):
            ex = fa[ee + 2 * s]
            ey = fa[ee + 2 * s + 1]
            px = fa[ep + 2 * s]
            py = fa[ep + 2 * s + 1]
            if box_m <= nearest:  # min_distance's operations
                wx = x - px
                wy = y - py
                e2 = ex * ex + ey * ey
                u = (wx * ex + wy * ey) / e2 if e2 > 0.0 else 0.0
                u = min(max(u, 0.0), 1.0)
                qx = wx - u * ex
                qy = wy - u * ey
                d2 = qx * qx + qy * qy
                if d2 < best2:
                    best2 = d2
            if box_m > max_range_m:
                continue
            wx = px - x  # cast_rays' operations
            wy = py - y
            num_t = wx * ey - wy * ex
            for k in range(n):
                rdx = dxs[k]
                rdy = dys[k]
                denom = rdx * ey - rdy * ex
                if denom == 0.0:
                    continue
                t = num_t / denom
                if t < 0.0 or t >= ranges[k]:
                    continue
                u = (wx * rdy - wy * rdx) / denom
                if 0.0 <= u <= 1.0:
                    ranges[k] = t
    best = math.sqrt(best2)
    return best if best < nearest else nearest


@njit(cache=True)
def gather_centres(
    moving: np.ndarray, floats: Any, ints: Any, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Each moving world's centroids into ``out[i]`` (``(N, k, 2)``; every moving world of
    the batch has k obstacles); rows of worlds without them are left as they are."""
    for w in range(moving.shape[0]):
        if not moving[w]:
            continue
        fa = floats[w]
        ia = ints[w]
        c = ia[H_CENTRES]
        for i in range(ia[H_N]):
            out[w, i, 0] = fa[c + 2 * i]
            out[w, i, 1] = fa[c + 2 * i + 1]
