"""HVFF and HVFF+: the paper's claim (Table 2), the VOC/VGC state, the map boundary."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest
from hvff_maps import known_map_of, make_workspace

import hvff_gym
from hvff_gym.envs import env_id
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.visibility import FreeSpace
from hvff_gym.policies import (
    SCRIPTED_POLICIES,
    HVFFLiteralPolicy,
    HVFFParams,
    HVFFPlusPolicy,
    HVFFPolicy,
    StallParams,
)
from hvff_gym.policies.hvff import pocket_containing
from hvff_gym.policies.rollout import rollout
from hvff_gym.policies.vff import VFFPolicy

TRIALS = 15  # the paper's Table 2 rates are out of 15 runs (93.3 % = 14/15)

LITERAL_FAILURES: dict[str, list[int]] = {"SPSet04": [1]}
"""Seeds (of ``TRIALS``) where ``hvff-literal`` fails, measured. Its chain is the paper's greedy
one (Section 4.1.4.2): on SPSet04 it runs 33.5 m (ten virtual goals, back and forth along the
rows of bars, against the shortest chain's 25.7 m), and on seed 1 VFF is held for about 170 s
behind the 1 m block at (5-6, 4.9-5.6) on the leg along the second corridor, then times out.
``hvff`` (the shortest chain and re-planning) reaches every goal."""


def run_episode(
    env: gym.Env, policy: HVFFLiteralPolicy | VFFPolicy, seed: int
) -> tuple[dict, bool, list[tuple[float, float, float]]]:
    """One episode; returns the last info, whether any step had a contact, the poses."""
    run = rollout(env, policy, seed=seed)
    return run.info, run.collided, [tuple(p) for p in run.poses]


@pytest.mark.slow
@pytest.mark.parametrize("cls", [HVFFPolicy, HVFFLiteralPolicy], ids=["hvff", "hvff-literal"])
@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_hvff_reaches_the_goal_in_15_of_15_trials(name: str, cls: type) -> None:
    env = gym.make(env_id(name))
    policy = cls.from_env(env)
    outcomes = []
    for seed in range(TRIALS):
        info, touched, _ = run_episode(env, policy, seed)
        outcomes.append((seed, bool(info["is_success"]), touched))
    failures = [seed for seed, success, touched in outcomes if not success or touched]
    expected = LITERAL_FAILURES.get(name, []) if cls is HVFFLiteralPolicy else []
    assert failures == expected


def _plan_for(name: str) -> tuple[HVFFLiteralPolicy, dict]:
    env = gym.make(env_id(name), start_jitter_m=0.0, heading_jitter_deg=0.0)
    policy = HVFFLiteralPolicy.from_env(env)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    return policy, info


def test_fig2_utrap_triggers_the_voc_with_the_obstacle_next_to_the_robot() -> None:
    policy, _info = _plan_for("Fig2-UTrap")
    plan = policy.plan
    assert plan is not None
    assert (plan.i_ls, plan.f_voc, plan.t_nso) == (1, 1, 0)
    vo = plan.virtual_obstacle
    assert vo is not None and vo.placement == "robot"
    # Start (8, 1.5), goal (8, 14.5): the line of sight is x = 8; the VO sits one robot
    # diameter (0.5 m) up it, spanning one diameter to either side.
    assert vo.centre == pytest.approx((8.0, 2.0))
    assert sorted(vo.segment) == [pytest.approx((7.5, 2.0)), pytest.approx((8.5, 2.0))]
    assert len(plan.virtual_goals) >= 1
    # The VO repels like sensed cells until the first virtual goal is left behind.
    points, certainty = policy.extra_sources(8.0, 1.5, math.pi / 2)
    assert points.shape[0] >= 10 and (certainty == 15.0).all()


def test_mouth_placement_puts_the_virtual_obstacle_on_p_p() -> None:
    env = gym.make("HVFF-Fig2-UTrap-v0", start_jitter_m=0.0, heading_jitter_deg=0.0)
    policy = HVFFLiteralPolicy.from_env(env, params=HVFFParams(virtual_obstacle_placement="mouth"))
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    vo = policy.plan.virtual_obstacle  # type: ignore[union-attr]
    assert vo is not None and vo.placement == "mouth"
    assert vo.segment == vo.pocket.mouth
    assert vo.centre[0] == pytest.approx(8.0)


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_virtual_goals_keep_clearance_and_see_each_other(name: str) -> None:
    policy, _info = _plan_for(name)
    plan = policy.plan
    assert plan is not None
    km = policy.known_map
    free = FreeSpace([o.polygon for o in km.obstacles], km.size_m, km.robot_radius_m)
    for vg in plan.virtual_goals:
        assert free.clearance(vg) >= 0.5 * km.robot_diameter_m
    # Backtracking order: the first placed is seen from the goal, each from the one before,
    # and the robot sees the last one placed (the first it visits).
    chain = [plan.goal, *reversed(plan.virtual_goals), plan.robot]
    for a, b in itertools.pairwise(chain):
        assert free.is_visible(a, b), (a, b)
    if plan.i_ls or plan.t_nso:
        assert plan.virtual_goals, "a trap on the line of sight must get virtual goals"


def test_plain_vff_where_no_trap_and_no_narrow_opening() -> None:
    ws = hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "Box",
            "size_m": [10.0, 10.0],
            "start": {"x": 2.0, "y": 2.0, "heading_deg": 45.0},
            "goal": {"x": 8.0, "y": 8.0},
            "obstacles": [{"vertices": [[4.5, 6.5], [5.5, 6.5], [5.5, 7.5], [4.5, 7.5]]}],
        }
    )
    env = gym.make("HVFF-Custom-v0", workspace=ws)
    hvff, vff = HVFFLiteralPolicy.from_env(env), VFFPolicy.from_env(env)
    _, _, poses_h = run_episode(env, hvff, 3)
    assert hvff.plan is not None and hvff.plan.virtual_goals == ()
    assert hvff.plan.virtual_obstacle is None
    _, _, poses_v = run_episode(env, vff, 3)
    assert poses_h == poses_v  # Step IV: exactly the VFF


def test_same_seed_same_trajectory() -> None:
    env = gym.make("HVFF-SPSet06-v0")
    a = run_episode(env, HVFFLiteralPolicy.from_env(env), 4)[2]
    b = run_episode(env, HVFFLiteralPolicy.from_env(env), 4)[2]
    assert a == b


def _with_unknown_bar(known: bool) -> hvff_gym.Workspace:
    base = hvff_gym.load_workspace("Fig2-UTrap").to_dict()
    base["obstacles"].append(
        {"vertices": [[2.0, 6.0], [4.0, 6.0], [4.0, 6.3], [2.0, 6.3]], "known": known}
    )
    return hvff_gym.Workspace.from_dict(base)


def test_policy_never_sees_unknown_obstacles() -> None:
    plain = gym.make("HVFF-Custom-v0", workspace="Fig2-UTrap")
    hidden = gym.make("HVFF-Custom-v0", workspace=_with_unknown_bar(False))
    shown = gym.make("HVFF-Custom-v0", workspace=_with_unknown_bar(True))
    km_plain: KnownMap = plain.unwrapped.known_map
    km_hidden: KnownMap = hidden.unwrapped.known_map
    assert km_hidden == km_plain  # the unknown bar is not on the map it is built from
    p_plain, p_hidden, p_shown = (HVFFLiteralPolicy.from_env(e) for e in (plain, hidden, shown))
    assert len(p_hidden.graph.nodes) == len(p_plain.graph.nodes)
    assert len(p_shown.graph.nodes) > len(p_plain.graph.nodes)  # the test could fail


def test_overlay_draws_pockets_virtual_goals_and_forces() -> None:
    env = gym.make("HVFF-SPSet08-v0", render_mode="rgb_array")
    policy = HVFFLiteralPolicy.from_env(env)
    assert rollout(env, policy, seed=0, max_steps=5).steps == 5
    plain = env.render()
    env.unwrapped.add_overlay(policy.draw)
    drawn = env.render()
    assert plain is not None and drawn is not None
    assert (plain != drawn).any(axis=2).mean() > 0.01


@pytest.mark.slow
def test_hvff_plus_escapes_a_trap_that_is_not_on_the_map() -> None:
    # Fig2's U, but unknown: the paper's HVFF has no map of it and is trapped like VFF;
    # hvff+ notices the stall and re-plans with what it sensed.
    ws = hvff_gym.load_workspace("Fig2-UTrap").to_dict()
    for o in ws["obstacles"]:
        o["known"] = False
    env = gym.make("HVFF-Custom-v0", workspace=hvff_gym.Workspace.from_dict(ws))
    paper, plus = HVFFLiteralPolicy.from_env(env), HVFFPlusPolicy.from_env(env)
    for seed in range(3):
        info_p, _, _ = run_episode(env, paper, seed)
        info_q, touched, _ = run_episode(env, plus, seed)
        assert not info_p["is_success"] and info_p["distance_to_goal"] > 2.0
        assert info_q["is_success"] and not touched
        assert plus.replans + plus.sensed_replans >= 1


def test_hvff_plus_replans_on_the_sensed_map_and_forgets_it_at_reset() -> None:
    ws = hvff_gym.load_workspace("Fig2-UTrap").with_map_hidden()
    env = gym.make("HVFF-Custom-v0", workspace=ws)
    plus = HVFFPlusPolicy.from_env(env)
    assert plus.planning_map.obstacles == ()
    obs, info = env.reset(seed=0)
    plus.reset(obs, info, seed=0)
    maps = []
    for _ in range(600):
        before = plus.replans + plus.sensed_replans
        obs, _, terminated, truncated, info = env.step(plus.act(obs, info))
        if plus.replans + plus.sensed_replans > before:
            maps.append(plus.planning_map)
        if terminated or truncated:
            break
    assert maps, "no re-plan in the unknown U"
    # Every re-plan's map is the a-priori one (empty) plus what the sensors had hit.
    assert all(km.obstacles and all(o.known for o in km.obstacles) for km in maps)
    assert len(maps[-1].obstacles) >= 1
    obs, info = env.reset(seed=1)
    plus.reset(obs, info, seed=1)
    assert plus.planning_map is plus.base_map


def test_stall_params_are_validated() -> None:
    for bad in (0, 2.5, True, "6"):
        with pytest.raises(ValueError, match="sensed_certainty must be an int >= 1"):
            StallParams(sensed_certainty=bad)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="must be a StallParams"):
        HVFFPlusPolicy.from_env(gym.make("HVFF-SPSet01-v0"), stall={"sensed_certainty": 6})


def test_policy_registry_names() -> None:
    assert sorted(SCRIPTED_POLICIES) == [
        "bug2",
        "dwa",
        "dwa-global",
        "dwa-vo",
        "ga-geisler",
        "ga-hermanu",
        "ga-sedighi",
        "hvff",
        "hvff+",
        "hvff-literal",
        "oracle",
        "tangent-bug",
        "vff",
        "vfh+",
        "vgraph-vff",
    ]
    env = gym.make("HVFF-SPSet01-v0")
    obs, info = env.reset(seed=0)
    for cls in SCRIPTED_POLICIES.values():
        policy = cls.from_env(env)
        policy.reset(obs, info)
        action = policy.act(obs, info)
        assert action.dtype == np.float32 and env.action_space.contains(action)


def test_nested_pockets_the_virtual_obstacle_seals_the_pocket_that_set_i_ls() -> None:
    # A big U (arms x = 2..2.5 and 13.5..14, y = 4..12, base y = 12..12.5) opening down, and
    # inside its pocket a small U (arms x = 6..6.4 and 9.6..10, y = 6..9, base y = 9..9.4),
    # 2.6 m and more from it (two groups). The robot (8, 7.5) stands in the small U, the
    # goal (8, 11) above the small U's base but under the big one's: the line of sight meets
    # the small U's frame (I_LS = 1) and not the big U's. The first pocket holding the
    # robot is the big U's (obstacle 0 comes first), which does not trap that line: a
    # virtual obstacle for it cannot be placed (place_virtual_obstacle raised ValueError).
    # It must be the small U's.
    big = [[2, 4], [2.5, 4], [2.5, 12], [13.5, 12], [13.5, 4], [14, 4], [14, 12.5], [2, 12.5]]
    small = [[6, 6], [6.4, 6], [6.4, 9], [9.6, 9], [9.6, 6], [10, 6], [10, 9.4], [6, 9.4]]
    robot, goal = (8.0, 7.5), (8.0, 11.0)
    km = known_map_of(make_workspace((16.0, 16.0), robot, goal, [big, small]))
    policy = HVFFLiteralPolicy(km)
    first = pocket_containing(policy.pockets, robot)
    assert first is not None and first.obstacle_indices == (0,)
    plan = policy.make_plan(robot, goal)
    assert (plan.i_ls, plan.f_voc) == (1, 1)
    vo = plan.virtual_obstacle
    assert vo is not None and vo.pocket.obstacle_indices == (1,)
    # Right next to the robot on the line of sight x = 8: one diameter up, one either side.
    assert vo.centre == pytest.approx((8.0, 8.0))
    assert sorted(vo.segment) == [pytest.approx((7.5, 8.0)), pytest.approx((8.5, 8.0))]


@pytest.mark.parametrize("cls", [HVFFLiteralPolicy, HVFFPolicy], ids=["hvff-literal", "hvff"])
def test_virtual_obstacle_switched_off_keeps_f_voc_and_the_goals(cls: type) -> None:
    # Fig. 2's U: I_LS = 1, so the VOC fires (f_voc = 1) and the virtual goals are needed;
    # with the ablation's switch off no virtual obstacle is placed, and nothing extra repels.
    env = gym.make("HVFF-Fig2-UTrap-v0", start_jitter_m=0.0, heading_jitter_deg=0.0)
    obs, info = env.reset(seed=0)
    on = cls.from_env(env)
    on.reset(obs, info)
    off = cls.from_env(env, params=HVFFParams(virtual_obstacle=False))
    off.reset(obs, info)
    assert on.plan is not None and off.plan is not None
    assert on.plan.virtual_obstacle is not None and off.plan.virtual_obstacle is None
    assert off.plan.f_voc == on.plan.f_voc == 1
    assert off.plan.virtual_goals == on.plan.virtual_goals and len(off.plan.virtual_goals) >= 1
    assert off.extra_sources(8.0, 1.5, math.pi / 2)[0].shape == (0, 2)
    assert off.plan_summary() is not None and off.plan_summary().virtual_obstacle_segment is None  # type: ignore[union-attr]
    with pytest.raises(TypeError, match="virtual_obstacle must be a bool"):
        HVFFParams(virtual_obstacle=1)  # type: ignore[arg-type]
