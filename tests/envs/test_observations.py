"""hvff_gym.envs.observations: the known-map windows (shape, bounds, meaning, determinism)."""

from __future__ import annotations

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
