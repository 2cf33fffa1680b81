"""MovingAI pathfinding benchmark grids (``.map``) and their scenarios (``.scen``).

A ``.map`` (Sturtevant, "Benchmarks for Grid-Based Pathfinding", 2012;
movingai.com/benchmarks) is::

    type octile
    height H
    width W
    map
    <H lines of W characters>

``@``, ``O``, ``T`` and ``W`` are blocked (out of bounds, trees, water); ``.``, ``G`` and
``S`` are passable. Each character is a square cell of ``cell_m`` metres, the first line
the top of the map. A ``.scen`` (``version 1``, then one tab-separated line per problem:
bucket, map, width, height, start x, start y, goal x, goal y, optimal length) gives start
and goal cells, column ``x`` from the left and row ``y`` from the top; the robot starts and
ends at the cells' centres, facing the goal. The map is read from the ``.scen``'s map
field, relative to the ``.scen``'s folder. The cells are traced exactly (no tolerance).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hvff_gym.workspace.importers.common import Pose, build_workspace, read_text, workspace_name
from hvff_gym.workspace.importers.raster import trace
from hvff_gym.workspace.model import DEFAULT_ROBOT_DIAMETER_M, Workspace, WorkspaceError

BLOCKED = frozenset("@OTW")
PASSABLE = frozenset(".GS")
DEFAULT_CELL_M = 1.0
"""Default cell side [m]: a one-cell corridor is twice the default robot's diameter."""


def read_map(path: Path) -> np.ndarray:
    """The blocked cells of a ``.map``, ``[row, col]`` with row 0 at the bottom.

    Raises:
        WorkspaceError: naming the file and the header field or map line that is wrong.
    """
    src = str(path)
    lines = read_text(path).splitlines()
    header: dict[str, str] = {}
    k = 0
    while k < len(lines) and lines[k].strip() != "map":
        parts = lines[k].split()
        if len(parts) != 2 or parts[0] not in ("type", "height", "width"):
            raise WorkspaceError(
                src,
                f"line {k + 1}",
                "not a MovingAI map header line",
                lines[k][:60],
                "a .map starts 'type octile', 'height H', 'width W', 'map'",
            )
        header[parts[0]] = parts[1]
        k += 1
    for key in ("type", "height", "width"):
        if key not in header:
            raise WorkspaceError(
                src, key, "missing from the header", None, f"add the '{key}' line before 'map'"
            )
    if header["type"] != "octile":
        raise WorkspaceError(
            src, "type", "only octile maps are read", header["type"], "write 'type octile'"
        )
    size = {}
    for key in ("height", "width"):
        try:
            size[key] = int(header[key])
        except ValueError:
            size[key] = 0
        if size[key] < 1:
            raise WorkspaceError(
                src, key, "expected an integer >= 1", header[key], f"give the map's {key} in cells"
            )
    rows = lines[k + 1 : k + 1 + size["height"]]
    if len(rows) != size["height"]:
        raise WorkspaceError(
            src,
            "map",
            f"{len(rows)} map lines, the header's height is {size['height']}",
            len(rows),
            "give one line per row",
        )
    grid = np.zeros((size["height"], size["width"]), dtype=bool)
    for r, line in enumerate(rows):
        line = line.rstrip("\r\n")
        where = f"map line {r + 1} (file line {k + 2 + r})"
        if len(line) != size["width"]:
            raise WorkspaceError(
                src,
                where,
                f"{len(line)} characters, the header's width is {size['width']}",
                line[:60],
                "give one character per column",
            )
        bad = set(line) - BLOCKED - PASSABLE
        if bad:
            raise WorkspaceError(
                src,
                where,
                f"unknown terrain {sorted(bad)[0]!r}",
                line[:60],
                "use @ O T W (blocked) or . G S (passable)",
            )
        grid[r] = [c in BLOCKED for c in line]
    return grid[::-1].copy()


