"""Regenerate ``hvff_gym/workspace/data/barn/`` from the BARN dataset (run once; committed).

    python scripts/convert_barn.py PATH/TO/the-barn-challenge [--out hvff_gym/workspace/data/barn]

``PATH`` is a clone of github.com/Daffan/the-barn-challenge (or its bare git directory). Every
``jackal_helper/worlds/BARN/world_<i>.world`` (i = 0..299) goes through the SDF importer
(:func:`hvff_gym.workspace.importers.sdf.world_obstacles`); its lattice cells are packed into
``barn_worlds.npz`` with BARN's path length per world (``path_files/path_<i>.npy`` in world
coordinates, with the start and goal added, as BARN's ``run.py`` computes it for its metric),
and the script checks that :func:`hvff_gym.workspace.barn.barn_workspace` rebuilds from the
packed grid exactly the obstacles that importing the world file gives, and that each world
is solvable for the Jackal (the oracle's grid planner, as ``hvff-bench``'s check). The dataset's MIT
licence is copied beside it as ``LICENSE-BARN``.
"""

from __future__ import annotations

import argparse
import io
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from hvff_gym.planning import plan_path
from hvff_gym.workspace import barn
from hvff_gym.workspace.importers.sdf import BARN_GOAL, BARN_START, import_barn, world_obstacles

WORLDS = "jackal_helper/worlds/BARN"


def _reader(repo: Path):  # type: ignore[no-untyped-def]
    """A function reading a file of the dataset, from a clone or a bare git directory."""
    if (repo / "jackal_helper").is_dir():
        return lambda rel: (repo / rel).read_bytes()
    commit = subprocess.check_output(["git", "-C", str(repo), "rev-parse", "HEAD"], text=True)

    def read(rel: str) -> bytes:
        return subprocess.check_output(["git", "-C", str(repo), "show", f"HEAD:{rel}"])

    read.commit = commit.strip()  # type: ignore[attr-defined]
    return read


def path_length_m(path_cells: np.ndarray) -> float:
    """BARN's path length: start, the path's cells in world coordinates, goal (``run.py``'s
    ``path_coord_to_gazebo_coord``: 0.15 m cells, shifted by (-4.575, 5.075) m)."""
    radius = 0.075
    xy = path_cells.astype(float) * (2 * radius) + np.array([-radius - 30 * radius * 2, radius + 5])
    points = np.vstack([[BARN_START.x, BARN_START.y], xy, [BARN_GOAL.x, BARN_GOAL.y]])
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("repo", type=Path)
    parser.add_argument("--out", type=Path, default=Path("hvff_gym/workspace/data/barn"))
    args = parser.parse_args()
    read = _reader(args.repo)
    grids, lengths, origin, shape = [], [], None, None
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(barn.BARN_WORLDS):
            world = Path(tmp) / f"world_{i}.world"
            world.write_bytes(read(f"{WORLDS}/world_{i}.world"))
            obstacles, cells = world_obstacles(world)
            assert cells is not None, f"world {i}: no lattice"
            # Every cylinder on the lattice (nothing else in BARN's worlds), the same extent.
            assert len(obstacles) > 0
            if origin is None:
                origin, shape = cells.origin_xy, cells.occupied.shape
            assert cells.origin_xy == origin and cells.occupied.shape == shape, i
            assert math.isclose(cells.cell_m, barn.CELL_M)
            grids.append(cells.occupied)
            lengths.append(
                path_length_m(np.load(io.BytesIO(read(f"{WORLDS}/path_files/path_{i}.npy"))))
            )
            imported = import_barn(world)
            if i % 50 == 0:
                print(f"world {i}: {len(imported.obstacles)} obstacles", file=sys.stderr)
            grids_i = np.array(grids[-1])
            rebuilt = barn.workspace_from_grid(grids_i, i)
            assert [o.vertices for o in rebuilt.obstacles] == [
                o.vertices for o in imported.obstacles
            ], f"world {i}: the packed grid does not rebuild the imported obstacles"
            # hvff-bench --suite barn skips its solvability check on the strength of this one.
            start, goal = (rebuilt.start.x, rebuilt.start.y), (rebuilt.goal.x, rebuilt.goal.y)
            plan_path(rebuilt.scene(), start, goal, margin_m=0.0)  # raises if unsolvable
    args.out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        args.out / barn.DATA_FILE,
        occupied=np.packbits(np.array(grids), axis=-1),
        shape=np.array(shape),
        origin_xy=np.array(origin),
        path_length_m=np.array(lengths),
        source=np.array(f"github.com/Daffan/the-barn-challenge@{getattr(read, 'commit', '?')}"),
    )
    (args.out / "LICENSE-BARN").write_bytes(read("LICENSE"))
    print(f"wrote {args.out / barn.DATA_FILE} and LICENSE-BARN", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
