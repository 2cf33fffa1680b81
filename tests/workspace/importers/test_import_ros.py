"""ROS map_server maps (YAML + PGM/PNG) as workspaces: thresholds, negate, unknown cells, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from hvff_gym.workspace import WorkspaceError, load_workspace
from hvff_gym.workspace.importers.ros import import_ros

FREE, WALL, UNKNOWN = 254, 0, 205  # map_saver's trinary values


def room(
    tmp_path: Path, *, yaml_extra: str = "", suffix: str = ".pgm", image: np.ndarray | None = None
) -> Path:
    """A 40 x 30 px room at 0.1 m: walls around, a pillar, a band of unknown on the right."""
    if image is None:
        image = np.full((30, 40), FREE, dtype=np.uint8)
        image[0, :] = image[-1, :] = image[:, 0] = WALL
        image[:, 33:] = UNKNOWN
        image[:, 32] = WALL
        image[10:14, 15:19] = WALL  # the pillar: image rows 10-13 from the top
    Image.fromarray(image).save(tmp_path / f"map{suffix}")
    yaml = tmp_path / "map.yaml"
    yaml.write_text(
        f"image: map{suffix}\nresolution: 0.1\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nstart: [0.0, -1.0]\ngoal: [1.0, -1.5]\n"
        + yaml_extra
    )
    return yaml


def test_a_room_becomes_walls_a_pillar_and_its_unknown_band(tmp_path: Path) -> None:
    ws = import_ros(room(tmp_path))
    assert ws.size_m == pytest.approx((4.0, 3.0))
    # Map frame (0, -1) is workspace (1, 1): the origin moved by (1, 2).
    assert (ws.start.x, ws.start.y) == pytest.approx((1.0, 1.0))
    blocked = unary_union([Polygon(o.vertices) for o in ws.obstacles])
    # The pillar: image rows 10-13 from the top are y = 3.0 - 1.4 .. 3.0 - 1.0.
    assert blocked.contains(Point(1.7, 1.8))
    assert blocked.contains(Point(3.6, 1.5))  # the unknown band, as obstacles by default
    assert not blocked.contains(Point(2.5, 0.5))
    assert "unknown cells occupied" in ws.description and "licence" in ws.description
    opened = import_ros(room(tmp_path), unknown="free")
    assert not unary_union([Polygon(o.vertices) for o in opened.obstacles]).contains(
        Point(3.6, 1.5)
    )


def test_png_negate_and_start_goal_arguments(tmp_path: Path) -> None:
    image = np.full((20, 20), 255 - FREE, dtype=np.uint8)  # negated: dark is free
    image[:, 10] = 255 - WALL
    path = room(tmp_path, suffix=".png", image=image, yaml_extra="")
    text = path.read_text().replace("negate: 0", "negate: 1")
    path.write_text(text)
    from hvff_gym.workspace.importers.common import Pose

    ws = import_ros(path, start=Pose(-0.5, -1.0), goal=Pose(-0.7, -0.5), robot_diameter_m=0.2)
    wall = unary_union([Polygon(o.vertices) for o in ws.obstacles])
    assert wall.contains(Point(1.05, 1.0)) and not wall.contains(Point(0.5, 1.0))
    assert ws.robot_diameter_m == 0.2


def test_gym_make_reads_the_yaml_directly(tmp_path: Path) -> None:
    import gymnasium as gym

    path = room(tmp_path)
    assert load_workspace(str(path)) == import_ros(path)
    env = gym.make("HVFF-Custom-v0", workspace=str(path))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda t: t.replace("image: map.pgm", "image: missing.pgm"),
            r"map\.yaml: image: no such image file",
        ),
        (
            lambda t: t.replace("free_thresh: 0.196", "free_thresh: 0.9"),
            r"occupied_thresh/free_thresh: thresholds",
        ),
        (
            lambda t: t.replace("resolution: 0.1", "resolution: fine"),
            r"resolution: expected a number",
        ),
        (lambda t: t.replace("negate: 0", "negate: 0\nmode: fancy"), r"mode: unknown mode"),
        (lambda t: t.replace("[-1.0, -2.0, 0.0]", "[-1.0, -2.0, 0.5]"), r"origin: a rotated map"),
        (lambda t: t.replace("start: [0.0, -1.0]\n", ""), r"start: a map_server map has no start"),
        (
            lambda t: t.replace("start: [0.0, -1.0]", "start: [0.7, -0.2]"),
            r"start: start is on an occupied cell",
        ),
        (
            lambda t: t.replace("goal: [1.0, -1.5]", "goal: [2.6, -0.5]"),
            r"goal: goal is on an unknown cell.*--unknown free",
        ),
        (
            lambda t: t.replace("start: [0.0, -1.0]", "start: [9, 9]"),
            r"start: start is outside the map",
        ),
        (lambda t: "just: text\n", r"image: not a map_server YAML"),
        (lambda t: t + "start: [unclosed\n", r"<file>: not YAML"),
    ],
)
def test_bad_maps_name_the_file_the_field_and_the_fix(tmp_path: Path, edit, match: str) -> None:  # type: ignore[no-untyped-def]
    path = room(tmp_path)
    path.write_text(edit(path.read_text()))
    with pytest.raises(WorkspaceError, match=match) as info:
        import_ros(path)
    assert str(info.value).startswith(str(path))


def test_an_image_that_is_not_one_names_the_image(tmp_path: Path) -> None:
    path = room(tmp_path)
    (tmp_path / "map.pgm").write_text("not an image")
    with pytest.raises(WorkspaceError, match=r"map\.pgm: <file>: not a readable image"):
        import_ros(path)
