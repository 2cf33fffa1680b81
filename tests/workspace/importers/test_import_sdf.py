"""Gazebo SDF worlds (BARN's) as workspaces: cells on the lattice, polygons off it, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from hvff_gym.workspace import WorkspaceError, load_workspace
from hvff_gym.workspace.barn import barn_workspace, grid
from hvff_gym.workspace.importers import import_source
from hvff_gym.workspace.importers.sdf import CYLINDER_SIDES, import_barn, read_shapes

CYLINDER = """<model name='{name}'><static>1</static>
<pose frame=''>{x} {y} 0 0 0 {yaw}</pose><link name='link'><collision name='collision'>
<geometry>{shape}</geometry></collision><visual name='v'><geometry>{shape}</geometry>
</visual></link></model>"""


def world(models: list[str], state: str = "") -> str:
    ground = (
        "<model name='ground_plane'><static>1</static><link name='link'><collision name='c'>"
        "<geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry>"
        "</collision></link></model>"
    )
    return (
        f"<sdf version='1.6'><world name='default'>{ground}{''.join(models)}{state}</world></sdf>"
    )


def cylinder(name: str, x: float, y: float, r: float = 0.075) -> str:
    shape = f"<cylinder><radius>{r}</radius><length>1</length></cylinder>"
    return CYLINDER.format(name=name, x=x, y=y, yaw=0, shape=shape)


def barn_world_text(occupied: np.ndarray) -> str:
    """A BARN world file of a grid, as BARN writes them (x = -0.075 - 0.15 c from the right)."""
    models = []
    for r, c in zip(*np.nonzero(occupied), strict=True):
        # Grid column 0 is BARN's leftmost (x = -4.5 + 0.15 c + 0.075).
        models.append(cylinder(f"unit_cylinder_{len(models)}", -4.425 + 0.15 * c, 0.075 + 0.15 * r))
    return world(models)


def test_a_shipped_barn_world_imports_to_the_shipped_workspace(tmp_path: Path) -> None:
    path = tmp_path / "world_42.world"
    path.write_text(barn_world_text(grid(42)))
    imported = import_barn(path)
    shipped = barn_workspace(42)
    assert [o.vertices for o in imported.obstacles] == [o.vertices for o in shipped.obstacles]
    assert (imported.start, imported.goal, imported.size_m) == (
        shipped.start,
        shipped.goal,
        shipped.size_m,
    )
    assert imported.robot_diameter_m == 0.43
    assert "MIT licence" in imported.description and "world_42.world" in imported.description


def test_cylinders_on_the_lattice_merge_and_the_start_is_barns(tmp_path: Path) -> None:
    path = tmp_path / "two.world"
    # Two touching lattice cylinders and one off the lattice of another radius.
    path.write_text(
        world(
            [
                cylinder("a", -0.075, 0.075),
                cylinder("b", -0.225, 0.075),
                cylinder("c", -1.0, 8.0, 0.2),
            ]
        )
    )
    ws = import_barn(path)
    sizes = sorted(len(o.vertices) for o in ws.obstacles)
    assert sizes == [4, CYLINDER_SIDES]  # one merged rectangle, one 12-gon
    # BARN's start (-2.25, 3) and goal (-2.25, 13), 1 m of margin: field from (-3.25, -1).
    assert (ws.start.x, ws.start.y, ws.start.heading_deg) == pytest.approx((1.0, 4.0, 90.0))
    assert (ws.goal.x, ws.goal.y) == pytest.approx((1.0, 14.0))
    gon = Polygon(next(o.vertices for o in ws.obstacles if len(o.vertices) == CYLINDER_SIDES))
    centre = Point(-1.0 + 3.25, 8.0 + 1.0)
    assert gon.contains(centre.buffer(0.2 - 1e-9))  # circumscribes the cylinder


def test_state_poses_win_boxes_rotate_and_nested_models_compose(tmp_path: Path) -> None:
    box_shape = "<box><size>1 0.5 1</size></box>"
    boxed = CYLINDER.format(name="crate", x=0, y=0, yaw=1.5707963267948966, shape=box_shape)
    state = (
        "<state world_name='default'><model name='crate'>"
        "<pose>2 5 0 0 0 1.5707963267948966</pose></model></state>"
    )
    nested = (
        "<model name='outer'><pose>1 1 0 0 0 0</pose>"
        + CYLINDER.format(
            name="inner", x=0.5, y=0, yaw=0, shape="<sphere><radius>0.1</radius></sphere>"
        )
        + "</model>"
    )
    path = tmp_path / "mixed.world"
    path.write_text(world([boxed, nested], state))
    shapes = {s.model: s for s in read_shapes(path)}
    assert (shapes["crate"].x, shapes["crate"].y) == (2.0, 5.0)
    assert (shapes["outer::inner"].x, shapes["outer::inner"].y) == (1.5, 1.0)
    ws = import_barn(path, start=None)
    crate = max((Polygon(o.vertices) for o in ws.obstacles), key=lambda p: p.area)
    minx, miny, maxx, maxy = crate.bounds
    assert (maxx - minx, maxy - miny) == pytest.approx((0.5, 1.0))  # turned by 90 degrees


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<sdf><world", "not XML"),
        ("<sdf><model name='m'/></sdf>", r"sdf\.world: no <world> element"),
        (world([]), "no cylinder, box or sphere"),
        (
            world(
                [CYLINDER.format(name="tree", x=0, y=0, yaw=0, shape="<mesh><uri>x</uri></mesh>")]
            ),
            r"model 'tree'\.collision\.geometry: <mesh> shapes are not supported",
        ),
        (
            world(
                [
                    CYLINDER.format(
                        name="m", x="a", y=0, yaw=0, shape="<sphere><radius>1</radius></sphere>"
                    )
                ]
            ),
            r"model 'm'\.pose: expected six numbers",
        ),
        (world([cylinder("m", 0, 0, -1)]), r"cylinder\.radius: expected 1 positive number"),
        (world([cylinder("on_start", -2.25, 3.0, 0.5)]), r"start: start is inside obstacles"),
    ],
)
def test_bad_worlds_name_the_file_and_the_field(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.world"
    path.write_text(text)
    with pytest.raises(WorkspaceError, match=match) as info:
        import_source("barn", path)
    assert str(path) in str(info.value)


def test_load_workspace_and_gym_make_read_a_world(tmp_path: Path) -> None:
    import gymnasium as gym

    path = tmp_path / "w.world"
    path.write_text(world([cylinder("a", -0.075, 0.075)]))
    assert load_workspace(str(path)) == import_barn(path)
    env = gym.make("HVFF-Custom-v0", workspace=str(path))
    env.reset(seed=0)
    assert env.unwrapped.workspace.name == "w"
    env.close()
