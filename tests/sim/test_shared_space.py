"""SharedSpace: N robots in one Space (the alternative WorldBatch is measured against)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hvff_gym
from hvff_gym.sim.shared_space import SharedSpace
from hvff_gym.sim.world import World

SPSET08 = hvff_gym.load_workspace("SPSet08").sim_scene()
native = pytest.mark.skipif(
    not World(SPSET08).native, reason="the compiled chipmunk calls do not work on this platform"
)


def _commands(steps: int, n: int, v_max: float) -> np.ndarray:
    rng = np.random.default_rng(2)  # forward-biased: the robots reach walls and press on
    return np.clip(rng.normal(0.6, 0.5, (steps, n, 2)), -1, 1) * v_max


def _world(x_m: float, y_m: float, heading_rad: float) -> World:
    world = World(SPSET08)
    world.reset(x_m, y_m, heading_rad)
    return world


@native
def test_one_robot_in_a_shared_space_steps_bitwise_as_its_world() -> None:
    world = _world(2.0, 0.75, -math.pi / 2)  # facing the bottom wall at 0.5 m
    shared = SharedSpace([world])
    contacts = 0
    for cmd in _commands(80, 1, world.drive.max_wheel_speed_mps):
        contacts += world.step((float(cmd[0, 0]), float(cmd[0, 1])))
        shared.step(cmd)
        assert tuple(shared.pose[0]) == world.pose and tuple(shared.velocity[0]) == world.velocity
    assert contacts > 10  # the wall was met: the same contacts, solved alike


@native
def test_robots_in_a_shared_space_pass_through_each_other() -> None:
    # Two robots on one pose, driven alike, never push each other apart.
    worlds = [_world(2.0, 2.0, 0.0), _world(2.0, 2.0, 0.0)]
    shared = SharedSpace(worlds)
    assert shared.pose.tolist() == [[2.0, 2.0, 0.0], [2.0, 2.0, 0.0]]
    for _ in range(20):
        shared.step(np.full((2, 2), 0.3))
    assert shared.pose[0, 0] > 2.5 and shared.pose.tolist()[0] == shared.pose.tolist()[1]
    assert worlds[0].pose == (2.0, 2.0, 0.0)  # the worlds are not touched


def test_a_shared_space_needs_a_world() -> None:
    with pytest.raises(ValueError, match="at least one world"):
        SharedSpace([])
