"""Gazebo SDF worlds (the BARN dataset's ``world_N.world``) as workspaces.

Read: every ``<model>`` of the ``<world>`` (nested models and ``<include>`` of Gazebo's
``model://unit_cylinder`` and ``model://unit_box`` too), each ``<collision>``'s cylinder, box
or sphere at its model, link and collision poses composed in the plane (x, y, yaw; z, roll
and pitch are dropped: the robot drives on the ground), a ``<state>``'s model pose taking
precedence over the model's own (Gazebo loads the state). Planes are the ground and are
skipped; a mesh, or any other shape, is an error naming the model.

Cylinders on a lattice of their own diameter (BARN's: 0.15 m cells of 0.075 m cylinders)
become **grid cells** (a square of side the diameter, circumscribing the cylinder), merged
with their neighbours into one traced polygon per connected blob
(:mod:`~hvff_gym.workspace.importers.raster`). Why cells and not one polygon per cylinder: a
BARN world has 181-365 cylinders, and as 12-gons they would give the range sensor, pymunk and
the planners 2,172-4,380 edges where the merged cells give 50-372 vertices; the
squares only close the 0.06 m diagonal gaps between cylinders that meet at a corner, which
no robot passes anyway, and leave every passage along the grid exactly as wide as the
cylinders do. Any other cylinder (off the lattice, or of another radius) is a circumscribed
:data:`CYLINDER_SIDES`-gon, conservative like the cells.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from hvff_gym.workspace.importers.common import (
    Pose,
    Vertices,
    build_workspace,
    read_bytes,
    workspace_name,
)
from hvff_gym.workspace.importers.raster import run_boxes, simple_polygons
from hvff_gym.workspace.model import Workspace, WorkspaceError

CYLINDER_SIDES = 12
"""Sides of the regular polygon that stands for a cylinder off the cell lattice; it
circumscribes the circle (its edges' midpoints on it), so it is never smaller."""

LATTICE_TOLERANCE = 1e-6
"""How far [in cell sides] a cylinder's centre may be from a lattice point and still be a cell."""

INCLUDED_MODELS = {"unit_cylinder": ("cylinder", 0.5), "unit_box": ("box", 1.0)}
"""Gazebo's stock models that a world may ``<include>``: shape and size (radius, side) [m]."""


@dataclass(frozen=True)
class Shape:
    """One collision shape in the world frame.

    Attributes:
        kind: ``"cylinder"``, ``"box"`` or ``"sphere"``.
        x, y: Centre [m].
        yaw_rad: Rotation [rad].
        size: ``(radius,)`` for a cylinder or sphere, ``(sx, sy)`` for a box [m].
        model: The model's name, for errors.
    """

    kind: str
    x: float
    y: float
    yaw_rad: float
    size: tuple[float, ...]
    model: str


@dataclass(frozen=True)
class Cells:
    """Cylinders on a lattice: the grid they fill.

    Attributes:
        occupied: ``(rows, cols)`` booleans, row 0 at the bottom.
        cell_m: Cell side (the cylinders' diameter) [m].
        origin_xy: The grid's lower-left corner [m].
    """

    occupied: np.ndarray
    cell_m: float
    origin_xy: tuple[float, float]


def _pose(element: ET.Element | None, src: str, where: str) -> tuple[float, float, float]:
    if element is None or element.text is None or not element.text.strip():
        return (0.0, 0.0, 0.0)
    try:
        values = [float(v) for v in element.text.split()]
    except ValueError:
        values = []
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise WorkspaceError(
            src,
            f"{where}.pose",
            "expected six numbers 'x y z roll pitch yaw'",
            element.text.strip(),
            "write the pose as six numbers (metres, radians)",
        )
    return (values[0], values[1], values[5])


def _compose(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> tuple[float, float, float]:
    x, y, yaw = a
    c, s = math.cos(yaw), math.sin(yaw)
    return (x + c * b[0] - s * b[1], y + s * b[0] + c * b[1], yaw + b[2])


def _number(parent: ET.Element, tag: str, src: str, where: str, count: int = 1) -> list[float]:
    element = parent.find(tag)
    text = "" if element is None or element.text is None else element.text
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) and v > 0 for v in values):
        raise WorkspaceError(
            src,
            f"{where}.{tag}",
            f"expected {count} positive number(s)",
            text.strip(),
            f"give the {tag} in metres",
        )
    return values


