"""PurePursuitTracker: following hand-made paths in an empty workspace, monotone progress,
turning on the spot, slowing down and stopping at the end."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from shapely.geometry import LineString, Point

import hvff_gym
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies.base import ScriptedPolicy
from hvff_gym.policies.tracking import PurePursuitParams, PurePursuitTracker
from hvff_gym.sim.config import DriveConfig

EMPTY = hvff_gym.Workspace.from_dict(
    {
        "format": "hvff-workspace/1",
        "name": "Empty",
        "size_m": [10.0, 10.0],
        "start": {"x": 2.0, "y": 2.0, "heading_deg": 0.0},
        "goal": {"x": 8.0, "y": 8.0},
        "obstacles": [],
    }
)
FAR_GOAL = (9.5, 9.5)
"""An env goal off every test path, so that only the tracker ends a drive."""
L_PATH = [(2.0, 2.0), (7.0, 2.0), (7.0, 7.0)]
U_PATH = [(2.0, 2.0), (2.0, 7.0), (2.6, 7.0), (2.6, 2.0)]
"""A U whose arms are 0.6 m apart: closer than the lookahead and the search window."""
MAX_CROSS_TRACK_M = 0.1
"""Bound on the distance from the robot's centre to the path. Measured: 0.074 m at the
90 degree corners of the L and the U with the default params (on the straight legs it is
below 1 mm), so it is well inside the oracle's 0.25 m safety margin."""


@dataclass
class Drive:
    """The record of one tracked drive."""

    xy: np.ndarray
    progress_m: np.ndarray
    commands: np.ndarray
    tracker: PurePursuitTracker


def drive(
    path: list[tuple[float, float]],
    heading_deg: float,
    max_steps: int = 2000,
    params: PurePursuitParams | None = None,
) -> Drive:
    """Drive the env's robot along ``path`` from its first point until the tracker is done."""
    env = NavigationEnv(EMPTY)
    _, info = env.reset(options={"start": (*path[0], heading_deg), "goal": FAR_GOAL})
    helper = ScriptedPolicy.from_env(env)
    tracker = PurePursuitTracker(env.drive, env.workspace.robot_diameter_m, params)
    tracker.set_path(np.array(path))
    xy, progress, commands = [info["pose"][:2]], [], []
    for _ in range(max_steps):
        command = tracker.command(info["pose"])
        progress.append(tracker.progress_m)
        commands.append(command)
        if tracker.done:
            break
        _, _, terminated, truncated, info = env.step(helper.wheel_command(*command))
        assert not (terminated or truncated or info["collision"])
        xy.append(info["pose"][:2])
    return Drive(np.array(xy), np.array(progress), np.array(commands), tracker)


def cross_track_m(xy: np.ndarray, path: list[tuple[float, float]]) -> np.ndarray:
    line = LineString(path)
    return np.array([line.distance(Point(p)) for p in xy])


@pytest.mark.parametrize("heading_deg", [0.0, 180.0])
def test_follows_an_l_shaped_path_within_the_cross_track_bound(heading_deg: float) -> None:
    run = drive(L_PATH, heading_deg)
    assert run.tracker.done
    assert math.dist(run.xy[-1], L_PATH[-1]) <= run.tracker.params.arrive_tolerance_m + 0.01
    cte = cross_track_m(run.xy, L_PATH)
    assert cte.max() < MAX_CROSS_TRACK_M
    assert np.median(cte) < 0.01  # on the legs it sits on the line
    # It drove round the corner, not a chord: it came within the bound of (7, 2).
    assert min(math.dist(p, (7.0, 2.0)) for p in run.xy) < 0.2


def test_progress_never_decreases_and_reaches_the_end() -> None:
    run = drive(L_PATH, 0.0)
    assert np.all(np.diff(run.progress_m) >= 0.0)
    assert run.progress_m[-1] > run.tracker.path_length_m - 0.1


def test_u_shaped_path_is_not_shortcut() -> None:
    run = drive(U_PATH, 90.0)
    assert run.tracker.done
    assert cross_track_m(run.xy, U_PATH).max() < MAX_CROSS_TRACK_M
    # The robot crosses the gap between the arms (2.0 < x < 2.6) only at the bend (y = 7):
    # a shortcut would cross it lower down.
    in_gap = (run.xy[:, 0] > 2.1) & (run.xy[:, 0] < 2.5)
    assert in_gap.any()
    assert run.xy[in_gap, 1].min() > 7.0 - MAX_CROSS_TRACK_M
    # And it drove the first arm up to the bend before leaving it.
    first_arm = LineString(U_PATH[:2])
    bend = int(np.argmax(run.xy[:, 1] > 6.8))
    assert max(first_arm.distance(Point(p)) for p in run.xy[:bend]) < 0.01


