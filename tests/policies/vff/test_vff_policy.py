"""VFFPolicy: forces (Models 20-27), steering, the HVFF hooks, and behaviour in the workspaces."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies.base import Info
from hvff_gym.policies.rollout import rollout
from hvff_gym.policies.vff import VFFParams, VFFPolicy

TRAPS = [
    "SPSet05",
    "SPSet06",
    "SPSet07",
    "SPSet08",
    "Fig2-UTrap",
    "Fig3a-Star",
    "Fig3b-TouchingPair",
]


def make(name: str, **kwargs: Any) -> gym.Env:
    return gym.make(f"HVFF-{name}-v0", start_jitter_m=0.0, heading_jitter_deg=0.0, **kwargs)


def nav(env: gym.Env) -> NavigationEnv:
    inner = env.unwrapped
    assert isinstance(inner, NavigationEnv)
    return inner


def policy(params: VFFParams | None = None) -> VFFPolicy:
    return VFFPolicy.from_env(make("SPSet01"), params=params)


def run_episode(
    env: gym.Env, pol: VFFPolicy, seed: int = 0
) -> tuple[np.ndarray, list[np.ndarray], Info, bool]:
    """Positions (T+1, 2), actions, last info and whether the episode terminated."""
    run = rollout(env, pol, seed=seed)
    return run.poses[:, :2], list(run.actions), run.info, run.terminated


# ---------------------------------------------------------------------- forces


def test_repulsion_of_one_cell_is_hand_computed() -> None:
    pol = policy(VFFParams(repulsion_gain_m2=0.002))
    # Cell 0.5 m away at (0.3, 0.4) from the robot, certainty 15:
    # |F| = 0.002 * 15 / 0.5^2 = 0.12, along (-0.6, -0.8).
    fx, fy = pol.repulsion(1.0, 1.0, 0.0, np.array([[1.3, 1.4]]), np.array([15.0]))
    assert (fx, fy) == pytest.approx((-0.072, -0.096), rel=1e-12)


def test_repulsion_falls_with_the_inverse_square_and_sums_over_cells() -> None:
    pol = policy()
    near = pol.repulsion(0.0, 0.0, 0.0, np.array([[0.0, 0.5]]), np.array([10.0]))
    far = pol.repulsion(0.0, 0.0, 0.0, np.array([[0.0, 1.0]]), np.array([10.0]))
    assert near[0] == pytest.approx(0.0, abs=1e-15) and near[1] < 0.0
    assert near[1] / far[1] == pytest.approx(4.0, rel=1e-12)
    both = pol.repulsion(0.0, 0.0, 0.0, np.array([[0.0, 0.5], [0.0, 1.0]]), np.array([10.0, 10.0]))
    assert both[1] == pytest.approx(near[1] + far[1], rel=1e-12)
    opposite = pol.repulsion(
        0.0, 0.0, 0.0, np.array([[0.0, 0.5], [0.0, -0.5]]), np.array([10.0, 10.0])
    )
    assert opposite == pytest.approx((0.0, 0.0), abs=1e-15)
    assert pol.repulsion(0.0, 0.0, 0.0, np.zeros((0, 2)), np.zeros(0)) == (0.0, 0.0)


def test_paper_repulsion_weights_cells_by_rel_angle() -> None:
    k = 0.001
    pol = policy(VFFParams(repulsion="paper", paper_repulsion_gain_m3=k))
    heading = math.pi / 2  # facing +y
    ahead = pol.repulsion(0.0, 0.0, heading, np.array([[0.0, 0.5]]), np.array([15.0]))
    side = pol.repulsion(0.0, 0.0, heading, np.array([[0.5, 0.0]]), np.array([15.0]))
    behind = pol.repulsion(0.0, 0.0, heading, np.array([[0.0, -0.5]]), np.array([15.0]))
    # Model 24 with Model 22's 1/3: k * rel_angle * c / d^3.
    assert ahead == pytest.approx((0.0, -k * math.pi * 15 / 0.125), abs=1e-12)
    assert side == pytest.approx((-k * math.pi / 2 * 15 / 0.125, 0.0), abs=1e-12)
    assert behind == pytest.approx((0.0, 0.0), abs=1e-12)


def test_attraction_is_f_ct_times_the_unit_vector_to_the_target() -> None:
    assert policy().attraction(1.0, 1.0, (4.0, 5.0)) == pytest.approx((0.6, 0.8))
    strong = policy(VFFParams(attraction_gain=2.5))
    assert strong.attraction(1.0, 1.0, (1.0, -9.0)) == pytest.approx((0.0, -2.5))
    assert policy().attraction(3.0, 3.0, (3.0, 3.0)) == (0.0, 0.0)


def test_act_sums_window_cells_into_the_resultant_and_steers_toward_it() -> None:
    env = make("SPSet01")
    pol = VFFPolicy.from_env(env)
    run = rollout(env, pol, seed=0, max_steps=40)  # up to the first obstacles: a full window
    assert run.steps == 40 and not run.terminated
    obs, info = run.observation, run.info
    action = pol.act(obs, info)
    st = pol.state
    assert st is not None
    x, y, heading = info["pose"]
    assert st.position == (x, y) and st.target == info["goal"]
    row0, row1, col0, col1 = st.window
    assert (row1 - row0, col1 - col0) == (33, 33)
    rows, cols = np.nonzero(pol.grid.values[row0:row1, col0:col1])
    assert rows.size > 0
    cells = np.stack(((cols + col0 + 0.5) * 0.1, (rows + row0 + 0.5) * 0.1), axis=1)
    certainty = pol.grid.values[row0:row1, col0:col1][rows, cols].astype(float)
    assert st.repulsion == pytest.approx(pol.repulsion(x, y, heading, cells, certainty))
    assert st.attraction == pytest.approx(pol.attraction(x, y, info["goal"]))
    assert st.resultant == pytest.approx(np.add(st.attraction, st.repulsion))
    error = math.atan2(st.resultant[1], st.resultant[0]) - heading
    assert st.heading_error_rad == pytest.approx(math.atan2(math.sin(error), math.cos(error)))
    # Turning toward the resultant: the right wheel is faster for a left (positive) error.
    assert np.sign(action[1] - action[0]) == np.sign(st.heading_error_rad)


def test_steering_turns_on_the_spot_behind_and_stops_before_obstacles() -> None:
    pol = policy(VFFParams(turn_gain_per_s=2.0, stop_distance_m=0.05, slow_distance_m=0.8))
    v_max = pol.known_map.drive.max_wheel_speed_mps
    assert pol._steer(0.0, math.inf) == (v_max, 0.0)
    forward, turn = pol._steer(math.radians(120), math.inf)
    assert forward == 0.0 and turn == pytest.approx(pol.known_map.max_turn_rate_rad_s)
    assert pol._steer(0.0, 0.05)[0] == 0.0
    assert pol._steer(0.0, 0.425)[0] == pytest.approx(0.5 * v_max)
    assert pol._steer(math.radians(60), math.inf)[0] == pytest.approx(0.5 * v_max)


# ---------------------------------------------------------------------- API


def test_from_env_name_and_params_validation() -> None:
    pol = policy()
    assert pol.name == "vff" and pol.params == VFFParams() and pol.state is None
    with pytest.raises(ValueError, match=r"window_cells must be odd.*got 32; use 33"):
        VFFParams(window_cells=32)
    with pytest.raises(ValueError, match="repulsion must be 'constant' or 'paper', got 'x'"):
        VFFParams(repulsion="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="repulsion_gain_m2 must be a finite number >= 0"):
        VFFParams(repulsion_gain_m2=math.nan)
    with pytest.raises(ValueError, match="slow_distance_m"):
        VFFParams(stop_distance_m=1.0, slow_distance_m=0.5)
    with pytest.raises(TypeError, match="must be a VFFParams"):
        VFFPolicy(pol.known_map, params={"cell_m": 0.1})  # type: ignore[arg-type]


class _Forbidden(tuple):
    """Stands in for the known obstacles; any read fails the test."""

    def __iter__(self) -> Any:
        raise AssertionError("VFF read known_map.obstacles")

    def __len__(self) -> int:
        raise AssertionError("VFF read known_map.obstacles")

    def __getitem__(self, item: Any) -> Any:
        raise AssertionError("VFF read known_map.obstacles")


def test_vff_does_not_read_the_known_obstacles() -> None:
    env = make("SPSet01")
    obs, info = env.reset(seed=0)
    blind = dataclasses.replace(nav(env).known_map, obstacles=_Forbidden())
    pol, ref = VFFPolicy(blind), VFFPolicy.from_env(env)
    pol.reset(obs, info)
    ref.reset(obs, info)
    for _ in range(50):
        action = pol.act(obs, info)
        np.testing.assert_array_equal(action, ref.act(obs, info))
        obs, *_, info = env.step(action)


def test_hooks_set_the_target_and_add_repulsive_sources() -> None:
    class Shifted(VFFPolicy):
        def current_target(self, observation: np.ndarray, info: Info) -> tuple[float, float]:
            return (1.0, 15.0)

        def extra_sources(
            self, x: float, y: float, heading_rad: float
        ) -> tuple[np.ndarray, np.ndarray]:
            return np.array([[x + 0.5, y]]), np.array([20.0])

    env = make("SPSet01")
    obs, info = env.reset(seed=0)
    params = VFFParams(repulsion_gain_m2=0.002)
    plain, hooked = VFFPolicy.from_env(env, params=params), Shifted.from_env(env, params=params)
    for p in (plain, hooked):
        p.reset(obs, info)
        p.act(obs, info)
    assert plain.state is not None and hooked.state is not None
    assert hooked.state.target == (1.0, 15.0)
    x, y, _ = info["pose"]
    assert hooked.state.attraction == pytest.approx(hooked.attraction(x, y, (1.0, 15.0)))
    push = 0.002 * 20.0 / 0.25  # the extra source 0.5 m to the robot's +x side
    assert hooked.state.repulsion == pytest.approx(
        (plain.state.repulsion[0] - push, plain.state.repulsion[1])
    )


def test_same_seed_gives_the_same_actions_bitwise() -> None:
    env = gym.make("HVFF-SPSet01-v0", max_episode_steps=300)
    runs = [run_episode(env, VFFPolicy.from_env(env), seed=4) for _ in range(2)]
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(np.asarray(runs[0][1]), np.asarray(runs[1][1]))


def test_draw_shows_the_grid_window_target_and_forces() -> None:
    env = make("SPSet01", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    pol = VFFPolicy.from_env(env)
    pol.reset(obs, info)
    nav(env).add_overlay(pol.draw)
    before = np.asarray(env.render())  # no state yet: draws nothing
    nav(env).remove_overlay(pol.draw)
    np.testing.assert_array_equal(before, np.asarray(env.render()))
    assert rollout(env, pol, seed=0, max_steps=40).steps == 40
    plain = np.asarray(env.render())
    nav(env).add_overlay(pol.draw)
    drawn = np.asarray(env.render())
    assert drawn.shape == plain.shape
    changed = np.any(drawn != plain, axis=2)
    assert changed.sum() > 500  # window outline alone is ~4 x 100 px


# ---------------------------------------------------------------------- behaviour


def test_reaches_the_goal_on_spset01_without_collision() -> None:
    env = make("SPSet01")
    _, _, info, terminated = run_episode(env, VFFPolicy.from_env(env))
    assert terminated and info["is_success"]
    assert info["collisions"] == 0


@pytest.mark.parametrize("name", TRAPS)
def test_is_trapped_by_the_concave_obstacle(name: str) -> None:
    env = make(name)
    positions, _, info, terminated = run_episode(env, VFFPolicy.from_env(env))
    assert not terminated, f"{name}: episode ended early ({info})"
    assert info["collisions"] == 0
    assert info["distance_to_goal"] > 2.0
    last = positions[-300:]
    spread = np.hypot(*(last - last.mean(axis=0)).T).max()
    assert spread < 1.5, f"{name}: not trapped, the last 300 positions spread {spread:.2f} m"
