"""Tests for hvff_gym.workspace: the ``hvff-workspace/1`` loader's contract."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import pickle
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from hvff_gym.workspace import (
    DEFAULT_ROBOT_DIAMETER_M,
    FORMAT_TAG,
    MAX_FIELD_SIZE_M,
    GoalPoint,
    Obstacle,
    StartPose,
    Workspace,
    WorkspaceError,
    load_workspace,
    shipped_workspace_names,
)

# A 16 m x 12 m room (not square, so a W/H mix-up shows) with a square and a U-shaped
# (concave) obstacle. Every optional key is present so that it can be broken.
SQUARE = [[3.0, 3.0], [6.0, 3.0], [6.0, 6.0], [3.0, 6.0]]
U_SHAPE = [
    [8.0, 2.0],
    [12.0, 2.0],
    [12.0, 8.0],
    [11.0, 8.0],
    [11.0, 3.0],
    [9.0, 3.0],
    [9.0, 8.0],
    [8.0, 8.0],
]
BOW_TIE = [[3.0, 3.0], [6.0, 6.0], [6.0, 3.0], [3.0, 6.0]]


def valid_dict() -> dict[str, Any]:
    """A fresh, valid workspace dict with every optional key given."""
    return {
        "format": FORMAT_TAG,
        "name": "TestRoom",
        "description": "unit-test room",
        "size_m": [16.0, 12.0],
        "robot_diameter_m": 0.5,
        "start": {"x": 1.0, "y": 1.0, "heading_deg": 90.0},
        "goal": {"x": 14.0, "y": 10.0},
        "obstacles": [
            {"vertices": copy.deepcopy(SQUARE), "known": True},
            {"vertices": copy.deepcopy(U_SHAPE), "known": False},
        ],
    }


def write(tmp_path: Path, data: Any, name: str = "Room12.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return path


def load_error(path: Path | str) -> WorkspaceError:
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    return info.value


def assert_message(
    err: WorkspaceError, source: str, field_path: str, problem: str, shown: str
) -> None:
    """The message names the source, the field path, the problem, the value and a fix."""
    msg = str(err)
    assert source in err.source
    assert err.field_path == field_path
    assert problem in err.problem
    assert msg.startswith(f"{err.source}: {field_path}: ")
    assert problem in msg
    assert f"(got {shown}" in msg
    assert err.fix and msg.endswith(f"; {err.fix}")


DELETE = object()
"""Marker: remove the key instead of setting it."""


def mutate(data: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    target: Any = data
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


# ------------------------------------------------------------------ validation errors

# (id, path to change, new value or DELETE, field path, problem wording, value as shown)
CASES: list[tuple[str, tuple[Any, ...], Any, str, str, str]] = [
    (
        "wrong-format",
        ("format",),
        "hvff-workspace/2",
        "format",
        "unsupported format tag",
        "'hvff-workspace/2'",
    ),
    ("missing-format", ("format",), DELETE, "format", "missing required key", "['description'"),
    ("missing-top-key", ("size_m",), DELETE, "size_m", "missing required key", "['description'"),
    (
        "missing-nested-key",
        ("start", "heading_deg"),
        DELETE,
        "start.heading_deg",
        "missing required key",
        "['x', 'y']",
    ),
    (
        "missing-vertices",
        ("obstacles", 1, "vertices"),
        DELETE,
        "obstacles[1].vertices",
        "missing required key",
        "['known']",
    ),
    ("unknown-top-key", ("colour",), "red", "colour", "unknown key", "'colour'"),
    ("unknown-start-key", ("start", "theta"), 0.0, "start.theta", "unknown key", "'theta'"),
    (
        "unknown-obstacle-key",
        ("obstacles", 1, "kown"),
        False,
        "obstacles[1].kown",
        "unknown key",
        "'kown'",
    ),
    (
        "string-for-number",
        ("start", "x"),
        "1.0",
        "start.x",
        "expected a number, found str",
        "'1.0'",
    ),
    ("bool-for-number", ("goal", "y"), True, "goal.y", "expected a number, found bool", "True"),
    (
        "bool-for-diameter",
        ("robot_diameter_m",),
        False,
        "robot_diameter_m",
        "expected a number, found bool",
        "False",
    ),
    (
        "obstacles-not-list",
        ("obstacles",),
        {"vertices": SQUARE},
        "obstacles",
        "expected a list, found dict",
        "{'vertices'",
    ),
    (
        "vertices-not-list",
        ("obstacles", 0, "vertices"),
        "3,3 6,3 6,6",
        "obstacles[0].vertices",
        "expected a list of points, found str",
        "'3,3 6,3 6,6'",
    ),
    (
        "point-with-3-numbers",
        ("obstacles", 0, "vertices", 2),
        [6.0, 6.0, 0.0],
        "obstacles[0].vertices[2]",
        "expected a point [x, y]",
        "[6.0, 6.0, 0.0]",
    ),
    (
        "coordinate-not-number",
        ("obstacles", 1, "vertices", 3, 1),
        None,
        "obstacles[1].vertices[3][1]",
        "expected a number, found NoneType",
        "None",
    ),
    (
        "known-not-bool",
        ("obstacles", 0, "known"),
        "yes",
        "obstacles[0].known",
        "expected true or false, found str",
        "'yes'",
    ),
    (
        "known-int-not-bool",
        ("obstacles", 0, "known"),
        1,
        "obstacles[0].known",
        "expected true or false, found int",
        "1",
    ),
    (
        "size-3-numbers",
        ("size_m",),
        [16.0, 12.0, 3.0],
        "size_m",
        "expected the field size [W, H]",
        "[16.0, 12.0, 3.0]",
    ),
    (
        "size-not-positive",
        ("size_m",),
        [16.0, 0.0],
        "size_m[1]",
        "field size must be positive",
        "0.0",
    ),
    (
        "size-huge",
        ("size_m",),
        [1e300, 12.0],
        "size_m[0]",
        f"at most {MAX_FIELD_SIZE_M:g} m",
        "1e+300",
    ),
    ("huge-int", ("start", "x"), 10**400, "start.x", "number is out of range", "1000000"),
    (
        "diameter-too-big",
        ("robot_diameter_m",),
        12.0,
        "robot_diameter_m",
        "smaller than the field",
        "12.0",
    ),
    (
        "diameter-negative",
        ("robot_diameter_m",),
        -0.5,
        "robot_diameter_m",
        "at least 0.01 m",
        "-0.5",
    ),
    ("name-with-space", ("name",), "My Room", "name", "non-empty string", "'My Room'"),
    ("name-empty", ("name",), "", "name", "non-empty string", "''"),
    ("name-not-ascii", ("name",), "Café", "name", "ASCII letters", "'Café'"),
    ("name-not-string", ("name",), 12, "name", "non-empty string", "12"),
    (
        "description-not-string",
        ("description",),
        ["a"],
        "description",
        "expected a string, found list",
        "['a']",
    ),
    (
        "start-not-object",
        ("start",),
        [1.0, 1.0, 0.0],
        "start",
        "expected an object, found list",
        "[1.0, 1.0, 0.0]",
    ),
    (
        "obstacle-not-object",
        ("obstacles", 1),
        U_SHAPE,
        "obstacles[1]",
        "expected an object, found list",
        "[[8.0, 2.0]",
    ),
    (
        "two-vertices",
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [6.0, 3.0]],
        "obstacles[0].vertices",
        "at least 3 vertices, found 2",
        "[[3.0, 3.0], [6.0, 3.0]]",
    ),
    (
        "closed-two-vertices",
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [6.0, 3.0], [3.0, 3.0]],
        "obstacles[0].vertices",
        "at least 3 vertices, found 2",
        "[[3.0, 3.0], [6.0, 3.0], [3.0",
    ),
    (
        "bow-tie",
        ("obstacles", 0, "vertices"),
        BOW_TIE,
        "obstacles[0].vertices",
        "polygon is not simple (Self-intersection",
        "[[3.0, 3.0], [6.0, 6.0]",
    ),
    (
        "collinear",
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [4.0, 3.0], [5.0, 3.0]],
        "obstacles[0].vertices",
        "all vertices lie on one line",
        "[[3.0, 3.0], [4.0, 3.0], [5.0, 3.0]]",
    ),
    (
        "collinear-spike",
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [6.0, 3.0], [6.0, 6.0], [3.0, 6.0], [3.0, 4.0], [3.0, 5.0]],
        "obstacles[0].vertices",
        "vertices 3, 4, 5 are collinear and the outline doubles back at vertex 4",
        "[[3.0, 3.0], [6.0, 3.0]",
    ),
    (
        "collinear-spike-at-0",
        ("obstacles", 0, "vertices"),
        [[7.0, 3.0], [6.0, 3.0], [6.0, 6.0], [3.0, 6.0], [3.0, 3.0]],
        "obstacles[0].vertices",
        "vertices 4, 0, 1 are collinear",
        "[[7.0, 3.0]",
    ),
    (
        "repeated-vertex",
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [6.0, 3.0], [6.0, 3.0], [6.0, 6.0]],
        "obstacles[0].vertices[2]",
        "repeats vertex 1",
        "[6.0, 3.0]",
    ),
    # y = 13 is inside W = 16 but outside H = 12.
    (
        "vertex-out-of-bounds",
        ("obstacles", 0, "vertices", 2),
        [6.0, 13.0],
        "obstacles[0].vertices[2]",
        "vertex outside the field [0, 16] x [0, 12]",
        "[6.0, 13.0]",
    ),
    (
        "vertex-negative",
        ("obstacles", 1, "vertices", 0),
        [-0.5, 2.0],
        "obstacles[1].vertices[0]",
        "vertex outside the field",
        "[-0.5, 2.0]",
    ),
    (
        "start-inside-obstacle",
        ("start",),
        {"x": 4.5, "y": 4.5, "heading_deg": 0.0},
        "start",
        "start is inside obstacles[0]",
        "[4.5, 4.5]",
    ),
    (
        "start-near-obstacle",
        ("start",),
        {"x": 2.9, "y": 4.5, "heading_deg": 0.0},
        "start",
        "start is 0.100 m from obstacles[0], closer than the robot radius 0.25 m",
        "[2.9, 4.5]",
    ),
    (
        "start-on-obstacle-edge",
        ("start",),
        {"x": 3.0, "y": 4.5, "heading_deg": 0.0},
        "start",
        "start is 0.000 m from obstacles[0]",
        "[3.0, 4.5]",
    ),
    (
        "goal-inside-obstacle",
        ("goal",),
        {"x": 10.0, "y": 2.5},
        "goal",
        "goal is inside obstacles[1]",
        "[10.0, 2.5]",
    ),
    (
        "goal-near-obstacle",
        ("goal",),
        {"x": 10.0, "y": 3.1},
        "goal",
        "goal is 0.100 m from obstacles[1], closer than the robot radius 0.25 m",
        "[10.0, 3.1]",
    ),
    (
        "start-near-wall",
        ("start", "x"),
        0.1,
        "start",
        "start is closer than the robot radius (0.25 m) to a wall",
        "[0.1, 1.0]",
    ),
    (
        "goal-near-top-wall",
        ("goal", "y"),
        11.9,
        "goal",
        "goal is closer than the robot radius (0.25 m) to a wall",
        "[14.0, 11.9]",
    ),
    (
        "goal-outside",
        ("goal", "x"),
        20.0,
        "goal",
        "goal is outside the field [0, 16] x [0, 12]",
        "[20.0, 10.0]",
    ),
    (
        "start-outside",
        ("start", "y"),
        -1.0,
        "start",
        "start is outside the field [0, 16] x [0, 12]",
        "[1.0, -1.0]",
    ),
    (
        "heading-huge",
        ("start", "heading_deg"),
        1e17,
        "start.heading_deg",
        "heading must be within [-360, 360] deg",
        "1e+17",
    ),
    (
        "heading-just-beyond",
        ("start", "heading_deg"),
        -360.5,
        "start.heading_deg",
        "heading must be within [-360, 360] deg",
        "-360.5",
    ),
    (
        "diameter-tiny",
        ("robot_diameter_m",),
        1e-200,
        "robot_diameter_m",
        "robot diameter must be at least 0.01 m",
        "1e-200",
    ),
    (
        "diameter-below-minimum",
        ("robot_diameter_m",),
        0.009,
        "robot_diameter_m",
        "robot diameter must be at least 0.01 m",
        "0.009",
    ),
    (
        "start-equals-goal",
        ("goal",),
        {"x": 1.0, "y": 1.0},
        "goal",
        "goal equals start",
        "[1.0, 1.0]",
    ),
]


@pytest.mark.parametrize(
    ("path", "value", "field_path", "problem", "shown"),
    [c[1:] for c in CASES],
    ids=[c[0] for c in CASES],
)
def test_invalid_file_raises_workspace_error_with_full_message(
    tmp_path: Path, path: tuple[Any, ...], value: Any, field_path: str, problem: str, shown: str
) -> None:
    file = write(tmp_path, mutate(valid_dict(), path, value))
    err = load_error(file)
    assert_message(err, "Room12.json", field_path, problem, shown)


def test_the_base_dict_of_the_error_table_is_valid(tmp_path: Path) -> None:
    # Otherwise every row of CASES could fail for a reason other than its own.
    ws = load_workspace(write(tmp_path, valid_dict()))
    assert ws.name == "TestRoom"
    assert len(ws.obstacles) == 2


def test_wrong_format_tag_is_reported_before_unknown_keys(tmp_path: Path) -> None:
    # A future format's new keys should not hide the real problem.
    data = valid_dict()
    data["format"] = "hvff-workspace/2"
    data["lights"] = []
    err = load_error(write(tmp_path, data))
    assert_message(err, "Room12.json", "format", "unsupported format tag", "'hvff-workspace/2'")
    assert FORMAT_TAG in err.fix


@pytest.mark.parametrize(
    ("token", "shown"), [("NaN", "nan"), ("Infinity", "inf"), ("-Infinity", "-inf")]
)
def test_non_finite_number_in_file(tmp_path: Path, token: str, shown: str) -> None:
    text = json.dumps(valid_dict()).replace('"heading_deg": 90.0', f'"heading_deg": {token}')
    assert token in text  # Python's json parser accepts these tokens; the loader must not
    path = tmp_path / "Room12.json"
    path.write_text(text, encoding="utf-8")
    err = load_error(path)
    assert_message(err, "Room12.json", "start.heading_deg", "number is not finite", shown)


def test_non_finite_vertex_in_file(tmp_path: Path) -> None:
    text = json.dumps(valid_dict()).replace("[6.0, 6.0]", "[6.0, NaN]", 1)
    path = tmp_path / "Room12.json"
    path.write_text(text, encoding="utf-8")
    err = load_error(path)
    assert_message(err, "Room12.json", "obstacles[0].vertices[2][1]", "number is not finite", "nan")


def test_top_level_not_an_object(tmp_path: Path) -> None:
    err = load_error(write(tmp_path, [1, 2, 3]))
    assert_message(err, "Room12.json", "<top level>", "expected an object, found list", "[1, 2, 3]")


# ------------------------------------------------------------------ file-level errors


def test_invalid_json_syntax(tmp_path: Path) -> None:
    path = tmp_path / "Broken.json"
    path.write_text(
        '{\n  "format": "hvff-workspace/1",\n  "name": "Broken",,\n}\n', encoding="utf-8"
    )
    err = load_error(path)
    assert_message(err, "Broken.json", "<file>", "not valid JSON", '\'"name": "Broken",,\'')
    assert "line 3 column 20" in err.problem


def test_invalid_json_on_one_long_line_shows_the_spot(tmp_path: Path) -> None:
    text = json.dumps(valid_dict())
    path = tmp_path / "OneLine.json"
    path.write_text(text.replace('"goal":', '"goal"', 1), encoding="utf-8")
    err = load_error(path)
    assert '"goal" {' in str(err.value)


def test_empty_file_is_invalid_json(tmp_path: Path) -> None:
    path = tmp_path / "Empty.json"
    path.write_text("", encoding="utf-8")
    assert_message(load_error(path), "Empty.json", "<file>", "not valid JSON", "''")


def test_missing_file_by_str_and_by_path(tmp_path: Path) -> None:
    missing = tmp_path / "Nowhere.json"
    assert_message(
        load_error(str(missing)), "Nowhere.json", "<file>", "no such file", repr(str(missing))
    )
    # A Path is a path even without a .json suffix: "no such file", not "unknown name".
    bare = tmp_path / "Nowhere"
    assert_message(load_error(bare), "Nowhere", "<file>", "no such file", repr(str(bare)))
    assert load_error(Path("NoSuchRoom")).problem == "no such file"
    assert load_error("NoSuchRoom").problem == "unknown workspace name"


def test_unknown_shipped_name_lists_the_shipped_names() -> None:
    names = shipped_workspace_names()
    err = load_error("NoSuchRoom")
    assert_message(err, "<name>", "workspace", "unknown workspace name", "'NoSuchRoom'")
    for name in names:
        assert name in err.fix


@pytest.mark.parametrize(
    ("typo", "meant"), [("SPSet1", "SPSet01"), ("spset08", "SPSet08"), ("Fig2-Utrap", "Fig2-UTrap")]
)
def test_near_miss_of_a_shipped_name_suggests_it(typo: str, meant: str) -> None:
    err = load_error(typo)
    assert_message(err, "<name>", "workspace", "unknown workspace name", repr(typo))
    assert err.fix.startswith(f"did you mean '{meant}'? ")
    assert all(name in err.fix for name in shipped_workspace_names())
    assert "did you mean" not in load_error("NoSuchRoom").fix


def test_a_vertex_on_a_straight_edge_is_accepted_and_kept() -> None:
    data = mutate(
        valid_dict(),
        ("obstacles", 0, "vertices"),
        [[3.0, 3.0], [4.5, 3.0], [6.0, 3.0], [6.0, 6.0], [3.0, 6.0]],
    )
    ws = Workspace.from_dict(data)
    assert len(ws.obstacles[0].vertices) == 5
    assert ws.obstacles[0].polygon.area == pytest.approx(9.0)


@pytest.mark.parametrize("diameter", [0.01, 10.0])
def test_robot_diameter_limits_are_inclusive(diameter: float) -> None:
    data = valid_dict()
    data["size_m"] = [40.0, 40.0]
    data["start"] = {"x": 6.0, "y": 20.0, "heading_deg": 0.0}
    data["goal"] = {"x": 34.0, "y": 20.0}
    data["obstacles"] = []
    data["robot_diameter_m"] = diameter
    assert Workspace.from_dict(data).robot_diameter_m == diameter
    data["robot_diameter_m"] = 10.5
    with pytest.raises(WorkspaceError, match="at most 10 m"):
        Workspace.from_dict(data)


@pytest.mark.parametrize("heading", [-360.0, 360.0, 359.9])
def test_headings_of_one_turn_either_way_are_accepted(heading: float) -> None:
    ws = Workspace.from_dict(mutate(valid_dict(), ("start", "heading_deg"), heading))
    assert ws.start.heading_deg == heading


def test_numpy_numbers_are_accepted_in_a_dict() -> None:
    np = pytest.importorskip("numpy")
    data = mutate(valid_dict(), ("start", "x"), np.float32(1.5))
    data = mutate(data, ("goal", "y"), np.int64(10))
    ws = Workspace.from_dict(data)
    assert ws.start.x == 1.5 and type(ws.start.x) is float
    assert ws.goal.y == 10.0 and type(ws.goal.y) is float
    with pytest.raises(WorkspaceError, match="found bool"):
        Workspace.from_dict(mutate(valid_dict(), ("goal", "y"), np.bool_(True)))


@pytest.mark.parametrize("name", ["", "x" * 5000], ids=["empty", "too-long-for-the-os"])
def test_degenerate_names_are_unknown_names(name: str) -> None:
    err = load_error(name)
    assert err.problem == "unknown workspace name"


def test_directory_as_path(tmp_path: Path) -> None:
    folder = tmp_path / "rooms.json"
    folder.mkdir()
    assert_message(load_error(folder), "rooms.json", "<file>", "is a directory", repr(str(folder)))
    assert_message(
        load_error(str(tmp_path)), str(tmp_path), "<file>", "is a directory", repr(str(tmp_path))
    )


def test_non_utf8_file(tmp_path: Path) -> None:
    path = tmp_path / "Latin1.json"
    text = json.dumps(valid_dict() | {"description": "Salle d'essai à Québec"}, ensure_ascii=False)
    path.write_bytes(text.encode("latin-1"))
    err = load_error(path)
    assert_message(err, "Latin1.json", "<file>", "not UTF-8 text (byte offset", "b'")
    assert b"\xe0" in err.value


def test_from_json_errors_name_the_given_source() -> None:
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_json("[" * 100_000, source="deep.json")
    assert_message(info.value, "deep.json", "<file>", "nested too deeply", "'[[[")
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_json('{"format": ' + "9" * 5000 + "}", source="digits.json")
    assert info.value.field_path == "<file>"
    assert "digits" in info.value.problem


def test_from_dict_default_source_and_mixed_type_keys() -> None:
    data: dict[Any, Any] = valid_dict()
    del data["goal"]
    data[3] = "x"  # only from_dict can see non-string keys; sorting them must not crash
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_dict(data)
    assert_message(info.value, "<dict>", "goal", "missing required key", "[3, 'description'")


def test_load_workspace_rejects_other_argument_types() -> None:
    with pytest.raises(TypeError, match="not int"):
        load_workspace(12)  # type: ignore[arg-type]


# ------------------------------------------------------------------ error type


def test_workspace_error_is_value_error_with_attributes(tmp_path: Path) -> None:
    err = load_error(write(tmp_path, mutate(valid_dict(), ("start", "x"), "one")))
    assert isinstance(err, ValueError)
    assert err.source == str(tmp_path / "Room12.json")
    assert err.field_path == "start.x"
    assert err.value == "one"
    assert err.problem == "expected a number, found str"
    assert "number" in err.fix


def test_workspace_error_pickles(tmp_path: Path) -> None:
    # Vector envs and benchmark workers send exceptions between processes.
    err = load_error(write(tmp_path, mutate(valid_dict(), ("goal", "x"), "far")))
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is WorkspaceError
    assert str(back) == str(err)
    assert (back.source, back.field_path, back.value) == (err.source, "goal.x", "far")


def test_long_values_are_shortened_in_the_message() -> None:
    err = WorkspaceError("f.json", "obstacles", "too long", list(range(1000)), "shorten it")
    assert "...)" in str(err)
    assert len(str(err)) < 250
    assert err.value == list(range(1000))


# ------------------------------------------------------------------ valid workspaces


def test_valid_file_loads_with_values(tmp_path: Path) -> None:
    ws = load_workspace(write(tmp_path, valid_dict()))
    assert isinstance(ws, Workspace)
    assert ws.size_m == (16.0, 12.0)
    assert (ws.width_m, ws.height_m) == (16.0, 12.0)
    assert ws.diagonal_m == pytest.approx(20.0)
    assert ws.robot_diameter_m == 0.5
    assert ws.robot_radius_m == 0.25
    assert ws.start == StartPose(1.0, 1.0, 90.0)
    assert ws.start.heading_rad == pytest.approx(math.pi / 2)
    assert ws.goal == GoalPoint(14.0, 10.0)
    assert ws.obstacles[0] == Obstacle(tuple((x, y) for x, y in SQUARE), known=True)
    assert ws.known_obstacles == (ws.obstacles[0],)
    assert ws.unknown_obstacles == (ws.obstacles[1],)
    assert ws.obstacles[0].edges()[-1] == ((3.0, 6.0), (3.0, 3.0))
    assert ws.obstacles[0].polygon.area == pytest.approx(9.0)
    assert ws.wall_segments() == [
        ((0.0, 0.0), (16.0, 0.0)),
        ((16.0, 0.0), (16.0, 12.0)),
        ((16.0, 12.0), (0.0, 12.0)),
        ((0.0, 12.0), (0.0, 0.0)),
    ]


def test_str_and_path_give_equal_workspaces(tmp_path: Path) -> None:
    path = write(tmp_path, valid_dict())
    by_path = load_workspace(path)
    by_str = load_workspace(str(path))
    assert by_path == by_str
    assert by_path.source == by_str.source == str(path)


def test_workspace_passes_through_load_workspace(tmp_path: Path) -> None:
    ws = Workspace.from_dict(valid_dict())
    assert load_workspace(ws) is ws


def test_defaults_applied(tmp_path: Path) -> None:
    data = valid_dict()
    del data["description"], data["robot_diameter_m"], data["obstacles"][1]["known"]
    ws = load_workspace(write(tmp_path, data))
    assert ws.description == ""
    assert ws.robot_diameter_m == DEFAULT_ROBOT_DIAMETER_M == 0.5
    assert ws.obstacles[1].known is True
    assert ws.unknown_obstacles == ()


def test_concave_obstacle_is_not_its_convex_hull(tmp_path: Path) -> None:
    # (10, 6) is inside the U's pocket: inside the hull, 1 m from both arms, free.
    data = mutate(valid_dict(), ("goal",), {"x": 10.0, "y": 6.0})
    ws = load_workspace(write(tmp_path, data))
    assert len(ws.obstacles[1].vertices) == 8
    assert ws.goal == GoalPoint(10.0, 6.0)


def test_either_winding_accepted_and_kept(tmp_path: Path) -> None:
    data = valid_dict()
    clockwise = list(reversed(U_SHAPE))
    data["obstacles"][1]["vertices"] = clockwise
    ws = load_workspace(write(tmp_path, data))
    assert ws.obstacles[1].vertices == tuple((x, y) for x, y in clockwise)
    assert ws.obstacles[1].polygon.exterior.is_ccw is False
    assert ws.obstacles[0].polygon.exterior.is_ccw is True


def test_touching_and_overlapping_obstacles_accepted(tmp_path: Path) -> None:
    data = valid_dict()
    data["obstacles"] += [
        {"vertices": [[6.0, 3.0], [7.0, 3.0], [7.0, 4.0], [6.0, 4.0]]},  # shares an edge
        {"vertices": [[5.0, 5.0], [7.0, 5.0], [7.0, 7.0]]},  # overlaps the square
        {"vertices": [[0.0, 8.0], [2.0, 8.0], [2.0, 12.0], [0.0, 12.0]]},  # touches walls
    ]
    ws = load_workspace(write(tmp_path, data))
    assert len(ws.obstacles) == 5
    assert ws.obstacles[0].polygon.intersects(ws.obstacles[3].polygon)


def test_explicitly_closed_ring_tolerated(tmp_path: Path) -> None:
    data = valid_dict()
    data["obstacles"][0]["vertices"] = [*SQUARE, SQUARE[0]]
    ws = load_workspace(write(tmp_path, data))
    assert ws == Workspace.from_dict(valid_dict())
    assert len(ws.obstacles[0].vertices) == 4


def test_empty_obstacle_list_and_integers_accepted() -> None:
    data = valid_dict()
    data["obstacles"] = []
    data["size_m"] = [16, 12]
    ws = Workspace.from_dict(data)
    assert ws.obstacles == ()
    assert ws.size_m == (16.0, 12.0)
    assert all(type(v) is float for v in ws.size_m)


def test_round_trip_through_json_and_file(tmp_path: Path) -> None:
    ws = Workspace.from_dict(valid_dict())
    assert Workspace.from_json(ws.to_json()) == ws
    assert Workspace.from_json(ws.to_json(indent=None)) == ws
    path = tmp_path / "Again.json"
    path.write_text(ws.to_json(), encoding="utf-8")
    assert load_workspace(path) == ws
    assert ws.to_dict() == valid_dict()


def test_immutable(tmp_path: Path) -> None:
    ws = load_workspace(write(tmp_path, valid_dict()))
    with pytest.raises(dataclasses.FrozenInstanceError):
        ws.name = "Other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ws.start.x = 2.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ws.goal.y = 2.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ws.obstacles[0].known = False  # type: ignore[misc]
    # No mutable containers inside, so it is also hashable.
    assert isinstance(ws.obstacles, tuple)
    assert all(isinstance(v, tuple) for v in ws.obstacles[0].vertices)
    assert hash(ws) == hash(Workspace.from_dict(valid_dict()))


def test_loader_is_pure(tmp_path: Path) -> None:
    data = valid_dict()
    before = copy.deepcopy(data)
    good = Workspace.from_dict(data)
    assert data == before  # input not modified
    data["obstacles"][0]["vertices"][0][0] = 4.0
    assert good.obstacles[0].vertices[0] == (3.0, 3.0)  # nothing aliased
    bad = write(tmp_path, mutate(valid_dict(), ("obstacles", 1, "vertices"), BOW_TIE), "Bad.json")
    with pytest.raises(WorkspaceError):
        load_workspace(bad)
    assert load_workspace(write(tmp_path, valid_dict())) == good
    with pytest.raises(WorkspaceError):
        load_workspace(bad)
    assert Workspace.from_dict(valid_dict()) == good


# ------------------------------------------------------------------ shipped workspaces


def test_shipped_names_are_sorted_and_nonempty() -> None:
    names = shipped_workspace_names()
    assert names
    assert names == sorted(names)
    assert all(not n.endswith(".json") for n in names)


@pytest.mark.parametrize("name", shipped_workspace_names())
def test_every_shipped_workspace_loads_and_round_trips(name: str) -> None:
    ws = load_workspace(name)
    assert ws.source == f"{name}.json"
    assert Workspace.from_json(ws.to_json()) == ws


# ------------------------------------------------------------------ properties

coordinate = st.floats(min_value=0.0, max_value=1.0, allow_nan=False, allow_infinity=False)


@st.composite
def rectangle_workspaces(draw: st.DrawFn) -> dict[str, Any]:
    """A valid workspace dict with rectangular obstacles, at arbitrary float coordinates."""
    width = draw(st.floats(min_value=2.0, max_value=100.0))
    height = draw(st.floats(min_value=2.0, max_value=100.0))
    diameter = draw(st.floats(min_value=0.01, max_value=1.0))
    r = diameter / 2

    margin = r + 1e-6  # so that rounding cannot put a point at less than r from a wall

    def free_point() -> tuple[float, float]:
        return (
            margin + draw(coordinate) * (width - 2 * margin),
            margin + draw(coordinate) * (height - 2 * margin),
        )

    start = free_point()
    goal = free_point()
    assume(math.dist(start, goal) > 1e-6)
    obstacles = []
    for _ in range(draw(st.integers(min_value=0, max_value=4))):
        x0, x1 = sorted((draw(coordinate) * width, draw(coordinate) * width))
        y0, y1 = sorted((draw(coordinate) * height, draw(coordinate) * height))
        if x1 - x0 < 1e-3 or y1 - y0 < 1e-3:
            continue
        # Keep only rectangles clear of start and goal by more than the radius (+ margin).
        if any(
            math.hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1)) < r + 1e-6
            for px, py in (start, goal)
        ):
            continue
        corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        if draw(st.booleans()):
            corners.reverse()
        obstacles.append({"vertices": corners, "known": draw(st.booleans())})
    return {
        "format": FORMAT_TAG,
        "name": draw(st.text("abcXYZ019_-", min_size=1, max_size=12)),
        "description": draw(st.text(max_size=20)),
        "size_m": [width, height],
        "robot_diameter_m": diameter,
        "start": {
            "x": start[0],
            "y": start[1],
            "heading_deg": draw(st.floats(min_value=-360.0, max_value=360.0)),
        },
        "goal": {"x": goal[0], "y": goal[1]},
        "obstacles": obstacles,
    }


@settings(max_examples=150, deadline=None, database=None)
@given(data=rectangle_workspaces())
def test_property_rectangle_workspaces_round_trip(data: dict[str, Any]) -> None:
    ws = Workspace.from_dict(data)
    again = Workspace.from_json(ws.to_json())
    assert again == ws
    assert again.to_dict() == data  # exact floats, nothing normalised away


json_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=8),
    st.integers(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(),  # includes nan and +-inf
)
json_values = st.recursive(
    json_scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


def field_paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path into ``value``, the root ``()`` included."""
    out = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            out += field_paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            out += field_paths(item, (*prefix, i))
    return out


