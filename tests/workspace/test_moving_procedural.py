"""with_moving_obstacles: seeded moving obstacles that fit, move and leave the map alone."""

from __future__ import annotations

import collections

import gymnasium as gym
import numpy as np
import pytest
from shapely.geometry import Point

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.envs import CUSTOM_ENV_ID
from hvff_gym.workspace import FORMAT_TAG, Workspace
from hvff_gym.workspace.moving_procedural import (
    MOVING_GAP_M,
    STATIC_CLEARANCE_M,
    moving_count,
    moving_speed_range_mps,
    with_moving_obstacles,
)
from hvff_gym.workspace.procedural import GenerationError, generate_workspace


@pytest.mark.parametrize("seed", [0, 7, 1_000_000])
def test_seeded_deterministic_and_the_static_map_is_kept(seed: int) -> None:
    ws = generate_workspace(seed)
    moving = with_moving_obstacles(ws, 5, seed)
    assert moving == with_moving_obstacles(ws, 5, seed)
    assert moving.to_json() == with_moving_obstacles(ws, 5, seed).to_json()
    assert moving != with_moving_obstacles(ws, 5, seed + 1)
    assert (moving.obstacles, moving.start, moving.goal, moving.name) == (
        ws.obstacles,
        ws.start,
        ws.goal,
        ws.name,
    )
    assert len(moving.moving_obstacles) == 5
    assert Workspace.from_json(moving.to_json()) == moving  # a valid file, round-trip exact
    assert "Plus 5 moving obstacles" in moving.description and f"seed {seed}" in moving.description
    # A generator advances: two calls from one generator differ, one fresh generator repeats.
    rng = np.random.default_rng(3)
    first = with_moving_obstacles(ws, 2, rng)
    assert first != with_moving_obstacles(ws, 2, rng)
    assert first == with_moving_obstacles(ws, 2, np.random.default_rng(3))


def test_start_poses_keep_their_clearances_and_speeds_their_range() -> None:
    kinds: collections.Counter[str] = collections.Counter()
    for seed in range(15):
        ws = with_moving_obstacles(generate_workspace(seed), 5, seed, (0.2, 0.4))
        statics = [o.polygon for o in ws.obstacles]
        polys = [m.polygon for m in ws.moving_obstacles]
        w, h = ws.size_m
        for i, (m, poly) in enumerate(zip(ws.moving_obstacles, polys, strict=True)):
            kinds[m.motion.type] += 1
            lane = m.motion.type == "waypoints"
            assert m.motion.on_block == ("wait" if lane else "reverse")
            assert m.motion.start_delay_s == 0.0
            assert 0.2 - 1e-9 <= m.motion.speed_mps <= 0.4 + 1e-9
            assert all(poly.distance(s) >= STATIC_CLEARANCE_M - 1e-6 for s in statics)
            x0, y0, x1, y1 = poly.bounds
            assert min(x0, y0, w - x1, h - y1) >= STATIC_CLEARANCE_M - 1e-6
            assert poly.distance(Point(ws.start.x, ws.start.y)) >= 1.0 - 1e-6
            assert poly.distance(Point(ws.goal.x, ws.goal.y)) >= 1.0 - 1e-6
            assert all(poly.distance(q) >= MOVING_GAP_M - 1e-6 for q in polys[:i])
            if m.motion.type == "waypoints":
                assert m.motion.mode == "ping-pong"
                (ax, ay), (bx, by) = m.motion.waypoints
                # The lane crosses the start-goal line: its ends lie on either side.
                sx, sy, gx, gy = ws.start.x, ws.start.y, ws.goal.x, ws.goal.y
                side = [(gx - sx) * (py - sy) - (gy - sy) * (px - sx) for px, py in
                        ((ax, ay), (bx, by))]  # fmt: skip
                assert side[0] * side[1] < 0
    # Taken in turn: each motion about a third of the time.
    assert set(kinds) == {"waypoints", "velocity", "random-walk"}
    assert min(kinds.values()) >= 20


def test_they_move_in_the_world() -> None:
    # The robot stands still for 30 s: every obstacle travels (none is stuck on a static).
    for seed in (0, 1, 2):
        ws = with_moving_obstacles(generate_workspace(seed), 4, seed)
        env = gym.make(CUSTOM_ENV_ID, workspace=ws, collision_moving="continue")
        _, info = env.reset(seed=0)
        prev = np.array(info["moving_obstacles"])
        travelled = np.zeros(len(prev))
        for _ in range(300):
            _, _, _, _, info = env.step(np.zeros(2, np.float32))
            now = np.array(info["moving_obstacles"])
            travelled += np.hypot(*(now - prev).T)
            prev = now
        speeds = np.array([m.motion.speed_mps for m in ws.moving_obstacles])
        assert np.all(travelled >= 0.9 * 30.0 * speeds), (seed, travelled, speeds)


def test_count_and_speed_scale_with_difficulty() -> None:
    assert [moving_count(d) for d in (0.0, 0.5, 1.0)] == [1, 3, 5]
    assert moving_speed_range_mps(1.0) == pytest.approx((0.15, 0.5))
    assert moving_speed_range_mps(0.0) == pytest.approx((0.15, 0.15))


def test_zero_returns_the_workspace_and_bad_arguments_say_what_is_wrong() -> None:
    ws = generate_workspace(0)
    assert with_moving_obstacles(ws, 0, 0) is ws
    with pytest.raises(ValueError, match=r"count=.*int >= 0.*-1"):
        with_moving_obstacles(ws, -1, 0)
    with pytest.raises(ValueError, match=r"count=.*True"):
        with_moving_obstacles(ws, True, 0)
    with pytest.raises(ValueError, match=r"rng_or_seed.*-3"):
        with_moving_obstacles(ws, 1, -3)
    with pytest.raises(ValueError, match=r"speed_range_mps.*0 < min <= max <= 5"):
        with_moving_obstacles(ws, 1, 0, (0.5, 0.2))
    with pytest.raises(ValueError, match=r"speed_range_mps"):
        with_moving_obstacles(ws, 1, 0, (0.0, 0.2))
    with pytest.raises(ValueError, match=r"endpoint_clearance_m.*robot radius"):
        with_moving_obstacles(ws, 1, 0, endpoint_clearance_m=0.1)


def test_a_full_field_raises_generation_error() -> None:
    tiny = Workspace.from_dict(
        {
            "format": FORMAT_TAG,
            "name": "Tiny",
            "size_m": [4.0, 4.0],
            "start": {"x": 1.0, "y": 1.0, "heading_deg": 0.0},
            "goal": {"x": 3.0, "y": 3.0},
            "obstacles": [],
        }
    )
    with pytest.raises(GenerationError, match=r"Tiny.*count=30.*add fewer"):
        with_moving_obstacles(tiny, 30, 0)
