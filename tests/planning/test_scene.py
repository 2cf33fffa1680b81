"""Scene: validated, hashable (an lru_cache key), built by Workspace and KnownMap; and the
planning layer imports nothing above it."""

from __future__ import annotations

import gymnasium as gym
import pytest
from layers import foreign_imports, modules_pulled_in  # tests/ is on sys.path
from shapely.geometry import Polygon, box

from hvff_gym import load_workspace
from hvff_gym.planning.scene import Scene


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
    imports = (
        "hvff_gym.planning, hvff_gym.planning.search, hvff_gym.planning.traps, "
        "hvff_gym.planning.visibility, hvff_gym.planning.distance_field"
    )
    bad = ("gymnasium", "pymunk", "pygame", "hvff_gym.workspace", "hvff_gym.envs")
    bad += ("hvff_gym.policies", "hvff_gym.sim", "hvff_gym.bench")
    assert modules_pulled_in(imports, bad) == []


def test_planning_modules_import_only_planning_and_config() -> None:
    assert foreign_imports("planning", ("hvff_gym.planning", "hvff_gym._config")) == []
