"""dwa-vo: DWA's actions where nothing moves, the prediction where something does."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs import CUSTOM_ENV_ID
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import declared_track
from hvff_gym.policies.dwa import DWAPolicy, DWAVOPolicy, VOParams
from hvff_gym.policies.range_tracker import Track
from hvff_gym.policies.rollout import Step, rollout
from hvff_gym.workspace import FORMAT_TAG, Workspace


def head_on() -> Workspace:
    """Start (5, 1.5) facing the goal (5, 8.5); the package's bar (1.0 x 0.3 m) comes down
    the robot's line at 0.3 m/s from y = 7.5 and shoves it (``on_block: push``)."""
    bar = [[4.5, 7.35], [5.5, 7.35], [5.5, 7.65], [4.5, 7.65]]
    return Workspace.from_dict(
        {
            "format": FORMAT_TAG,
            "name": "HeadOn",
            "size_m": [10.0, 10.0],
            "start": {"x": 5.0, "y": 1.5, "heading_deg": 90.0},
            "goal": {"x": 5.0, "y": 8.5},
            "obstacles": [
                {
                    "vertices": bar,
                    "motion": {
                        "type": "waypoints",
                        "waypoints": [[5.0, 7.5], [5.0, 0.5]],
                        "speed_mps": 0.3,
                        "on_block": "push",
                    },
                }
            ],
        }
    )


def crossing() -> Workspace:
    """The same start and goal; the bar runs lengthwise along y = 5 at 0.3 m/s from x = 2.3,
    timed to reach the robot's line (x = 5) 9 s in, as the robot (0.5 m/s) gets there."""
    x0 = 5.0 - 0.3 * 9.0
    bar = [[x0 - 0.5, 4.85], [x0 + 0.5, 4.85], [x0 + 0.5, 5.15], [x0 - 0.5, 5.15]]
    return Workspace.from_dict(
        {
            **head_on().to_dict(),
            "name": "Crossing",
            "obstacles": [
                {
                    "vertices": bar,
                    "motion": {
                        "type": "waypoints",
                        "waypoints": [[x0, 5.0], [9.0, 5.0]],
                        "speed_mps": 0.3,
                        "on_block": "push",
                    },
                }
            ],
        }
    )


def test_registered_on_the_sensors_track() -> None:
    assert SCRIPTED_POLICIES["dwa-vo"] is DWAVOPolicy
    track = declared_track(DWAVOPolicy)
    assert (track.information, track.planner) == ("sensors", "local")


@pytest.mark.parametrize(("name", "seed"), [("SPSet05", 4), ("Fig2-UTrap", 0), ("SPSet01", 2)])
def test_where_nothing_moves_the_actions_are_dwa_s_bit_for_bit(name: str, seed: int) -> None:
    # True by construction when no track is moving (nothing blocked, the extra term 0); the
    # tracker calls no static cluster moving on these maps, so the whole episode is dwa's.
    env = gym.make(f"HVFF-{name}-v0")
    vo = DWAVOPolicy.from_env(env)
    a = rollout(env, DWAPolicy.from_env(env), seed=seed, max_steps=400)
    b = rollout(env, vo, seed=seed, max_steps=400)
    assert a.actions.tobytes() == b.actions.tobytes()
    assert vo.moving_steps == 0 and vo.tracker.tracks  # it tracked clusters, none moving


def test_same_seed_same_actions_bitwise_where_something_moves() -> None:
    runs = []
    for _ in range(2):
        env = gym.make("HVFF-UTrap-MovingBar-v0")
        runs.append(rollout(env, DWAVOPolicy.from_env(env), seed=3, max_steps=300))
    assert runs[0].actions.tobytes() == runs[1].actions.tobytes()
    assert runs[0].poses.tobytes() == runs[1].poses.tobytes()


