"""Workspace model (format ``hvff-workspace/1``): the dataclasses, the format's limits, JSON.

A workspace is a walled rectangle ``[0, W] x [0, H]`` (metres, origin bottom-left,
x right, y up) with polygonal obstacles, a robot start pose and a goal. The file
format is a contract that other tools rely on; see docs/workspaces.md, "Workspace format".

Validation happens in :mod:`hvff_gym.workspace.io`, before anything reaches pymunk: every
problem raises :class:`WorkspaceError` naming the file, the field path, the problem, the value
and the fix. This module imports neither gymnasium nor pymunk.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from shapely.geometry import Polygon

from hvff_gym.planning.scene import Scene
from hvff_gym.sim.scene import MovingBody, SimScene

FORMAT_TAG = "hvff-workspace/1"
"""The only accepted value of a workspace file's ``format`` field."""

DEFAULT_ROBOT_DIAMETER_M = 0.5
"""Robot diameter used when a file omits ``robot_diameter_m`` [m]."""

MIN_ROBOT_DIAMETER_M = 0.01
"""Smallest accepted robot diameter [m]. Below it the disc's moment of inertia and turn rate
leave the range where the physics stays finite (a 1e-200 m robot turned positions into NaN)."""

MAX_ROBOT_DIAMETER_M = 10.0
"""Largest accepted robot diameter [m] (it must also be smaller than the field)."""

MAX_HEADING_DEG = 360.0
"""Largest accepted ``|heading_deg|`` [deg]: one turn either way admits every convention
(0..360, -180..180). Far larger headings lose the float precision a turn needs (at 1e17 deg
a control step's turn rounds to nothing)."""

HIDDEN_SUFFIX = "-Hidden"
"""Name suffix of :meth:`Workspace.with_map_hidden` (``--hide-map``), also that of
``with_unknown(1, seed)``."""

MAX_FIELD_SIZE_M = 1000.0
"""Largest accepted field width or height [m]. Far beyond any indoor scene; it keeps
coordinates well away from float overflow in shapely (which then answers nonsense). An env on
a 1,000 x 1,000 m field builds in about 0.1-0.3 s (the sensor's bucket grid grows with the
obstacles, one integer per empty 1 m cell); only grid searches over the whole field (the
geodesic progress reward, the grid policies) grow with its area."""

MAX_TOTAL_VERTICES = 10_000
"""Most vertices all obstacles may have together. Build and reset costs grow with them, and
the reset's faster than their number: pymunk indexes every edge anew in the ``Space`` each
reset rebuilds. At the limit an env is made in about 0.5 s and reset in about 0.25 s of CPU
time (``python benchmarks/perf_build.py``; 100,000 vertices took over 30 s). The largest
shipped or generated workspace has 72."""

MAX_TOTAL_EDGE_LENGTH_M = 100_000.0
"""Longest the obstacles' edges may be together [m] (100 km). The range sensor's bucket grid
holds each edge once for every 1 m cell within range of it, so its size grows with this
length whatever the vertices: a 2,000-vertex star across a 1,000 m field (970 km of edges)
needs 0.3 GB; at the limit it needs about 60 MB. The largest shipped workspace has 139 m."""

MAX_NAME_LENGTH = 64
"""Longest accepted workspace ``name`` [characters]. The name becomes a file name
(``figures/<name>.png``) and a part of the env id; generated names (``Procedural-<seed>``,
``wall-corner-<seed>``) stay far below it for any 64-bit seed."""


class WorkspaceError(ValueError):
    """A workspace file or object is invalid.

    The message reads ``<source>: <field path>: <problem> (got <value>); <fix>``.
    """

    def __init__(self, source: str, field_path: str, problem: str, value: Any, fix: str) -> None:
        self.source = source
        self.field_path = field_path
        self.problem = problem
        self.value = value
        self.fix = fix
        super().__init__(f"{source}: {field_path}: {problem} (got {_short_repr(value)}); {fix}")

    def __reduce__(self) -> tuple[Any, ...]:
        # The default rebuilds from ``self.args`` (the message alone), which fails; vector
        # envs and benchmark workers pickle exceptions across processes.
        return (type(self), (self.source, self.field_path, self.problem, self.value, self.fix))


