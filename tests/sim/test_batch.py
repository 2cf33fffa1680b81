"""WorldBatch: N worlds stepped and sensed by compiled loops, bitwise as N World objects."""

from __future__ import annotations

import math
import pickle
from functools import cache

import numpy as np
import pytest

import hvff_gym
from hvff_gym.sim import batch as batch_module
from hvff_gym.sim.batch import WorldBatch
from hvff_gym.sim.world import World

SPSET08 = hvff_gym.load_workspace("SPSet08")
N = 20  # above THREADED_MIN_WORLDS, so threads=2 really splits the worlds


def _worlds() -> list[World]:
    """N worlds of SPSet08; every other one starts facing the bottom wall at 0.45 m from it,
    so it is pressed into the wall within a few steps."""
    out = []
    for i in range(N):
        world = World(SPSET08.sim_scene())
        if i % 2:
            world.reset(2.0 + 0.5 * i, 0.75, -math.pi / 2)
        out.append(world)
    return out


def _commands(steps: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    cmd = rng.uniform(-0.5, 0.5, size=(steps, N, 2))
    cmd[:, 1::2] = (0.5, 0.45)  # forward into the wall, turning slowly
    return cmd


@cache
def _reference(steps: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Pose, ranges and contacts of N separate worlds, each stepped by World.step."""
    worlds, out = _worlds(), []
    for cmd in _commands(steps):
        touched = np.array(
            [w.step((float(c[0]), float(c[1]))) for w, c in zip(worlds, cmd, strict=True)]
        )
        pose = np.array([w.pose for w in worlds])
        ranges = np.array([w.ranges() for w in worlds])
        out.append((pose, ranges, touched))
    return out


def _batched(
    steps: int, threads: int, fused: bool
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    batch = WorldBatch(_worlds(), threads=threads)
    rays = len(batch.ray_angles_rad)
    ranges, nearest = np.zeros((N, rays)), np.zeros(N)
    active = np.ones(N, dtype=bool)
    out = []
    try:
        for cmd in _commands(steps):
            if fused:
                touched = batch.advance(cmd, active, ranges, nearest)
            else:
                touched = batch.step(cmd, active)
                batch.sense(active, ranges, nearest)
            out.append((batch.pose.copy(), ranges.copy(), touched.copy()))
    finally:
        batch.close()
    return out


@pytest.mark.parametrize(("threads", "fused"), [(1, True), (1, False), (2, True)])
def test_batch_equals_separate_worlds_bitwise(threads: int, fused: bool) -> None:
    reference = _reference(40)
    got = _batched(40, threads, fused)
    contacts = 0
    for (pose, ranges, touched), (b_pose, b_ranges, b_touched) in zip(reference, got, strict=True):
        assert np.array_equal(pose, b_pose)
        assert np.array_equal(ranges, b_ranges)
        assert np.array_equal(touched, b_touched)
        contacts += int(touched.sum())
    # The check means something only if the walls were touched, by the pressed worlds only.
    assert contacts > 100
    assert not any(t[::2].any() for _, _, t in reference)


def test_batch_without_native_calls_gives_the_same_results(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(batch_module, "native_calls_work", lambda: False)
    batch = WorldBatch(_worlds())
    assert not batch.native
    reference = _reference(40)
    ranges, nearest = np.zeros((N, len(batch.ray_angles_rad))), np.zeros(N)
    for cmd, (pose, r, touched) in zip(_commands(40)[:10], reference[:10], strict=True):
        got = batch.advance(cmd, np.ones(N, dtype=bool), ranges, nearest)
        assert np.array_equal(batch.pose, pose)
        assert np.array_equal(ranges, r)
        assert np.array_equal(got, touched)


def test_inactive_worlds_do_not_move_or_report_contact() -> None:
    batch = WorldBatch(_worlds())
    active = np.zeros(N, dtype=bool)
    active[:4] = True
    pose = batch.pose.copy()
    ranges, nearest = np.zeros((N, len(batch.ray_angles_rad))), np.zeros(N)
    for cmd in _commands(30):
        touched = batch.advance(cmd, active, ranges, nearest)
        assert not touched[4:].any()
    assert np.array_equal(batch.pose[4:], pose[4:])
    assert not np.array_equal(batch.pose[:4], pose[:4])


def test_a_world_reset_after_attach_keeps_reporting_contacts_to_the_batch() -> None:
    worlds = _worlds()
    batch = WorldBatch(worlds)
    world = worlds[1]
    world.reset(3.0, 0.75, -math.pi / 2)  # a new pymunk space
    batch.attach(1, world)
    active = np.ones(N, dtype=bool)
    cmd = np.zeros((N, 2))
    cmd[1] = (0.5, 0.5)
    ranges, nearest = np.zeros((N, len(batch.ray_angles_rad))), np.zeros(N)
    seen = [bool(batch.advance(cmd, active, ranges, nearest)[1]) for _ in range(20)]
    assert any(seen)
    # The world's own flag is the batch's row: a pickled copy carries its own flag.
    copy = pickle.loads(pickle.dumps(world))
    assert copy.contact_flag.ctypes.data != world.contact_flag.ctypes.data
    copy.reset(3.0, 0.75, -math.pi / 2)
    assert any(copy.step((0.5, 0.5)) for _ in range(20))


def test_bad_threads_and_empty_batches_are_refused() -> None:
    with pytest.raises(ValueError, match="at least one world"):
        WorldBatch([])
    with pytest.raises(ValueError, match="threads"):
        WorldBatch(_worlds()[:1], threads=0)