def test_time_to_collision_along_the_arcs() -> None:
    env = gym.make("HVFF-SPSet01-v0")
    pol = DWAVOPolicy.from_env(env, vo=VOParams(margin_m=0.0))
    # A 0.3 m track 2 m ahead coming at 0.5 m/s: head on at 0.5 m/s the discs (0.25 + 0.3)
    # touch when 2 - (0.5 + 0.5) t = 0.55, t = 1.45 s; standing, at 2.9 s.
    track = Track(0, np.array([2.0, 0.0]), np.array([-0.5, 0.0]), 0.3)
    v = np.array([0.5, 0.0])
    omega = np.array([0.0, 0.0])
    ttc = pol.time_to_collision((0.0, 0.0, 0.0), v, omega, [track])
    assert ttc == pytest.approx([1.5, 2.9], abs=1e-9)  # 1.5: the first instant past 1.45 s
    # A track 0.6 m to the left, drifting back at 0.1 m/s, never comes within 0.55 m of
    # the straight arc; the arc turning left at 1 rad/s (a 0.5 m circle: (0.5, 0.52) at
    # 1.6 s, the track then at (1.04, 0.6), 0.547 m away) meets it at 1.6 s.
    v3, omega3 = np.array([0.5, 0.5]), np.array([0.0, 1.0])
    side = Track(0, np.array([1.2, 0.6]), np.array([-0.1, 0.0]), 0.3)
    ttc3 = pol.time_to_collision((0.0, 0.0, 0.0), v3, omega3, [side])
    assert math.isinf(ttc3[0]) and ttc3[1] == pytest.approx(1.6, abs=1e-9)
    far = Track(0, np.array([2.0, 1.5]), np.array([-0.5, 0.0]), 0.3)
    assert np.isinf(pol.time_to_collision((0.0, 0.0, 0.0), v3, omega3, [far])).all()
    # The same in a turned, shifted frame.
    turned = Track(0, np.array([1.0, 3.0]), np.array([0.0, -0.5]), 0.3)
    ttc2 = pol.time_to_collision((1.0, 1.0, math.pi / 2), v, omega, [turned])
    assert ttc2 == pytest.approx(ttc)


def test_the_bar_coming_head_on_is_predicted_and_the_robot_still_meets_it() -> None:
    # dwa drives up the line and stops in front of the bar (static hit points block every
    # arc), and the bar shoves it: collision_moving. dwa-vo's tracker calls the bar moving
    # 2.3 m away, with its velocity, and from then on its commands differ from dwa's, but
    # without reversing (DWA never does) and with the wheels' window it cannot leave a
    # 1 m bar's lane in the 2 s left: it meets the bar too. A finding, not a goal: on
    # this map the prediction comes too late to help.
    env = gym.make(CUSTOM_ENV_ID, workspace=head_on())
    plain = rollout(env, DWAPolicy.from_env(env), seed=0, max_steps=400)
    assert plain.outcome == "collision_moving"
    pol = DWAVOPolicy.from_env(env)
    nav = env.unwrapped
    assert isinstance(nav, NavigationEnv)
    first: list[int] = []
    estimates: list[np.ndarray] = []

    def on_step(step: Step) -> None:
        st = pol.vo_state
        assert st is not None
        if st.moving.shape[0]:
            if not first:
                first.append(step.index - 1)  # the index of the action in run.actions
            estimates.append(st.moving[0, 2:4].copy())

    run = rollout(env, pol, seed=0, max_steps=400, on_step=on_step)
    assert run.outcome == "collision_moving"
    assert first and first[0] < run.steps - 10  # predicted at least 1 s before the contact
    v = np.array(estimates)
    assert np.abs(v - (0.0, -0.3)).max() < 0.1  # coming down the line at 0.3 m/s
    k = first[0]
    assert run.actions[:k].tobytes() == plain.actions[:k].tobytes()
    assert run.actions[k:].tobytes() != plain.actions[k : run.steps].tobytes()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"horizon_s": 0.0}, "horizon_s"),
        ({"time_step_s": 5.0}, "time_step_s"),
        ({"min_time_to_collision_s": 4.0}, "min_time_to_collision_s"),
        ({"margin_m": -0.1}, "margin_m"),
        ({"time_to_collision_weight": math.inf}, "time_to_collision_weight"),
    ],
)
def test_params_are_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        VOParams(**kwargs)


def test_param_types_are_checked() -> None:
    env = gym.make("HVFF-SPSet01-v0")
    with pytest.raises(TypeError, match="VOParams"):
        DWAVOPolicy.from_env(env, vo={"horizon_s": 2.0})
    with pytest.raises(TypeError, match="TrackerParams"):
        DWAVOPolicy.from_env(env, tracker={"gate_m": 1.0})


def test_a_bar_crossing_the_path_broadside_is_met_by_both() -> None:
    # A finding, as above: the bar, met broadside by one or two rays whose hits slide along
    # its face as they would along a wall, is called moving only late (seed 0: on 3 steps),
    # and dwa-vo meets it as dwa does.
    env = gym.make(CUSTOM_ENV_ID, workspace=crossing())
    assert rollout(env, DWAPolicy.from_env(env), seed=0, max_steps=400).outcome == (
        "collision_moving"
    )
    pol = DWAVOPolicy.from_env(env)
    run = rollout(env, pol, seed=0, max_steps=400)
    assert run.outcome == "collision_moving" and 0 < pol.moving_steps < 10
