"""Moving obstacles in the world: paths, on_block, never into static geometry, the sensor."""

from __future__ import annotations

import copy
import math
import pickle
from typing import Any

import numpy as np
import pytest
import shapely

from hvff_gym.sim.batch import WorldBatch
from hvff_gym.sim.moving import MovingObstacles
from hvff_gym.sim.world import World
from hvff_gym.workspace import FORMAT_TAG, Workspace, load_workspace


def bar(x0: float, y0: float, w: float = 1.0, h: float = 0.3) -> list[list[float]]:
    return [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]]


def workspace(*moving: dict[str, Any], statics: list[Any] | None = None) -> Workspace:
    """A 16 m room, start (1, 1) heading +x, goal (15, 15), with ``moving`` obstacles."""
    obstacles = [{"vertices": v} for v in (statics or [])]
    return Workspace.from_dict(
        {
            "format": FORMAT_TAG,
            "name": "Moving",
            "size_m": [16.0, 16.0],
            "start": {"x": 1.0, "y": 1.0, "heading_deg": 0.0},
            "goal": {"x": 15.0, "y": 15.0},
            "obstacles": obstacles + list(moving),
        }
    )


def lane(on_block: str, **motion: Any) -> dict[str, Any]:
    """A bar at y 5.0-5.3 running from x = 3 to x = 12 (its anchor is its left end)."""
    return {
        "vertices": bar(3.0, 5.0),
        "motion": {
            "type": "waypoints",
            "waypoints": [[3.0, 5.0], [12.0, 5.0]],
            "speed_mps": 0.5,
            "mode": "ping-pong",
            "on_block": on_block,
            **motion,
        },
    }


CLUTTER = [bar(4, 4, 2, 2), bar(10, 3, 1, 6), [[6, 10], [9, 12], [6, 13]], bar(2, 12, 0.4, 3)]
WANDERERS = (
    {
        "vertices": bar(1.0, 7.0, 0.8, 0.8),
        "motion": {"type": "velocity", "velocity_mps": [0.9, 0.6]},
    },
    {
        "vertices": [[13.0, 13.0], [14.0, 13.2], [13.4, 14.0]],
        "motion": {"type": "random-walk", "speed_mps": 1.0, "turn_every_s": 0.5},
    },
    {
        "vertices": bar(7.0, 1.5, 0.6, 0.6),
        "motion": {"type": "velocity", "velocity_mps": [-1.3, 0.2], "on_block": "reverse"},
    },
)


def test_a_ping_pong_path_runs_at_its_speed_and_comes_back() -> None:
    world = World(workspace(lane("wait")))
    assert world.moving is not None
    for _ in range(10):
        world.step((0.0, 0.0))
    assert world.moving.offsets[0] == pytest.approx((0.5, 0.0), abs=1e-12)  # 10 x 0.05 m
    for _ in range(180 + 10):  # 10 m in all: 9 m out, then 1 m back
        world.step((0.0, 0.0))
    assert world.moving.offsets[0] == pytest.approx((8.0, 0.0), abs=1e-9)
    # The pymunk body stands exactly where the plan put it.
    assert tuple(world._moving_bodies[0].position) == world.moving.offsets[0]


def test_start_delay_holds_it() -> None:
    world = World(workspace(lane("wait", start_delay_s=1.0)))
    assert world.moving is not None
    for _ in range(10):
        world.step((0.0, 0.0))
    assert world.moving.offsets[0] == (0.0, 0.0)
    world.step((0.0, 0.0))
    assert world.moving.offsets[0][0] == pytest.approx(0.05)


def robot_in_lane(on_block: str) -> World:
    """A world whose robot stands in the bar's lane at (6, 5.15), facing +y."""
    world = World(workspace(lane(on_block)))
    world.reset(6.0, 5.15, math.pi / 2)
    return world


def test_wait_stops_short_of_the_robot_and_never_touches_it() -> None:
    world = robot_in_lane("wait")
    assert world.moving is not None
    for _ in range(100):
        world.step((0.0, 0.0))
        assert not world.in_moving_contact
    x = world.moving.offsets[0][0]
    # The bar's right end (x = 4 + offset) waits a margin (0.06 m) from the robot's rim
    # (x = 5.75), within one step (0.05 m).
    assert 5.75 - 0.06 - 0.05 <= 4.0 + x < 5.75 - 0.06
    assert world.clearance_m() > 0.0