def read_shapes(path: Path) -> list[Shape]:
    """Every collision shape of the SDF world at ``path``, in the world frame.

    Raises:
        WorkspaceError: a file that is not SDF XML, a world-less file, a bad pose or size,
            or a shape other than cylinder, box, sphere or plane (naming the model).
    """
    src = str(path)
    try:
        root = ET.fromstring(read_bytes(path))
    except ET.ParseError as exc:
        raise WorkspaceError(
            src, "<file>", f"not XML: {exc}", path.name, "give a Gazebo .world (SDF) file"
        ) from None
    world = root if root.tag == "world" else root.find("world")
    if world is None:
        raise WorkspaceError(
            src,
            "sdf.world",
            "no <world> element",
            root.tag,
            "give a Gazebo world file (<sdf><world>...</world></sdf>), not a model or launch file",
        )
    state_poses: dict[str, ET.Element | None] = {}
    for state in world.findall("state"):
        for m in state.findall("model"):
            state_poses[m.get("name", "")] = m.find("pose")
    shapes: list[Shape] = []
    for model in world.findall("model"):
        name = model.get("name", "?")
        pose_el = state_poses.get(name, model.find("pose"))
        _model(model, _pose(pose_el, src, f"model '{name}'"), src, name, shapes)
    for include in world.findall("include"):
        uri = (include.findtext("uri") or "").strip()
        stock = uri.removeprefix("model://")
        name = include.findtext("name") or stock
        if stock not in INCLUDED_MODELS:
            raise WorkspaceError(
                src,
                f"include '{name}'.uri",
                "an included model other than Gazebo's "
                "unit_cylinder and unit_box cannot be read without its files",
                uri,
                "inline the model's <collision> shapes in the world",
            )
        kind, size = INCLUDED_MODELS[stock]
        x, y, yaw = _pose(include.find("pose"), src, f"include '{name}'")
        dims = (size / 2,) if kind == "cylinder" else (size, size)
        shapes.append(Shape(kind, x, y, yaw, dims, name))
    return shapes


def _model(
    model: ET.Element, frame: tuple[float, float, float], src: str, name: str, out: list[Shape]
) -> None:
    for link in model.findall("link"):
        link_frame = _compose(frame, _pose(link.find("pose"), src, f"model '{name}'.link"))
        for collision in link.findall("collision"):
            where = f"model '{name}'.collision"
            x, y, yaw = _compose(link_frame, _pose(collision.find("pose"), src, where))
            geometry = collision.find("geometry")
            if geometry is None or len(geometry) == 0:
                continue
            shape = geometry[0]
            if shape.tag == "plane":
                continue  # the ground
            if shape.tag in ("cylinder", "sphere"):
                (radius,) = _number(shape, "radius", src, f"{where}.{shape.tag}")
                out.append(Shape(shape.tag, x, y, yaw, (radius,), name))
            elif shape.tag == "box":
                sx, sy, _ = _number(shape, "size", src, f"{where}.box", 3)
                out.append(Shape("box", x, y, yaw, (sx, sy), name))
            else:
                raise WorkspaceError(
                    src,
                    f"{where}.geometry",
                    f"<{shape.tag}> shapes are not supported",
                    shape.tag,
                    "use cylinder, box or sphere collision shapes",
                )
    for nested in model.findall("model"):
        inner = nested.get("name", "?")
        nested_frame = _compose(frame, _pose(nested.find("pose"), src, f"model '{inner}'"))
        _model(nested, nested_frame, src, f"{name}::{inner}", out)


def lattice_cells(shapes: list[Shape]) -> tuple[Cells | None, list[Shape]]:
    """The cylinders that lie on a lattice of their own diameter, as a grid, and the rest.

    The lattice is that of the most common cylinder radius: centres at odd multiples of the
    radius in x and y (BARN's ``-0.075 - 0.15 i``, ``0.075 + 0.15 j``).
    """
    radii = [s.size[0] for s in shapes if s.kind == "cylinder"]
    if not radii:
        return None, shapes
    values, counts = np.unique(np.round(radii, 9), return_counts=True)
    radius = float(values[np.argmax(counts)])
    cell = 2 * radius
    on, rest, ij = [], [], []
    for s in shapes:
        if s.kind == "cylinder" and abs(s.size[0] - radius) <= 1e-9:
            i, j = s.x / cell - 0.5, s.y / cell - 0.5
            if abs(i - round(i)) <= LATTICE_TOLERANCE and abs(j - round(j)) <= LATTICE_TOLERANCE:
                on.append(s)
                ij.append((round(i), round(j)))
                continue
        rest.append(s)
    if not on:
        return None, shapes
    cols, rows = np.array(ij).T
    occupied = np.zeros((rows.max() - rows.min() + 1, cols.max() - cols.min() + 1), dtype=bool)
    occupied[rows - rows.min(), cols - cols.min()] = True
    origin = (float(cols.min() * cell), float(rows.min() * cell))
    return Cells(occupied, cell, origin), rest


