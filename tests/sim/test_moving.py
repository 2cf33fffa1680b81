"""Moving obstacles in the world: paths, on_block, never into static geometry, the sensor."""

from __future__ import annotations

import copy
import math
import pickle
from typing import Any

import numpy as np
import pymunk
import pytest
import shapely

from hvff_gym.sim import _moving_kernels as mk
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
    world = World(workspace(lane("wait")).sim_scene())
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
    world = World(workspace(lane("wait", start_delay_s=1.0)).sim_scene())
    assert world.moving is not None
    for _ in range(10):
        world.step((0.0, 0.0))
    assert world.moving.offsets[0] == (0.0, 0.0)
    world.step((0.0, 0.0))
    assert world.moving.offsets[0][0] == pytest.approx(0.05)


def robot_in_lane(on_block: str) -> World:
    """A world whose robot stands in the bar's lane at (6, 5.15), facing +y."""
    world = World(workspace(lane(on_block)).sim_scene())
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
    world = World(workspace(lane("push")).sim_scene())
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
    world = World(workspace(data).sim_scene())
    world.reset(15.2, 5.15, 0.0)
    assert world.moving is not None
    for _ in range(400):
        world.step((0.0, 0.0))
        x = world.pose[0]
        assert x <= 16.0 - world.radius_m + 0.011  # a contact's depth at most
    # It waited with the robot pressed to the wall, its right end at the robot's rim.
    assert 4.0 + world.moving.offsets[0][0] <= world.pose[0] - world.radius_m + 0.011
    assert world.pose[0] > 15.6


@pytest.mark.parametrize(("max_force_n", "shoved"), [(100.0, False), (150.0, False), (250.0, True)])
def test_a_pusher_shoves_a_still_robot_only_with_more_than_its_drive_force(
    max_force_n: float, shoved: bool
) -> None:
    # The robot at rest holds its pose with its drive joint's 200 N (DriveConfig).
    world = World(workspace(lane("push", max_force_n=max_force_n)).sim_scene())
    world.reset(6.0, 5.15, 0.0)
    assert world.drive.max_drive_force_n == 200.0
    touched = 0
    for _ in range(60):
        world.step((0.0, 0.0))
        touched += world.in_moving_contact
    assert touched > 10  # it did come and press
    if shoved:
        assert world.pose[0] > 7.0
    else:
        assert world.pose[0] < 6.05  # held: at most the momentum of its arrival
        assert world.moving is not None and world.moving.offsets[0][0] < 1.8  # stopped at it


def test_only_an_obstacle_the_robot_can_reach_has_its_joint() -> None:
    world = World(workspace(lane("push")).sim_scene())  # the bar runs from x = 3 to the robot
    world.reset(6.0, 5.15, 0.0)
    assert world.moving is not None
    joined, kinds = [], []
    for _ in range(60):
        world.step((0.0, 0.0))
        joined.append(int(world.moving.istate[0, mk.I_JOINED]))
        kinds.append(world._moving_bodies[0].body_type)
        assert len(world.space.constraints) == 2 + joined[-1]  # the robot's two, and its
    assert joined[0] == 0 and kinds[0] == pymunk.Body.KINEMATIC  # far: kinematic, no joint
    assert joined[-1] == 1 and kinds[-1] == pymunk.Body.DYNAMIC  # pressing on the robot
    # It was joined before it first touched: the reach covers both their steps.
    world.reset(6.0, 5.15, 0.0)
    for _ in range(60):
        before = int(world.moving.istate[0, mk.I_JOINED])
        world.step((0.0, 0.0))
        if world.in_moving_contact:
            assert before == 1
            break
    else:
        raise AssertionError("it never touched the robot")