def test_reverse_turns_back_at_the_robot() -> None:
    world = robot_in_lane("reverse")
    assert world.moving is not None
    xs = []
    for _ in range(100):
        world.step((0.0, 0.0))
        xs.append(world.moving.offsets[0][0])
    turn = int(np.argmax(xs))
    assert 5.75 - 0.11 <= 4.0 + xs[turn] < 5.75 - 0.06
    # The turning step stands still, the next goes back, down to x = 3 (its start).
    assert xs[turn + 1] == xs[turn] > xs[turn + 2]
    assert min(xs[turn:]) == pytest.approx(0.0, abs=1e-9)
    assert max(xs) == xs[turn]  # and, back again, it turns at the robot once more
    assert not world.in_moving_contact


def test_push_shoves_the_robot_and_reports_the_contact() -> None:
    world = World(workspace(lane("push")))
    world.reset(6.0, 5.15, 0.0)  # in the lane itself
    assert world.moving is not None
    touched = False
    for _ in range(60):
        world.step((0.0, 0.0))
        touched = touched or world.in_moving_contact
    assert touched
    assert world.pose[0] > 6.3  # shoved along +x


def test_push_never_crushes_the_robot_against_a_wall() -> None:
    # The lane runs to the wall at x = 16; the robot stands in it by the wall.
    data = lane("push")
    data["motion"]["waypoints"] = [[3.0, 5.0], [15.0, 5.0]]
    world = World(workspace(data))
    world.reset(15.2, 5.15, 0.0)
    assert world.moving is not None
    for _ in range(400):
        world.step((0.0, 0.0))
        x = world.pose[0]
        assert x <= 16.0 - world.radius_m + 0.011  # a contact's depth at most
    # It waited with the robot pressed to the wall, its right end at the robot's rim.
    assert 4.0 + world.moving.offsets[0][0] <= world.pose[0] - world.radius_m + 0.011
    assert world.pose[0] > 15.6


def test_the_sensor_sees_a_moving_obstacle_as_pymunk_does() -> None:
    world = World(workspace(lane("wait", start_delay_s=100.0)))
    world.reset(3.5, 3.5, math.pi / 2)  # below the bar, facing it; walls 3.5 m away
    ranges = world.ranges()
    ahead = int(np.argmin(np.abs(world.sensor.ray_angles_rad)))
    assert ranges[ahead] == pytest.approx(1.5, abs=1e-9)  # y 3.5 -> 5.0
    np.testing.assert_allclose(ranges, world.reference_ranges(), atol=1e-6)
    assert world.clearance_m() == pytest.approx(1.5 - world.radius_m)
    static = World(load_workspace("Fig2-UTrap"))
    assert static.moving is None


def test_the_scan_after_a_step_follows_the_obstacle() -> None:
    world = World(workspace(lane("wait")))
    world.reset(8.0, 2.0, math.pi / 2)
    for _ in range(50):
        world.step((0.0, 0.0))
        np.testing.assert_allclose(world.ranges(), world.reference_ranges(), atol=1e-6)
    assert world.ranges().min() < 3.5  # the bar is over the robot by now


def run(world: World, actions: np.ndarray, seed: int) -> bytes:
    x, y, heading = world.workspace.start.x, world.workspace.start.y, 0.0
    world.reset(x, y, heading, motion_seed=seed)
    out = []
    for a in actions:
        world.step((float(a[0]), float(a[1])))
        assert world.moving is not None
        out.append(np.asarray(world.moving.offsets).tobytes() + world.ranges().tobytes())
        out.append(np.asarray(world.pose).tobytes())
    return b"".join(out)


def test_same_seed_same_actions_bitwise_and_the_seed_matters() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    actions = np.random.default_rng(0).uniform(-0.5, 0.5, size=(300, 2))
    a = run(World(ws), actions, seed=7)
    b = run(World(ws), actions, seed=7)
    world = World(ws)
    run(world, actions[:10], seed=1)  # a used world gives the same after its reset
    assert run(world, actions, seed=7) == a == b
    assert run(World(ws), actions, seed=8) != a


