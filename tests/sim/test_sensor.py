"""The range sensor: fast caster vs pymunk vs an analytic intersection, noise, config."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

import hvff_gym
from hvff_gym.sim import _kernels
from hvff_gym.sim.config import RangeSensorConfig
from hvff_gym.sim.sensor import (
    RayCaster,
    apply_noise,
    scene_segments,
    segment_point_distances,
)
from hvff_gym.sim.world import World


def analytic_ranges(
    segments: np.ndarray, x: float, y: float, angles: np.ndarray, max_range_m: float
) -> np.ndarray:
    """Ray-segment intersection written out plainly, one ray and one segment at a time."""
    out = []
    for a in angles:
        dx, dy = math.cos(a), math.sin(a)
        best = max_range_m
        for x0, y0, x1, y1 in segments:
            ex, ey = x1 - x0, y1 - y0
            denom = dx * ey - dy * ex
            if abs(denom) < 1e-15:
                continue
            t = ((x0 - x) * ey - (y0 - y) * ex) / denom
            u = ((x0 - x) * dy - (y0 - y) * dx) / denom
            if t >= 0 and 0 <= u <= 1:
                best = min(best, t)
        out.append(best)
    return np.array(out)


def _free_poses(world: World, count: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    w, h = world.scene.size_m
    from shapely.geometry import Point, Polygon

    polygons = [Polygon(v) for v in world.scene.obstacles]

    poses: list[tuple[float, float, float]] = []
    while len(poses) < count:
        x, y = rng.uniform(0.3, w - 0.3), rng.uniform(0.3, h - 0.3)
        if world.caster.min_distance(x, y) > world.radius_m and not any(
            p.contains(Point(x, y)) for p in polygons
        ):
            poses.append((x, y, rng.uniform(-math.pi, math.pi)))
    return poses


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_fast_caster_matches_pymunk_and_analytic_to_1e6(name: str) -> None:
    world = World(hvff_gym.load_workspace(name).sim_scene())
    hits = 0
    for x, y, heading in _free_poses(world, 60, seed=1):
        world.reset(x, y, heading)
        fast = world.ranges()
        reference = world.reference_ranges()
        angles = world.sensor.ray_angles_rad + world.pose[2]
        exact = analytic_ranges(world.segments, x, y, angles, world.sensor.max_range_m)
        np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-6)
        np.testing.assert_allclose(fast, exact, rtol=0, atol=1e-6)
        hits += int((fast < world.sensor.max_range_m).sum())
    assert hits > 100  # the comparison covered real hits, not only max-range misses


def test_known_geometry_reads_exact_distances() -> None:
    ws = hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "Box",
            "size_m": [10.0, 6.0],
            "start": {"x": 2.0, "y": 3.0, "heading_deg": 0.0},
            "goal": {"x": 9.0, "y": 5.0},
            "obstacles": [
                {"vertices": [[5.0, 2.0], [6.0, 2.0], [6.0, 4.0], [5.0, 4.0]], "known": False}
            ],
        }
    )
    world = World(ws.sim_scene(), sensor=RangeSensorConfig(num_rays=4, max_range_m=10.0))
    world.reset(2.0, 3.0, 0.0)
    # Ahead: the unknown box at x = 5; left: wall y = 6; behind: wall x = 0; right: y = 0.
    np.testing.assert_allclose(world.ranges(), [3.0, 3.0, 2.0, 3.0], atol=1e-12)
    world.reset(2.0, 3.0, math.pi / 2)
    np.testing.assert_allclose(world.ranges(), [3.0, 2.0, 3.0, 3.0], atol=1e-12)


def test_rays_beyond_max_range_read_max_range_and_never_see_the_robot() -> None:
    ws = hvff_gym.load_workspace(hvff_gym.shipped_workspace_names()[0])
    world = World(ws.sim_scene(), sensor=RangeSensorConfig(num_rays=36, max_range_m=0.3))
    world.reset(ws.start.x, ws.start.y, 0.0)
    # The start is at least 0.75 m from everything: a 0.3 m ring sees nothing, not itself.
    np.testing.assert_array_equal(world.ranges(), 0.3)
    np.testing.assert_array_equal(world.reference_ranges(), 0.3)


def test_field_of_view_spreads_rays_inclusive() -> None:
    cfg = RangeSensorConfig(num_rays=5, fov_deg=180.0)
    np.testing.assert_allclose(np.degrees(cfg.ray_angles_rad), [-90, -45, 0, 45, 90])
    ring = RangeSensorConfig(num_rays=4)
    np.testing.assert_allclose(np.degrees(ring.ray_angles_rad), [0, 90, 180, 270])


def test_noise_and_dropout_are_seeded_and_clipped() -> None:
    cfg = RangeSensorConfig(num_rays=2000, max_range_m=4.0, noise_std_m=0.05, dropout_prob=0.2)
    base = np.full(2000, 2.0)
    a = apply_noise(base.copy(), cfg, np.random.default_rng(7))
    b = apply_noise(base.copy(), cfg, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    dropped = a == 4.0
    assert 0.15 < dropped.mean() < 0.25
    kept = a[~dropped]
    assert abs(kept.std() - 0.05) < 0.01
    assert abs(kept.mean() - 2.0) < 0.01
    near = apply_noise(
        np.full(1000, 0.01), RangeSensorConfig(noise_std_m=0.5), np.random.default_rng(0)
    )
    assert near.min() == 0.0 and near.max() <= 4.0


@pytest.mark.parametrize(
    "field,value",
    [
        ("num_rays", 0),
        ("fov_deg", 400.0),
        ("max_range_m", -1.0),
        ("noise_std_m", math.inf),
        ("dropout_prob", 1.5),
    ],
)
def test_sensor_config_rejects_bad_values(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        RangeSensorConfig(**{field: value})


def _large_field(size_m: float) -> hvff_gym.Workspace:
    """A square field with four small boxes and a long diagonal bar."""
    boxes = [
        [[c, c], [c + 5.0, c], [c + 5.0, c + 5.0], [c, c + 5.0]]
        for c in (0.2 * size_m, 0.4 * size_m, 0.6 * size_m, 0.8 * size_m)
    ]
    bar = [[10.0, 20.0], [size_m - 20.0, size_m - 10.0], [size_m - 21.0, size_m - 9.0], [9.0, 21.0]]
    return hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "Large",
            "size_m": [size_m, size_m],
            "start": {"x": 2.0, "y": 2.0, "heading_deg": 45.0},
            "goal": {"x": size_m - 2.0, "y": size_m - 2.0},
            "obstacles": [{"vertices": v} for v in (*boxes, bar)],
        }
    )


def test_ray_caster_memory_scales_with_the_segments_not_the_field() -> None:
    import tracemalloc

    ws = _large_field(1000.0)  # the loader's largest field, a million 1 m cells
    tracemalloc.start()
    try:
        caster = RayCaster(scene_segments(ws.sim_scene()), ws.size_m, 4.0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # One offset per cell (8 MB) plus the candidates near the segments; a list of arrays
    # per cell took 400 MB here.
    assert peak < 40e6
    assert caster.nbytes < 20e6


def test_fast_caster_matches_pymunk_on_a_large_field() -> None:
    world = World(_large_field(1000.0).sim_scene())
    rng = np.random.default_rng(0)
    hits = 0
    # Near the walls, the boxes and the bar, where the rays hit something.
    spots = [
        (3.0, 500.0),
        (500.0, 997.0),
        (200.0 - 1.0, 202.0),
        (600.0 + 6.0, 603.0),
        (400.0, 412.5),
        (985.0, 993.5),
    ]
    for sx, sy in spots:
        for _ in range(10):
            x, y = sx + rng.uniform(-1.5, 1.5), sy + rng.uniform(-1.5, 1.5)
            if world.caster.min_distance(x, y) <= world.radius_m:
                continue
            world.reset(x, y, rng.uniform(-math.pi, math.pi))
            fast = world.ranges()
            np.testing.assert_allclose(fast, world.reference_ranges(), rtol=0, atol=1e-6)
            hits += int((fast < world.sensor.max_range_m).sum())
    assert hits > 50


def _reference_buckets(caster: RayCaster) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bucket grid written plainly in numpy, one segment and its bounding box of cells at
    a time (the implementation before the compiled one)."""
    cell, nx, ny = caster.cell_m, caster._nx, caster._ny
    reach = caster.max_range_m + 0.5 * math.sqrt(2.0) * cell + 1e-9
    cells, segs = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    for k, (x0, y0, x1, y1) in enumerate(caster.segments):
        i0 = max(0, math.floor((min(x0, x1) - reach) / cell - 0.5))
        i1 = min(nx - 1, math.ceil((max(x0, x1) + reach) / cell - 0.5))
        j0 = max(0, math.floor((min(y0, y1) - reach) / cell - 0.5))
        j1 = min(ny - 1, math.ceil((max(y0, y1) + reach) / cell - 0.5))
        ii, jj = (g.ravel() for g in np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1)))
        centres = np.stack(((ii + 0.5) * cell, (jj + 0.5) * cell), axis=1)
        near = segment_point_distances(caster.segments[k], centres) <= reach
        cells.append(ii[near] * ny + jj[near])
        segs.append(np.full(int(near.sum()), k, dtype=np.int64))
    cell_ids, seg_ids = np.concatenate(cells), np.concatenate(segs)
    order = np.lexsort((seg_ids, cell_ids))
    offsets = np.zeros(nx * ny + 1, dtype=np.int64)
    np.cumsum(np.bincount(cell_ids[order], minlength=nx * ny), out=offsets[1:])
    return offsets, caster._p[seg_ids[order]], caster._e[seg_ids[order]]


