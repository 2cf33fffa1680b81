"""The shipped workspaces with moving obstacles: solvable, their paths clear, and they move.

The registry sweep (``tests/envs/test_registry_sweep.py``) runs check_env, determinism,
pickling and rendering for every id of ``moving_workspace_names()``, these included.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import shapely
from shapely.geometry import Point

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.envs import env_id
from hvff_gym.workspace import load_workspace, moving_workspace_names
from hvff_gym.workspace.parse_motion import swept_hull
from hvff_gym.workspace.procedural import is_solvable

NAMES = moving_workspace_names()


def idle_run(name: str, steps: int) -> np.ndarray:
    """Centroids (steps + 1, n, 2) of the moving obstacles while the robot stands still."""
    env = gym.make(env_id(name), start_jitter_m=0.0, heading_jitter_deg=0.0)
    _, info = env.reset(seed=0)
    out = [info["moving_obstacles"]]
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        assert not (terminated or truncated)
        out.append(info["moving_obstacles"])
    return np.array(out)


@pytest.mark.parametrize("name", NAMES)
def test_ours_solvable_without_the_moving_obstacles_and_their_paths_clear(name: str) -> None:
    ws = load_workspace(name)
    assert ws.description.startswith("Ours (not from the HVFF paper)")
    assert ws.moving_obstacles and all(o.known for o in ws.obstacles)
    # ws.scene() holds the static obstacles only: a path through passages >= 1 m wide.
    assert is_solvable(ws, cell_m=0.05)
    statics = shapely.union_all([o.polygon for o in ws.obstacles])
    for m in ws.moving_obstacles:
        if m.motion.type != "waypoints":
            continue
        w0 = m.motion.waypoints[0]
        offsets = [(x - w0[0], y - w0[1]) for x, y in m.motion.waypoints]
        for a, b in zip(offsets, [*offsets[1:], offsets[0]], strict=True):
            # Every leg (the closing one too) keeps a margin: the world never stops them.
            assert swept_hull(m.vertices, a, b).distance(statics) >= 0.04


@pytest.mark.parametrize("name", ["Corridor-People", "Door-Periodic"])
def test_they_move_their_whole_way(name: str) -> None:
    ws = load_workspace(name)
    xy = idle_run(name, 400)
    travelled = np.hypot(*np.diff(xy, axis=0).transpose(2, 0, 1)).sum(axis=0)
    for m, d in zip(ws.moving_obstacles, travelled, strict=True):
        moving_s = 40.0 - m.motion.start_delay_s
        assert d == pytest.approx(m.motion.speed_mps * moving_s, rel=0.02)


def test_corridor_people_walk_both_ways_towards_the_robot() -> None:
    ws = load_workspace("Corridor-People")
    assert 4 <= len(ws.moving_obstacles) <= 6
    lanes = sorted(m.motion.waypoints[0][1] for m in ws.moving_obstacles)
    assert len(set(lanes)) == len(lanes)  # a lane each: they never pass through one another
    start = Point(ws.start.x, ws.start.y)
    for m in ws.moving_obstacles:
        w, h = m.polygon.bounds[2] - m.polygon.bounds[0], m.polygon.bounds[3] - m.polygon.bounds[1]
        assert 0.4 <= w <= 0.5 and 0.4 <= h <= 0.5 and 0.3 <= m.motion.speed_mps <= 0.6
        assert m.motion.on_block == "wait"
        xs = [x for x, _ in m.motion.waypoints]
        assert min(xs) - 0.5 * w - ws.start.x >= 1.0 and ws.goal.x - max(xs) - 0.5 * w >= 1.0
        assert m.polygon.distance(start) >= 1.0
    assert len({m.motion.start_delay_s for m in ws.moving_obstacles}) == len(ws.moving_obstacles)
    xy = idle_run("Corridor-People", 60)
    dx = xy[-1, :, 0] - xy[0, :, 0]
    assert (dx < -1.0).sum() >= 2 and (dx > 1.0).sum() >= 1  # towards the robot, and away


def test_door_periodic_shuts_the_doorway_on_its_period() -> None:
    ws = load_workspace("Door-Periodic")
    (panel,) = ws.moving_obstacles
    assert panel.motion.on_block == "wait" and "period 30 s" in ws.description
    jambs = (7.25, 8.75)  # the doorway, between the two wall pieces
    assert sorted(o.polygon.bounds[2] for o in ws.obstacles)[0] == jambs[0]
    half = 0.5 * (panel.polygon.bounds[2] - panel.polygon.bounds[0])
    x = idle_run("Door-Periodic", 600)[:, 0, 0]  # the panel's centre x, 60 s in 0.1 s steps

    def gap_m(cx: float) -> float:  # the doorway's widest opening beside the panel
        return max(cx - half - jambs[0], jambs[1] - (cx + half), 0.0)

    gaps = np.array([gap_m(c) for c in x])
    shut = gaps < 0.7  # too narrow for the 0.5 m robot and a margin
    # Shut from 7 s to 13 s, then 30 s later (0.1 s steps; a step's margin either side).
    assert not shut[:65].any() and shut[75:125].all() and not shut[135:365].any()
    assert shut[375:425].all() and not shut[435:].any()
    assert shut.mean() == pytest.approx(0.2, abs=0.02)  # 6 s of each 30 s
    assert (gaps >= 1.5 - 1e-9).mean() == pytest.approx(18.7 / 30.0, abs=0.02)
