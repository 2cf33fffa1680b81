"""Moving obstacles: where each is, and where it goes next (no pymunk here).

:class:`MovingObstacles` holds the state of a scene's moving obstacles (each a convex
polygon that translates, :class:`~hvff_gym.sim.scene.MovingBody`) in flat arrays and plans one
control step at a time in compiled code (:mod:`._moving_kernels`, numba);
:class:`~hvff_gym.sim.world.World` turns the plan into the velocities of dynamic pymunk
bodies, in the same compiled call where pymunk's C calls work
(:func:`._moving_kernels.advance_moving_world`).

Why planned, not only simulated: a body driven at a velocity presses into whatever its way
crosses, and a pymunk contact yields by its slop. So every step is checked before it is
taken: the region the polygon sweeps (the
convex hull of its two poses, exact for a convex polygon) must stay inside the field and
clear of every static obstacle (each a simple polygon, concave allowed: a bounding-box test,
then the rims' segment distance and a containment test, touching within
:data:`~._moving_kernels.CONTACT_EPS_M` counting as meeting), else the motion's own rule
applies (a velocity reflects, a random walk draws a new heading, a waypoint step that would
cut a corner stops at the corner), and a step that still does not fit is not taken. A moving
obstacle's own motion therefore never overlaps a wall or a static obstacle, not even by a
contact's depth. The robot is checked next, at its pose before the step: a swept region within
``margin_m`` of the robot's rim triggers ``on_block`` (unless the obstacle is already that
near and the step takes it farther); ``"push"`` moves anyway. A waypoint path with
``dwell_s`` stops at every waypoint it reaches and stands there for ``dwell_s`` (rounded to
whole control steps) before it goes on.

The plan is a velocity, not a pose: :class:`~hvff_gym.sim.world.World` makes each obstacle a
pymunk *dynamic* body of the motion's ``mass_kg`` that never turns, gives it the planned
velocity at the start of the step and holds it there through the substeps with a pivot joint
to a kinematic guide (``max_bias = 0``, ``max_force`` = the motion's ``max_force_n``). Where
nothing touches it, it ends on its planned pose (within rounding, which is then dropped:
``SNAP_M``); where the robot blocks it or pushes it, it ends where pymunk puts it, and the
next step is planned from there. So the robot meets a moving obstacle with a bounded force:
``"wait"`` and ``"reverse"`` never drive an obstacle into the robot (only the robot can drive
into one, and cannot shove one whose ``max_force_n`` exceeds its drive force), ``"push"``
shoves it with at most ``max_force_n`` plus the obstacle's momentum, and a robot pinned
against a wall or static obstacle stops the pusher. The obstacles' shapes also collide with
the walls and static obstacles (not with each other), so a shoved obstacle cannot pass
through them either, and a shove that would sink it into one by pymunk's contact slop
(1 mm) is cut short where it touches (:func:`~._moving_kernels.settle`): it never ends
inside one, and its own next step fits again. Far from the robot the joint does
nothing, so there the body is kinematic, without joint or static collisions: the world turns
them on from the step after which the robot could reach it
(:func:`~._moving_kernels.want_joints`).

Time counts in control steps (an int); the only randomness is a random walk's headings, a
counter-based stream per obstacle keyed by the reset's seed
(:func:`~._moving_kernels.uniform01`), so a step is a pure function of the state, the
robot's pose and the seed: the same seed and actions give bitwise the same motion. Python
objects (``offsets``, ``poses()``, ``polygons()``, ``trails``) are built from the arrays
only when asked for.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from shapely.geometry import Polygon

from hvff_gym.sim import _moving_kernels as mk
from hvff_gym.sim.scene import MovingBody, SimScene

TRAIL_STEPS = 20
"""Positions kept per moving obstacle for the rendered trail (2 s at 0.1 s steps)."""
RANDOM_WALK_TAG = 0x6D6F76
"""Mixed into a random walk's stream key, so that its draws are no other stream's."""
REDRAWS = mk.REDRAWS
"""Headings a random walk tries when its next step would meet a wall or static obstacle."""

_TYPES = {"waypoints": mk.WAYPOINTS, "velocity": mk.VELOCITY, "random-walk": mk.RANDOM_WALK}
_MODES = {"loop": mk.LOOP, "ping-pong": mk.PING_PONG}
_ON_BLOCK = {"wait": mk.WAIT, "reverse": mk.REVERSE, "push": mk.PUSH}


def _rows(points: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``points`` stacked ``(K, 2)`` and their offsets ``(len + 1,)`` (int64)."""
    first = np.zeros(len(points) + 1, dtype=np.int64)
    first[1:] = np.cumsum([len(p) for p in points], dtype=np.int64)
    stacked = np.concatenate(points) if points else np.zeros((0, 2))
    return np.ascontiguousarray(stacked, dtype=np.float64).reshape(-1, 2), first


