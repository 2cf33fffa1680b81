"""MovingAI .map grids and .scen scenarios as workspaces, and their errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from hvff_gym.workspace import WorkspaceError, load_workspace
from hvff_gym.workspace.importers.movingai import import_movingai

MAP = """type octile
height 4
width 6
map
......
.@@T..
...W..
......
"""


def write(
    tmp_path: Path, map_text: str = MAP, scen: str = "0\tarena.map\t6\t4\t0\t0\t5\t3\t7.8\n"
) -> Path:
    (tmp_path / "arena.map").write_text(map_text)
    path = tmp_path / "arena.map.scen"
    path.write_text("version 1\n" + scen)
    return path


def test_cells_rows_from_the_top_and_the_scenarios_start_and_goal(tmp_path: Path) -> None:
    ws = import_movingai(write(tmp_path), cell_m=0.5, robot_diameter_m=0.3)
    assert ws.size_m == (3.0, 2.0)
    # Start cell (0, 0) is the top-left: centre (0.25, 1.75); goal (5, 3) bottom-right.
    assert (ws.start.x, ws.start.y, ws.goal.x, ws.goal.y) == (0.25, 1.75, 2.75, 0.25)
    blocked = unary_union([Polygon(o.vertices) for o in ws.obstacles])
    assert blocked.area == pytest.approx(4 * 0.25)  # @ @ T W
    assert blocked.contains(Point(0.75, 1.25)) and blocked.contains(Point(1.75, 0.75))
    assert ws.name == "arena-0" and "MovingAI map arena.map" in ws.description


def test_load_workspace_reads_a_scen_and_refuses_a_bare_map(tmp_path: Path) -> None:
    path = write(tmp_path)
    assert load_workspace(str(path)) == import_movingai(path)
    with pytest.raises(WorkspaceError, match=r"arena\.map: <file>: a \.map has no start or goal"):
        load_workspace(str(tmp_path / "arena.map"))


@pytest.mark.parametrize(
    ("map_text", "scen", "match"),
    [
        (MAP.replace("type octile", "type tile"), None, r"arena\.map: type: only octile"),
        (MAP.replace("width 6", "width 7"), None, r"map line 1 \(file line 5\): 6 characters"),
        (MAP.replace(".@@T..", ".@@X.."), None, r"map line 2 .*unknown terrain 'X'"),
        (MAP.replace("height 4\n", ""), None, r"arena\.map: height: missing"),
        (MAP, "0\tarena.map\t6\t4\t1\t1\t5\t3\t7\n", r"scen: line 2\.start: cell is blocked"),
        (MAP, "0\tarena.map\t6\t4\t0\t0\t9\t3\t7\n", r"line 2\.goal: cell outside the 6 x 4 map"),
        (MAP, "0\tother.map\t6\t4\t0\t0\t5\t3\t7\n", r"line 2\.map: no such map file"),
        (MAP, "garbage\n", r"line 2: expected 9 fields"),
    ],
)
def test_bad_input_names_the_file_and_the_field(
    tmp_path: Path, map_text: str, scen: str | None, match: str
) -> None:
    path = write(tmp_path, map_text, scen or "0\tarena.map\t6\t4\t0\t0\t5\t3\t7.8\n")
    with pytest.raises(WorkspaceError, match=match):
        import_movingai(path)


def test_a_scenario_out_of_range_lists_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(WorkspaceError, match=r"scenario: the file has 1 scenarios .*0\.\.0"):
        import_movingai(write(tmp_path), scenario=3)
