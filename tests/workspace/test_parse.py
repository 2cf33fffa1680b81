"""The format's hostile-input limits: repeated JSON keys, names, total vertices and edges."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

import hvff_gym.workspace.parse as parse
from hvff_gym.bench.families import FAMILIES
from hvff_gym.bench.registry import HIDDEN_SUFFIX
from hvff_gym.workspace import (
    FORMAT_TAG,
    MAX_NAME_LENGTH,
    MAX_TOTAL_EDGE_LENGTH_M,
    MAX_TOTAL_VERTICES,
    Workspace,
    WorkspaceError,
    load_workspace,
    shipped_workspace_names,
)


def room(**changes: Any) -> dict[str, Any]:
    """A valid 16 m room with one square obstacle, with ``changes`` to its top-level keys."""
    return {
        "format": FORMAT_TAG,
        "name": "Room",
        "size_m": [16.0, 16.0],
        "start": {"x": 1.0, "y": 1.0, "heading_deg": 0.0},
        "goal": {"x": 15.0, "y": 15.0},
        "obstacles": [{"vertices": [[5.0, 5.0], [7.0, 5.0], [7.0, 7.0], [5.0, 7.0]]}],
        **changes,
    }


def error_of(data: Any, text: str | None = None) -> WorkspaceError:
    with pytest.raises(WorkspaceError) as info:
        if text is not None:
            Workspace.from_json(text, source="room.json")
        else:
            Workspace.from_dict(data, source="room.json")
    return info.value


# ------------------------------------------------------------------ repeated keys


@pytest.mark.parametrize(
    ("old", "new", "field", "where"),
    [
        ('"format": ', '"format": "hvff-workspace/0", "format": ', "format", "the top level"),
        ('"x": 15.0', '"x": 3.0, "x": 15.0', "goal.x", "goal"),
        ('"vertices"', '"known": false, "known": true, "vertices"', "obstacles[0].known", None),
    ],
    ids=["top-level", "nested", "in-an-obstacle"],
)
def test_a_repeated_key_is_refused_with_its_path(
    old: str, new: str, field: str, where: str | None
) -> None:
    # Before: json.loads kept the last value and the file loaded.
    text = json.dumps(room()).replace(old, new, 1)
    assert text != json.dumps(room())
    err = error_of(None, text)
    key = field.rsplit(".", 1)[-1]
    assert err.source == "room.json" and err.field_path == field and err.value == key
    assert err.problem == f"key {key!r} appears more than once in {where or 'obstacles[0]'}"
    assert err.fix.startswith(f"keep one {key!r}")


def test_a_repeat_inside_an_object_its_parent_drops_names_the_parent() -> None:
    # The first "start" (with its own repeat) is replaced by the second: the repeat that
    # is still in the document is the top level's.
    text = json.dumps(room()).replace(
        '"start": ', '"start": {"x": 1, "x": 2, "y": 1, "heading_deg": 0}, "start": ', 1
    )
    assert error_of(None, text).field_path == "start"


def test_equal_keys_in_different_objects_are_not_repeats() -> None:
    text = json.dumps(room())  # "x" in start and in goal, "vertices" once per obstacle
    assert Workspace.from_json(text).name == "Room"


# ------------------------------------------------------------------ names


def test_a_name_of_a_million_characters_is_refused_and_shown_short() -> None:
    # Before: accepted (and a 256-character one broke the benchmark's figure file name).
    err = error_of(room(name="x" * 1_000_000))
    assert err.field_path == "name"
    assert err.problem == (
        f"name is 1,000,000 characters long, more than the {MAX_NAME_LENGTH} allowed"
    )
    assert err.value == "x" * MAX_NAME_LENGTH + "..."
    assert len(str(err)) < 400
    assert f"at most {MAX_NAME_LENGTH} characters" in err.fix


def test_the_name_length_limit_is_inclusive() -> None:
    assert Workspace.from_dict(room(name="n" * MAX_NAME_LENGTH)).name == "n" * MAX_NAME_LENGTH
    err = error_of(room(name="n" * (MAX_NAME_LENGTH + 1)))
    assert err.problem.startswith(f"name is {MAX_NAME_LENGTH + 1} characters long")


@pytest.mark.parametrize("name", ["NUL", "con", "Aux", "COM1", "lpt9"])
def test_windows_device_names_are_refused(name: str) -> None:
    err = error_of(room(name=name))
    assert err.field_path == "name" and err.value == name
    assert "device name on Windows" in err.problem


@pytest.mark.parametrize("name", ["CONSOLE", "NULL", "COM10", "LPT0", "con-1"])
def test_names_that_only_start_like_a_device_are_accepted(name: str) -> None:
    assert Workspace.from_dict(room(name=name)).name == name


def test_every_shipped_and_generated_name_is_within_the_limit() -> None:
    names = [load_workspace(n).name for n in shipped_workspace_names()]
    # Family and procedural maps are named <family>-<seed>: the largest 64-bit seed, and the
    # benchmark's hidden-map suffix on top (with_map_hidden renames, it does not parse).
    names += [f"{f}-{2**64 - 1}" for f in FAMILIES] + [f"Procedural-{2**64 - 1}"]
    for name in names:
        assert Workspace.from_dict(room(name=name)).name == name
    assert max(len(n) + len(HIDDEN_SUFFIX) for n in names) <= MAX_NAME_LENGTH


# ------------------------------------------------------------------ total vertices


def ring(n: int, cx: float = 8.0, cy: float = 8.0, r: float = 3.0) -> list[list[float]]:
    return [
        [cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n)]
        for k in range(n)
    ]


def test_the_vertex_limit_admits_exactly_its_count() -> None:
    ws = Workspace.from_dict(room(obstacles=[{"vertices": ring(MAX_TOTAL_VERTICES)}]))
    assert sum(len(o.vertices) for o in ws.obstacles) == MAX_TOTAL_VERTICES


def test_one_vertex_over_the_limit_is_refused_before_any_is_checked() -> None:
    # Before: 100,000 vertices loaded, and gym.make + reset then ran for over 30 s.
    half = MAX_TOTAL_VERTICES // 2
    garbage = [["not", "a point"]] * 5  # never validated: the count comes first
    obstacles = [
        {"vertices": ring(half, 4.0, 4.0, 1.5)},
        {"vertices": ring(MAX_TOTAL_VERTICES - half, 12.0, 12.0, 1.5)},
        {"vertices": [[1.0, 15.0], *garbage]},
        {"vertices": ring(3, 12.0, 4.0, 1.0)},
    ]
    err = error_of(room(obstacles=obstacles))
    total = MAX_TOTAL_VERTICES + 6 + 3
    assert err.field_path == "obstacles[2].vertices"
    assert err.value == total
    assert err.problem == (
        f"the obstacles have {total:,} vertices in all, more than the "
        f"{MAX_TOTAL_VERTICES:,} allowed; the count passes the limit at this obstacle"
    )
    assert "simplify" in err.fix


def test_malformed_obstacles_are_not_counted_but_reported_by_their_own_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(parse, "MAX_TOTAL_VERTICES", 5)
    err = error_of(room(obstacles=[{"vertices": "square"}, {"vertices": ring(4)}]))
    assert err.field_path == "obstacles[0].vertices"
    assert err.problem.startswith("expected a list of points")


# ------------------------------------------------------------------ total edge length


def bars(count: int) -> dict[str, Any]:
    """``count`` thin 980 m bars across a 1,000 m field: 1,961 m of edges each."""
    obstacles = [
        {"vertices": [[10.0, y], [990.0, y], [990.0, y + 0.5], [10.0, y + 0.5]]}
        for y in (100.0 + 2.0 * i for i in range(count))
    ]
    return room(
        size_m=[1000.0, 1000.0],
        goal={"x": 900.0, "y": 900.0},
        obstacles=obstacles,
    )


def test_edges_longer_than_the_limit_together_are_refused() -> None:
    # Before: 2,000 vertices across a 1,000 m field built the sensor's grid for 14 s in 0.8 GB.
    per_bar = 2 * 980.0 + 2 * 0.5
    over = math.floor(MAX_TOTAL_EDGE_LENGTH_M / per_bar) + 1
    err = error_of(bars(over + 2))
    assert err.field_path == f"obstacles[{over - 1}]"
    total = (over + 2) * per_bar
    assert err.value == round(total)
    assert err.problem == (
        f"the obstacles' edges are {total:,.0f} m long together, more than the "
        f"{MAX_TOTAL_EDGE_LENGTH_M:,.0f} m allowed; the sum passes the limit at this obstacle"
    )
    ws = Workspace.from_dict(bars(over - 1))  # just under: accepted
    assert len(ws.obstacles) == over - 1
