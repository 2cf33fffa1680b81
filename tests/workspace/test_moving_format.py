"""Moving obstacles in the workspace format: what is accepted, round trips, what is refused."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from hvff_gym.workspace import (
    FORMAT_TAG,
    Motion,
    MovingObstacle,
    Workspace,
    WorkspaceError,
    load_workspace,
    moving_workspace_names,
    shipped_workspace_names,
)

BAR = [[3.5, 3.0], [4.5, 3.0], [4.5, 3.3], [3.5, 3.3]]


def room(motion: dict[str, Any], **obstacle: Any) -> dict[str, Any]:
    """A 16 m room with a static square at (5..7, 5..7) and a bar that moves by ``motion``."""
    return {
        "format": FORMAT_TAG,
        "name": "Room",
        "size_m": [16.0, 16.0],
        "start": {"x": 1.0, "y": 1.0, "heading_deg": 0.0},
        "goal": {"x": 15.0, "y": 15.0},
        "obstacles": [
            {"vertices": [[5.0, 5.0], [7.0, 5.0], [7.0, 7.0], [5.0, 7.0]]},
            {"vertices": BAR, "motion": motion, **obstacle},
        ],
    }


WAYPOINTS = {"type": "waypoints", "waypoints": [[4.0, 3.15], [12.0, 3.15]], "speed_mps": 0.3}
VELOCITY = {"type": "velocity", "velocity_mps": [0.2, -0.1], "on_block": "reverse"}
RANDOM = {"type": "random-walk", "speed_mps": 0.2, "turn_every_s": 2.0, "on_block": "push"}


def error_of(data: Any) -> WorkspaceError:
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_dict(data, "room.json")
    return info.value


@pytest.mark.parametrize("motion", [WAYPOINTS, VELOCITY, RANDOM])
def test_each_motion_loads_apart_from_the_static_obstacles_and_round_trips(
    motion: dict[str, Any],
) -> None:
    ws = Workspace.from_dict(room(motion))
    assert len(ws.obstacles) == 1 and len(ws.moving_obstacles) == 1
    moving = ws.moving_obstacles[0]
    assert isinstance(moving, MovingObstacle) and moving.motion.type == motion["type"]
    assert moving.known is False
    assert ws.known_obstacles == ws.obstacles  # the a-priori map never holds it
    assert len(ws.scene().obstacles) == 1  # nor does the planning scene
    assert Workspace.from_dict(ws.to_dict()) == ws
    assert Workspace.from_json(ws.to_json()) == ws
    assert ws.to_dict()["obstacles"][1]["known"] is False


def test_defaults_and_fields() -> None:
    motion = Workspace.from_dict(room(WAYPOINTS)).moving_obstacles[0].motion
    assert motion == Motion(
        "waypoints", speed_mps=0.3, waypoints=((4.0, 3.15), (12.0, 3.15)), mode="loop"
    )
    assert (motion.start_delay_s, motion.on_block) == (0.0, "wait")
    velocity = Workspace.from_dict(room(VELOCITY)).moving_obstacles[0].motion
    assert velocity.velocity_mps == (0.2, -0.1) and velocity.on_block == "reverse"
    assert velocity.speed_mps == pytest.approx(0.2236068, abs=1e-6)


def test_a_waypoint_dwell_loads_round_trips_and_is_written_only_when_set() -> None:
    ws = Workspace.from_dict(room(with_motion(dwell_s=2.5, mode="ping-pong")))
    motion = ws.moving_obstacles[0].motion
    assert motion.dwell_s == 2.5 and motion.mode == "ping-pong"
    assert ws.to_dict()["obstacles"][1]["motion"]["dwell_s"] == 2.5
    assert Workspace.from_dict(ws.to_dict()) == ws
    plain = Workspace.from_dict(room(WAYPOINTS))
    assert plain.moving_obstacles[0].motion.dwell_s == 0.0
    assert "dwell_s" not in plain.to_dict()["obstacles"][1]["motion"]  # files stay as they were
    zero = Workspace.from_dict(room(with_motion(dwell_s=0)))
    assert zero == plain


def test_mass_and_force_load_round_trip_and_are_written_only_when_set() -> None:
    ws = Workspace.from_dict(room({**VELOCITY, "mass_kg": 70.0, "max_force_n": 150.0}))
    motion = ws.moving_obstacles[0].motion
    assert (motion.mass_kg, motion.max_force_n) == (70.0, 150.0)
    written = ws.to_dict()["obstacles"][1]["motion"]
    assert (written["mass_kg"], written["max_force_n"]) == (70.0, 150.0)
    assert Workspace.from_dict(ws.to_dict()) == ws
    plain = Workspace.from_dict(room(VELOCITY)).moving_obstacles[0].motion
    assert (plain.mass_kg, plain.max_force_n) == (20.0, 400.0)  # the documented defaults
    written = Workspace.from_dict(room(VELOCITY)).to_dict()["obstacles"][1]["motion"]
    assert "mass_kg" not in written and "max_force_n" not in written


def test_a_static_workspace_writes_no_moving_key() -> None:
    ws = load_workspace("Fig2-UTrap")
    assert ws.moving_obstacles == ()
    assert all("motion" not in o for o in ws.to_dict()["obstacles"])


def test_the_shipped_moving_workspace_is_apart_from_the_static_ones() -> None:
    assert moving_workspace_names() == ["Corridor-People", "Door-Periodic", "UTrap-MovingBar"]
    assert "UTrap-MovingBar" not in shipped_workspace_names()
    ws = load_workspace("UTrap-MovingBar")
    assert len(ws.moving_obstacles) == 1 and ws.obstacles == load_workspace("Fig2-UTrap").obstacles
    assert "Ours" in ws.description and "collision_moving" in ws.description


def with_motion(**changes: Any) -> dict[str, Any]:
    return {**WAYPOINTS, **changes}


@pytest.mark.parametrize(
    ("data", "field", "problem"),
    [
        (room(WAYPOINTS, known=True), "obstacles[1].known", "cannot be on the a-priori map"),
        (room({"speed_mps": 1.0}), "obstacles[1].motion.type", "missing required key"),
        (room(with_motion(type="teleport")), "obstacles[1].motion.type", "unknown value"),
        (room(with_motion(speed_mps=0.0)), "obstacles[1].motion.speed_mps", "positive"),
        (room(with_motion(speed_mps=50.0)), "obstacles[1].motion.speed_mps", "at most 5"),
        (room(with_motion(speed_mps="fast")), "obstacles[1].motion.speed_mps", "number"),
        (room(with_motion(mode="bounce")), "obstacles[1].motion.mode", "unknown value"),
        (room(with_motion(on_block="crush")), "obstacles[1].motion.on_block", "unknown value"),
        (room(with_motion(start_delay_s=-1)), "obstacles[1].motion.start_delay_s", "within"),
        (room(with_motion(dwell_s=-0.5)), "obstacles[1].motion.dwell_s", "within [0, 3600] s"),
        (room(with_motion(dwell_s=1e9)), "obstacles[1].motion.dwell_s", "within"),
        (room(with_motion(dwell_s="long")), "obstacles[1].motion.dwell_s", "number"),
        (room({**VELOCITY, "dwell_s": 1.0}), "obstacles[1].motion.dwell_s", "unknown key"),
        (room(with_motion(velocity_mps=[1, 0])), "obstacles[1].motion.velocity_mps", "unknown"),
        (room(with_motion(waypoints=[[4.0, 3.15]])), "obstacles[1].motion.waypoints", "2 to"),
        (
            room(with_motion(waypoints=[[4.0, 3.15], [4.0, 3.15]])),
            "obstacles[1].motion.waypoints[1]",
            "repeats waypoint 0",
        ),
        (
            room(with_motion(waypoints=[[4.0, 3.15], [17.0, 3.15]])),
            "obstacles[1].motion.waypoints[1]",
            "outside the field",
        ),
        (
            # The bar's anchor stays inside, but the bar sticks out past x = 16.
            room(with_motion(waypoints=[[4.0, 3.15], [15.8, 3.15]])),
            "obstacles[1].motion.waypoints[0]",
            "leaves the field",
        ),
        (
            # Up through the static square: the leg from waypoint 0 to 1 meets obstacles[0].
            room(with_motion(waypoints=[[4.0, 3.15], [6.0, 12.0]])),
            "obstacles[1].motion.waypoints[0]",
            "meets obstacles[0]",
        ),
        (
            # A loop's closing leg is checked too: 2 -> 0 cuts through the square.
            room(with_motion(waypoints=[[4.0, 3.15], [4.0, 9.0], [9.0, 9.0]])),
            "obstacles[1].motion.waypoints[2]",
            "meets obstacles[0]",
        ),
        (room(with_motion(mass_kg=0.0)), "obstacles[1].motion.mass_kg", "positive"),
        (room(with_motion(mass_kg=-20.0)), "obstacles[1].motion.mass_kg", "positive"),
        (room(with_motion(mass_kg=1e9)), "obstacles[1].motion.mass_kg", "at most 10,000"),
        (room(with_motion(mass_kg="heavy")), "obstacles[1].motion.mass_kg", "number"),
        (room(with_motion(max_force_n=0.0)), "obstacles[1].motion.max_force_n", "positive"),
        (room(with_motion(max_force_n=1e7)), "motion.max_force_n", "at most 1,000,000"),
        (room(with_motion(max_force_n=float("nan"))), "motion.max_force_n", "not finite"),
        (room({"type": "velocity", "velocity_mps": [0.0, 0.0]}), "velocity_mps", "positive"),
        (room({**RANDOM, "turn_every_s": 0}), "obstacles[1].motion.turn_every_s", "positive"),
        (room({**RANDOM, "seed": 3}), "obstacles[1].motion.seed", "unknown key"),
    ],
)
def test_bad_motions_name_the_field_and_the_fix(
    data: dict[str, Any], field: str, problem: str
) -> None:
    err = error_of(data)
    assert err.source == "room.json"
    assert err.field_path.endswith(field), err
    assert problem in err.problem, err
    assert err.fix


def test_a_ping_pong_path_needs_no_closing_leg() -> None:
    # The same path as the refused loop above, run back and forth, never crosses the square.
    path = [[4.0, 3.15], [4.0, 9.0], [9.0, 9.0]]
    ws = Workspace.from_dict(room(with_motion(waypoints=path, mode="ping-pong")))
    assert ws.moving_obstacles[0].motion.mode == "ping-pong"


def test_a_concave_moving_obstacle_is_refused() -> None:
    data = room(WAYPOINTS)
    data["obstacles"][1]["vertices"] = [[3, 3], [5, 3], [5, 4], [4, 3.5], [3, 4]]
    err = error_of(data)
    assert err.field_path == "obstacles[1].vertices" and "convex" in err.problem


def test_a_start_on_a_moving_obstacle_is_refused_and_static_indices_stay_the_files() -> None:
    data = room(VELOCITY)
    data["start"] = {"x": 4.0, "y": 2.8, "heading_deg": 0.0}
    err = error_of(data)
    assert err.field_path == "start" and "obstacles[1]" in err.problem
    # A moving obstacle listed first: a static one's error still names its index in the file.
    data = room(VELOCITY)
    data["obstacles"].reverse()
    data["goal"] = {"x": 6.0, "y": 6.0}
    err = error_of(data)
    assert err.field_path == "goal" and "obstacles[1]" in err.problem


def test_moving_obstacles_must_start_clear_of_the_static_ones() -> None:
    data = room(VELOCITY)
    data["obstacles"][1]["vertices"] = [[4.5, 5.5], [5.5, 5.5], [5.5, 5.8], [4.5, 5.8]]
    err = error_of(data)
    assert err.field_path == "obstacles[1].vertices" and "meets obstacles[0]" in err.problem


def test_with_map_hidden_keeps_the_moving_obstacles() -> None:
    ws = Workspace.from_dict(room(RANDOM))
    hidden = ws.with_map_hidden()
    assert hidden.moving_obstacles == ws.moving_obstacles
    assert copy.deepcopy(ws) == ws
