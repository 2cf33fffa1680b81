"""Maps people already have, as ``hvff-workspace/1`` workspaces.

- :mod:`~hvff_gym.workspace.importers.sdf`: Gazebo SDF worlds, the BARN dataset's among
  them (kind ``barn``);
- :mod:`~hvff_gym.workspace.importers.ros`: ROS ``map_server`` maps, YAML + PGM/PNG
  (kind ``ros``);
- :mod:`~hvff_gym.workspace.importers.movingai`: MovingAI ``.map`` grids with their
  ``.scen`` start/goal pairs (kind ``movingai``);
- :mod:`~hvff_gym.workspace.importers.raster`: the one tracer (grid cells to simple
  polygons, through shapely) that all three use;
- :mod:`~hvff_gym.workspace.importers.cli`: ``hvff-workspace import``.

:func:`load_workspace <hvff_gym.workspace.io.load_workspace>` (and so
``gym.make("HVFF-Custom-v0", workspace=...)``) reads the source formats directly, by their
suffix (:data:`SUFFIXES`), with each importer's defaults. Every error is a
:class:`~hvff_gym.workspace.model.WorkspaceError` naming the source file and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hvff_gym.workspace.model import Workspace

KINDS: tuple[str, ...] = ("barn", "ros", "movingai")
"""The source kinds of ``hvff-workspace import``."""

SUFFIXES: dict[str, str] = {
    ".world": "barn",
    ".sdf": "barn",
    ".yaml": "ros",
    ".yml": "ros",
    ".scen": "movingai",
    ".map": "movingai",
}
"""File suffix -> kind, for :func:`kind_of`."""


def kind_of(path: str | Path) -> str | None:
    """The kind of a source file by its suffix, or None for any other file."""
    return SUFFIXES.get(Path(path).suffix.lower())


def import_source(kind: str, path: str | Path, **options: Any) -> Workspace:
    """Import ``path`` as a ``kind`` source (see :data:`KINDS`); ``options`` are the
    importer's keyword arguments (``start``, ``goal``, ``robot_diameter_m``, ...).

    Raises:
        ValueError: for an unknown kind.
        WorkspaceError: for a bad source, naming the file and the field.
    """
    path = Path(path)
    if kind == "barn":
        from hvff_gym.workspace.importers.sdf import import_barn

        return import_barn(path, **options)
    if kind == "ros":
        from hvff_gym.workspace.importers.ros import import_ros

        return import_ros(path, **options)
    if kind == "movingai":
        from hvff_gym.workspace.importers.movingai import import_movingai

        return import_movingai(path, **options)
    raise ValueError(f"unknown source kind {kind!r}; valid: {', '.join(KINDS)}")


__all__ = ["KINDS", "SUFFIXES", "import_source", "kind_of"]