def _random_segments(rng: np.random.Generator, size_m: tuple[float, float]) -> np.ndarray:
    w, h = size_m
    segs = rng.uniform(0.0, 1.0, (150, 4)) * np.array([w, h, w, h])
    lattice = rng.integers(0, 2 * int(min(w, h)), (50, 4)) / 2.0  # ties on the cell grid
    segs = np.concatenate([segs, lattice])
    segs[::7, 2] = segs[::7, 0]  # vertical
    segs[::11, 3] = segs[::11, 1]  # horizontal
    segs[::13, 2:] = segs[::13, :2] + 1e-9  # nearly a point
    return segs


@pytest.mark.parametrize("max_range_m", [0.3, 4.0, 7.77])
def test_compiled_buckets_equal_the_plain_numpy_grid_bitwise(max_range_m: float) -> None:

    cases = [
        (scene_segments(ws.sim_scene()), ws.size_m)
        for ws in map(hvff_gym.load_workspace, hvff_gym.shipped_workspace_names())
    ]
    rng = np.random.default_rng(int(max_range_m * 100))
    cases += [(_random_segments(rng, size), size) for size in ((16.0, 16.0), (37.5, 9.0))]
    cases.append((scene_segments(_large_field(200.0).sim_scene()), (200.0, 200.0)))
    for segments, size in cases:
        caster = RayCaster(segments, size, max_range_m)
        for got, want in zip(
            (caster._offsets, caster._cell_p, caster._cell_e),
            _reference_buckets(caster),
            strict=True,
        ):
            assert got.dtype == want.dtype and got.shape == want.shape
            np.testing.assert_array_equal(got, want)