def test_a_joint_that_stays_on_keeps_its_body_dynamic_and_moving() -> None:
    world = World(workspace(*WANDERERS).sim_scene())
    assert world.moving is not None
    istate = world.moving.istate
    istate[:, mk.I_WANT] = 1
    world.sync_joints()
    bodies = world._moving_bodies
    bodies[2].velocity = (0.25, -0.5)
    robot_joints = list(world.space.constraints)[:2]
    istate[:, mk.I_WANT] = (0, 1, 1)  # the first one off: the others come off and back on
    world.sync_joints()
    assert [b.body_type for b in bodies] == [
        pymunk.Body.KINEMATIC, pymunk.Body.DYNAMIC, pymunk.Body.DYNAMIC,
    ]  # fmt: skip
    assert bodies[2].velocity == (0.25, -0.5)
    assert list(world.space.constraints) == [*robot_joints, *world._moving_pivots[1:]]
    assert istate[:, mk.I_JOINED].tolist() == [0, 1, 1]
    assert world.moving.counters[mk.K_JOINTS] == 0


def drifting_box(max_force_n: float) -> World:
    """A 0.6 m box at x 13.0-13.6 drifting up (+y) at 0.05 m/s, the robot at its left
    facing it (+x)."""
    box = {
        "vertices": bar(13.0, 5.0, 0.6, 0.6),
        "motion": {
            "type": "velocity",
            "velocity_mps": [0.0, 0.05],
            "mass_kg": 5.0,
            "max_force_n": max_force_n,
        },
    }
    world = World(workspace(box).sim_scene())
    world.reset(12.4, 5.3, 0.0)
    return world


def test_the_robot_shoves_a_weak_obstacle_to_the_wall_never_into_it_and_it_goes_on() -> None:
    world = drifting_box(20.0)
    assert world.moving is not None
    solid = shapely.Polygon()
    for _ in range(300):
        world.step((1.0, 1.0))  # full speed at it, then on into the wall at x = 16
        assert inside_field_and_clear(world, solid)
    right = float(world.moving.polygons()[0][:, 0].max())
    assert 16.0 - 1e-6 < right <= 16.0  # at the wall, touching, not a slop's depth in
    stuck_y = world.moving.offsets[0][1]
    for _ in range(100):
        world.step((-0.5, -0.5))
    for _ in range(100):
        world.step((0.0, 0.0))
        assert inside_field_and_clear(world, solid)
    assert world.moving.offsets[0][1] > stuck_y + 0.5  # free again, it drifts on


def test_a_strong_obstacle_holds_against_the_robot() -> None:
    world = drifting_box(400.0)  # the default: twice the robot's drive force
    assert world.moving is not None
    for _ in range(300):
        world.step((1.0, 1.0))
    assert world.moving.offsets[0][0] < 0.05  # the robot's momentum on arrival, no more
    assert world.pose[0] < 12.8


def test_a_shove_into_a_wall_is_the_same_compiled_and_in_python() -> None:
    native, python = drifting_box(20.0), drifting_box(20.0)
    if not native.native:
        pytest.skip("pymunk's compiled calls do not work here")
    python.native = False
    for k in range(400):
        cmd = (1.0, 1.0) if k < 300 else (-0.5, -0.5)
        native.step(cmd)
        python.step(cmd)
        assert native.moving is not None and python.moving is not None
        assert native.moving.offsets == python.moving.offsets, k
        assert native.pose == python.pose, k


def test_the_sensor_sees_a_moving_obstacle_as_pymunk_does() -> None:
    world = World(workspace(lane("wait", start_delay_s=100.0)).sim_scene())
    world.reset(3.5, 3.5, math.pi / 2)  # below the bar, facing it; walls 3.5 m away
    ranges = world.ranges()
    ahead = int(np.argmin(np.abs(world.sensor.ray_angles_rad)))
    assert ranges[ahead] == pytest.approx(1.5, abs=1e-9)  # y 3.5 -> 5.0
    np.testing.assert_allclose(ranges, world.reference_ranges(), atol=1e-6)
    assert world.clearance_m() == pytest.approx(1.5 - world.radius_m)
    static = World(load_workspace("Fig2-UTrap").sim_scene())
    assert static.moving is None


