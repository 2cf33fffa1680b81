"""The BARN dataset's 300 static worlds, shipped as packed grids (``HVFF-BARN-v0``).

BARN (Perille, Truong, Xiao and Stone, "Benchmarking Metric Ground Navigation", SSRR 2020;
github.com/Daffan/the-barn-challenge, MIT licence: ``data/barn/LICENSE-BARN``) is 300 Gazebo
worlds of 0.15 m cylinders on a 30 x 64 cell grid, ordered by difficulty. They are shipped
as ``data/barn/barn_worlds.npz`` (their cells as packed bits, 23 kB for all 300, and BARN's
path length per world), written by ``scripts/convert_barn.py`` through the SDF importer
(:mod:`hvff_gym.workspace.importers.sdf`), which checks that :func:`barn_workspace` rebuilds
exactly what importing the world file gives: cells merged into traced polygons, BARN's
start ``(-2.25, 3)`` facing +y and goal ``(-2.25, 13)`` (``run.py``), a 0.43 m Jackal, 1 m of
free ground around it all.

BARN's episode, which ``HVFF-BARN-v0`` registers: success within
:data:`BARN_GOAL_RADIUS_M` of the goal, :data:`BARN_TIME_LIMIT_S` at most. BARN's metric
(:func:`hvff_gym.bench.suites.barn_metric`) uses :func:`path_length_m`.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

from hvff_gym.workspace.importers.common import build_workspace
from hvff_gym.workspace.importers.raster import run_boxes, simple_polygons
from hvff_gym.workspace.importers.sdf import (
    BARN_GOAL,
    BARN_LICENCE,
    BARN_MARGIN_M,
    BARN_ROBOT_DIAMETER_M,
    BARN_START,
)
from hvff_gym.workspace.model import Workspace

BARN_WORLDS = 300
"""Static BARN worlds, ``world_0`` (easiest) to ``world_299``."""

CELL_M = 0.15
"""BARN's cell: the cylinders' diameter [m]."""

ORIGIN_XY = (-4.5, 0.0)
"""The grid's lower-left corner in BARN's world frame [m] (the same in every world)."""

BARN_GOAL_RADIUS_M = 1.0
"""Success: within 1 m of the goal (``run.py``)."""

BARN_TIME_LIMIT_S = 100.0
"""BARN's time limit [s] (``run.py``)."""

BARN_SPEED_MPS = 2.0
"""BARN's speed for its optimal time: ``optimal_time = path_length / 2`` (``run.py``) [m/s]."""

DATA_FILE = "barn_worlds.npz"
_PACKAGE = "hvff_gym.workspace"
"""``data/barn/`` of this package holds :data:`DATA_FILE` and ``LICENSE-BARN``."""


def check_world(world: Any) -> int:
    """``world`` as an index in ``0..299``.

    Raises:
        ValueError: naming the value and the range.
    """
    if isinstance(world, bool) or not isinstance(world, (int, np.integer)):
        raise ValueError(f"world must be an int in 0..{BARN_WORLDS - 1}, got {world!r}")
    if not 0 <= world < BARN_WORLDS:
        raise ValueError(
            f"world must be in 0..{BARN_WORLDS - 1} (BARN's static worlds), got {world}"
        )
    return int(world)


@lru_cache(maxsize=1)
def _data() -> dict[str, np.ndarray]:
    ref = resources.files(_PACKAGE) / "data" / "barn" / DATA_FILE
    with ref.open("rb") as f, np.load(f) as npz:
        return {k: npz[k] for k in npz.files}


def grid(world: int) -> np.ndarray:
    """World ``world``'s occupied cells, ``(64, 30)`` booleans, row 0 at the bottom (y up)."""
    data = _data()
    rows, cols = (int(v) for v in data["shape"])
    bits = data["occupied"][check_world(world)]
    return np.unpackbits(bits, axis=-1, count=cols).astype(bool).reshape(rows, cols)


def path_length_m(world: int) -> float:
    """BARN's path length of ``world`` [m]: start, ``path_<i>.npy``'s cells, goal."""
    return float(_data()["path_length_m"][check_world(world)])


def source() -> str:
    """The dataset's repository and commit the shipped grids were converted from."""
    return str(_data()["source"])


def workspace_from_grid(
    occupied: np.ndarray, world: int, origin_xy: tuple[float, float] = ORIGIN_XY
) -> Workspace:
    """The workspace of a BARN grid, as the SDF importer builds it from the world file."""
    obstacles = simple_polygons(list(run_boxes(occupied)), cell_m=CELL_M, origin_xy=origin_xy)
    description = (
        f"BARN world {world} (jackal_helper/worlds/BARN/world_{world}.world; "
        f"{int(occupied.sum())} cylinders of {CELL_M:g} m as grid cells; BARN's start, goal "
        f"and Jackal). Source licence: {BARN_LICENCE}."
    )
    return build_workspace(
        source=f"BARN world {world}",
        name=f"BARN-{world}",
        description=description,
        obstacles=obstacles,
        start=BARN_START,
        goal=BARN_GOAL,
        robot_diameter_m=BARN_ROBOT_DIAMETER_M,
        margin_m=BARN_MARGIN_M,
    )


@lru_cache(maxsize=16)
def barn_workspace(world: int) -> Workspace:
    """BARN world ``world`` (0..299) as a workspace named ``BARN-<world>``."""
    return workspace_from_grid(grid(world), check_world(world))