def _short_repr(value: Any, limit: int = 120) -> str:
    # repr() itself can fail on garbage: ints beyond the str conversion limit, deep nesting.
    try:
        shown = repr(value)
    except (ValueError, RecursionError):
        shown = f"<unprintable {type(value).__name__}>"
    return shown if len(shown) <= limit else shown[: limit - 3] + "..."


@dataclass(frozen=True)
class StartPose:
    """Nominal start pose of the robot.

    Attributes:
        x: Position x [m].
        y: Position y [m].
        heading_deg: Heading, counter-clockwise from +x [deg] (degrees only at the file edge).
    """

    x: float
    y: float
    heading_deg: float

    @property
    def heading_rad(self) -> float:
        """Heading [rad]."""
        return math.radians(self.heading_deg)


@dataclass(frozen=True)
class GoalPoint:
    """Goal position.

    Attributes:
        x: Position x [m].
        y: Position y [m].
    """

    x: float
    y: float


@dataclass(frozen=True)
class Obstacle:
    """A simple polygon obstacle (either winding, concave allowed).

    Attributes:
        vertices: The polygon's vertices [m], not closed (the last is joined to the first).
        known: Whether the obstacle is on the robot's a-priori map. Unknown obstacles are
            physically present and sensed, but no policy may read them from a map.
    """

    vertices: tuple[tuple[float, float], ...]
    known: bool = True

    @property
    def polygon(self) -> Polygon:
        """The obstacle as a shapely polygon."""
        return Polygon(self.vertices)

    def edges(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The polygon's edges as ``((x0, y0), (x1, y1))`` pairs, closing edge included."""
        v = self.vertices
        return [(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]


MotionType = Literal["waypoints", "velocity", "random-walk"]
"""The kinds of :class:`Motion`."""
MOTION_TYPES: tuple[MotionType, ...] = ("waypoints", "velocity", "random-walk")
WaypointMode = Literal["loop", "ping-pong"]
"""How a waypoint path repeats: back to the first waypoint, or back along itself."""
WAYPOINT_MODES: tuple[WaypointMode, ...] = ("loop", "ping-pong")
OnBlock = Literal["wait", "reverse", "push"]
"""What a moving obstacle does when its next step would meet the robot."""
ON_BLOCK_CHOICES: tuple[OnBlock, ...] = ("wait", "reverse", "push")
MAX_OBSTACLE_SPEED_MPS = 5.0
"""Fastest accepted moving obstacle [m/s] (ten times the default robot's top speed)."""
MAX_START_DELAY_S = 3600.0
"""Longest accepted ``start_delay_s`` [s]."""
MAX_WAYPOINTS = 100
"""Most waypoints one motion may have."""
DEFAULT_MOVING_MASS_KG = 20.0
"""A moving obstacle's mass when its motion gives none [kg] (a cart; twice the default
robot's 10 kg)."""
DEFAULT_MOVING_FORCE_N = 400.0
"""The force with which a moving obstacle holds to its planned velocity when its motion gives
none [N]: twice the default robot's drive force (200 N), so the robot cannot shove it aside,
while a robot pinned against a wall stops it."""
MAX_MOVING_MASS_KG = 10_000.0
"""Heaviest accepted moving obstacle [kg]."""
MAX_MOVING_FORCE_N = 1_000_000.0
"""Largest accepted ``max_force_n`` [N]."""


@dataclass(frozen=True)
class Motion:
    """How a moving obstacle moves: it translates (never turns) from where its vertices put it.

    ``type`` chooses the motion; only the fields of that type are read (the others keep their
    defaults, and :meth:`to_dict` writes only those of the type):

    * ``"waypoints"``: the polygon's *anchor*, ``waypoints[0]`` at the vertices' position,
      travels along the waypoints at ``speed_mps`` (the polygon at waypoint ``k`` is the
      vertices shifted by ``waypoints[k] - waypoints[0]``); ``mode`` ``"loop"`` returns from
      the last waypoint to the first, ``"ping-pong"`` back along the path. With
      ``dwell_s > 0`` it stops at every waypoint it reaches and stands there that long
      (rounded to whole control steps) before it goes on: a door that opens and closes.
    * ``"velocity"``: constant ``velocity_mps``; where the next step would meet a wall or a
      static obstacle it reflects: first the x component, else the y one, else both (an exact
      reflection off axis-aligned walls and edges).
    * ``"random-walk"``: ``speed_mps`` in a heading drawn anew every ``turn_every_s`` (and
      when the next step would meet a wall or static obstacle) from a generator seeded by
      the episode (the env's ``reset(seed=...)``), so the same seed gives the same walk.

    Attributes:
        type: ``"waypoints"``, ``"velocity"`` or ``"random-walk"``.
        speed_mps: Speed along the path [m/s] (waypoints, random-walk); ``|velocity_mps|``
            for ``"velocity"``.
        waypoints: The anchor's path [m], at least 2 points (waypoints only).
        mode: ``"loop"`` or ``"ping-pong"`` (waypoints only).
        dwell_s: Pause at each waypoint reached [s], >= 0 (waypoints only; 0: none).
        velocity_mps: ``(vx, vy)`` [m/s] (velocity only).
        turn_every_s: Time between heading draws [s] (random-walk only).
        start_delay_s: The obstacle stands still for this long after a reset [s].
        on_block: When its next step would meet the robot: ``"wait"`` (stand still this
            step, try again next), ``"reverse"`` (turn back: a waypoint path is run the other
            way, a velocity or heading is negated) or ``"push"`` (keep going and shove the
            robot with at most ``max_force_n``: a robot pinned against a wall or static
            obstacle stops it).
        mass_kg: The obstacle's mass [kg] (a pymunk dynamic body that never turns).
        max_force_n: The most force [N] with which it holds to its planned velocity during a
            control step (a pivot joint to a kinematic guide, ``max_bias = 0``): what it can
            push the robot with, and what the robot must exceed to push it.

    Physics (:mod:`hvff_gym.sim.world`): at each control step the obstacle's velocity is set
    to what its plan asks (so it moves as planned where nothing touches it, exactly), and the
    joint holds it there with at most ``max_force_n``, so the force a contact with the robot
    exerts is bounded: by ``max_force_n`` plus the momentum it brings (``mass_kg`` times its
    speed, once per control step). Its shape collides with the robot and with the walls and
    static obstacles (never with another moving obstacle), so even shoved it cannot pass
    through them. The joint and the static collisions are on only while the robot can reach
    the obstacle within a step (elsewhere it is a kinematic body on its plan, which nothing
    touches).
    """

    type: MotionType
    speed_mps: float = 0.0
    waypoints: tuple[tuple[float, float], ...] = ()
    mode: WaypointMode = "loop"
    dwell_s: float = 0.0
    velocity_mps: tuple[float, float] = (0.0, 0.0)
    turn_every_s: float = 1.0
    start_delay_s: float = 0.0
    on_block: OnBlock = "wait"
    mass_kg: float = DEFAULT_MOVING_MASS_KG
    max_force_n: float = DEFAULT_MOVING_FORCE_N

    def to_dict(self) -> dict[str, Any]:
        """The motion as the JSON object of a workspace file (``mass_kg`` and
        ``max_force_n`` only where they differ from the defaults)."""
        out: dict[str, Any] = {"type": self.type}
        if self.type == "waypoints":
            out["waypoints"] = [[x, y] for x, y in self.waypoints]
            out["speed_mps"] = self.speed_mps
            out["mode"] = self.mode
            if self.dwell_s:
                out["dwell_s"] = self.dwell_s
        elif self.type == "velocity":
            out["velocity_mps"] = [self.velocity_mps[0], self.velocity_mps[1]]
        else:
            out["speed_mps"] = self.speed_mps
            out["turn_every_s"] = self.turn_every_s
        out["start_delay_s"] = self.start_delay_s
        out["on_block"] = self.on_block
        if self.mass_kg != DEFAULT_MOVING_MASS_KG:
            out["mass_kg"] = self.mass_kg
        if self.max_force_n != DEFAULT_MOVING_FORCE_N:
            out["max_force_n"] = self.max_force_n
        return out


@dataclass(frozen=True)
class MovingObstacle:
    """A convex polygon that moves (:class:`Motion`); never on the a-priori map.

    In a file it is an obstacle with a ``"motion"`` (and ``"known"`` absent or false). It is
    kept apart from :attr:`Workspace.obstacles`, which are static: the planning scene, the
    known map and the progress reward never see it; the world and its range sensor do.

    Attributes:
        vertices: The polygon's vertices at the start of an episode [m], convex, not closed.
        motion: How it moves.
    """

    vertices: tuple[tuple[float, float], ...]
    motion: Motion

    known = False
    """Always false: a moving obstacle is never on the a-priori map."""

    @property
    def polygon(self) -> Polygon:
        """The obstacle at its start pose, as a shapely polygon."""
        return Polygon(self.vertices)

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as the JSON object of a workspace file."""
        return {
            "vertices": [[x, y] for x, y in self.vertices],
            "known": False,
            "motion": self.motion.to_dict(),
        }

    def sim_body(self) -> MovingBody:
        """The obstacle as the simulation reads it (:class:`~hvff_gym.sim.scene.MovingBody`):
        its vertices, its motion's ``type`` as ``motion_type`` and every other field of the
        motion under its own name."""
        motion_fields = {f.name for f in dataclasses.fields(Motion)}
        same = {
            f.name: getattr(self.motion, f.name)
            for f in dataclasses.fields(MovingBody)
            if f.name in motion_fields
        }
        return MovingBody(vertices=self.vertices, motion_type=self.motion.type, **same)


@dataclass(frozen=True)
class Workspace:
    """An immutable, validated workspace.

    Build one with :func:`~hvff_gym.workspace.io.load_workspace` or
    :meth:`Workspace.from_dict`; both validate.

    Attributes:
        name: Short name, used in env ids (``HVFF-<name>-v0``).
        description: Free text; shipped workspaces say what they reconstruct.
        size_m: Field size ``(W, H)`` [m]; the rectangle ``[0, W] x [0, H]`` is walled.
        robot_diameter_m: Robot diameter [m] (also the differential drive's wheel base).
        start: Nominal start pose.
        goal: Goal position.
        obstacles: The static obstacles, known and unknown.
        moving_obstacles: The moving obstacles (never known); a file lists them among its
            ``obstacles``, each with a ``motion``, and :meth:`to_dict` writes them after the
            static ones.
        source: Where it came from (file path or ``"<dict>"``); used in error messages.
    """

    name: str
    description: str
    size_m: tuple[float, float]
    robot_diameter_m: float
    start: StartPose
    goal: GoalPoint
    obstacles: tuple[Obstacle, ...]
    source: str = field(default="<dict>", compare=False)
    moving_obstacles: tuple[MovingObstacle, ...] = ()

    @property
    def width_m(self) -> float:
        """Field width W [m]."""
        return self.size_m[0]

    @property
    def height_m(self) -> float:
        """Field height H [m]."""
        return self.size_m[1]

    @property
    def diagonal_m(self) -> float:
        """Field diagonal [m]: the largest possible robot-goal distance."""
        return math.hypot(*self.size_m)

    @property
    def robot_radius_m(self) -> float:
        """Robot radius [m]."""
        return 0.5 * self.robot_diameter_m

    @property
    def known_obstacles(self) -> tuple[Obstacle, ...]:
        """Obstacles on the a-priori map."""
        return tuple(o for o in self.obstacles if o.known)

    @property
    def unknown_obstacles(self) -> tuple[Obstacle, ...]:
        """Obstacles that are physically present but not on the a-priori map."""
        return tuple(o for o in self.obstacles if not o.known)

    def wall_segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The four boundary walls as segments, counter-clockwise from the origin."""
        return self.sim_scene().wall_segments()

    def with_map_hidden(self) -> Workspace:
        """This workspace with every obstacle unknown (no a-priori map), named ``<name>-Hidden``.

        The obstacles are physically unchanged; policies only meet them through the sensors.
        """
        return dataclasses.replace(
            self,
            name=f"{self.name}{HIDDEN_SUFFIX}",
            description=f"{self.name} with every obstacle unknown. {self.description}",
            obstacles=tuple(dataclasses.replace(o, known=False) for o in self.obstacles),
        )

    def with_unknown(self, fraction: float, seed: int) -> Workspace:
        """This workspace with a seeded share of its known obstacles marked unknown.

        The choice (:mod:`hvff_gym.workspace.partial`): of the ``n`` obstacles known now,
        ``floor(fraction * n + 0.5)``, the first of
        ``np.random.default_rng([seed, UNKNOWN_CHOICE_TAG]).permutation(n)``; for one seed
        a larger fraction hides a superset. The obstacles are physically unchanged; only the
        a-priori map (``known_obstacles``, the env's ``known_map``) loses them.

        Args:
            fraction: In ``[0, 1]``. 0 returns this workspace itself; 1 is
                :meth:`with_map_hidden` (``<name>-Hidden``, for any seed); in between the
                name is ``<name>-u<percent>s<seed>`` (``SPSet08-u50s0``) and the
                description lists the chosen obstacles.
            seed: An int ``>= 0``.

        Raises:
            ValueError: for a fraction outside ``[0, 1]`` or a seed that is not an int >= 0.
        """
        # partial imports this module for its types; hence the late import (as from_dict).
        from hvff_gym.workspace.partial import with_unknown

        return with_unknown(self, fraction, seed)

    def to_dict(self) -> dict[str, Any]:
        """The workspace as a JSON-ready dict in format ``hvff-workspace/1``."""
        return {
            "format": FORMAT_TAG,
            "name": self.name,
            "description": self.description,
            "size_m": [self.size_m[0], self.size_m[1]],
            "robot_diameter_m": self.robot_diameter_m,
            "start": {"x": self.start.x, "y": self.start.y, "heading_deg": self.start.heading_deg},
            "goal": {"x": self.goal.x, "y": self.goal.y},
            "obstacles": [
                {"vertices": [[x, y] for x, y in o.vertices], "known": o.known}
                for o in self.obstacles
            ]
            + [m.to_dict() for m in self.moving_obstacles],
        }

    def to_json(self, indent: int | None = 2) -> str:
        """The workspace as JSON text; ``Workspace.from_json(ws.to_json()) == ws``."""
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> Workspace:
        """Validate ``data`` (a parsed workspace file) and build a workspace.

        Raises:
            WorkspaceError: naming ``source``, the field, the problem, the value and the fix.
        """
        # io validates into these classes, so it imports this module; hence the late import.
        from hvff_gym.workspace.io import parse_workspace

        return parse_workspace(data, source)

    @classmethod
    def from_json(cls, text: str, source: str = "<json>") -> Workspace:
        """Parse and validate JSON text.

        Raises:
            WorkspaceError: if the text is not JSON (an object repeating a key included) or
                not a valid workspace.
        """
        from hvff_gym.workspace.parse import UniqueKeys

        unique_keys = UniqueKeys()
        try:
            data = json.loads(text, object_pairs_hook=unique_keys)
        except json.JSONDecodeError as exc:
            lines = exc.doc.splitlines() or [""]
            line = lines[min(exc.lineno, len(lines)) - 1]
            near = line[max(0, exc.colno - 41) : exc.colno + 40]  # one-line files can be long
            raise WorkspaceError(
                source,
                "<file>",
                f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                near.strip(),
                "fix the JSON syntax",
            ) from None
        except RecursionError:
            raise WorkspaceError(
                source,
                "<file>",
                "JSON nested too deeply to parse",
                text[:60],
                "a workspace file nests at most 4 levels",
            ) from None
        except ValueError as exc:  # e.g. an integer beyond Python's digit limit
            raise WorkspaceError(
                source,
                "<file>",
                f"JSON value cannot be read: {exc}",
                text[:60],
                "write plain numbers of a sensible size",
            ) from None
        unique_keys.check(data, source)
        return cls.from_dict(data, source)

    def scene(self, known_only: bool = False) -> Scene:
        """The planning scene: field, obstacle polygons (all, or the known ones only) and
        robot radius, for :mod:`hvff_gym.planning`."""
        obstacles = self.known_obstacles if known_only else self.obstacles
        return Scene(
            self.size_m, tuple(o.polygon for o in obstacles), self.robot_radius_m, self.source
        )

    def sim_scene(self) -> SimScene:
        """The simulation scene (:class:`~hvff_gym.sim.scene.SimScene`): field, every static
        obstacle's vertices, robot, start pose and moving obstacles, what
        :class:`~hvff_gym.sim.world.World` is built from.

        Built at the first call and kept on the workspace (every later call returns the same
        object), so that it lives exactly as long as the workspace: the static geometry the
        simulation caches by scene is freed with a discarded procedural workspace, and equal
        workspaces give equal scenes that share it. The scene trusts this workspace's
        validation and checks nothing again.
        """
        scene: SimScene | None = self.__dict__.get("_sim_scene")
        if scene is None:
            scene = SimScene(
                size_m=self.size_m,
                obstacles=tuple(o.vertices for o in self.obstacles),
                robot_diameter_m=self.robot_diameter_m,
                start_pose=(self.start.x, self.start.y, self.start.heading_rad),
                moving_obstacles=tuple(m.sim_body() for m in self.moving_obstacles),
            )
            object.__setattr__(self, "_sim_scene", scene)  # frozen: a cache, not a field
        return scene
