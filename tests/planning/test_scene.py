"""Scene: validated, hashable (an lru_cache key), built by Workspace and KnownMap; and the
planning layer imports nothing above it."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from shapely.geometry import Polygon, box

import hvff_gym
from hvff_gym import load_workspace
from hvff_gym.planning.scene import Scene

PLANNING = Path(hvff_gym.__file__).parent / "planning"


def test_scenes_of_equal_geometry_are_equal_and_hash_alike() -> None:
    a = Scene(
        (4.0, 4.0), (Polygon([(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]),), 0.25, "a.json"
    )
    b = Scene((4, 4), (Polygon([(1, 1), (2, 1), (2, 2), (1, 2)]),), 0.25, "b.json")
    assert a == b and hash(a) == hash(b)  # the source is for messages only
    assert a != a.with_obstacles(()) and a != a.with_obstacles((box(1, 1, 2, 2.5),))
    assert {a: 1}[b] == 1


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"size_m": (0.0, 4.0)}, "size_m"),
        ({"robot_radius_m": float("nan")}, "robot_radius_m"),
        ({"obstacles": ("square",)}, r"obstacles\[0\]"),
    ],
)
def test_bad_scenes_are_refused_with_the_field(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {
        "size_m": (4.0, 4.0),
        "obstacles": (),
        "robot_radius_m": 0.25,
        "source": "x.json",
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"x.json: Scene.{match}"):
        Scene(**args)  # type: ignore[arg-type]


def test_workspace_and_known_map_scenes() -> None:
    ws = load_workspace("SPSet04")
    assert len(ws.scene().obstacles) == len(ws.obstacles) > 0
    hidden = ws.with_map_hidden()
    assert hidden.scene(known_only=True).obstacles == ()
    assert hidden.scene() == ws.scene()
    env = gym.make("HVFF-SPSet04-v0")
    km = env.unwrapped.known_map  # type: ignore[attr-defined]
    assert km.scene() == ws.scene(known_only=True)
    assert ws.scene().robot_radius_m == ws.robot_radius_m
    env.close()


def test_planning_imports_nothing_above_it() -> None:
    # hvff_gym/__init__ registers the envs (and so imports gymnasium); load the planning
    # package on its own, under a bare hvff_gym package, to see what IT pulls in.
    code = (
        "import sys, types\n"
        f"pkg = types.ModuleType('hvff_gym'); pkg.__path__ = [{str(PLANNING.parent)!r}]\n"
        "sys.modules['hvff_gym'] = pkg\n"
        "import hvff_gym.planning, hvff_gym.planning.search, hvff_gym.planning.traps\n"
        "import hvff_gym.planning.visibility, hvff_gym.planning.distance_field\n"
        "bad = ('gymnasium', 'pymunk', 'pygame', 'hvff_gym.workspace', 'hvff_gym.envs',\n"
        "       'hvff_gym.policies', 'hvff_gym.sim', 'hvff_gym.bench')\n"
        "print(sorted(m for m in sys.modules if m.startswith(bad)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]"


def test_planning_modules_import_only_planning_and_config() -> None:
    for path in sorted(PLANNING.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                if name.startswith("hvff_gym"):
                    assert name.startswith(("hvff_gym.planning", "hvff_gym._config")), (
                        f"{path.name} imports {name}"
                    )