def shape_polygon(shape: Shape) -> Polygon:
    """A shape off the lattice as a polygon: a circumscribed :data:`CYLINDER_SIDES`-gon for
    a cylinder or sphere, the rotated rectangle for a box."""
    c, s = math.cos(shape.yaw_rad), math.sin(shape.yaw_rad)
    if shape.kind == "box":
        hx, hy = shape.size[0] / 2, shape.size[1] / 2
        corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    else:
        r = shape.size[0] / math.cos(math.pi / CYLINDER_SIDES)
        corners = [
            (
                r * math.cos(2 * math.pi * k / CYLINDER_SIDES),
                r * math.sin(2 * math.pi * k / CYLINDER_SIDES),
            )
            for k in range(CYLINDER_SIDES)
        ]
    return Polygon([(shape.x + c * u - s * v, shape.y + s * u + c * v) for u, v in corners])


def world_obstacles(path: Path) -> tuple[list[Vertices], Cells | None]:
    """The obstacles of an SDF world (source frame), and the lattice cells among them."""
    shapes = read_shapes(path)
    if not shapes:
        raise WorkspaceError(
            str(path),
            "sdf.world",
            "no cylinder, box or sphere collision shape in the world",
            0,
            "add the obstacles as models with <collision> shapes",
        )
    cells, rest = lattice_cells(shapes)
    # In the lattice's cell units (exact for the cells: see raster.run_boxes), or metres.
    cell_m, (x0, y0) = (cells.cell_m, cells.origin_xy) if cells is not None else (1.0, (0.0, 0.0))
    geoms: list[BaseGeometry] = [
        affinity.affine_transform(
            shape_polygon(s), [1 / cell_m, 0, 0, 1 / cell_m, -x0 / cell_m, -y0 / cell_m]
        )
        for s in rest
    ]
    if cells is not None:
        geoms.extend(run_boxes(cells.occupied))
    return simple_polygons(geoms, cell_m=cell_m, origin_xy=(x0, y0)), cells


BARN_START = Pose(-2.25, 3.0, 90.0)
"""BARN's start for worlds 0-299 (the-barn-challenge ``run.py``: ``INIT_POSITION =
[-2.25, 3, 1.57]``), world frame; heading 1.57 rad taken as 90 deg."""
BARN_GOAL = Pose(-2.25, 13.0)
"""BARN's goal: 10 m ahead of the start (``GOAL_POSITION = [0, 10]``, relative)."""
BARN_ROBOT_DIAMETER_M = 0.43
"""A Clearpath Jackal's width [m], BARN's robot."""
BARN_MARGIN_M = 1.0
"""Free space around the world's obstacles, start and goal [m]: Gazebo's ground goes on
beyond them, the workspace's field is walled."""
BARN_LICENCE = (
    "BARN dataset (Perille, Truong, Xiao and Stone, 'Benchmarking Metric Ground Navigation', "
    "SSRR 2020; github.com/Daffan/the-barn-challenge), MIT licence, Copyright (c) 2022 "
    "Zifan Xu (see LICENSE-BARN)"
)


def import_barn(
    path: Path,
    *,
    start: Pose | None = None,
    goal: Pose | None = None,
    robot_diameter_m: float | None = None,
    margin_m: float = BARN_MARGIN_M,
    name: str | None = None,
    licence: str | None = None,
) -> Workspace:
    """The workspace of a Gazebo world; BARN's start, goal and Jackal by default.

    Args:
        path: The ``.world`` (SDF) file.
        start, goal: World frame; default :data:`BARN_START`, :data:`BARN_GOAL`.
        robot_diameter_m: Default :data:`BARN_ROBOT_DIAMETER_M`.
        margin_m: Free space around obstacles, start and goal [m].
        name: Default the file's name (``world_0``).
        licence: Named in the description; default BARN's (:data:`BARN_LICENCE`).

    Raises:
        WorkspaceError: naming the file and the field.
    """
    obstacles, cells = world_obstacles(path)
    grid = (
        f"{int(cells.occupied.sum())} cylinders on a {cells.cell_m:g} m lattice as cells"
        if cells is not None
        else "no lattice"
    )
    description = (
        f"Gazebo world {path.name} ({grid}; other cylinders as circumscribed "
        f"{CYLINDER_SIDES}-gons). Source licence: {licence or BARN_LICENCE}."
    )
    return build_workspace(
        source=path,
        name=name or workspace_name(path),
        description=description,
        obstacles=obstacles,
        start=start or BARN_START,
        goal=goal or BARN_GOAL,
        robot_diameter_m=BARN_ROBOT_DIAMETER_M if robot_diameter_m is None else robot_diameter_m,
        margin_m=margin_m,
    )
