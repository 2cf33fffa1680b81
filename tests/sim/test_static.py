"""Static geometry built once per scene and shared; the space rebuilt, its shapes kept."""

from __future__ import annotations

import gc
import math

import numpy as np

import hvff_gym
from hvff_gym.sim.config import RangeSensorConfig
from hvff_gym.sim.static import _CACHE, static_geometry
from hvff_gym.sim.world import World

SPSET08 = hvff_gym.load_workspace("SPSet08")


def test_worlds_on_equal_workspaces_share_one_static_geometry() -> None:
    # Before: every World bucketed the segments again (10,000 edges: 1.5 s a world, so a
    # vector env of N copies paid it N times).
    again = hvff_gym.load_workspace("SPSet08")  # equal, not the same object
    assert again is not SPSET08 and again == SPSET08
    a, b = World(SPSET08.sim_scene()), World(again.sim_scene())
    assert a.caster is b.caster and a.segments is b.segments
    assert a._solid is not b._solid  # each world its own prepared copy (GEOS threads)
    other_range = World(SPSET08.sim_scene(), sensor=RangeSensorConfig(max_range_m=2.0))
    assert other_range.caster is not a.caster
    assert other_range.caster.max_range_m == 2.0


def test_workspaces_of_equal_geometry_share_it_too() -> None:
    # The cache is keyed by the scene, which has no name, goal or known flags.
    hidden = SPSET08.with_map_hidden()
    assert hidden != SPSET08 and hidden.sim_scene() == SPSET08.sim_scene()
    assert World(hidden.sim_scene()).caster is World(SPSET08.sim_scene()).caster


def test_the_cache_lets_a_workspace_go() -> None:
    # A geometry no other workspace has: its entry is keyed by this workspace's scene alone.
    data = SPSET08.to_dict()
    data["size_m"] = [data["size_m"][0] + 0.5, data["size_m"][1]]
    ws = hvff_gym.Workspace.from_dict({**data, "name": "Gone"})
    size = ws.size_m
    static_geometry(ws.sim_scene(), 4.0)
    assert ws.sim_scene() in _CACHE and any(s.size_m == size for s in list(_CACHE))
    del ws
    gc.collect()
    assert all(s.size_m != size for s in list(_CACHE))


def test_reset_builds_a_new_space_from_the_same_static_shapes() -> None:
    # Before: every reset made every Segment again (100,000 edges: over 10 s a reset).
    world = World(SPSET08.sim_scene())
    first_space = world.space
    statics = [s for s in first_space.shapes if s.body.body_type == s.body.STATIC]
    assert len(statics) == len(world.segments)
    world.reset(2.0, 2.0, 0.0)
    assert world.space is not first_space  # the house rule: a new Space every reset
    again = [s for s in world.space.shapes if s.body.body_type == s.body.STATIC]
    assert again == statics  # the very same shape objects, in the same order
    assert not any(s.body.body_type == s.body.STATIC for s in first_space.shapes)


def _drive(world: World, steps: int) -> tuple[list[tuple[float, float, float]], int]:
    rng = np.random.default_rng(3)
    poses, contacts = [], 0
    for t in range(steps):
        cmd = (0.5, 0.45) if t % 4 else tuple(rng.uniform(-0.5, 0.5, 2))
        contacts += world.step((float(cmd[0]), float(cmd[1])))
        poses.append(world.pose)
    return poses, contacts


def test_a_world_reset_after_contacts_steps_bitwise_as_a_fresh_one() -> None:
    # The shapes a reset moves into the new space must leave nothing of the old episode.
    used = World(SPSET08.sim_scene())
    used.reset(2.0, 0.75, -math.pi / 2)  # facing the bottom wall at 0.5 m
    _, contacts = _drive(used, 60)
    assert contacts > 10
    used.reset(3.0, 0.75, -math.pi / 2.5)
    fresh = World(SPSET08.sim_scene())
    fresh.reset(3.0, 0.75, -math.pi / 2.5)
    (poses_used, contacts_used), (poses_fresh, contacts_fresh) = _drive(used, 80), _drive(fresh, 80)
    assert contacts_used == contacts_fresh > 10
    assert poses_used == poses_fresh  # bitwise
