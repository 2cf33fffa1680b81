"""hvff_gym.envs.observations: the known-map windows (shape, bounds, meaning, determinism)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hvff_gym
from hvff_gym.envs.observations import (
    BLOCKED_COST,
    KnownMapFeatures,
    KnownMapObservation,
    KnownMapObservationConfig,
)

BASE = 29  # 24 rays + 5


@pytest.mark.parametrize("channels", [("cost",), ("cost", "obstacles"), ("obstacles",)])
def test_shape_bounds_and_check_env(channels: tuple[str, ...]) -> None:
    env = KnownMapObservation(gym.make("HVFF-SPSet05-v0"), channels=channels, window_cells=7)
    assert env.observation_space.shape == (BASE + 49 * len(channels),)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "different from the unwrapped version"
        check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(np.array([0.6, 0.4], dtype=np.float32))


def test_cost_window_points_downhill_toward_the_goal_in_free_space() -> None:
    # No obstacle on the map: the cost-to-go is the straight distance to the goal (15, 15).
    ws = hvff_gym.load_workspace("SPSet01").with_map_hidden()
    env = KnownMapObservation(
        gym.make("HVFF-Custom-v0", workspace=ws), window_cells=5, window_cell_m=0.5
    )
    obs, _ = env.reset(options={"start": (4.0, 4.0, 45.0)})  # facing the goal
    win = obs[BASE:].reshape(5, 5)  # rows from 1 m behind to 1 m ahead, columns right to left
    # The robot's own sample: its cell's cost against the robot's exact one, which differ by
    # at most a cell diagonal (0.14 m), over the scale (the 1 m window's half-diagonal).
    scale = math.sqrt(2.0)
    assert win[2, 2] == pytest.approx(0.0, abs=0.15 / scale)
    assert win[4, 2] == pytest.approx(-1.0 / scale, abs=0.1)  # 1 m ahead: 1 m closer
    assert win[0, 2] == pytest.approx(1.0 / scale, abs=0.1)  # 1 m behind: 1 m farther
    assert abs(win[2, 0] - win[2, 4]) < 0.1  # left and right of the line of sight alike
    # Turning the robot by 180 deg flips the window (it is egocentric).
    obs2, _ = env.reset(options={"start": (4.0, 4.0, 225.0)})
    np.testing.assert_allclose(obs2[BASE:].reshape(5, 5)[::-1, ::-1], win, atol=0.1)


def test_cost_is_the_known_map_path_length_and_blocked_inside_obstacles() -> None:
    env = gym.make("HVFF-SPSet05-v0")
    _, info = env.reset(seed=0)
    km = env.unwrapped.known_map
    cfg = KnownMapObservationConfig(window_cells=1, channels=("cost", "obstacles"))
    f = KnownMapFeatures(km, info["goal"], cfg)
    x, y, _ = info["pose"]
    # U trap on the line of sight: the path is much longer than the straight line.
    assert f.geodesic_distance_m(x, y) > 1.2 * math.dist((x, y), info["goal"])
    inside = km.obstacles[0].polygon.representative_point()
    cost, occupied = f.features((inside.x, inside.y, 0.0))
    assert cost == BLOCKED_COST and occupied == 1.0


def test_unknown_obstacles_are_not_on_the_map() -> None:
    ws = hvff_gym.load_workspace("SPSet05").with_map_hidden()
    env = gym.make("HVFF-Custom-v0", workspace=ws)
    _, info = env.reset(seed=0)
    f = KnownMapFeatures(env.unwrapped.known_map, info["goal"])
    x, y, _ = info["pose"]
    # No known obstacle: the cost-to-go is the straight distance (within the octile error).
    assert f.geodesic_distance_m(x, y) == pytest.approx(math.dist((x, y), info["goal"]), rel=0.09)


def test_deterministic_and_rebuilt_for_each_random_workspace() -> None:
    a = KnownMapObservation(gym.make("HVFF-Random-v0"))
    b = KnownMapObservation(gym.make("HVFF-Random-v0"))
    windows = []
    for seed in (3, 4):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        np.testing.assert_array_equal(oa, ob)
        for _ in range(20):
            act = np.array([0.5, 0.55], dtype=np.float32)
            oa, *_ = a.step(act)
            ob, *_ = b.step(act)
            np.testing.assert_array_equal(oa, ob)
        windows.append(oa[BASE:])
        assert a.unwrapped.known_map is a._features.known_map  # type: ignore[union-attr]
    assert not np.array_equal(windows[0], windows[1])


def test_bad_config_is_refused_with_the_valid_choices() -> None:
    with pytest.raises(ValueError, match="odd int"):
        KnownMapObservationConfig(window_cells=4)
    with pytest.raises(ValueError, match="distinct names from"):
        KnownMapObservationConfig(channels=("costs",))
    with pytest.raises(ValueError, match="valid keys"):
        KnownMapObservationConfig.from_dict({"window": 3})
    cfg = KnownMapObservationConfig(window_cells=5, channels=("obstacles", "cost"))
    assert KnownMapObservationConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(TypeError, match="navigation env"):
        KnownMapObservation(gym.make("CartPole-v1"))


def test_the_compiled_observation_is_bitwise_the_plain_one() -> None:
    # NavigationEnv._observe calls vector_kernels.observe_row; sensor_observation is the plain
    # Python form it must equal, clipping (speed, turn rate, distance beyond 1) included.
    from hvff_gym.envs.observations import sensor_observation
    from hvff_gym.envs.vector_kernels import observe_row

    rng = np.random.default_rng(11)
    inv_range, v_max, omega_max = 1.0 / 5.0, 0.5, 1.875
    for _ in range(500):
        ranges = rng.uniform(0.0, 5.0, size=24)
        x, y, gx, gy = rng.uniform(0.0, 16.0, size=4).tolist()
        heading = float(rng.uniform(-math.pi, math.pi))
        v, w = (rng.uniform(-1.5, 1.5, size=2) * (v_max, omega_max)).tolist()
        distance = math.hypot(gx - x, gy - y)
        inv_diag = float(rng.choice([1.0 / 22.6, 1.0 / 8.0]))  # 1/8: the distance clips
        expected = sensor_observation(
            ranges * inv_range,
            distance * inv_diag,
            math.atan2(gy - y, gx - x) - heading,
            v / v_max,
            w / omega_max,
        )
        got = np.empty(29, dtype=np.float32)
        observe_row(
            ranges, x, y, heading, v, w, gx, gy, distance, inv_diag, inv_range, v_max,
            omega_max, got,
        )  # fmt: skip
        assert got.tobytes() == expected.tobytes()


# ------------------------------------------------------------------------------ sensed map


def _sensed_drive(
    ws_name: str = "SPSet05", steps: int = 250, force_search: bool = False
) -> tuple[list[np.ndarray], list[int], int]:
    """Drive the oracle on ``ws_name`` with every obstacle hidden; the sensed window and
    the sensed cell count per step, and the searches run."""
    from hvff_gym.envs.observations import SensedMapFeatures
    from hvff_gym.policies.oracle import PathFollowerPolicy

    ws = hvff_gym.load_workspace(ws_name)
    env = gym.make("HVFF-Custom-v0", workspace=ws.with_map_hidden())
    obs, info = env.reset(seed=0)
    km = env.unwrapped.known_map
    assert km.obstacles == ()  # the map is hidden
    oracle = PathFollowerPolicy(km, env.unwrapped.workspace)
    oracle.reset(obs, info)
    cfg = KnownMapObservationConfig(channels=("cost", "obstacles"), map_source="sensed")
    f = SensedMapFeatures(km, info["goal"], cfg)
    windows: list[np.ndarray] = []
    counts: list[int] = []
    for _ in range(steps):
        f.update(obs, info["pose"])
        if force_search:
            f._search()
        windows.append(f.features(info["pose"]))
        counts.append(f.sensed_cells)
        obs, _, terminated, truncated, info = env.step(oracle.act(obs, info))
        if terminated or truncated:
            break
    return windows, counts, f.searches


@pytest.mark.slow
def test_the_sensed_window_shows_an_empty_field_until_a_ray_hits() -> None:
    from hvff_gym.envs.observations import SensedMapFeatures
    from hvff_gym.workspace import GoalPoint, Obstacle, StartPose, Workspace

    # A wall across the way, 8 m ahead of a start 5 m and more from the field's walls (the
    # sensor reaches 4 m); the wall is unknown, so the known map holds nothing.
    ws = Workspace(
        name="wall-ahead",
        description="one unknown wall across the way",
        size_m=(20.0, 20.0),
        robot_diameter_m=0.5,
        start=StartPose(10.0, 5.0, 90.0),
        goal=GoalPoint(10.0, 17.0),
        obstacles=(Obstacle(((6.0, 13.0), (14.0, 13.0), (14.0, 13.4), (6.0, 13.4)), False),),
    )
    env = gym.make("HVFF-Custom-v0", workspace=ws)
    obs, info = env.reset(seed=0)
    km = env.unwrapped.known_map
    assert km.obstacles == ()
    cfg = KnownMapObservationConfig(channels=("cost", "obstacles"), map_source="sensed")
    f = SensedMapFeatures(km, info["goal"], cfg)
    empty = SensedMapFeatures(km, info["goal"], cfg)  # never updated: the empty field
    seen_at = None
    for k in range(400):
        f.update(obs, info["pose"])
        window = f.features(info["pose"])
        y = info["pose"][1]
        if 13.0 - y > km.sensor.max_range_m + 0.5:  # the wall out of reach: nothing sensed
            assert f.sensed_cells == 0
            assert window.tobytes() == empty.features(info["pose"]).tobytes()
        elif seen_at is None and f.sensed_cells:
            seen_at = k
            assert 13.0 - y <= km.sensor.max_range_m + 0.5
        obs, _, terminated, truncated, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
        if terminated or truncated or y > 11.5:
            break
    assert seen_at is not None and f.searches > 1
    assert window.tobytes() != empty.features(info["pose"]).tobytes()
    # Straight behind the wall lies farther than around it: the window's cost says so.
    here = f.geodesic_distance_m(10.0, 12.0)
    assert here > empty.geodesic_distance_m(10.0, 12.0) + 1.0


def test_the_sensed_window_reads_no_obstacle_of_the_known_map() -> None:
    from hvff_gym.envs.observations import SensedMapFeatures

    ws = hvff_gym.load_workspace("SPSet05")
    env = gym.make("HVFF-Custom-v0", workspace=ws)  # every obstacle known
    obs, info = env.reset(seed=0)
    km = env.unwrapped.known_map
    assert km.obstacles
    cfg = KnownMapObservationConfig(map_source="sensed")
    full = SensedMapFeatures(km, info["goal"], cfg)
    bare = SensedMapFeatures(dataclasses.replace(km, obstacles=()), info["goal"], cfg)
    for _ in range(100):
        full.update(obs, info["pose"])
        bare.update(obs, info["pose"])
        assert full.features(info["pose"]).tobytes() == bare.features(info["pose"]).tobytes()
        obs, *_, info = env.step(np.array([0.7, 0.5], dtype=np.float32))


@pytest.mark.slow
def test_the_lazy_search_gives_the_windows_of_a_search_every_step() -> None:
    lazy, counts, searches = _sensed_drive()
    eager, _, eager_searches = _sensed_drive(force_search=True)
    assert len(lazy) == len(eager) and counts[-1] > 0
    assert searches < 0.8 * eager_searches  # searches skipped (167 of 251 run, measured)
    for a, b in zip(lazy, eager, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-5)


def test_the_sensed_window_is_deterministic() -> None:
    a, ca, _ = _sensed_drive(steps=120)
    b, cb, _ = _sensed_drive(steps=120)
    assert ca == cb
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))


def test_map_source_round_trips_and_is_written_only_when_sensed() -> None:
    known = KnownMapObservationConfig()
    assert "map_source" not in known.to_dict()  # the layouts written before it, unchanged
    sensed = KnownMapObservationConfig(map_source="sensed")
    assert sensed.to_dict()["map_source"] == "sensed"
    assert KnownMapObservationConfig.from_dict(sensed.to_dict()) == sensed
    assert KnownMapObservationConfig.from_dict(known.to_dict()) == known
    with pytest.raises(ValueError, match="map_source must be one of"):
        KnownMapObservationConfig(map_source="lidar")  # type: ignore[arg-type]


def test_the_wrapper_builds_the_sensed_map_step_by_step() -> None:
    ws = hvff_gym.load_workspace("SPSet05").with_map_hidden()
    env = KnownMapObservation(gym.make("HVFF-Custom-v0", workspace=ws), map_source="sensed")
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(np.array([0.6, 0.6], dtype=np.float32))
    assert env._features is not None and env._features.sensed_cells > 0


def test_known_plus_sensed_starts_from_the_known_map_and_adds_what_is_sensed() -> None:
    from hvff_gym.envs.observations import SensedMapFeatures, features_for

    ws = hvff_gym.load_workspace("SPSet05")
    env = gym.make("HVFF-Custom-v0", workspace=ws)  # every obstacle known
    obs, info = env.reset(seed=0)
    km = env.unwrapped.known_map
    cfg = KnownMapObservationConfig(map_source="known+sensed")
    both = SensedMapFeatures(km, info["goal"], cfg)
    bare = SensedMapFeatures(km, info["goal"], dataclasses.replace(cfg, map_source="sensed"))
    known = KnownMapFeatures(km, info["goal"], KnownMapObservationConfig())
    x, y = ws.start.x, ws.start.y
    # Before any scan, the known obstacles already lengthen the way (the bare field's is
    # the straight line); the known map's own search agrees within a grid cell or two.
    assert both.geodesic_distance_m(x, y) > bare.geodesic_distance_m(x, y) + 1.0
    assert abs(both.geodesic_distance_m(x, y) - known.geodesic_distance_m(x, y)) < 0.5
    # The same cells sensed in both; the known map leaves fewer cells free.
    for _ in range(60):
        both.update(obs, info["pose"])
        bare.update(obs, info["pose"])
        obs, *_, info = env.step(np.array([0.7, 0.5], dtype=np.float32))
    assert bare.sensed_cells > 0
    free_both = both._walls_free & ~both.blocked
    free_bare = bare._walls_free & ~bare.blocked
    assert (free_both <= free_bare).all() and free_both.sum() < free_bare.sum()
    assert (both.sensed == bare.sensed).all()  # the same scans, the same cells sensed
    assert features_for(both, km, info["goal"], cfg) is not both  # new episode, new grid