class MovingObstacles:
    """The moving obstacles of one world: state, plan of a step, edges for the sensor.

    Args:
        scene: Its ``moving_obstacles`` are simulated, against its static obstacles.
        control_dt_s: Length of a control step [s].
        margin_m: How near the robot's rim a swept region may come before ``on_block``
            applies [m]: the robot's own travel in one step, so that a waiting obstacle is
            never run into by its own motion.

    Everything the kernels read or write is in two flat arrays, :attr:`floats` (float64) and
    :attr:`ints` (int64), laid out as :mod:`._moving_kernels` says (two arrays: a compiled call
    costs per array argument); the named attributes (``params``, ``fstate``, ``edge_p``, ...)
    are views into them. :meth:`plan` and :meth:`commit` run the kernels on them, and
    :func:`._moving_kernels.advance_moving_world` takes them as they are.
    """

    def __init__(
        self,
        scene: SimScene,
        control_dt_s: float,
        margin_m: float,
    ) -> None:
        self.obstacles: tuple[MovingBody, ...] = scene.moving_obstacles
        """The moving obstacles as the scene describes them (start poses and motions)."""
        self.size_m = scene.size_m
        self.radius_m = scene.robot_radius_m
        self.dt_s = float(control_dt_s)
        self.margin_m = float(margin_m)
        n = len(self.obstacles)
        self.vertices = [np.asarray(o.vertices, dtype=np.float64) for o in self.obstacles]
        polygons = [Polygon(o.vertices) for o in self.obstacles]
        self.centroids = [(float(p.centroid.x), float(p.centroid.y)) for p in polygons]
        self._centroid = np.asarray(self.centroids, dtype=np.float64).reshape(n, 2)
        verts, vfirst = _rows(self.vertices)
        wps, wfirst = _rows(
            [np.asarray(o.waypoints, dtype=np.float64).reshape(-1, 2) for o in self.obstacles]
        )
        statics = [np.asarray(v, dtype=np.float64) for v in scene.obstacles]
        sverts, sfirst = _rows(statics)
        sbox = np.asarray(
            [(*v.min(axis=0), *v.max(axis=0)) for v in statics], dtype=np.float64
        ).reshape(-1, 4)
        edge_e = _rows([np.roll(v, -1, axis=0) - v for v in self.vertices])[0]
        k = len(verts)
        # The layout: each block's size, in order.
        floats = {
            "cfg": mk.CFG, "params": n * mk.PARAMS, "verts": 2 * k, "edge_e": 2 * k,
            "edge_p": 2 * k, "wps": wps.size, "sverts": sverts.size, "sbox": sbox.size,
            "fstate": n * mk.FSTATE, "trails": n * TRAIL_STEPS * 2, "centres": 2 * n,
        }  # fmt: skip
        ints = {
            "counters": mk.COUNTERS, "vfirst": n + 1, "wfirst": n + 1, "sfirst": len(sfirst),
            "istate": n * mk.ISTATE, "keys": n, "bodies": 2 * n,
        }  # fmt: skip
        self.floats = np.zeros(sum(floats.values()))
        self.ints = np.zeros(mk.HEADER + sum(ints.values()), dtype=np.int64)
        header = {
            "cfg": mk.H_CFG, "params": mk.H_PARAMS, "verts": mk.H_VERTS, "edge_e": mk.H_EDGE_E,
            "edge_p": mk.H_EDGE_P, "wps": mk.H_WPS, "sverts": mk.H_SVERTS, "sbox": mk.H_SBOX,
            "fstate": mk.H_FSTATE, "trails": mk.H_TRAILS, "counters": mk.H_COUNTERS,
            "vfirst": mk.H_VFIRST, "wfirst": mk.H_WFIRST, "sfirst": mk.H_SFIRST,
            "istate": mk.H_ISTATE, "keys": mk.H_KEYS, "bodies": mk.H_BODIES,
            "centres": mk.H_CENTRES,
        }  # fmt: skip
        at = 0
        for name, size in floats.items():
            self.ints[header[name]] = at
            at += size
        at = mk.HEADER
        for name, size in ints.items():
            self.ints[header[name]] = at
            at += size
        self.ints[mk.H_N], self.ints[mk.H_M], self.ints[mk.H_K] = n, len(statics), k
        self.ints[mk.H_TRAIL], self.ints[mk.H_S], self.ints[mk.H_WN] = (
            TRAIL_STEPS,
            len(sverts),
            len(wps),
        )
        self._bind_views()
        self.cfg[[mk.C_W, mk.C_H]] = self.size_m
        self.cfg[mk.C_DT] = self.dt_s
        self.cfg[mk.C_RADIUS] = self.radius_m
        self.cfg[mk.C_NEAR] = self.radius_m + self.margin_m
        for i, (m, v) in enumerate(zip(self.obstacles, self.vertices, strict=True)):
            row = self.params[i]
            row[mk.P_TYPE] = _TYPES[m.motion_type]
            row[mk.P_SPEED] = m.speed_mps
            row[mk.P_MODE] = _MODES[m.mode]
            row[mk.P_DELAY] = m.start_delay_s
            row[mk.P_ON_BLOCK] = _ON_BLOCK[m.on_block]
            row[mk.P_TURN_STEPS] = max(1, round(m.turn_every_s / self.dt_s))
            row[mk.P_VX], row[mk.P_VY] = m.velocity_mps
            row[mk.P_DWELL_STEPS] = round(m.dwell_s / self.dt_s)
            row[mk.P_BOX_X0], row[mk.P_BOX_Y0] = v.min(axis=0)
            row[mk.P_BOX_X1], row[mk.P_BOX_Y1] = v.max(axis=0)
            row[mk.P_CX], row[mk.P_CY] = self.centroids[i]
        self.verts[:] = verts
        self.edge_e[:] = edge_e
        self.wps[:] = wps
        self.sverts[:] = sverts
        self.sbox[:] = sbox
        self.vfirst[:] = vfirst
        self.wfirst[:] = wfirst
        self.sfirst[:] = sfirst
        self.reset(0)

    def _bind_views(self) -> None:
        """The named views into :attr:`floats` and :attr:`ints` (after building or unpickling)."""
        fa, ia = self.floats, self.ints
        n, k = int(ia[mk.H_N]), int(ia[mk.H_K])

        def f(block: int, size: int) -> np.ndarray:
            at = int(ia[block])
            return fa[at : at + size]

        def i(block: int, size: int) -> np.ndarray:
            at = int(ia[block])
            return ia[at : at + size]

        self.cfg = f(mk.H_CFG, mk.CFG)
        self.params = f(mk.H_PARAMS, n * mk.PARAMS).reshape(n, mk.PARAMS)
        self.verts = f(mk.H_VERTS, 2 * k).reshape(k, 2)
        self.edge_e = f(mk.H_EDGE_E, 2 * k).reshape(k, 2)
        """Edge vectors of every moving polygon, ``(K, 2)`` [m]: fixed, since they translate."""
        self.edge_p = f(mk.H_EDGE_P, 2 * k).reshape(k, 2)
        """Edge start points at the current poses, ``(K, 2)`` [m] (updated in place)."""
        w = int(ia[mk.H_WN])
        self.wps = f(mk.H_WPS, 2 * w).reshape(w, 2)
        s, m = int(ia[mk.H_S]), int(ia[mk.H_M])
        self.sverts = f(mk.H_SVERTS, 2 * s).reshape(s, 2)
        self.sbox = f(mk.H_SBOX, 4 * m).reshape(m, 4)
        self.fstate = f(mk.H_FSTATE, n * mk.FSTATE).reshape(n, mk.FSTATE)
        self.centres = f(mk.H_CENTRES, 2 * n).reshape(n, 2)
        """Each obstacle's centroid now, ``(n, 2)`` [m]."""
        self.trail_xy = f(mk.H_TRAILS, n * TRAIL_STEPS * 2).reshape(n, TRAIL_STEPS, 2)
        """The trails' ring buffer, ``(n, TRAIL_STEPS, 2)`` [m] (see :attr:`trails`)."""
        self.counters = i(mk.H_COUNTERS, mk.COUNTERS)
        self.vfirst = i(mk.H_VFIRST, n + 1)
        self.wfirst = i(mk.H_WFIRST, n + 1)
        self.sfirst = i(mk.H_SFIRST, m + 1)
        self.istate = i(mk.H_ISTATE, n * mk.ISTATE).reshape(n, mk.ISTATE)
        self.keys = i(mk.H_KEYS, n)
        """Each random walk's stream key (a uint64's bits)."""
        self.bodies = i(mk.H_BODIES, 2 * n)
        """The world's bodies of the obstacles, then their kinematic guides (chipmunk
        pointers), set by the world."""

    _VIEWS = (
        "cfg", "params", "verts", "centres", "edge_e", "edge_p", "wps", "sverts", "sbox", "fstate",
        "trail_xy", "counters", "vfirst", "wfirst", "sfirst", "istate", "keys", "bodies",
    )  # fmt: skip

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_views()

    def __len__(self) -> int:
        return len(self.obstacles)

    def reset(self, seed: int) -> None:
        """Every obstacle back at its start pose; random walks keyed from ``seed``."""
        n = len(self.obstacles)
        self.counters[:] = 0
        self.fstate[:] = 0.0
        self.fstate[:, mk.F_VX] = self.params[:, mk.P_VX]
        self.fstate[:, mk.F_VY] = self.params[:, mk.P_VY]
        self.istate[:] = 0
        self.istate[:, mk.I_LEG] = 1
        self.istate[:, mk.I_DIR] = 1
        keys = [mk.walk_key(int(seed), RANDOM_WALK_TAG, i) for i in range(n)]
        self.keys[:] = np.array(keys, dtype=np.uint64).view(np.int64)
        self.trail_xy[:, 0] = self._centroid
        self.centres[:] = self._centroid
        self.counters[mk.K_TRAIL_HEAD] = 1 % TRAIL_STEPS
        self.counters[mk.K_TRAIL_LEN] = 1
        self.edge_p[:] = self.verts

    # ------------------------------------------------------------------ views

    @property
    def steps(self) -> int:
        """Control steps since the reset."""
        return int(self.counters[mk.K_STEPS])

    @property
    def offset(self) -> np.ndarray:
        """Each obstacle's offset from its file pose now, ``(n, 2)`` [m] (a view)."""
        return self.fstate[:, mk.F_OX : mk.F_OY + 1]

    @property
    def planned(self) -> np.ndarray:
        """The offsets :meth:`plan` decided, ``(n, 2)`` [m] (a view)."""
        return self.fstate[:, mk.F_NX : mk.F_NY + 1]

    @property
    def offsets(self) -> list[tuple[float, float]]:
        """Each obstacle's offset now, as ``(dx, dy)`` tuples [m]."""
        return [(x, y) for x, y in self.offset.tolist()]

    @property
    def velocities(self) -> list[tuple[float, float]]:
        """Each velocity motion's current velocity ``(vx, vy)`` [m/s] (as reflected)."""
        return [(x, y) for x, y in self.fstate[:, mk.F_VX : mk.F_VY + 1].tolist()]

    def centre_xy(self, i: int) -> tuple[float, float]:
        """Obstacle ``i``'s centroid now [m]."""
        (cx, cy), (dx, dy) = self.centroids[i], self.offsets[i]
        return (cx + dx, cy + dy)

    def poses(self) -> tuple[tuple[float, float], ...]:
        """Each obstacle's centroid ``(x [m], y [m])`` now (they translate, never turn)."""
        return tuple(map(tuple, self.centres.tolist()))

    def polygons(self) -> list[np.ndarray]:
        """Each obstacle's vertices now, ``(n_i, 2)`` [m]."""
        return [v + d for v, d in zip(self.vertices, self.offset, strict=True)]

    @property
    def trails(self) -> list[np.ndarray]:
        """Each obstacle's last positions (centroids, oldest first, at most
        :data:`TRAIL_STEPS`), ``(k, 2)`` [m]."""
        head, count = int(self.counters[mk.K_TRAIL_HEAD]), int(self.counters[mk.K_TRAIL_LEN])
        order = [(head - count + k) % TRAIL_STEPS for k in range(count)]
        return [t[order] for t in self.trail_xy]

    # ------------------------------------------------------------------ one step

    def plan(self, robot_xy: tuple[float, float]) -> np.ndarray:
        """Decide this control step's move of every obstacle; the new offsets ``(n, 2)``
        [m] (:attr:`planned`, a view).

        Nothing moves until :meth:`commit`; the world sets each body's velocity to
        ``(new - old) / dt`` for the substeps and then commits.

        Args:
            robot_xy: The robot's centre before the step [m].
        """
        mk.plan_step(float(robot_xy[0]), float(robot_xy[1]), self.floats, self.ints)
        return self.planned

    def commit(self) -> None:
        """Take the step :meth:`plan` decided."""
        mk.commit_step(self.floats, self.ints)
