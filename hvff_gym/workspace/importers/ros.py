"""ROS ``map_server`` maps (``map.yaml`` + a PGM or PNG image) as workspaces.

The YAML's fields, as ``map_server`` reads them: ``image`` (relative to the YAML),
``resolution`` [m/pixel], ``origin`` ``[x, y, yaw]`` (the lower-left pixel's corner in the
map frame; only yaw 0 is accepted), ``occupied_thresh``, ``free_thresh``, ``negate`` and
``mode`` (``trinary``, the default, ``scale`` or ``raw``). A pixel's occupancy is
``p = (255 - v) / 255`` (``v / 255`` with ``negate: 1``; the mean of the colour channels for
a colour image), or ``v / 100`` in ``raw`` mode: occupied if ``p > occupied_thresh``, free if
``p < free_thresh``, else **unknown** (as is a transparent pixel, and in ``raw`` mode any
``v > 100``).

Unknown cells are obstacles by default (``unknown="occupied"``): a SLAM map is unknown
outside what the robot saw, and a robot that drives there has left the map. ``unknown="free"``
opens them. The occupied cells are traced with a tolerance of two pixels by default
(:data:`DEFAULT_TOLERANCE_PX`; conservative: see :mod:`~hvff_gym.workspace.importers.raster`)
and the image's extent is the walled field.

A map has no start or goal: give them (map frame) as the YAML's extra keys ``start: [x, y]``
or ``[x, y, heading_deg]`` and ``goal: [x, y]`` (``map_server`` ignores keys it does not
know), or on the command line, which takes precedence.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from hvff_gym.workspace.importers.common import Pose, build_workspace, read_bytes, read_text
from hvff_gym.workspace.importers.raster import trace
from hvff_gym.workspace.model import DEFAULT_ROBOT_DIAMETER_M, Workspace, WorkspaceError

DEFAULT_TOLERANCE_PX = 2.0
"""Default simplification tolerance, in pixels (times ``resolution`` in metres): two, so
that a wall's one-pixel staircase (its corners 0.7 px off the line) becomes a straight edge;
obstacles grow by at most 2 px (0.1 m at map_saver's usual 0.05 m)."""

MODES = ("trinary", "scale", "raw")
UNKNOWN_RULES = ("occupied", "free")
INSTALL_HINT = "pip install 'hvff-gym[maps]'"


def _yaml(path: Path) -> dict[str, Any]:
    try:
        import yaml  # type: ignore[import-untyped, unused-ignore]
    except ImportError:  # pragma: no cover - an install without the extra
        raise WorkspaceError(
            str(path), "<file>", "reading a ROS map needs PyYAML", "yaml", INSTALL_HINT
        ) from None
    try:
        data = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise WorkspaceError(
            str(path),
            "<file>",
            f"not YAML: {exc}".splitlines()[0],
            path.name,
            "give a map_server map.yaml",
        ) from None
    if not isinstance(data, dict) or "image" not in data:
        raise WorkspaceError(
            str(path),
            "image",
            "not a map_server YAML (no 'image' field)",
            type(data).__name__,
            "give the map.yaml that map_server's map_saver wrote",
        )
    return data


def _field_number(data: dict[str, Any], key: str, src: str, default: float | None = None) -> float:
    value = data.get(key, default)
    if value is None:
        raise WorkspaceError(src, key, "missing", None, f"add '{key}:' to the YAML")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise WorkspaceError(src, key, "expected a number", value, f"write '{key}:' as a number")
    return float(value)


def _pose(value: Any, src: str, key: str, with_heading: bool) -> Pose:
    ok = isinstance(value, (list, tuple)) and len(value) in ((2, 3) if with_heading else (2,))
    if ok:
        ok = all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    if not ok:
        form = "[x, y] or [x, y, heading_deg]" if with_heading else "[x, y]"
        raise WorkspaceError(
            src, key, f"expected {form} in metres (map frame)", value, f"write '{key}: {form}'"
        )
    return Pose(float(value[0]), float(value[1]), float(value[2]) if len(value) == 3 else None)


def occupancy(path: Path) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """The map's occupied and unknown cells (row 0 at the bottom), and its YAML.

    Raises:
        WorkspaceError: naming the YAML (or the image) and the field for a missing image,
            thresholds outside ``0 <= free_thresh < occupied_thresh <= 1``, an unknown mode,
            a non-zero origin yaw.
    """
    src = str(path)
    data = _yaml(path)
    image_name = data["image"]
    if not isinstance(image_name, str) or not image_name:
        raise WorkspaceError(
            src, "image", "expected a file name", image_name, "write 'image: map.pgm'"
        )
    image_path = (
        (path.parent / image_name) if not Path(image_name).is_absolute() else Path(image_name)
    )
    if not image_path.is_file():
        raise WorkspaceError(
            src,
            "image",
            f"no such image file {image_path}",
            image_name,
            "put the image beside the YAML or fix the 'image:' path",
        )
    occupied_t = _field_number(data, "occupied_thresh", src, 0.65)
    free_t = _field_number(data, "free_thresh", src, 0.196)
    if not 0.0 <= free_t < occupied_t <= 1.0:
        raise WorkspaceError(
            src,
            "occupied_thresh/free_thresh",
            "thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1",
            [free_t, occupied_t],
            "use map_saver's defaults, free_thresh: 0.196, occupied_thresh: 0.65",
        )
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise WorkspaceError(src, "mode", "unknown mode", mode, f"use one of {', '.join(MODES)}")
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise WorkspaceError(src, "negate", "expected 0 or 1", negate, "write 'negate: 0'")
    origin = data.get("origin", [0.0, 0.0, 0.0])
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) != 3
        or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in origin)
    ):
        raise WorkspaceError(
            src,
            "origin",
            "expected [x, y, yaw]",
            origin,
            "write 'origin: [x, y, 0.0]' (metres, radians)",
        )
    if origin[2] != 0:
        raise WorkspaceError(
            src,
            "origin",
            "a rotated map (yaw != 0) is not supported",
            origin,
            "rotate the image so that its yaw is 0",
        )
    _field_number(data, "resolution", src)
    if data["resolution"] <= 0:
        raise WorkspaceError(
            src,
            "resolution",
            "must be > 0",
            data["resolution"],
            "give the metres per pixel, e.g. 0.05",
        )
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover
        raise WorkspaceError(
            src, "image", "reading the image needs Pillow", image_name, INSTALL_HINT
        ) from None
    try:
        with Image.open(io.BytesIO(read_bytes(image_path, "image"))) as img:
            img.load()
            if img.mode == "L":
                pixels = np.asarray(img)
            else:  # colour, palette or bilevel: as RGB, with the alpha channel if any
                pixels = np.asarray(img.convert("RGBA" if "A" in img.getbands() else "RGB"))
    except (OSError, ValueError) as exc:
        raise WorkspaceError(
            str(image_path),
            "<file>",
            f"not a readable image: {exc}",
            image_name,
            "save the map as PGM or PNG",
        ) from None
    if pixels.ndim == 2:
        value, alpha = pixels.astype(float), None
    else:
        value = pixels[..., :3].astype(float).mean(axis=2)
        alpha = pixels[..., 3] if pixels.shape[2] == 4 else None
    value = value[::-1]  # image row 0 is the top
    if mode == "raw":
        p = value / 100.0
        unknown = value > 100
    else:
        p = value / 255.0 if negate else (255.0 - value) / 255.0
        unknown = np.zeros(value.shape, dtype=bool)
    occupied = (p > occupied_t) & ~unknown
    unknown |= ~occupied & ~(p < free_t)
    if alpha is not None:
        transparent = alpha[::-1] == 0
        unknown |= transparent
        occupied &= ~transparent
    return occupied, unknown, data


