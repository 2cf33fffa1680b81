"""DWA: the dynamic window is the drive's, chosen arcs are admissible, dwa-global's carrot."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.dwa import CarrotParams, DWAGlobalPolicy, DWAParams, DWAPolicy
from hvff_gym.policies.dwa.window import (
    arc_pose,
    free_arc_length,
    stopping_distance_m,
    window_samples,
)
from hvff_gym.policies.rollout import Step, rollout


def make(name: str, **kwargs: Any) -> gym.Env:
    return gym.make(f"HVFF-{name}-v0", **kwargs)


def nav(env: gym.Env) -> NavigationEnv:
    inner = env.unwrapped
    assert isinstance(inner, NavigationEnv)
    return inner


# ---------------------------------------------------------------------- the window


def test_window_samples_are_the_wheel_box_of_one_control_step() -> None:
    reach, v_max, base = 0.1, 0.5, 0.5
    v, omega, ok = window_samples(0.2, 0.4, reach, v_max, base, 15)
    left, right = v - 0.5 * base * omega, v + 0.5 * base * omega
    assert ok.sum() > 50
    assert np.all(np.abs(left[ok] - 0.2) <= reach + 1e-9)
    assert np.all(np.abs(right[ok] - 0.4) <= reach + 1e-9)
    # Everything reachable in the bounding rectangle is sampled: the corners are not.
    assert not ok[0, 0] and not ok[-1, -1]
    # The current command and the full-acceleration extremes are samples.
    assert np.any(ok & np.isclose(left, 0.2) & np.isclose(right, 0.4))
    assert np.any(ok & np.isclose(left, 0.3) & np.isclose(right, 0.5))
    # At the limit: nothing beyond v_max, and v >= 0 from rest (standing still is a sample).
    v, omega, ok = window_samples(0.5, 0.5, reach, v_max, base, 15)
    left, right = v - 0.5 * base * omega, v + 0.5 * base * omega
    assert np.all(np.maximum(np.abs(left), np.abs(right))[ok] <= v_max + 1e-9)
    assert np.any(ok & np.isclose(v, 0.5) & np.isclose(omega, 0.0))
    v, omega, ok = window_samples(0.0, 0.0, reach, v_max, base, 15)
    assert np.all(v[ok] >= 0.0) and np.any(ok & (v == 0.0) & (omega == 0.0))
    assert np.any(ok & (v == 0.0) & np.isclose(omega, 2 * reach / base))  # turn on the spot


def test_free_arc_length_matches_a_brute_force_walk_along_the_arc() -> None:
    rng = np.random.default_rng(3)
    radius = 0.3
    pts = rng.uniform(-2.0, 2.0, size=(25, 2))
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > radius + 0.01]  # none overlapping at start
    v = np.array([0.5, 0.5, 0.5, 0.3, 0.2, 0.4])
    omega = np.array([0.0, 0.8, -0.8, 2.0, -1.5, 1e-12])
    free = free_arc_length(v, omega, pts, radius)
    t = np.linspace(0.0, 20.0, 40001)
    for k in range(v.shape[0]):
        x, y, _ = arc_pose(np.full_like(t, v[k]), np.full_like(t, omega[k]), t)
        s = v[k] * t
        if abs(omega[k]) > 1e-9:
            keep = s <= 2 * math.pi * v[k] / abs(omega[k])  # once round the circle
            x, y, s = x[keep], y[keep], s[keep]
        d = np.hypot(x[:, None] - pts[None, :, 0], y[:, None] - pts[None, :, 1]).min(axis=1)
        touching = np.nonzero(d <= radius)[0]
        expected = s[touching[0]] if touching.size else math.inf
        if math.isinf(expected):
            assert math.isinf(free[k]) or free[k] > s[-1] - 1e-3
        else:
            assert free[k] == pytest.approx(expected, abs=2e-3)


def test_free_arc_length_of_an_overlapping_point_blocks_only_toward_it() -> None:
    ahead = np.array([[0.2, 0.0]])
    behind = np.array([[-0.2, 0.0]])
    v, omega = np.array([0.3]), np.array([0.0])
    assert free_arc_length(v, omega, ahead, 0.3)[0] == 0.0
    assert math.isinf(free_arc_length(v, omega, behind, 0.3)[0])


def test_stopping_distance_keeps_the_curvature() -> None:
    # Straight at 0.4 m/s, a = 1: hold 0.1 s (0.04 m), then v^2 / (2a) = 0.08 m.
    assert stopping_distance_m(np.array(0.4), np.array(0.4), 1.0, 0.1) == pytest.approx(0.12)
    # On an arc the faster wheel (0.5 m/s) sets the stop time: 0.3 * 0.5 / 2 = 0.075 m.
    assert stopping_distance_m(np.array(0.3), np.array(0.5), 1.0, 0.0) == pytest.approx(0.075)


# ---------------------------------------------------------------------- whole episodes


@pytest.mark.parametrize(("cls", "name"), [(DWAPolicy, "SPSet01"), (DWAGlobalPolicy, "Fig2-UTrap")])
def test_every_command_of_an_episode_lies_in_the_dynamic_window(
    cls: type[DWAPolicy], name: str
) -> None:
    env = make(name)
    world = nav(env).world
    pol = cls.from_env(env)
    drive = pol.known_map.drive
    reach = drive.max_wheel_accel_mps2 * drive.control_dt_s
    base = pol.known_map.robot_diameter_m
    tracked: list[tuple[tuple[float, float], tuple[float, float]]] = []

    def on_step(step: Step) -> None:
        tracked.append((pol.wheel_speeds_mps, world.wheel_speeds_mps))

    run = rollout(env, pol, seed=0, on_step=on_step, max_steps=600)
    # dwa-global reaches the goal; dwa stalls beside an obstacle on SPSet01 (a finding).
    assert run.success == (cls is DWAGlobalPolicy)
    wheels = np.vstack([[0.0, 0.0], run.actions.astype(np.float64) * drive.max_wheel_speed_mps])
    step = np.abs(np.diff(wheels, axis=0))
    # Within a dt of the previous command, per wheel (float32 actions: 1e-7 of v_max)...
    assert step.max() <= reach + 1e-7
    assert step.max() >= reach - 1e-7  # ...and the search does use the full window
    assert np.abs(wheels).max() <= drive.max_wheel_speed_mps + 1e-9
    v = wheels.sum(axis=1) / 2
    omega = (wheels[:, 1] - wheels[:, 0]) / base
    assert np.abs(np.diff(v)).max() <= reach + 1e-7
    assert np.abs(np.diff(omega)).max() <= 2 * reach / base + 1e-6
    # The window's centre, the policy's own last command, is the drive's real wheel speed.
    for mine, real in tracked:
        assert mine == pytest.approx(real, abs=1e-6)


def test_the_chosen_arc_is_admissible_at_every_step() -> None:
    env = make("SPSet08")
    pol = DWAGlobalPolicy.from_env(env)  # it keeps moving; dwa stands still in SPSet08
    radius = pol.known_map.robot_radius_m + pol.params.collision_margin_m
    checked = 0
    brakes = 0

    def on_step(step: Step) -> None:
        nonlocal checked
        nonlocal brakes
        st = pol.state
        assert st is not None
        if st.chosen < 0:
            # Nothing admissible (an obstacle seen late, between rays): the hardest brake
            # the window allows, the slowest reachable sample.
            assert not st.admissible.any()
            v_cmd = 0.5 * (st.command_mps[0] + st.command_mps[1])
            assert v_cmd == pytest.approx(st.v_mps[st.reachable].min(), abs=1e-6)
            brakes += 1
            return
        i = st.chosen
        assert st.admissible[i] and st.reachable[i]
        v, omega = float(st.v_mps[i]), float(st.omega_rad_s[i])
        if v <= 1e-12:
            return  # turning on the spot: always admissible
        assert st.stop_m[i] <= st.free_m[i]
        # Walk the arc up to the stopping distance: the disc touches no hit point of the
        # scan the decision was made on (recorded by the wrapped act below).
        t = np.linspace(0.0, float(st.stop_m[i]) / v, 60)
        ax, ay, _ = arc_pose(np.full_like(t, v), np.full_like(t, omega), t)
        pts = hits[-1]
        if pts.shape[0]:
            d = np.hypot(ax[:, None] - pts[None, :, 0], ay[:, None] - pts[None, :, 1])
            assert d.min() >= radius - 1e-9
        checked += 1

    hits: list[np.ndarray] = []
    original_act = pol.act

    def act(observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        r = pol.ranges_m(observation)
        hit = r < pol.max_range_m - 1e-9
        a = pol.ray_angles_rad[hit]
        hits.append(np.stack((r[hit] * np.cos(a), r[hit] * np.sin(a)), axis=1))
        return original_act(observation, info)

    pol.act = act  # type: ignore[method-assign]
    rollout(env, pol, seed=2, max_steps=300, on_step=on_step)
    assert checked > 150 and brakes <= 10, (checked, brakes)


def test_dwa_global_follows_the_known_path_out_of_the_u_where_dwa_is_trapped() -> None:
    env = make("Fig2-UTrap")
    trapped = rollout(env, DWAPolicy.from_env(env), seed=0, max_steps=500)
    # dwa drives into the U (inner walls x 6.5-9.5, y < 9.2) toward the goal and stays.
    x, y = trapped.poses[-1, :2]
    assert not trapped.success and 6.5 < x < 9.5 and 6.0 < y < 9.2
    assert np.all(trapped.poses[-100:, 1] < 9.2)
    pol = DWAGlobalPolicy.from_env(env)
    run = rollout(env, pol, seed=0)
    assert run.success and run.steps < 500
    assert pol.path is not None
    # It goes round the U: past its side walls (x < 6.2 or x > 9.8) at the U's depth.
    mid = (run.poses[:, 1] > 7.0) & (run.poses[:, 1] < 9.5)
    assert np.all((run.poses[mid, 0] < 6.2) | (run.poses[mid, 0] > 9.8))


def test_dwa_global_without_a_known_path_aims_at_the_goal() -> None:
    env = make("Fig2-UTrap")
    obs, info = env.reset(seed=0)
    pol = DWAGlobalPolicy.from_env(env)
    pol.reset(obs, info)
    assert pol.path is not None
    assert pol.heading_target(obs, info) != info["goal"]
    pol.path = None
    assert pol.heading_target(obs, info) == info["goal"]


def test_same_seed_same_actions_bitwise() -> None:
    for cls in (DWAPolicy, DWAGlobalPolicy):
        env = make("SPSet05")
        a = rollout(env, cls.from_env(env), seed=4, max_steps=150)
        b = rollout(env, cls.from_env(env), seed=4, max_steps=150)
        assert a.actions.tobytes() == b.actions.tobytes()
        assert a.poses.tobytes() == b.poses.tobytes()


# ---------------------------------------------------------------------- params and API


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"velocity_samples": 14}, "odd"),
        ({"velocity_samples": 1}, ">= 3"),
        ({"velocity_samples": 15.0}, "int"),
        ({"heading_weight": -1.0}, "heading_weight"),
        ({"clearance_cap_m": 0.0}, "clearance_cap_m"),
        ({"collision_margin_m": math.nan}, "collision_margin_m"),
        ({"heading_weight": 0.0, "clearance_weight": 0.0, "velocity_weight": 0.0}, "all 0"),
        ({"smoothing_cells": -1}, "smoothing_cells"),
    ],
)
def test_params_are_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        DWAParams(**kwargs)


def test_carrot_params_and_param_types_are_validated() -> None:
    with pytest.raises(ValueError, match="search_window_m"):
        CarrotParams(lookahead_m=2.0, search_window_m=0.9)
    with pytest.raises(ValueError, match="lookahead_m"):
        CarrotParams(lookahead_m=0.0)
    env = make("SPSet01")
    with pytest.raises(TypeError, match="DWAParams"):
        DWAPolicy.from_env(env, params={"heading_weight": 1.0})
    with pytest.raises(TypeError, match="CarrotParams"):
        DWAGlobalPolicy.from_env(env, carrot={"lookahead_m": 1.0})


def test_registered_and_drawn() -> None:
    assert SCRIPTED_POLICIES["dwa"] is DWAPolicy
    assert SCRIPTED_POLICIES["dwa-global"] is DWAGlobalPolicy
    env = make("Fig2-UTrap", render_mode="rgb_array")
    pol = DWAGlobalPolicy.from_env(env)
    nav(env).add_overlay(pol.draw)
    run = rollout(env, pol, seed=0, max_steps=5)
    frame = env.render()
    assert run.steps == 5 and pol.state is not None
    assert isinstance(frame, np.ndarray)
    # The overlay draws the chosen arc in blue (0, 114, 178).
    assert np.any(np.all(frame == (0, 114, 178), axis=-1))
