"""Validation of a parsed workspace file: :func:`parse_workspace`.

Every problem raises :class:`~hvff_gym.workspace.model.WorkspaceError` naming the file, the
field path, the problem, the value and the fix. :mod:`hvff_gym.workspace.io` loads files and
shipped names and calls this.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any, cast

from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from hvff_gym.workspace.model import (
    DEFAULT_ROBOT_DIAMETER_M,
    FORMAT_TAG,
    MAX_FIELD_SIZE_M,
    MAX_HEADING_DEG,
    MAX_NAME_LENGTH,
    MAX_ROBOT_DIAMETER_M,
    MAX_TOTAL_EDGE_LENGTH_M,
    MAX_TOTAL_VERTICES,
    MIN_ROBOT_DIAMETER_M,
    GoalPoint,
    MovingObstacle,
    Obstacle,
    StartPose,
    Workspace,
    WorkspaceError,
)

_TOP_KEYS_REQUIRED = ("format", "name", "size_m", "start", "goal", "obstacles")
_TOP_KEYS_OPTIONAL = ("description", "robot_diameter_m")
_WINDOWS_DEVICE_NAMES = frozenset(
    ["CON", "PRN", "AUX", "NUL"] + [f"{d}{i}" for d in ("COM", "LPT") for i in range(1, 10)]
)
"""Names Windows reserves for devices, whatever the extension: ``NUL.png`` is no file."""


class UniqueKeys:
    """A ``json.loads`` ``object_pairs_hook`` that notes every object repeating a key.

    JSON leaves a repeated key undefined (RFC 8259); Python keeps the last value, other
    readers the first, so a file with one means different things to different tools.
    ``json.loads(text, object_pairs_hook=hook)`` then ``hook.check(data, src)``.
    """

    def __init__(self) -> None:
        self._repeats: list[tuple[dict[str, Any], str]] = []

    def __call__(self, pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        obj = dict(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            for key, _ in pairs:
                if key in seen:
                    self._repeats.append((obj, key))
                    break
                seen.add(key)
        return obj

    def check(self, data: Any, src: str) -> None:
        """Raise for the first object of ``data`` (the parsed document) with a repeated key.

        Raises:
            WorkspaceError: naming ``src``, the key's path and the key.
        """
        if not self._repeats:
            return
        paths = _object_paths(data)
        # An object can be lost to a repeat of its own key one level up: report one that
        # is in the document (the outermost always is).
        for obj, key in self._repeats:
            where = paths.get(id(obj))
            if where is None:
                continue
            raise WorkspaceError(
                src,
                f"{where}.{key}" if where else key,
                f"key {key!r} appears more than once in {where or 'the top level'}",
                key,
                f"keep one {key!r} (JSON leaves a repeated key undefined: Python takes the "
                "last, other readers the first)",
            )


def _object_paths(data: Any) -> dict[int, str]:
    """The field path of every object (dict) in ``data``, by ``id``."""
    paths: dict[int, str] = {}
    stack: list[tuple[Any, str]] = [(data, "")]
    while stack:
        value, path = stack.pop()
        if isinstance(value, dict):
            paths[id(value)] = path
            stack.extend((v, f"{path}.{k}" if path else str(k)) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, f"{path}[{i}]") for i, v in enumerate(value))
    return paths


def _type_name(value: Any) -> str:
    return type(value).__name__


def _number(value: Any, src: str, path: str) -> float:
    # Python and numpy reals (np.float32 as well as np.float64); never a bool, which is an
    # int to Python but not a number in a file.
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise WorkspaceError(
            src,
            path,
            f"expected a number, found {_type_name(value)}",
            value,
            "write a plain JSON number",
        )
    try:
        out = float(value)
    except OverflowError:  # an int literal beyond the float range
        raise WorkspaceError(
            src,
            path,
            "number is out of range",
            value,
            "use a number of metres or degrees of a sensible size",
        ) from None
    if not math.isfinite(out):
        raise WorkspaceError(
            src, path, "number is not finite", value, "use a finite number of metres or degrees"
        )
    return out


def _mapping(
    value: Any, src: str, path: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    where = path if path else "<top level>"
    if not isinstance(value, Mapping):
        raise WorkspaceError(
            src,
            where,
            f"expected an object, found {_type_name(value)}",
            value,
            f"write an object with keys {list(required + optional)}",
        )
    for key in required:
        if key not in value:
            # key=str: from_dict may see keys of mixed types, which do not sort together.
            raise WorkspaceError(
                src,
                f"{path}.{key}" if path else key,
                "missing required key",
                sorted(value.keys(), key=str),
                f"add '{key}' to {where}",
            )
    allowed = set(required) | set(optional)
    for key in value:
        if key not in allowed:
            raise WorkspaceError(
                src,
                f"{path}.{key}" if path else str(key),
                "unknown key",
                key,
                f"remove it; {where} accepts only {sorted(allowed)}",
            )
    return value


def _name(name: Any, src: str) -> str:
    # The name becomes an env id and a file name (the benchmark's figures/<name>.png).
    if isinstance(name, str) and len(name) > MAX_NAME_LENGTH:
        raise WorkspaceError(
            src,
            "name",
            f"name is {len(name):,} characters long, more than the {MAX_NAME_LENGTH} allowed",
            f"{name[:MAX_NAME_LENGTH]}...",
            f"shorten it to at most {MAX_NAME_LENGTH} characters (the name becomes a file name "
            "and an env id)",
        )
    if (
        not isinstance(name, str)
        or not name
        or not all((c.isascii() and c.isalnum()) or c in "_-" for c in name)
    ):
        raise WorkspaceError(
            src,
            "name",
            "name must be a non-empty string of ASCII letters, digits, '-' or '_'",
            name,
            'pick a name usable in an env id, e.g. "MyRoom"',
        )
    if name.upper() in _WINDOWS_DEVICE_NAMES:
        raise WorkspaceError(
            src,
            "name",
            "name is a device name on Windows, where no file can bear it",
            name,
            f'pick another name, e.g. "{name}Room"',
        )
    return name


def _point(
    value: Any, src: str, path: str, what: str = "a point [x, y]", example: str = "[1.0, 2.5]"
) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise WorkspaceError(
            src, path, f"expected {what}", value, f"write two numbers, e.g. {example}"
        )
    return (_number(value[0], src, f"{path}[0]"), _number(value[1], src, f"{path}[1]"))


def parse_workspace(data: Any, src: str) -> Workspace:
    """Validate ``data`` (a parsed workspace file, from ``src``) and build a workspace.

    Raises:
        WorkspaceError: naming ``src``, the field, the problem, the value and the fix.
    """
    # The format tag first: a file of another format is best told so, not that its keys
    # are unknown.
    if isinstance(data, Mapping) and "format" in data and data["format"] != FORMAT_TAG:
        raise WorkspaceError(
            src, "format", "unsupported format tag", data["format"], f'set "format": "{FORMAT_TAG}"'
        )
    top = _mapping(data, src, "", _TOP_KEYS_REQUIRED, _TOP_KEYS_OPTIONAL)
    name = _name(top["name"], src)
    description = top.get("description", "")
    if not isinstance(description, str):
        raise WorkspaceError(
            src,
            "description",
            f"expected a string, found {_type_name(description)}",
            description,
            "write free text in quotes",
        )

    size = _point(top["size_m"], src, "size_m", "the field size [W, H]", "[16.0, 16.0]")
    for i, extent in enumerate(size):
        if not 0.0 < extent <= MAX_FIELD_SIZE_M:
            raise WorkspaceError(
                src,
                f"size_m[{i}]",
                f"field size must be positive and at most {MAX_FIELD_SIZE_M:g} m",
                extent,
                "give width and height in metres, e.g. [16.0, 16.0]",
            )
    width, height = size
    diameter = _number(
        top.get("robot_diameter_m", DEFAULT_ROBOT_DIAMETER_M), src, "robot_diameter_m"
    )
    if diameter < MIN_ROBOT_DIAMETER_M:
        raise WorkspaceError(
            src,
            "robot_diameter_m",
            f"robot diameter must be at least {MIN_ROBOT_DIAMETER_M:g} m",
            diameter,
            f"give the diameter in metres, {MIN_ROBOT_DIAMETER_M:g} to "
            f"{MAX_ROBOT_DIAMETER_M:g}, e.g. 0.5",
        )
    if diameter >= min(size):
        raise WorkspaceError(
            src,
            "robot_diameter_m",
            "robot diameter must be smaller than the field",
            diameter,
            "use e.g. 0.5, or a larger size_m",
        )
    if diameter > MAX_ROBOT_DIAMETER_M:
        raise WorkspaceError(
            src,
            "robot_diameter_m",
            f"robot diameter must be at most {MAX_ROBOT_DIAMETER_M:g} m",
            diameter,
            f"give the diameter in metres, {MIN_ROBOT_DIAMETER_M:g} to "
            f"{MAX_ROBOT_DIAMETER_M:g}, e.g. 0.5",
        )
    radius = 0.5 * diameter

    s = _mapping(top["start"], src, "start", ("x", "y", "heading_deg"))
    heading_deg = _number(s["heading_deg"], src, "start.heading_deg")
    if abs(heading_deg) > MAX_HEADING_DEG:
        raise WorkspaceError(
            src,
            "start.heading_deg",
            f"heading must be within [-{MAX_HEADING_DEG:g}, {MAX_HEADING_DEG:g}] deg",
            heading_deg,
            "give the heading in degrees counter-clockwise from +x, e.g. "
            f"{math.remainder(heading_deg, 360.0):g} for this one"
            if abs(heading_deg) < 1e15
            else "give the heading in degrees counter-clockwise from +x, e.g. 90",
        )
    start = StartPose(_number(s["x"], src, "start.x"), _number(s["y"], src, "start.y"), heading_deg)
    g = _mapping(top["goal"], src, "goal", ("x", "y"))
    goal = GoalPoint(_number(g["x"], src, "goal.x"), _number(g["y"], src, "goal.y"))

    raw_obstacles = top["obstacles"]
    if not isinstance(raw_obstacles, (list, tuple)):
        raise WorkspaceError(
            src,
            "obstacles",
            f"expected a list, found {_type_name(raw_obstacles)}",
            raw_obstacles,
            'write a list of {"vertices": [...]} objects (it may be empty)',
        )
    _check_vertex_total(raw_obstacles, src)
    parsed = [
        _obstacle(o, src, f"obstacles[{i}]", width, height) for i, o in enumerate(raw_obstacles)
    ]
    # File indices of each kind, so that errors name the obstacle as the file numbers it.
    static_at = [i for i, o in enumerate(parsed) if isinstance(o, Obstacle)]
    moving_at = [i for i, o in enumerate(parsed) if isinstance(o, MovingObstacle)]
    obstacles = tuple(cast(Obstacle, parsed[i]) for i in static_at)
    moving = tuple(cast(MovingObstacle, parsed[i]) for i in moving_at)
    _check_edge_length(obstacles, src)

    for label, x, y in (("start", start.x, start.y), ("goal", goal.x, goal.y)):
        _check_free_point(src, label, x, y, radius, width, height, obstacles, static_at)
    if moving:
        # Late import: parse_motion uses this module's helpers.
        from hvff_gym.workspace.parse_motion import check_moving_obstacles

        check_moving_obstacles(
            moving, moving_at, obstacles, static_at, start, radius, (width, height), src
        )
    if math.hypot(goal.x - start.x, goal.y - start.y) < 1e-9:
        raise WorkspaceError(
            src, "goal", "goal equals start", [goal.x, goal.y], "move the goal away from the start"
        )
    return Workspace(
        name=name,
        description=description,
        size_m=(width, height),
        robot_diameter_m=diameter,
        start=start,
        goal=goal,
        obstacles=obstacles,
        source=src,
        moving_obstacles=moving,
    )


def _check_vertex_total(raw_obstacles: Any, src: str) -> None:
    """Refuse more than ``MAX_TOTAL_VERTICES`` vertices in all, before any is validated (a
    file of a million vertices takes seconds to validate)."""
    counts = [
        len(o["vertices"])
        if isinstance(o, Mapping) and isinstance(o.get("vertices"), (list, tuple))
        else 0
        for o in raw_obstacles
    ]
    total = sum(counts)
    if total <= MAX_TOTAL_VERTICES:
        return
    running = 0
    for i, count in enumerate(counts):  # name the obstacle that passes the limit
        running += count
        if running > MAX_TOTAL_VERTICES:
            raise WorkspaceError(
                src,
                f"obstacles[{i}].vertices",
                f"the obstacles have {total:,} vertices in all, more than the "
                f"{MAX_TOTAL_VERTICES:,} allowed; the count passes the limit at this obstacle",
                total,
                "simplify the polygons (e.g. shapely's simplify() with a tolerance of a few "
                "cm) or split the scene into several workspaces",
            )


def _check_edge_length(obstacles: tuple[Obstacle, ...], src: str) -> None:
    """Refuse obstacle edges longer than ``MAX_TOTAL_EDGE_LENGTH_M`` together."""
    running = 0.0
    for i, o in enumerate(obstacles):
        v = o.vertices
        running += sum(math.dist(v[k - 1], v[k]) for k in range(len(v)))
        if running > MAX_TOTAL_EDGE_LENGTH_M:
            total = running + sum(
                math.dist(a, b) for later in obstacles[i + 1 :] for a, b in later.edges()
            )
            raise WorkspaceError(
                src,
                f"obstacles[{i}]",
                f"the obstacles' edges are {total:,.0f} m long together, more than the "
                f"{MAX_TOTAL_EDGE_LENGTH_M:,.0f} m allowed; the sum passes the limit at this "
                "obstacle",
                round(total),
                "use fewer or shorter obstacles (the range sensor indexes every metre of edge)",
            )


def _obstacle(
    value: Any, src: str, path: str, width: float, height: float
) -> Obstacle | MovingObstacle:
    o = _mapping(value, src, path, ("vertices",), ("known", "motion"))
    known = o.get("known", "motion" not in o)
    if not isinstance(known, bool):
        raise WorkspaceError(
            src,
            f"{path}.known",
            f"expected true or false, found {_type_name(known)}",
            known,
            "write true or false",
        )
    if known and "motion" in o:
        raise WorkspaceError(
            src,
            f"{path}.known",
            "a moving obstacle cannot be on the a-priori map",
            known,
            'write "known": false (or leave it out), or remove the "motion"',
        )
    raw = o["vertices"]
    vpath = f"{path}.vertices"
    if not isinstance(raw, (list, tuple)):
        raise WorkspaceError(
            src,
            vpath,
            f"expected a list of points, found {_type_name(raw)}",
            raw,
            "write [[x0, y0], [x1, y1], [x2, y2], ...]",
        )
    vertices = tuple(_point(p, src, f"{vpath}[{k}]") for k, p in enumerate(raw))
    if len(vertices) >= 2 and vertices[0] == vertices[-1]:
        vertices = vertices[:-1]  # tolerate an explicitly closed ring
    if len(vertices) < 3:
        raise WorkspaceError(
            src,
            vpath,
            f"a polygon needs at least 3 vertices, found {len(vertices)}",
            raw,
            "give 3 or more distinct points",
        )
    for k in range(len(vertices)):
        # shapely accepts repeated points, but they make zero-length edges for the
        # sensor and pymunk.
        if vertices[k] == vertices[k - 1]:
            raise WorkspaceError(
                src,
                f"{vpath}[{k}]",
                f"repeats vertex {(k - 1) % len(vertices)}",
                list(vertices[k]),
                "remove the duplicate point",
            )
    for k, (x, y) in enumerate(vertices):
        if not (0.0 <= x <= width and 0.0 <= y <= height):
            raise WorkspaceError(
                src,
                f"{vpath}[{k}]",
                f"vertex outside the field [0, {width:g}] x [0, {height:g}]",
                [x, y],
                "move it inside size_m",
            )
    poly = Polygon(vertices)
    if not poly.is_valid or poly.area < 1e-9:
        _explain_invalid(vertices, poly, raw, src, vpath)
    if "motion" in o:
        from hvff_gym.workspace.parse_motion import moving_obstacle

        return moving_obstacle(vertices, poly, o["motion"], src, path, width, height)
    return Obstacle(vertices=vertices, known=known)


def _explain_invalid(
    vertices: tuple[tuple[float, float], ...], poly: Polygon, raw: Any, src: str, vpath: str
) -> None:
    """Raise the most specific error for an invalid or zero-area polygon.

    Three vertices on a line are fine when the outline runs straight through the middle one
    (it is kept: a vertex on an edge); they are an error when the outline doubles back
    there, making a spike of zero width that pymunk and the sensor would see as a wall.
    """
    n = len(vertices)

    def cross(i: int) -> float:
        (ax, ay), (bx, by), (cx, cy) = vertices[i - 1], vertices[i], vertices[(i + 1) % n]
        return (bx - ax) * (cy - by) - (by - ay) * (cx - bx)

    if all(cross(i) == 0.0 for i in range(n)):
        raise WorkspaceError(
            src,
            vpath,
            "all vertices lie on one line: the polygon has zero area",
            raw,
            "give vertices that enclose an area",
        )
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = vertices[i - 1], vertices[i], vertices[(i + 1) % n]
        back = (bx - ax) * (cx - bx) + (by - ay) * (cy - by) < 0.0
        if cross(i) == 0.0 and back:
            raise WorkspaceError(
                src,
                vpath,
                f"vertices {(i - 1) % n}, {i}, {(i + 1) % n} are "
                f"collinear and the outline doubles back at vertex {i}",
                raw,
                f"remove vertex {i} {list(vertices[i])}",
            )
    if not poly.is_valid:
        raise WorkspaceError(
            src,
            vpath,
            f"polygon is not simple ({explain_validity(poly)})",
            raw,
            "reorder the vertices so that edges do not cross or repeat",
        )
    raise WorkspaceError(
        src, vpath, "polygon has zero area", raw, "give vertices that enclose an area"
    )


def _check_free_point(
    src: str,
    label: str,
    x: float,
    y: float,
    radius: float,
    width: float,
    height: float,
    obstacles: tuple[Obstacle, ...],
    indices: list[int] | None = None,
) -> None:
    """Refuse a start or goal outside the field, near a wall, in or near an obstacle
    (``obstacles[k]`` is named ``obstacles[indices[k]]``, its index in the file)."""
    at = indices if indices is not None else list(range(len(obstacles)))
    if not (0.0 <= x <= width and 0.0 <= y <= height):
        raise WorkspaceError(
            src,
            label,
            f"{label} is outside the field [0, {width:g}] x [0, {height:g}]",
            [x, y],
            f"move {label} inside size_m, at least the robot radius ({radius:g} m) from every wall",
        )
    if not (radius <= x <= width - radius and radius <= y <= height - radius):
        raise WorkspaceError(
            src,
            label,
            f"{label} is closer than the robot radius ({radius:g} m) to a wall",
            [x, y],
            f"keep {label} within [{radius:g}, W-{radius:g}] x [{radius:g}, H-{radius:g}]",
        )
    p = Point(x, y)
    for i, o in zip(at, obstacles, strict=True):
        poly = o.polygon
        if poly.contains(p):
            raise WorkspaceError(
                src,
                label,
                f"{label} is inside obstacles[{i}]",
                [x, y],
                f"move {label} out of the obstacle",
            )
        d = poly.exterior.distance(p)
        if d < radius:
            raise WorkspaceError(
                src,
                label,
                f"{label} is {d:.3f} m from obstacles[{i}], closer "
                f"than the robot radius {radius:g} m",
                [x, y],
                f"move {label} at least {radius:g} m away from every obstacle",
            )