def test_closest_point_search_is_restricted_to_the_window_ahead() -> None:
    tracker = PurePursuitTracker(DriveConfig(), 0.5)
    tracker.set_path(np.array(U_PATH))
    # A pose right on the return arm, 10 m further along the path: a global closest-point
    # search would jump there; the window keeps the progress on the first arm.
    tracker.command((2.6, 2.5, -math.pi / 2))
    assert tracker.progress_m <= tracker.params.search_window_m
    assert tracker.lookahead_point is not None
    assert tracker.lookahead_point[0] == pytest.approx(2.0)


def test_turns_on_the_spot_when_facing_away() -> None:
    run = drive(L_PATH, 180.0)
    v, omega = run.commands[0]
    assert v == 0.0 and abs(omega) > 0.5
    turning = np.flatnonzero(run.commands[:, 0] == 0.0)
    first_drive = int(np.argmax(run.commands[:, 0] > 0.0))
    assert turning[0] == 0 and first_drive > 5
    # Turning on the spot does not move the centre (only contact-free wheel lag).
    assert math.dist(run.xy[first_drive], L_PATH[0]) < 0.01


def test_slows_down_near_the_end_and_stops() -> None:
    run = drive(L_PATH, 0.0)
    v = run.commands[:, 0]
    v_cruise = run.tracker.params.cruise_speed_fraction * DriveConfig().max_wheel_speed_mps
    assert v.max() == pytest.approx(v_cruise)
    assert 0.0 < v[-2] < 0.5 * v_cruise
    assert tuple(run.commands[-1]) == (0.0, 0.0)


def test_commands_respect_the_turn_rate_and_speed_ramp() -> None:
    run = drive(U_PATH, 0.0)
    p = run.tracker.params
    assert np.abs(run.commands[:, 1]).max() <= p.max_turn_rate_rad_s + 1e-12
    dv = np.diff(run.commands[:, 0])
    assert dv.max() <= p.max_accel_mps2 * DriveConfig().control_dt_s + 1e-12


def test_set_path_validates_and_drops_repeated_points() -> None:
    tracker = PurePursuitTracker(DriveConfig(), 0.5)
    with pytest.raises(RuntimeError, match="set_path"):
        tracker.command((0.0, 0.0, 0.0))
    for bad in (np.zeros((0, 2)), np.zeros((3, 3)), np.array([[0.0, math.nan]])):
        with pytest.raises(ValueError, match="set_path"):
            tracker.set_path(bad)
    tracker.set_path(np.array([(0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (1.0, 0.0)]))
    assert tracker.path.shape == (2, 2)
    assert tracker.path_length_m == 1.0
    assert tracker.point_at(0.25) == (0.25, 0.0)
    assert tracker.point_at(5.0) == (1.0, 0.0)


def test_single_point_path_turns_and_drives_to_it() -> None:
    tracker = PurePursuitTracker(DriveConfig(), 0.5)
    tracker.set_path(np.array([(3.0, 0.0)]))
    v, omega = tracker.command((0.0, 0.0, math.pi / 2))
    assert v == 0.0 and omega == pytest.approx(-1.6)  # a clockwise turn on the spot
    tracker.set_path(np.array([(3.0, 0.0)]))
    v, omega = tracker.command((0.0, 0.0, 0.0))
    assert v > 0.0 and omega == 0.0


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("lookahead_m", 0.0, "lookahead_m must be a finite number > 0"),
        ("cruise_speed_fraction", 1.5, "cruise_speed_fraction is a fraction"),
        ("resume_driving_rad", 2.0, "resume_driving_rad"),
        ("turn_in_place_rad", 3.5, "turn_in_place_rad must be < pi"),
        ("search_window_m", 0.1, "search_window_m"),
        ("max_accel_mps2", math.inf, "max_accel_mps2"),
    ],
)
def test_params_are_validated(field: str, value: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PurePursuitParams(**{field: value})


def test_bad_wheel_base_is_rejected() -> None:
    with pytest.raises(ValueError, match="wheel_base_m"):
        PurePursuitTracker(DriveConfig(), 0.0)