def test_pickle_and_deepcopy_continue_identically() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    world = World(ws)
    world.reset(1.0, 1.0, 0.0, motion_seed=3)
    for _ in range(40):
        world.step((0.0, 0.0))  # the robot at rest: no contact impulses to lose
    copies = [pickle.loads(pickle.dumps(world)), copy.deepcopy(world)]
    for _ in range(100):
        world.step((0.0, 0.0))
        for c in copies:
            c.step((0.0, 0.0))
    for c in copies:
        assert c.moving is not None and world.moving is not None
        assert c.moving.offsets == world.moving.offsets
        assert c.ranges().tobytes() == world.ranges().tobytes()


def inside_field_and_clear(world: World, solid: Any) -> bool:
    assert world.moving is not None
    w, h = world.workspace.size_m
    for verts in world.moving.polygons():
        if verts.min() < 0.0 or verts[:, 0].max() > w or verts[:, 1].max() > h:
            return False
        if shapely.intersects(solid, shapely.Polygon(verts)):
            return False
    return True


@pytest.mark.slow
def test_never_inside_a_static_obstacle_over_100k_random_steps() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    world = World(ws)
    world.reset(1.0, 1.0, 0.0, motion_seed=11)
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    rng = np.random.default_rng(5)
    actions = rng.uniform(-0.5, 0.5, size=(100_000, 2))
    moved = np.zeros(len(WANDERERS))
    assert world.moving is not None
    for k, a in enumerate(actions):
        before = list(world.moving.offsets)
        world.step((float(a[0]), float(a[1])))
        moved += [b != c for b, c in zip(before, world.moving.offsets, strict=True)]
        if k % 10 == 0:  # shapely's test costs more than a step: a tenth of them, exactly
            assert inside_field_and_clear(world, solid), k
    assert inside_field_and_clear(world, solid)
    assert (moved > 50_000).all(), moved  # they did move, most of the time


def test_never_inside_a_static_obstacle_over_5k_steps_checked_each() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    world = World(ws)
    world.reset(1.0, 1.0, 0.0, motion_seed=2)
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    rng = np.random.default_rng(1)
    for a in rng.uniform(-0.5, 0.5, size=(5_000, 2)):
        world.step((float(a[0]), float(a[1])))
        assert inside_field_and_clear(world, solid)


def test_a_velocity_reflects_off_walls() -> None:
    ws = workspace(WANDERERS[0])
    world = World(ws)
    assert world.moving is not None
    for _ in range(200):
        world.step((0.0, 0.0))
    vx, vy = world.moving.velocities[0]
    assert abs(vx) == 0.9 and abs(vy) == 0.6 and (vx, vy) != (0.9, 0.6)


def test_the_batch_refuses_a_moving_world() -> None:
    world = World(workspace(lane("wait")))
    with pytest.raises(ValueError, match="moving obstacles"):
        WorldBatch([world])


def test_the_planner_alone_is_pure_python_state() -> None:
    planner = MovingObstacles(workspace(lane("wait")), 0.1, 0.06)
    assert len(planner) == 1 and planner.poses() == ((3.5, 5.15),)
    assert planner.edge_p.shape == planner.edge_e.shape == (4, 2)


def test_the_compiled_step_and_the_python_step_agree_bitwise() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    native, python = World(ws), World(ws)
    if not native.native:
        pytest.skip("pymunk's compiled calls do not work here")
    python.native = False
    actions = np.random.default_rng(3).uniform(-0.5, 0.5, size=(300, 2))
    assert run(native, actions, seed=9) == run(python, actions, seed=9)


def test_a_step_that_would_cut_a_corner_stops_at_it_and_goes_on() -> None:
    # Up the static square's right side and left along its top, 0.05 m clear of both; at
    # 2 m/s the step round the corner would clip the square's corner (7, 7).
    square = {
        "vertices": bar(7.05, 4.15, 0.2, 0.2),
        "motion": {
            "type": "waypoints",
            "waypoints": [[7.05, 4.15], [7.05, 7.05], [3.0, 7.05]],
            "speed_mps": 2.0,
            "mode": "ping-pong",
        },
    }
    ws = workspace(square, statics=[bar(5.0, 5.0, 2.0, 2.0)])
    world = World(ws)
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    assert world.moving is not None
    corners = 0
    for _ in range(30):
        world.step((0.0, 0.0))
        assert inside_field_and_clear(world, solid)
        corners += world.moving.offsets[0] == pytest.approx((0.0, 2.9), abs=1e-12)
    assert corners >= 1  # it stopped at the corner on the way
    assert world.moving.offsets[0][0] < -2.0  # and went on along the top
