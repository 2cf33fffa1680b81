"""The simulation's input is a SimScene: plain geometry, built from a workspace once and kept;
the simulation layer imports nothing above it."""

from __future__ import annotations

import math
import pickle

from layers import foreign_imports, modules_pulled_in  # tests/ is on sys.path

import hvff_gym
from hvff_gym.sim.scene import MovingBody, SimScene
from hvff_gym.sim.world import World


def test_a_workspace_keeps_the_scene_it_builds() -> None:
    ws = hvff_gym.load_workspace("SPSet08")
    scene = ws.sim_scene()
    assert ws.sim_scene() is scene  # built once: the cache keyed by it lives as long as ws
    assert scene.size_m == ws.size_m and scene.robot_diameter_m == ws.robot_diameter_m
    assert scene.robot_radius_m == ws.robot_radius_m
    assert scene.obstacles == tuple(o.vertices for o in ws.obstacles)  # known and unknown
    assert scene.start_pose == (ws.start.x, ws.start.y, math.radians(ws.start.heading_deg))
    assert scene.moving_obstacles == ()
    assert scene.wall_segments() == ws.wall_segments()
    again = pickle.loads(pickle.dumps(ws))
    assert again == ws and again.sim_scene() == scene and hash(again.sim_scene()) == hash(scene)


def test_moving_obstacles_carry_their_motion_numbers() -> None:
    ws = hvff_gym.load_workspace("Door-Periodic")
    assert ws.moving_obstacles
    for body, obstacle in zip(ws.sim_scene().moving_obstacles, ws.moving_obstacles, strict=True):
        m = obstacle.motion
        assert isinstance(body, MovingBody) and body.vertices == obstacle.vertices
        assert body.motion_type == m.type and body.on_block == m.on_block
        assert (body.waypoints, body.mode, body.dwell_s) == (m.waypoints, m.mode, m.dwell_s)
        assert (body.speed_mps, body.velocity_mps) == (m.speed_mps, m.velocity_mps)
        assert (body.turn_every_s, body.start_delay_s) == (m.turn_every_s, m.start_delay_s)
        assert (body.mass_kg, body.max_force_n) == (m.mass_kg, m.max_force_n)


def test_a_hand_built_scene_simulates_without_a_workspace() -> None:
    box = ((3.0, 1.0), (4.0, 1.0), (4.0, 3.0), (3.0, 3.0))
    scene = SimScene(
        size_m=(5.0, 4.0), obstacles=(box,), robot_diameter_m=0.5, start_pose=(1.0, 2.0, 0.0)
    )
    world = World(scene)
    assert world.scene is scene and world.pose == (1.0, 2.0, 0.0)
    assert len(world.segments) == 4 + 4
    touched = False
    for _ in range(60):  # 0.5 m/s toward the box's face at x = 3
        touched = world.step((0.5, 0.5)) or touched
    assert touched and abs(world.pose[0] - (3.0 - 0.25)) < 0.011  # stopped at the face
    assert not world.is_free(3.5, 2.0) and world.is_free(1.0, 2.0)


def test_sim_imports_nothing_above_it() -> None:
    bad = ("gymnasium", "pygame", "hvff_gym.workspace", "hvff_gym.planning", "hvff_gym.envs")
    bad += ("hvff_gym.policies", "hvff_gym.render", "hvff_gym.bench")
    imports = "hvff_gym.sim.world, hvff_gym.sim.batch, hvff_gym.sim.shared_space"
    assert modules_pulled_in(imports, bad) == []


def test_sim_modules_import_only_sim_and_config() -> None:
    assert foreign_imports("sim", ("hvff_gym.sim", "hvff_gym._config")) == []