def import_ros(
    path: Path,
    *,
    start: Pose | None = None,
    goal: Pose | None = None,
    robot_diameter_m: float | None = None,
    unknown: str = "occupied",
    tolerance_m: float | None = None,
    name: str | None = None,
    licence: str | None = None,
) -> Workspace:
    """The workspace of a ``map_server`` map (see the module docstring).

    Args:
        path: The map's YAML.
        start, goal: Map frame; default the YAML's ``start``/``goal`` keys.
        robot_diameter_m: Default the format's (0.5 m).
        unknown: ``"occupied"`` (default) or ``"free"``.
        tolerance_m: Default two pixels (``2 * resolution``).
        name: Default the YAML's file name.
        licence: Named in the description; default "not stated in the map".

    Raises:
        WorkspaceError: naming the file and field.
    """
    from hvff_gym.workspace.importers.common import workspace_name

    src = str(path)
    if unknown not in UNKNOWN_RULES:
        raise ValueError(f"unknown={unknown!r}: use one of {', '.join(UNKNOWN_RULES)}")
    occupied, unknown_cells, data = occupancy(path)
    if start is None:
        if "start" not in data:
            raise WorkspaceError(
                src,
                "start",
                "a map_server map has no start pose",
                None,
                "add 'start: [x, y, heading_deg]' and 'goal: [x, y]' (map frame, metres) to "
                "the YAML, or pass --start X,Y --goal X,Y",
            )
        start = _pose(data["start"], src, "start", True)
    if goal is None:
        if "goal" not in data:
            raise WorkspaceError(
                src,
                "goal",
                "a map_server map has no goal",
                None,
                "add 'goal: [x, y]' (map frame, metres) or pass --goal X,Y",
            )
        goal = _pose(data["goal"], src, "goal", False)
    resolution = float(data["resolution"])
    blocked = occupied | unknown_cells if unknown == "occupied" else occupied
    x0, y0 = float(data["origin"][0]), float(data["origin"][1])
    rows, cols = blocked.shape
    for label, pose in (("start", start), ("goal", goal)):
        c, r = math.floor((pose.x - x0) / resolution), math.floor((pose.y - y0) / resolution)
        if not (0 <= r < rows and 0 <= c < cols):
            raise WorkspaceError(
                src,
                label,
                f"{label} is outside the map [{x0:g}, {x0 + cols * resolution:g}] x "
                f"[{y0:g}, {y0 + rows * resolution:g}] (map frame)",
                [pose.x, pose.y],
                f"give a {label} on the map",
            )
        if blocked[r, c]:
            what = "an unknown" if unknown_cells[r, c] and not occupied[r, c] else "an occupied"
            raise WorkspaceError(
                src,
                label,
                f"{label} is on {what} cell (row {rows - 1 - r}, column {c} of the image)",
                [pose.x, pose.y],
                f"move the {label} onto a free cell"
                + (", or import with --unknown free" if what == "an unknown" else ""),
            )
    tol = resolution * DEFAULT_TOLERANCE_PX if tolerance_m is None else tolerance_m
    obstacles = trace(blocked, resolution, (x0, y0), tol)
    description = (
        f"ROS map_server map {path.name} (image {data['image']}, {cols} x {rows} px at "
        f"{resolution:g} m; unknown cells {unknown}; traced with tolerance {tol:g} m). "
        f"Source licence: {licence or 'not stated in the map; ask its author'}."
    )
    return build_workspace(
        source=path,
        name=name or workspace_name(path),
        description=description,
        obstacles=obstacles,
        start=start,
        goal=goal,
        robot_diameter_m=DEFAULT_ROBOT_DIAMETER_M if robot_diameter_m is None else robot_diameter_m,
        field=(x0, y0, x0 + cols * resolution, y0 + rows * resolution),
    )