def read_scen(path: Path) -> list[tuple[str, int, int, int, int]]:
    """A ``.scen``'s problems: ``(map name, start x, start y, goal x, goal y)`` each.

    Raises:
        WorkspaceError: naming the file and line.
    """
    src = str(path)
    lines = [line for line in read_text(path).splitlines() if line.strip()]
    if not lines or not lines[0].lower().startswith("version"):
        raise WorkspaceError(
            src,
            "line 1",
            "not a MovingAI scenario file",
            lines[0][:60] if lines else "",
            "a .scen starts 'version 1'",
        )
    out = []
    for n, line in enumerate(lines[1:], start=2):
        parts = line.split("\t") if "\t" in line else line.split()
        try:
            if len(parts) != 9:
                raise ValueError
            sx, sy, gx, gy = (int(p) for p in parts[4:8])
        except ValueError:
            raise WorkspaceError(
                src,
                f"line {n}",
                "expected 9 fields: bucket, map, width, height, start x, "
                "start y, goal x, goal y, optimal length",
                line[:80],
                "fix the scenario line",
            ) from None
        out.append((parts[1], sx, sy, gx, gy))
    if not out:
        raise WorkspaceError(src, "line 2", "no scenario in the file", 0, "add a scenario line")
    return out


def import_movingai(
    path: Path,
    *,
    scenario: int = 0,
    cell_m: float = DEFAULT_CELL_M,
    robot_diameter_m: float | None = None,
    name: str | None = None,
    licence: str | None = None,
) -> Workspace:
    """The workspace of a ``.scen`` problem (its map and its start and goal).

    Args:
        path: The ``.scen`` (a ``.map`` alone has no start or goal: an error says so).
        scenario: Which problem, 0 the first.
        cell_m: Cell side [m], > 0.
        robot_diameter_m: Default the format's (0.5 m).
        name: Default ``<map name>-<scenario>``.
        licence: Named in the description.

    Raises:
        WorkspaceError: naming the file and the field.
    """
    src = str(path)
    if path.suffix == ".map":
        read_map(path)  # a broken map is reported as such first
        raise WorkspaceError(
            src,
            "<file>",
            "a .map has no start or goal",
            path.name,
            f"give its scenario file (e.g. {path.name}.scen) instead",
        )
    if not cell_m > 0:
        raise ValueError(f"cell_m must be > 0, got {cell_m}")
    problems = read_scen(path)
    if not 0 <= scenario < len(problems):
        raise WorkspaceError(
            src,
            "scenario",
            f"the file has {len(problems)} scenarios",
            scenario,
            f"give a scenario in 0..{len(problems) - 1}",
        )
    map_name, sx, sy, gx, gy = problems[scenario]
    map_path = path.parent / map_name
    if not map_path.is_file():
        map_path = path.parent / Path(map_name).name
    if not map_path.is_file():
        raise WorkspaceError(
            src,
            f"line {scenario + 2}.map",
            "no such map file beside the .scen",
            map_name,
            "put the .map in the .scen's folder",
        )
    blocked = read_map(map_path)
    rows, cols = blocked.shape
    poses = []
    for label, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
        where = f"line {scenario + 2}.{label}"
        if not (0 <= x < cols and 0 <= y < rows):
            raise WorkspaceError(
                src,
                where,
                f"cell outside the {cols} x {rows} map",
                [x, y],
                "give a cell on the map",
            )
        if blocked[rows - 1 - y, x]:
            raise WorkspaceError(
                src, where, "cell is blocked", [x, y], "give a passable cell ('.', 'G' or 'S')"
            )
        poses.append(Pose((x + 0.5) * cell_m, (rows - 1 - y + 0.5) * cell_m))
    obstacles = trace(blocked, cell_m)
    description = (
        f"MovingAI map {map_path.name} ({cols} x {rows} cells of {cell_m:g} m), scenario "
        f"{scenario} of {path.name}. Source licence: "
        f"{licence or 'see movingai.com/benchmarks for the map collection licence'}."
    )
    return build_workspace(
        source=path,
        name=name or f"{workspace_name(map_path)}-{scenario}"[:64],
        description=description,
        obstacles=obstacles,
        start=poses[0],
        goal=poses[1],
        robot_diameter_m=DEFAULT_ROBOT_DIAMETER_M if robot_diameter_m is None else robot_diameter_m,
        field=(0.0, 0.0, cols * cell_m, rows * cell_m),
    )