def test_the_scan_after_a_step_follows_the_obstacle() -> None:
    world = World(workspace(lane("wait")).sim_scene())
    world.reset(8.0, 2.0, math.pi / 2)
    for _ in range(50):
        world.step((0.0, 0.0))
        np.testing.assert_allclose(world.ranges(), world.reference_ranges(), atol=1e-6)
    assert world.ranges().min() < 3.5  # the bar is over the robot by now


def run(world: World, actions: np.ndarray, seed: int) -> bytes:
    x, y, heading = world.scene.start_pose[0], world.scene.start_pose[1], 0.0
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
    a = run(World(ws.sim_scene()), actions, seed=7)
    b = run(World(ws.sim_scene()), actions, seed=7)
    world = World(ws.sim_scene())
    run(world, actions[:10], seed=1)  # a used world gives the same after its reset
    assert run(world, actions, seed=7) == a == b
    assert run(World(ws.sim_scene()), actions, seed=8) != a


def test_pickle_and_deepcopy_continue_identically() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    world = World(ws.sim_scene())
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


def weak(*obstacles: dict[str, Any]) -> list[dict[str, Any]]:
    """``obstacles`` light and weak enough (5 kg, 30 N) for the robot to shove them."""
    out = copy.deepcopy(list(obstacles))
    for o in out:
        o["motion"].update(mass_kg=5.0, max_force_n=30.0)
    return out


def inside_field_and_clear(world: World, solid: Any) -> bool:
    assert world.moving is not None
    w, h = world.scene.size_m
    for verts in world.moving.polygons():
        if verts.min() < 0.0 or verts[:, 0].max() > w or verts[:, 1].max() > h:
            return False
        if shapely.intersects(solid, shapely.Polygon(verts)):
            return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("shoved", [False, True])
def test_never_inside_a_static_obstacle_over_100k_random_steps(shoved: bool) -> None:
    ws = workspace(*(weak(*WANDERERS) if shoved else WANDERERS), statics=CLUTTER)
    world = World(ws.sim_scene())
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


@pytest.mark.parametrize("shoved", [False, True])
def test_never_inside_a_static_obstacle_over_5k_steps_checked_each(shoved: bool) -> None:
    ws = workspace(*(weak(*WANDERERS) if shoved else WANDERERS), statics=CLUTTER)
    world = World(ws.sim_scene())
    world.reset(1.0, 1.0, 0.0, motion_seed=2)
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    rng = np.random.default_rng(1)
    touched = 0
    assert world.moving is not None
    for a in rng.uniform(-0.5, 0.5, size=(5_000, 2)):
        joined = world.moving.istate[:, mk.I_JOINED].copy()
        world.step((float(a[0]), float(a[1])))
        touched += world.in_moving_contact
        assert inside_field_and_clear(world, solid)
        # Whatever touched the robot had its joint on through the step (want_joints' reach).
        robot = shapely.Point(world.pose[:2])
        for i, verts in enumerate(world.moving.polygons()):
            if shapely.Polygon(verts).distance(robot) < world.radius_m + 1e-3:
                assert joined[i], i
    assert touched > (100 if shoved else -1)  # the weak ones were run into, and shoved


def test_a_velocity_reflects_off_walls() -> None:
    ws = workspace(WANDERERS[0])
    world = World(ws.sim_scene())
    assert world.moving is not None
    for _ in range(200):
        world.step((0.0, 0.0))
    vx, vy = world.moving.velocities[0]
    assert abs(vx) == 0.9 and abs(vy) == 0.6 and (vx, vy) != (0.9, 0.6)


