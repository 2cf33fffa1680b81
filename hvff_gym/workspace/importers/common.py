"""What the importers share: reading a source file, naming, and building the workspace.

Every importer produces obstacles, a start and a goal in the *source's* frame (metres);
:func:`build_workspace` moves them into the workspace frame (the field ``[0, W] x [0, H]``,
origin bottom-left), says in the description where the source's origin went, and validates
the result as any workspace file is validated, with the source file named in every error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hvff_gym.workspace.model import (
    FORMAT_TAG,
    MAX_NAME_LENGTH,
    MAX_TOTAL_VERTICES,
    Workspace,
    WorkspaceError,
)

MAX_SOURCE_BYTES = 64 * 1024 * 1024
"""Largest source file an importer reads [bytes] (64 MiB: a BARN world is 0.45 MB, a
4,000 x 4,000 PGM 16 MB)."""

Vertices = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Pose:
    """A start pose or goal in the source's frame.

    Attributes:
        x: [m].
        y: [m].
        heading_deg: Counter-clockwise from +x [deg]; None for a goal, or to face the goal.
    """

    x: float
    y: float
    heading_deg: float | None = None


def read_bytes(path: Path, field: str = "<file>") -> bytes:
    """The bytes of a source file, or a :class:`WorkspaceError` naming it."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise WorkspaceError(
            str(path),
            field,
            f"cannot read file: {exc.strerror or exc}",
            str(path),
            "check the path",
        ) from None
    if not path.is_file():
        raise WorkspaceError(
            str(path), field, "not a regular file", str(path), "give the path of a file"
        )
    if size > MAX_SOURCE_BYTES:
        raise WorkspaceError(
            str(path),
            field,
            f"file has {size:,} bytes, more than {MAX_SOURCE_BYTES:,}",
            str(path),
            "check the path; crop the map first",
        )
    return path.read_bytes()


def read_text(path: Path, field: str = "<file>") -> str:
    """A source file as UTF-8 (or Latin-1, which never fails) text."""
    raw = read_bytes(path, field)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def workspace_name(path: Path) -> str:
    """A valid workspace name from a file name: ``world_0.world`` -> ``world_0``."""
    stem = path.name.split(".")[0] or "imported"
    name = "".join(c if (c.isascii() and c.isalnum()) or c in "_-" else "_" for c in stem)
    return name[:MAX_NAME_LENGTH]


def parse_xy(text: str, label: str, with_heading: bool) -> Pose:
    """``"x,y"`` or ``"x,y,heading_deg"`` (command line) as a :class:`Pose`.

    Raises:
        ValueError: naming ``label`` and the expected form.
    """
    parts = [p.strip() for p in text.split(",")]
    form = "X,Y[,HEADING_DEG]" if with_heading else "X,Y"
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"{label}: expected {form} in metres, got {text!r}") from None
    if len(values) not in ((2, 3) if with_heading else (2,)) or not all(
        math.isfinite(v) for v in values
    ):
        raise ValueError(f"{label}: expected {form} (finite numbers), got {text!r}")
    return Pose(values[0], values[1], values[2] if len(values) == 3 else None)


def build_workspace(
    *,
    source: str | Path,
    name: str,
    description: str,
    obstacles: list[Vertices],
    start: Pose,
    goal: Pose,
    robot_diameter_m: float,
    field: tuple[float, float, float, float] | None = None,
    margin_m: float = 0.0,
) -> Workspace:
    """The validated workspace of an importer's obstacles, start and goal (source frame).

    Args:
        source: The source file, named in every error.
        name, description: The workspace's; the description gains where the source's
            origin lies in the workspace.
        obstacles: Polygons in the source's frame [m].
        start, goal: In the source's frame; a start without a heading faces the goal.
        robot_diameter_m: [m].
        field: ``(xmin, ymin, xmax, ymax)`` of the field in the source's frame (a raster's
            extent); None: the bounds of the obstacles, start and goal, ``margin_m`` around.
        margin_m: Free space added around those bounds when ``field`` is None [m].

    Raises:
        WorkspaceError: naming ``source`` and the field (``start``, ``goal``,
            ``obstacles[i]``...) for anything the format refuses.
    """
    total = sum(len(v) for v in obstacles)
    if total > MAX_TOTAL_VERTICES:
        raise WorkspaceError(
            str(source),
            "obstacles",
            f"the traced obstacles have {total:,} vertices together, more than the format's "
            f"{MAX_TOTAL_VERTICES:,}",
            len(obstacles),
            "crop the map to the area the robot drives in, use a coarser cell, or (ros) a "
            "larger --tolerance-m",
        )
    if field is None:
        xs = [start.x, goal.x] + [x for v in obstacles for x, _ in v]
        ys = [start.y, goal.y] + [y for v in obstacles for _, y in v]
        field = (min(xs) - margin_m, min(ys) - margin_m, max(xs) + margin_m, max(ys) + margin_m)
    x0, y0, x1, y1 = field
    heading = start.heading_deg
    if heading is None:
        heading = math.degrees(math.atan2(goal.y - start.y, goal.x - start.x))

    def shift(x: float, y: float) -> list[float]:
        # Clamped onto the field: a traced edge on the raster's border is exactly on it.
        return [min(max(x - x0, 0.0), x1 - x0), min(max(y - y0, 0.0), y1 - y0)]

    data: dict[str, Any] = {
        "format": FORMAT_TAG,
        "name": name,
        "description": f"{description} Workspace (0, 0) is the source's ({x0:g}, {y0:g}) m.",
        "size_m": [x1 - x0, y1 - y0],
        "robot_diameter_m": robot_diameter_m,
        "start": {"x": start.x - x0, "y": start.y - y0, "heading_deg": round(heading, 6)},
        "goal": {"x": goal.x - x0, "y": goal.y - y0},
        "obstacles": [{"vertices": [shift(x, y) for x, y in v]} for v in obstacles],
    }
    return Workspace.from_dict(data, source=str(source))