BASE_PATHS = field_paths(valid_dict())


@settings(
    max_examples=1000, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    path=st.sampled_from(BASE_PATHS),
    op=st.sampled_from(["set", "delete", "add"]),
    garbage=json_values,
    key=st.text(max_size=6),
)
@pytest.mark.slow
def test_property_garbage_at_any_field_raises_only_workspace_error(
    path: tuple[Any, ...], op: str, garbage: Any, key: str
) -> None:
    data: Any = valid_dict()
    target: Any = data
    for step in path[:-1]:
        target = target[step]
    if not path:
        data = garbage
    elif op == "set":
        target[path[-1]] = garbage
    elif op == "delete":
        del target[path[-1]]
    elif isinstance(target[path[-1]], dict):
        target[path[-1]][key] = garbage
    elif isinstance(target[path[-1]], list):
        target[path[-1]].append(garbage)
    else:
        target[path[-1]] = [target[path[-1]], garbage]
    for load in (
        lambda: Workspace.from_dict(data, source="fuzz.json"),
        lambda: Workspace.from_json(json.dumps(data), source="fuzz.json"),
    ):
        try:
            ws = load()
        except WorkspaceError as err:
            assert str(err).startswith("fuzz.json: ")
            assert err.field_path
            assert str(pickle.loads(pickle.dumps(err))) == str(err)
        else:
            assert isinstance(ws, Workspace)
            assert Workspace.from_json(ws.to_json()) == ws


@settings(max_examples=200, deadline=None, database=None)
@given(text=st.one_of(st.text(max_size=40), json_values.map(json.dumps)))
def test_property_garbage_json_text_raises_only_workspace_error(text: str) -> None:
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_json(text, source="text.json")
    assert str(info.value).startswith("text.json: ")


def test_with_map_hidden_keeps_the_geometry_and_drops_the_map() -> None:
    ws = load_workspace(shipped_workspace_names()[0])
    hidden = ws.with_map_hidden()
    assert hidden.name == f"{ws.name}-Hidden"
    assert [o.vertices for o in hidden.obstacles] == [o.vertices for o in ws.obstacles]
    assert hidden.known_obstacles == () and len(hidden.unknown_obstacles) == len(ws.obstacles)
    assert Workspace.from_json(hidden.to_json()) == hidden