def _mixed_worlds(n: int) -> list[World]:
    """Worlds with the wanderers and a pushing lane (two thirds) and without (a third),
    every other robot in the lane."""
    low_lane = lane("push")  # y 2.0-2.3, below the clutter
    low_lane["vertices"] = bar(3.0, 2.0)
    low_lane["motion"]["waypoints"] = [[3.0, 2.0], [12.0, 2.0]]
    moving = workspace(*WANDERERS, low_lane, statics=CLUTTER)
    static = workspace(statics=CLUTTER)
    out = []
    for i in range(n):
        world = World((static if i % 3 == 2 else moving).sim_scene())
        world.reset(4.0 + 0.4 * i, 2.15 if i % 2 else 1.0, 0.3 * i, motion_seed=i)
        out.append(world)
    return out


@pytest.mark.parametrize(("threads", "fused"), [(1, True), (1, False), (2, True)])
def test_the_batch_moves_them_bitwise_as_separate_worlds(threads: int, fused: bool) -> None:
    n, steps = 18, 120
    cmds = np.random.default_rng(4).uniform(-0.5, 0.5, size=(steps, n, 2))
    worlds = _mixed_worlds(n)
    reference = []
    for cmd in cmds:
        touched = [w.step((float(c[0]), float(c[1]))) for w, c in zip(worlds, cmd, strict=True)]
        reference.append(
            (
                np.array([w.pose for w in worlds]),
                np.array([w.ranges() for w in worlds]),
                np.array(touched),
                np.array([w.in_moving_contact for w in worlds]),
                [w.moving.offsets if w.moving else [] for w in worlds],
            )
        )
    batch = WorldBatch(_mixed_worlds(n), threads=threads)
    ranges, nearest = np.zeros((n, len(batch.ray_angles_rad))), np.zeros(n)
    active = np.ones(n, dtype=bool)
    pushed = 0
    try:
        for cmd, (pose, ref_ranges, touched, moving_touched, offsets) in zip(
            cmds, reference, strict=True
        ):
            if fused:
                got = batch.advance(cmd, active, ranges, nearest)
            else:
                got = batch.step(cmd, active)
                batch.sense(active, ranges, nearest)
            assert np.array_equal(batch.pose, pose)
            assert np.array_equal(ranges, ref_ranges)
            assert np.array_equal(got, touched)
            assert np.array_equal(batch.moving_touched(active), moving_touched)
            assert [w.moving.offsets if w.moving else [] for w in batch.worlds] == offsets
            pushed += int(moving_touched.sum())
    finally:
        batch.close()
    assert pushed > 20  # the robots in the lane were pushed


def test_the_batch_without_native_calls_moves_them_as_well(monkeypatch: pytest.MonkeyPatch) -> None:
    from hvff_gym.sim import batch as batch_module

    n = 6
    cmds = np.random.default_rng(5).uniform(-0.5, 0.5, size=(40, n, 2))
    worlds = _mixed_worlds(n)
    monkeypatch.setattr(batch_module, "native_calls_work", lambda: False)
    batch = WorldBatch(_mixed_worlds(n))
    assert not batch.native
    ranges, nearest = np.zeros((n, len(batch.ray_angles_rad))), np.zeros(n)
    active = np.ones(n, dtype=bool)
    for cmd in cmds:
        touched = [w.step((float(c[0]), float(c[1]))) for w, c in zip(worlds, cmd, strict=True)]
        assert np.array_equal(batch.advance(cmd, active, ranges, nearest), touched)
        assert np.array_equal(batch.pose, np.array([w.pose for w in worlds]))
        assert np.array_equal(ranges, np.array([w.ranges() for w in worlds]))
        assert np.array_equal(batch.moving_touched(active), [w.in_moving_contact for w in worlds])


