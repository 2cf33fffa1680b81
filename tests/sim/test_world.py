"""The pymunk world: kinematics of the differential drive, contacts, no tunnelling."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from shapely.geometry import Point

import hvff_gym
from hvff_gym.sim.config import DriveConfig
from hvff_gym.sim.world import World

OPEN_FIELD = hvff_gym.Workspace.from_dict(
    {
        "format": "hvff-workspace/1",
        "name": "Open",
        "size_m": [20.0, 20.0],
        "start": {"x": 10.0, "y": 10.0, "heading_deg": 0.0},
        "goal": {"x": 18.0, "y": 18.0},
        "obstacles": [],
    }
)

# Overlap allowed while pressing against a wall at full speed: documented in the env's Notes and
# docs/environments.md (Physics; tests/docs/test_pages.py checks that it states this bound).
# The world takes shorter substeps at high speed, so the bound does not grow with v_max
# (before it did: 0.074 m at 5 m/s here, 0.096 m driving at random).
PENETRATION_TOL_M = {0.5: 0.01, 2.0: 0.01, 5.0: 0.01}


def _instant_drive(v_max: float = 0.5) -> DriveConfig:
    # An acceleration limit high enough to reach the command in one substep isolates the
    # kinematics from the ramp.
    return DriveConfig(max_wheel_speed_mps=v_max, max_wheel_accel_mps2=1e4)


def test_equal_wheel_speeds_cover_2v_in_2s() -> None:
    world = World(OPEN_FIELD.sim_scene(), _instant_drive())
    world.reset(5.0, 10.0, 0.0)
    v = 0.4
    # The drive joint's bounded force needs one substep to bring the body up to speed from
    # rest; measure from the first control step on.
    world.step((v, v))
    x0 = world.pose[0]
    for _ in range(20):  # 20 control steps of 0.1 s
        world.step((v, v))
    x, y, heading = world.pose
    assert x - x0 == pytest.approx(2 * v, rel=1e-4)
    assert y == pytest.approx(10.0, abs=1e-6)
    assert heading == pytest.approx(0.0, abs=1e-6)
    assert world.velocity[0] == pytest.approx(v, rel=1e-3)


def test_opposite_wheel_speeds_turn_on_the_spot_at_2v_over_b() -> None:
    world = World(OPEN_FIELD.sim_scene(), _instant_drive())
    world.reset(10.0, 10.0, 0.0)
    v = 0.3
    world.step((-v, v))
    rate = 2 * v / world.wheel_base_m
    assert world.velocity[1] == pytest.approx(rate, rel=1e-4)
    h0 = world.pose[2]
    for _ in range(5):
        world.step((-v, v))
    x, y, heading = world.pose
    assert heading - h0 == pytest.approx(rate * 0.5, rel=1e-4)  # 5 steps of 0.1 s
    assert math.hypot(x - 10.0, y - 10.0) < 1e-3


def test_acceleration_limit_ramps_the_wheels() -> None:
    world = World(OPEN_FIELD.sim_scene())  # default: 1 m/s^2
    world.reset(5.0, 10.0, 0.0)
    world.step((0.5, 0.5))
    assert world.wheel_speeds_mps == pytest.approx((0.1, 0.1))
    for _ in range(10):
        world.step((0.5, 0.5))
    assert world.wheel_speeds_mps == pytest.approx((0.5, 0.5))


def test_free_motion_reports_no_contact_and_wall_contact_does() -> None:
    world = World(OPEN_FIELD.sim_scene())
    world.reset(10.0, 10.0, 0.0)
    assert not any(world.step((0.5, 0.5)) for _ in range(30))
    world.reset(10.0, 1.0, -math.pi / 2)
    contacts = [world.step((0.5, 0.5)) for _ in range(30)]
    assert any(contacts)
    assert world.clearance_m() > -PENETRATION_TOL_M[0.5]


def _approach_poses(
    workspace: hvff_gym.Workspace, standoff_m: float
) -> list[tuple[float, float, float]]:
    """A free pose facing the midpoint of every wall and obstacle edge, from outside."""
    r = workspace.robot_radius_m
    w, h = workspace.size_m
    polygons = [o.polygon for o in workspace.obstacles]
    world = World(workspace.sim_scene())
    poses = []
    edges = [e for o in workspace.obstacles for e in o.edges()] + workspace.wall_segments()
    for (x0, y0), (x1, y1) in edges:
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        length = math.hypot(x1 - x0, y1 - y0)
        nx, ny = -(y1 - y0) / length, (x1 - x0) / length
        for sign in (1.0, -1.0):
            px, py = mx + sign * nx * (r + standoff_m), my + sign * ny * (r + standoff_m)
            inside = any(p.contains(Point(px, py)) for p in polygons)
            if (
                r < px < w - r
                and r < py < h - r
                and not inside
                and world.caster.min_distance(px, py) > r + 0.01
            ):
                poses.append((px, py, math.atan2(-sign * ny, -sign * nx)))
    return poses


@pytest.mark.parametrize("v_max", sorted(PENETRATION_TOL_M))
@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_full_speed_into_every_edge_never_tunnels(name: str, v_max: float) -> None:
    workspace = hvff_gym.load_workspace(name)
    polygons = [o.polygon for o in workspace.obstacles]
    w, h = workspace.size_m
    drive = DriveConfig(max_wheel_speed_mps=v_max, max_wheel_accel_mps2=max(1.0, 4 * v_max))
    world = World(workspace.sim_scene(), drive)
    poses = _approach_poses(workspace, standoff_m=0.4)
    assert len(poses) >= len(workspace.wall_segments())
    worst = math.inf
    for x, y, heading in poses:
        world.reset(x, y, heading)
        contact = False
        for _ in range(15):  # 1.5 s: reaches v_max and presses on
            contact = world.step((v_max, v_max)) or contact
            worst = min(worst, world.clearance_m())
        rx, ry, _ = world.pose
        assert 0.0 < rx < w and 0.0 < ry < h, (x, y, heading, world.pose)
        assert not any(p.contains(Point(rx, ry)) for p in polygons), (x, y, heading)
        assert contact, f"drove at ({x:.2f}, {y:.2f}) heading {heading:.2f} but never touched"
    assert worst > -PENETRATION_TOL_M[v_max]


def test_pickle_round_trip_continues_identically() -> None:
    world = World(OPEN_FIELD.sim_scene())
    world.reset(3.0, 4.0, 0.5)
    for _ in range(7):
        world.step((0.5, 0.2))
    clone = pickle.loads(pickle.dumps(world))
    assert clone.pose == world.pose
    assert clone.wheel_speeds_mps == world.wheel_speeds_mps
    for _ in range(20):
        world.step((0.1, 0.5))
        clone.step((0.1, 0.5))
    assert clone.pose == world.pose  # bitwise, not approx
    np.testing.assert_array_equal(clone.ranges(), world.ranges())


def test_reset_rebuilds_the_space() -> None:
    world = World(OPEN_FIELD.sim_scene())
    first = world.space
    world.reset(5.0, 5.0, 0.0)
    assert world.space is not first
    assert world.pose == (5.0, 5.0, 0.0)
    assert world.velocity == (0.0, 0.0)


@pytest.mark.parametrize(
    "field,value",
    [("max_wheel_speed_mps", 0.0), ("physics_dt_s", float("nan")), ("control_dt_s", 0.05 + 1e-3)],
)
def test_drive_config_rejects_bad_values(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        DriveConfig(**{field: value})


def test_substeps_bound_the_travel_per_substep() -> None:
    assert World(OPEN_FIELD.sim_scene()).substeps == 5  # the default drive: unchanged, 0.02 s
    assert World(OPEN_FIELD.sim_scene()).substep_dt_s == 0.02
    fast = World(OPEN_FIELD.sim_scene(), DriveConfig(max_wheel_speed_mps=5.0))
    assert fast.substeps == 50 and fast.substep_dt_s == pytest.approx(0.002)
    assert 5.0 * fast.substep_dt_s <= 0.01 + 1e-12
    tiny_ws = hvff_gym.Workspace.from_dict({**OPEN_FIELD.to_dict(), "robot_diameter_m": 0.01})
    tiny = World(tiny_ws.sim_scene())
    # A 5 mm radius: at most a quarter of it per substep, whatever the speed.
    assert tiny.substeps * tiny.substep_dt_s == pytest.approx(0.1)
    assert 0.5 * tiny.substep_dt_s <= 0.00125 + 1e-12


def _random_wall_runs(
    workspace: hvff_gym.Workspace, drive: DriveConfig, runs: int, seed: int
) -> float:
    """Worst clearance over ``runs`` drives at full speed from random free poses, steering a
    little and sometimes at random, so that the robot meets walls, corners and obstacles at
    every angle."""
    world = World(workspace.sim_scene(), drive)
    rng = np.random.default_rng(seed)
    w, h = workspace.size_m
    v = drive.max_wheel_speed_mps
    worst = math.inf
    for _ in range(runs):
        while True:
            x, y = rng.uniform(0.3, w - 0.3), rng.uniform(0.3, h - 0.3)
            if world.caster.min_distance(x, y) > world.radius_m + 0.01 and not any(
                o.polygon.contains(Point(x, y)) for o in workspace.obstacles
            ):
                break
        world.reset(x, y, rng.uniform(-math.pi, math.pi))
        for k in range(120):
            if k % 30 == 0:
                turn = rng.uniform(-0.3, 0.3)
                cmd = (v * (1.0 - max(turn, 0.0)), v * (1.0 + min(turn, 0.0)))
                if rng.random() < 0.2:
                    cmd = tuple(v * rng.uniform(-1.0, 1.0, 2))
            world.step(cmd)
            worst = min(worst, world.clearance_m())
    return worst


@pytest.mark.parametrize("name", ["Fig2-UTrap", "SPSet08"])
def test_overlap_at_5_mps_driving_at_random_stays_within_the_documented_bound(name: str) -> None:
    drive = DriveConfig(max_wheel_speed_mps=5.0, max_wheel_accel_mps2=20.0)
    worst = _random_wall_runs(hvff_gym.load_workspace(name), drive, runs=15, seed=14)
    assert worst > -PENETRATION_TOL_M[5.0]


@pytest.mark.parametrize("v_max", sorted(PENETRATION_TOL_M))
@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_overlap_driving_at_random_into_every_workspace(name: str, v_max: float) -> None:
    drive = DriveConfig(max_wheel_speed_mps=v_max, max_wheel_accel_mps2=20.0)
    worst = _random_wall_runs(hvff_gym.load_workspace(name), drive, runs=20, seed=1)
    assert worst > -PENETRATION_TOL_M[v_max]


def test_a_1_cm_robot_does_not_tunnel_through_walls() -> None:
    tiny = hvff_gym.Workspace.from_dict(
        {**hvff_gym.load_workspace("SPSet08").to_dict(), "robot_diameter_m": 0.01}
    )
    worst = _random_wall_runs(tiny, DriveConfig(max_wheel_accel_mps2=20.0), runs=15, seed=3)
    assert worst > -0.0025


def _pressed_and_wandering(world: World, steps: int, seed: int) -> list[tuple[object, ...]]:
    """Everything a step leaves behind, over a drive that presses into the bottom wall and
    then wanders at random (turning on the spot, reversing, clipped commands)."""
    world.reset(3.0, 0.75, -math.pi / 2)
    rng = np.random.default_rng(seed)
    v = world.drive.max_wheel_speed_mps
    out: list[tuple[object, ...]] = []
    for k in range(steps):
        cmd = (v, 0.9 * v) if k < 30 else tuple(rng.uniform(-v, v, size=2).tolist())
        touched = world.step(cmd)
        out.append(
            (
                world.pose,
                world.velocity,
                world.wheel_speeds_mps,
                world.control_omega_rad_s,
                touched,
                world.ranges().tobytes(),
                world.clearance_m(),
            )
        )
    return out


@pytest.mark.parametrize("v_max", [0.5, 5.0])
def test_the_compiled_step_is_bitwise_the_python_step(v_max: float) -> None:
    # World.step is one compiled call (substeps, state, scan); World._step_python, the
    # pymunk-API loop it replaced, stays as the fallback and the reference.
    scene = hvff_gym.load_workspace("SPSet08").sim_scene()
    compiled = World(scene, DriveConfig(max_wheel_speed_mps=v_max))
    if not compiled.native:
        pytest.skip("the compiled chipmunk calls do not work on this platform")
    reference = World(scene, DriveConfig(max_wheel_speed_mps=v_max))
    reference.native = False  # World.step takes the Python path
    fast = _pressed_and_wandering(compiled, 300, seed=5)
    slow = _pressed_and_wandering(reference, 300, seed=5)
    assert any(row[4] for row in fast) and not all(row[4] for row in fast)  # contacts happened
    assert fast == slow  # bitwise: floats compared with ==, ranges as bytes


def test_ranges_after_a_step_are_the_scan_at_the_pose_and_follow_a_moved_pose() -> None:
    world = World(hvff_gym.load_workspace("SPSet08").sim_scene())
    world.step((0.3, 0.5))
    x, y, heading = world.pose
    fresh = world.caster.cast(x, y, heading, world.sensor.ray_angles_rad)
    assert world.ranges().tobytes() == fresh.tobytes()
    assert world.clearance_m() == world.caster.min_distance(x, y) - world.radius_m
    # A pose written from outside (WorldBatch.write_back does) is sensed anew.
    world.pose = (2.0, 2.0, 0.5)
    expected = world.caster.cast(2.0, 2.0, 0.5, world.sensor.ray_angles_rad)
    assert world.ranges().tobytes() == expected.tobytes()
    assert world.clearance_m() == world.caster.min_distance(2.0, 2.0) - world.radius_m
