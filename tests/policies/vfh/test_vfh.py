"""VFH+: the four stages (hysteresis, enlargement, trajectory mask, valleys and cost), the
policy in a workspace, parameters and determinism."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.rollout import rollout
from hvff_gym.policies.vff import GridSteeringParams, VFFParams
from hvff_gym.policies.vfh import VFHPlusParams, VFHPlusPolicy
from hvff_gym.policies.vfh.histogram import (
    binary_histogram,
    candidate_directions,
    masked_histogram,
    primary_histogram,
    sector_distance,
    select_direction,
    turning_limits,
    valleys,
)

N = 72


def test_binary_histogram_has_hysteresis() -> None:
    primary = np.array([50.0, 50.0, 150.0, 150.0, 250.0, 250.0])
    previous = np.array([False, True, False, True, False, True])
    out = binary_histogram(primary, previous, 100.0, 200.0)
    # Below tau_low free, above tau_high blocked, in between the previous value is kept.
    assert out.tolist() == [False, False, False, True, True, True]


def test_primary_histogram_enlarges_a_cell_by_arcsin_of_the_enlarged_radius() -> None:
    # One cell of certainty 3 at 1 m straight along +y (sector 18 of 72).
    d, r = 1.0, 0.35
    hp = primary_histogram(np.array([0.0]), np.array([d]), np.array([3.0]), N, r, 5.0, 1.6)
    gamma = math.degrees(math.asin(r / d))  # 20.5 deg: sectors 18 +- 4 (20 deg)
    covered = np.nonzero(hp)[0]
    assert covered.tolist() == list(range(18 - int(gamma // 5), 18 + int(gamma // 5) + 1))
    b = 4.0 / 1.6**2
    assert hp[18] == pytest.approx(9.0 * (5.0 - b * d * d))
    # At the window's rim a cell weighs c^2 (a - b d_max^2 = 1); beyond it, nothing.
    rim = primary_histogram(np.array([1.6]), np.array([0.0]), np.array([3.0]), N, r, 5.0, 1.6)
    assert rim[0] == pytest.approx(9.0)
    far = primary_histogram(np.array([1.7]), np.array([0.0]), np.array([3.0]), N, r, 5.0, 1.6)
    assert not far.any()


def test_mask_blocks_directions_behind_an_obstacle_the_robot_cannot_turn_around() -> None:
    # Heading +x at speed: trajectory circles of radius 0.5 m to the right and left. A cell
    # at (0.3, -0.6) lies within r + r_rs of the right circle's centre (0, -0.5).
    heading = 0.0
    cell_x, cell_y = np.array([0.3]), np.array([-0.6])
    phi_r, phi_l = turning_limits(heading, cell_x, cell_y, 0.5, 0.35)
    assert phi_r == pytest.approx(math.atan2(-0.6, 0.3))
    assert phi_l == math.pi
    free = np.zeros(N, dtype=bool)
    masked = masked_histogram(free, heading, phi_r, phi_l)
    # Directions right of the obstacle's -63.4 deg (-70 and -90 deg: sectors 58 and 54)
    # are masked though free in the binary histogram; -60 deg (sector 60), straight ahead
    # and all of the left side stay free.
    assert masked[54] and masked[58]
    assert not masked[60] and not masked[0] and not masked[18] and not masked[36]
    # Standing still (radius 0) the robot can turn on the spot: the same cell masks nothing.
    phi_r0, phi_l0 = turning_limits(heading, cell_x, cell_y, 0.0, 0.35)
    assert not masked_histogram(free, heading, phi_r0, phi_l0).any()
    # A cell the right circle does not reach blocks nothing either.
    far = turning_limits(heading, np.array([0.3]), np.array([-2.0]), 0.5, 0.35)
    assert far == (-math.pi, math.pi)


def test_valleys_and_candidates_follow_the_wide_and_narrow_rule() -> None:
    blocked = np.ones(N, dtype=bool)
    blocked[10:40] = False  # a wide valley of 30 sectors (> s_max = 16)
    blocked[50:56] = False  # a narrow one of 6
    assert valleys(blocked) == [(10, 30), (50, 6)]
    cands = candidate_directions(blocked, 25.0, 16)
    # Wide: k_r + s_max/2 = 18, k_l - s_max/2 = 31, and the target 25 between them;
    # narrow: its centre (50 + 55) / 2.
    assert sorted(cands.tolist()) == [18.0, 25.0, 31.0, 52.5]
    # A target outside the wide valley's inner span is not a candidate.
    assert 5.0 not in candidate_directions(blocked, 5.0, 16).tolist()
    # A valley across sector 0 is one valley.
    wrap = np.ones(N, dtype=bool)
    wrap[:5] = False
    wrap[-5:] = False
    assert valleys(wrap) == [(67, 10)]
    assert candidate_directions(wrap, 30.0, 16).tolist() == [pytest.approx(71.5)]
    assert candidate_directions(np.ones(N, dtype=bool), 3.0, 16).shape == (0,)


def test_the_cost_picks_the_target_direction_in_free_space() -> None:
    free = np.zeros(N, dtype=bool)
    cands = candidate_directions(free, 40.0, 16)
    assert cands.tolist() == [40.0]
    # In a wide valley holding the target, the target wins against its borders even when
    # the robot heads and previously went elsewhere (mu_1 > mu_2 + mu_3).
    blocked = np.ones(N, dtype=bool)
    blocked[10:50] = False
    cands = candidate_directions(blocked, 40.0, 16)
    i, cost = select_direction(cands, 40.0, 18.0, 18.0, (5.0, 2.0, 2.0), N)
    assert cands[i] == 40.0
    assert cost[i] == pytest.approx(2 * 22 + 2 * 22)
    assert sector_distance(71.0, 1.0, N) == 2.0


def test_policy_heads_for_the_goal_when_nothing_blocks_it() -> None:
    env = gym.make("HVFF-SPSet01-v0", start_jitter_m=0.0, heading_jitter_deg=0.0)
    obs, info = env.reset(seed=0)
    pol = VFHPlusPolicy.from_env(env)
    pol.reset(obs, info)
    pol.act(obs, info)
    st = pol.state
    assert st is not None and st.chosen_sector is not None
    assert not st.masked[round(st.target_sector) % N]
    assert st.chosen_sector == pytest.approx(st.target_sector)


def test_reaches_the_goal_on_spset01_and_is_deterministic() -> None:
    env = gym.make("HVFF-SPSet01-v0")
    a = rollout(env, VFHPlusPolicy.from_env(env), seed=0)
    b = rollout(env, VFHPlusPolicy.from_env(env), seed=0)
    assert a.success
    assert a.actions.tobytes() == b.actions.tobytes()
    assert a.poses.tobytes() == b.poses.tobytes()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"target_weight": 4.0}, "mu_1 > mu_2 \\+ mu_3"),
        ({"threshold_low": 500.0, "threshold_high": 400.0}, "threshold_high"),
        ({"sector_deg": 7.0}, "divide 360"),
        ({"window_cells": 32}, "odd"),
        ({"near_weight": 0.5}, "near_weight"),
        ({"safety_distance_m": -0.1}, "safety_distance_m"),
        ({"wide_valley_sectors": 0}, "wide_valley_sectors"),
        ({"max_speed_mps": 0.0}, "max_speed_mps"),
    ],
)
def test_params_are_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        VFHPlusParams(**kwargs)


def test_registered_reuses_vffs_grid_and_draws() -> None:
    assert SCRIPTED_POLICIES["vfh+"] is VFHPlusPolicy
    env = gym.make("HVFF-SPSet01-v0", render_mode="rgb_array")
    pol = VFHPlusPolicy.from_env(env)
    from hvff_gym.policies.vff.certainty_grid import CertaintyGrid

    assert type(pol.grid) is CertaintyGrid
    env.unwrapped.add_overlay(pol.draw)  # type: ignore[attr-defined]
    rollout(env, pol, seed=0, max_steps=5)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert np.any(np.all(frame == (0, 114, 178), axis=-1))  # the chosen direction's arrow
    with pytest.raises(TypeError, match="VFHPlusParams"):
        VFHPlusPolicy.from_env(env, params={"sector_deg": 5.0})


def test_vff_and_vfh_params_share_one_grid_and_steering_base() -> None:
    assert issubclass(VFFParams, GridSteeringParams)
    assert issubclass(VFHPlusParams, GridSteeringParams)
    # Siblings, not one a kind of the other: each policy still refuses the other's.
    assert not issubclass(VFHPlusParams, VFFParams) and not issubclass(VFFParams, VFHPlusParams)
    vff, vfh = VFFParams(), VFHPlusParams()
    for f in dataclasses.fields(GridSteeringParams):
        assert getattr(vff, f.name) == getattr(vfh, f.name), f.name
    # The shared checks name the class they run for.
    with pytest.raises(ValueError, match=r"VFHPlusParams\.certainty_max must be an int >= 1"):
        VFHPlusParams(certainty_max=0)
    with pytest.raises(ValueError, match=r"VFFParams\.cell_m must be > 0"):
        VFFParams(cell_m=0.0)
    with pytest.raises(ValueError, match=r"VFHPlusParams\.window_cells must be odd and >= 3"):
        VFHPlusParams(window_cells=1)