def test_the_planner_alone_needs_no_world_and_its_views_share_its_arrays() -> None:
    planner = MovingObstacles(workspace(lane("wait")).sim_scene(), 0.1, 0.06)
    assert len(planner) == 1 and planner.poses() == ((3.5, 5.15),)
    assert planner.edge_p.shape == planner.edge_e.shape == (4, 2)
    planner.plan((1.0, 1.0))
    planner.commit()
    step = planner.offsets
    assert step[0] == pytest.approx((0.05, 0.0), abs=1e-12)
    assert planner.poses() == ((3.5 + step[0][0], 5.15),)
    assert np.shares_memory(planner.edge_p, planner.floats)
    assert planner.edge_p[0].tolist() == [3.0 + step[0][0], 5.0]
    clone = pickle.loads(pickle.dumps(planner))  # the views are rebound, not copied
    clone.plan((1.0, 1.0))
    clone.commit()
    assert np.shares_memory(clone.edge_p, clone.floats) and clone.offsets[0][0] > 0.09
    assert planner.offsets == step
    np.testing.assert_allclose(clone.trails[0], [[3.5, 5.15], [3.55, 5.15], [3.6, 5.15]])


def test_the_compiled_step_and_the_python_step_agree_bitwise() -> None:
    ws = workspace(*WANDERERS, statics=CLUTTER)
    native, python = World(ws.sim_scene()), World(ws.sim_scene())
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
    world = World(ws.sim_scene())
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    assert world.moving is not None
    corners = 0
    for _ in range(30):
        world.step((0.0, 0.0))
        assert inside_field_and_clear(world, solid)
        corners += world.moving.offsets[0] == pytest.approx((0.0, 2.9), abs=1e-12)
    assert corners >= 1  # it stopped at the corner on the way
    assert world.moving.offsets[0][0] < -2.0  # and went on along the top


U_TRAP = [[6.2, 6.5], [6.5, 6.5], [6.5, 9.2], [9.5, 9.2], [9.5, 6.5], [9.8, 6.5], [9.8, 9.5],
          [6.2, 9.5]]  # fmt: skip
IN_THE_U = (
    {
        "vertices": bar(7.6, 7.6, 0.5, 0.5),
        "motion": {"type": "velocity", "velocity_mps": [1.7, 1.1]},
    },
    {
        "vertices": [[8.6, 8.0], [9.1, 8.2], [8.8, 8.7]],
        "motion": {"type": "random-walk", "speed_mps": 1.5, "turn_every_s": 0.3},
    },
    {
        "vertices": bar(10.2, 7.0, 0.4, 0.4),
        "motion": {"type": "random-walk", "speed_mps": 2.0, "turn_every_s": 0.5},
    },
)


def test_never_inside_a_concave_static_obstacle_over_5k_steps_checked_each() -> None:
    # Starting inside the U's cavity and by its arm, fast: the arms' edges, their inner
    # corners and the U's box (which covers the cavity) are met again and again.
    ws = workspace(*IN_THE_U, statics=[U_TRAP])
    world = World(ws.sim_scene())
    world.reset(2.0, 2.0, 0.0, motion_seed=4)
    solid = shapely.union_all([o.polygon for o in ws.obstacles])
    in_box = near = 0
    box = shapely.box(*solid.bounds)
    assert world.moving is not None
    for _ in range(5_000):
        world.step((0.0, 0.0))
        assert inside_field_and_clear(world, solid)
        polygons = [shapely.Polygon(v) for v in world.moving.polygons()]
        in_box += sum(bool(shapely.intersects(box, p)) for p in polygons)  # the exact test ran
        near += sum(shapely.distance(solid, p) < 0.1 for p in polygons)
    # About 1,000 poses in the U's box (where the exact test runs: they leave the cavity by
    # its mouth and come back) and 180 within 0.1 m of it with this seed.
    assert in_box > 500 and near > 50, (in_box, near)