@njit(cache=False)
def _ray_by_ray(ox, oy, heading_rad, ray_angles_rad, p, e, max_range_m, out):  # pragma: no cover
    """``cast_rays`` as it was before issue 25: rays outside, every term per (ray, segment)."""
    m = p.shape[0]
    for k in range(ray_angles_rad.shape[0]):
        a = heading_rad + ray_angles_rad[k]
        dx = math.cos(a)
        dy = math.sin(a)
        best = max_range_m
        for s in range(m):
            ex = e[s, 0]
            ey = e[s, 1]
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue
            wx = p[s, 0] - ox
            wy = p[s, 1] - oy
            t = (wx * ey - wy * ex) / denom
            if t < 0.0 or t >= best:
                continue
            u = (wx * dy - wy * dx) / denom
            if 0.0 <= u <= 1.0:
                best = t
        out[k] = best


def test_cast_rays_equals_the_ray_by_ray_loop_bitwise() -> None:
    """Segments outside and rays inside, the ray-independent terms hoisted: the same ranges."""
    rng = np.random.default_rng(0)
    for trial in range(2000):
        m, n = int(rng.integers(0, 80)), int(rng.choice([1, 8, 24, 37]))
        p, e = rng.uniform(0, 10, (m, 2)), rng.uniform(-3, 3, (m, 2))
        if m and trial % 3 == 0:  # axis-parallel edges and grid points: parallels, grazes
            e[: m // 2] = np.round(e[: m // 2])
            p[: m // 3] = np.round(p[: m // 3])
        ox, oy = (p[0] if trial % 5 == 0 and m else rng.uniform(0, 10, 2)).tolist()
        angles = np.sort(rng.uniform(-math.pi, math.pi, n))
        if trial % 4 == 0:
            angles = np.linspace(-math.pi, math.pi, n, endpoint=False)
        heading = float(rng.uniform(-7, 7))
        want, got = np.empty(n), np.empty(n)
        _ray_by_ray(ox, oy, heading, angles, p, e, 4.0, want)
        _kernels.cast_rays(ox, oy, heading, angles, p, e, 4.0, got)
        assert want.tobytes() == got.tobytes(), trial
