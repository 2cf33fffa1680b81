"""Bug2Policy: the m-line, hit and leave points (Lumelsky and Stepanov 1987), determinism."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

from hvff_gym.policies.bug import Bug2Policy, ModeSwitch
from hvff_gym.policies.rollout import rollout
from hvff_gym.workspace import Obstacle, Workspace


def wall(x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    """A rectangle obstacle."""
    return Obstacle(vertices=((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def check_leaves(policy: Bug2Policy) -> list[ModeSwitch]:
    """Assert Bug2's leave rule for every leave of the episode; the leaves."""
    assert policy.mline is not None
    (sx, sy), (tx, ty) = policy.mline
    length = math.hypot(tx - sx, ty - sy)
    ux, uy = (tx - sx) / length, (ty - sy) / length
    hit = None
    leaves = []
    for event in policy.events:
        x, y = event.position
        if event.kind == "hit":
            hit = event.position
        elif event.kind == "leave":
            assert hit is not None, "a leave without a hit before it"
            offset = ux * (y - sy) - uy * (x - sx)
            along = ux * (x - sx) + uy * (y - sy)
            # On the m-line segment: within the tolerance, or crossed during the last step
            # (at most one step's travel, 0.05 m at v_max, away).
            step_m = policy.v_max_mps * policy.known_map.drive.control_dt_s
            assert abs(offset) <= max(policy.params.mline_tolerance_m, step_m) + 1e-9, event
            assert 0.0 <= along <= length, event
            d_leave = math.hypot(tx - x, ty - y)
            d_hit = math.hypot(tx - hit[0], ty - hit[1])
            assert d_leave < d_hit, (event, hit)
            leaves.append(event)
            hit = None
    return leaves


@pytest.mark.parametrize("name", ["Fig2-UTrap", "SPSet01", "SPSet06", "SPSet08"])
def test_leaves_only_on_the_m_line_closer_to_the_goal_than_the_hit(
    name: str, env_of: Callable[..., gym.Env]
) -> None:
    env = env_of(name)
    policy = Bug2Policy.from_env(env)
    result = rollout(env, policy, seed=0, record=False)
    leaves = check_leaves(policy)
    assert leaves, "the m-line is blocked in these workspaces: Bug2 must hit and leave"
    assert result.outcome == "success"


def test_open_field_drives_the_m_line_without_a_hit(
    env_of: Callable[..., gym.Env], field_of: Callable[..., Workspace]
) -> None:
    env = env_of(field_of("open"))
    policy = Bug2Policy.from_env(env)
    result = rollout(env, policy, seed=3)
    assert result.outcome == "success"
    assert policy.events == []
    offsets = [policy.mline_offset_m(x, y) for x, y, _ in result.poses]
    assert max(abs(o) for o in offsets) < 0.1


def test_square_on_the_m_line_hit_follow_leave(
    env_of: Callable[..., gym.Env],
    field_of: Callable[..., Workspace],
    square_of: Callable[..., Obstacle],
) -> None:
    env = env_of(field_of("square", square_of(4.0, 4.0, 0.6)))
    policy = Bug2Policy.from_env(env)
    result = rollout(env, policy, seed=0)
    assert result.outcome == "success"
    assert [e.kind for e in policy.events] == ["hit", "leave"]
    check_leaves(policy)
    hit = policy.events[0]
    # The hit is sensed ahead: the corridor (radius + corridor_margin_m) clearance_m from
    # the square, within a step.
    p = policy.params
    assert 4.0 - 0.6 - hit.position[1] - policy.radius_m == pytest.approx(
        p.clearance_m + p.corridor_margin_m, abs=0.06
    )
    # Side "right": turned left at the hit, round the square clockwise (x < 4 on the way).
    xs = result.poses[:, 0]
    assert xs.min() < 4.0 - 0.6 - policy.radius_m and xs.max() < 4.0 + 0.2


def test_enclosed_goal_is_reported_unreachable(
    env_of: Callable[..., gym.Env], field_of: Callable[..., Workspace]
) -> None:
    # A closed box round the goal (4, 7), free of the field's walls.
    box = (
        wall(3.0, 5.8, 5.0, 6.0),
        wall(3.0, 7.6, 5.0, 7.8),
        wall(3.0, 5.8, 3.2, 7.8),
        wall(4.8, 5.8, 5.0, 7.8),
    )
    ws = dataclasses.replace(field_of("enclosed", *box), size_m=(8.0, 9.5))
    env = env_of(ws, max_episode_steps=700)
    policy = Bug2Policy.from_env(env)
    result = rollout(env, policy, seed=0, record=False)
    assert result.outcome == "timeout"
    kinds = [e.kind for e in policy.events]
    assert kinds[:1] == ["hit"] and "loop" in kinds and "leave" not in kinds
    assert policy.unreachable


def test_same_seed_same_actions_bitwise(env_of: Callable[..., gym.Env]) -> None:
    runs = []
    for _ in range(2):
        env = env_of("Fig2-UTrap")
        runs.append(rollout(env, Bug2Policy.from_env(env), seed=5, max_steps=250))
    assert runs[0].actions.tobytes() == runs[1].actions.tobytes()
    # The a-priori map is never read: hiding it changes nothing.
    env = env_of("Fig2-UTrap", hidden=True)
    hidden = rollout(env, Bug2Policy.from_env(env), seed=5, max_steps=250)
    assert hidden.actions.tobytes() == runs[0].actions.tobytes()
    assert np.array_equal(hidden.poses, runs[0].poses)