def test_the_swept_test_agrees_with_shapely_on_a_concave_polygon() -> None:
    from hvff_gym.sim import _moving_kernels as mk

    ws = workspace(IN_THE_U[0], statics=[U_TRAP])
    planner = MovingObstacles(ws.sim_scene(), 0.1, 0.06)
    solid = shapely.Polygon(U_TRAP)
    verts = planner.vertices[0]
    rng = np.random.default_rng(0)
    outcomes = {True: 0, False: 0}
    for _ in range(3_000):
        a = rng.uniform(-3.0, 3.0, 2)
        b = a + rng.normal(0.0, 0.6, 2)
        ok = mk.fits(planner.floats, planner.ints, 0, a[0], a[1], b[0], b[1])
        swept = shapely.convex_hull(shapely.MultiPoint(np.concatenate((verts + a, verts + b))))
        gap = shapely.distance(solid, swept)
        inside = shapely.Polygon([(0, 0), (16, 0), (16, 16), (0, 16)]).covers(swept)
        assert ok == (inside and gap >= mk.CONTACT_EPS_M), (a, b, gap)
        outcomes[ok] += 1
    assert min(outcomes.values()) > 300, outcomes


def test_the_random_walk_stream_is_a_pure_function_of_key_and_counter() -> None:
    from hvff_gym.sim import _moving_kernels as mk

    key = mk.walk_key(7, 0x6D6F76, 2)
    draws = [mk.uniform01(np.uint64(key), k) for k in range(2_000)]
    assert draws[:5] == [mk.uniform01(np.uint64(key), k) for k in range(5)]
    expected = [(mk.mix64(key + (k + 1) * 0x9E3779B97F4A7C15) >> 11) / 2.0**53 for k in range(5)]
    assert draws[:5] == expected
    assert min(draws) >= 0.0 and max(draws) < 1.0 and abs(np.mean(draws) - 0.5) < 0.03
    assert mk.walk_key(7, 0x6D6F76, 3) != key != mk.walk_key(8, 0x6D6F76, 2)


def dwelling_lane(mode: str, dwell_s: float) -> dict[str, Any]:
    """A bar from x = 3 to x = 4 and back (1 m at 0.5 m/s: 20 steps a leg)."""
    data = lane("wait", mode=mode, dwell_s=dwell_s)
    data["motion"]["waypoints"] = [[3.0, 5.0], [4.0, 5.0]]
    return data


@pytest.mark.parametrize("mode", ["ping-pong", "loop"])
def test_a_waypoint_dwell_stops_it_that_long_at_each_waypoint(mode: str) -> None:
    world = World(workspace(dwelling_lane(mode, 1.0)).sim_scene())  # 10 control steps
    assert world.moving is not None
    xs = []
    for _ in range(100):
        world.step((0.0, 0.0))
        xs.append(round(world.moving.offsets[0][0], 9))
    # 20 steps out, 10 standing at x = 1, 20 back, 10 standing at 0, then out again.
    assert xs[19] == 1.0 and xs[18] < 1.0
    assert xs[19:30] == [1.0] * 11 and xs[30] < 1.0
    assert xs[49] == 0.0 and xs[48] > 0.0
    assert xs[49:60] == [0.0] * 11 and xs[60] > 0.0
    assert xs[79] == 1.0 and xs[89] == 1.0 and xs[90] < 1.0
    no_dwell = World(workspace(dwelling_lane(mode, 0.0)).sim_scene())
    assert no_dwell.moving is not None
    for _ in range(21):
        no_dwell.step((0.0, 0.0))
    assert no_dwell.moving.offsets[0][0] == pytest.approx(0.95)  # turned straight back


def test_a_dwell_stops_a_fast_step_at_the_waypoint_it_passes() -> None:
    # At 3 m/s a step (0.3 m) would run past the waypoint at x = 1; with a dwell it ends there.
    data = dwelling_lane("ping-pong", 0.3)
    data["motion"]["speed_mps"] = 3.0
    world = World(workspace(data).sim_scene())
    assert world.moving is not None
    xs = []
    for _ in range(10):
        world.step((0.0, 0.0))
        xs.append(round(world.moving.offsets[0][0], 9))
    assert xs[:8] == [0.3, 0.6, 0.9, 1.0, 1.0, 1.0, 1.0, 0.7]
