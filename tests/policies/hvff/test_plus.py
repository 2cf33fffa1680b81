"""``hvff+`` on hidden maps: the survey on the sensed map (SensedSurvey) and the re-plan it
triggers as soon as the sensed obstacles trap VFF, before any stall."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from hvff_maps import known_map_of, make_workspace, rect

import hvff_gym  # noqa: F401  (registers the envs)
from hvff_gym.bench.families import family_workspace
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.minima import descent_field
from hvff_gym.policies import HVFFPlusPolicy, StallParams
from hvff_gym.policies.hvff.sensed import SensedSurvey
from hvff_gym.policies.hvff.step3 import GridSurvey, safe_virtual_obstacle, walk_descent
from hvff_gym.policies.rollout import rollout


def _hidden_env(family: str, seed: int) -> gym.Env:
    return gym.make("HVFF-Custom-v0", workspace=family_workspace(family, seed).with_map_hidden())


def _empty_survey() -> tuple[GridSurvey, KnownMap]:
    env = _hidden_env("convex", 0)
    known = HVFFPlusPolicy.from_env(env).base_map
    return GridSurvey(known), known


def _wall(x0: float, x1: float, y: float) -> np.ndarray:
    xs = np.arange(x0, x1, 0.1) + 0.05
    return np.stack((xs, np.full_like(xs, y)), axis=1)


def test_sensed_wall_traps_the_descent_and_nothing_else_does() -> None:
    survey, known = _empty_survey()
    sensed = SensedSurvey(survey, known.robot_radius_m)
    start, goal = (8.0, 4.0), (8.0, 12.0)
    assert not sensed.trapped(start, goal)  # empty field: the descent reaches the goal
    assert sensed.add(_wall(5.0, 11.0, 8.0)) > 0
    assert sensed.trapped(start, goal)  # a bar met face-on: VFF rests in front of it
    assert not sensed.trapped((2.0, 4.0), (2.0, 12.0))  # beside the bar: still clear
    assert sensed.add(_wall(5.0, 11.0, 8.0)) == 0  # nothing new
    sensed.reset()
    assert not sensed.trapped(start, goal)


def test_sensed_descent_ends_where_the_whole_descent_field_does() -> None:
    survey, known = _empty_survey()
    sensed = SensedSurvey(survey, known.robot_radius_m)
    sensed.add(np.concatenate((_wall(4.0, 12.0, 9.0), _wall(2.0, 6.0, 5.0))))
    rng = np.random.default_rng(3)
    for _ in range(20):
        start = tuple(rng.uniform(1.0, 15.0, 2))
        target = tuple(rng.uniform(1.0, 15.0, 2))
        field = descent_field(sensed.free, sensed.cell_m, target)
        assert sensed.descent_end(start, target) == field.end_of(start, sensed.free)


def _first_replans(
    plus: HVFFPlusPolicy, env: gym.Env, max_steps: int | None = None
) -> tuple[str, list[tuple[int, str]]]:
    """Run an episode (at most ``max_steps``); its outcome and every re-plan's (step,
    reason)."""
    steps: list[tuple[int, str]] = []
    replan = plus._replan

    def spy(robot: tuple[float, float], goal: tuple[float, float], reason: str) -> None:
        steps.append((plus._steps, reason))
        replan(robot, goal, reason)

    plus._replan = spy  # type: ignore[method-assign]
    return rollout(env, plus, seed=0, max_steps=max_steps).outcome, steps


def test_hvff_plus_leaves_a_hidden_dead_end_before_it_stalls() -> None:
    # Tuning seed 52 of the dead-end family timed out when only a stall (8 s) re-planned.
    env = _hidden_env("dead-end", 52)
    plus = HVFFPlusPolicy.from_env(env)
    outcome, steps = _first_replans(plus, env)
    assert outcome == "success"
    assert steps and steps[0][1] == "sensed"
    assert steps[0][0] < plus._stall_steps  # before a stall could have been noticed
    assert plus.sensed_replans >= 1


def test_sensed_check_off_waits_for_the_stall() -> None:
    env = _hidden_env("dead-end", 52)
    plus = HVFFPlusPolicy.from_env(env, stall=StallParams(sensed_check_every=0))
    _, steps = _first_replans(plus, env, max_steps=200)
    assert plus.sensed_replans == 0
    assert steps and steps[0][1] == "stall" and steps[0][0] > plus._stall_steps


def test_sensed_check_every_is_validated() -> None:
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="sensed_check_every must be an int >= 0"):
            StallParams(sensed_check_every=bad)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="max_sensed_replans must be an int >= 0"):
            StallParams(max_sensed_replans=bad)  # type: ignore[arg-type]


def test_sensed_replans_have_their_own_budget() -> None:
    # They are not hvff's re-plans: a stall still finds hvff's budget of 12 untouched.
    env = _hidden_env("dead-end", 52)
    plus = HVFFPlusPolicy.from_env(env)
    outcome, steps = _first_replans(plus, env)
    assert outcome == "success" and plus.sensed_replans >= 3 and plus.replans == 0
    capped = HVFFPlusPolicy.from_env(env, stall=StallParams(max_sensed_replans=1))
    _, steps = _first_replans(capped, env, max_steps=200)
    assert capped.sensed_replans == 1 and [r for _, r in steps][:2] == ["sensed", "stall"]


def test_blocked_ahead_with_the_resultant_in_front_turns_on_the_spot() -> None:
    env = _hidden_env("convex", 0)
    plus = HVFFPlusPolicy.from_env(env)
    # A corner 0.22 m ahead and 0.2 m to the right: inside the corridor, within the stop
    # distance. VFF alone stops and holds its heading (the resultant is straight ahead).
    free = plus._free_distance(0.0, np.array([0.22]), np.array([-0.2]))
    assert free <= plus.params.stop_distance_m
    wait = plus._blocked_after_steps
    assert wait == 10  # 1 s at the 0.1 s step
    for _ in range(wait):  # first VFF's own law, while the robot comes to rest
        assert plus._steer(0.0, free) == (0.0, 0.0)
    forward, turn = plus._steer(0.0, free)
    assert forward == 0.0 and turn == pytest.approx(1.0)  # left, away from the corner
    free = plus._free_distance(0.0, np.array([0.22]), np.array([0.2]))
    assert plus._steer(0.0, free) == (0.0, pytest.approx(-1.0))
    # Resultant behind: VFF's own turn on the spot; clear ahead: VFF's law.
    assert plus._steer(2.5, free)[1] > 0.0
    free = plus._free_distance(0.0, np.array([2.0]), np.array([-0.2]))
    assert plus._steer(0.0, free)[0] > 0.0
    off = HVFFPlusPolicy.from_env(env, stall=StallParams(blocked_turn_rad_s=0.0))
    free = off._free_distance(0.0, np.array([0.22]), np.array([-0.2]))
    assert all(off._steer(0.0, free) == (0.0, 0.0) for _ in range(30))


def test_blocked_turn_rate_is_validated() -> None:
    with pytest.raises(ValueError, match="blocked_turn_rad_s must be a finite number >= 0"):
        StallParams(blocked_turn_rad_s=-1.0)


def test_a_new_target_behind_sensed_obstacles_replans_without_waiting_for_new_cells() -> None:
    # Tuning seed 89 of wall-corner: the chain's next virtual goal lies beyond a bar whose
    # end, already sensed, meets the field wall; nothing new is sensed while VFF presses
    # toward it, so only judging the new target at once avoids the 8 s stall.
    env = _hidden_env("wall-corner", 89)
    plus = HVFFPlusPolicy.from_env(env)
    outcome, steps = _first_replans(plus, env)
    assert outcome == "success"
    assert steps and all(reason == "sensed" for _, reason in steps)


def test_sensed_obstacles_leave_out_the_field_walls_cells() -> None:
    # Hits on the field's walls land in the grid's outermost ring; the walls are the
    # workspace's bounds, on the a-priori map, so they are not sensed obstacles (a sensed
    # corner of two walls framed a pocket holding the robot on the hidden SPSet05).
    policy = HVFFPlusPolicy.from_env(_hidden_env("convex", 0))
    g = policy.grid
    rows, cols = g.values.shape
    c = policy.stall.sensed_certainty
    g.values[:] = 0
    g.values[0, : cols // 2] = c  # the bottom wall, half of it
    g.values[: rows // 2, -1] = c  # the right wall, half of it
    assert policy.sensed_obstacles() == []
    g.values[20:30, 40:45] = c  # a box inside the field, and one touching the left wall
    g.values[60:70, 0:5] = c
    obstacles = policy.sensed_obstacles()
    assert len(obstacles) == 2
    w, h = policy.base_map.size_m
    for ob in obstacles:
        xs, ys = zip(*ob.vertices, strict=True)
        assert min(xs) >= g.cell_m - 1e-9 and min(ys) >= g.cell_m - 1e-9
        assert max(xs) <= w - g.cell_m + 1e-9 and max(ys) <= h - g.cell_m + 1e-9
    touching = min(obstacles, key=lambda ob: min(x for x, _ in ob.vertices))
    assert min(x for x, _ in touching.vertices) == pytest.approx(g.cell_m)  # lost one cell


def test_in_sight_is_blocked_by_sensed_cells_alone_and_not_at_the_start() -> None:
    survey, known = _empty_survey()
    sensed = SensedSurvey(survey, known.robot_radius_m)
    start, end = (8.0, 4.0), (8.0, 12.0)
    assert sensed.in_sight(start, end)
    sensed.add(_wall(5.0, 11.0, 8.0))
    assert not sensed.in_sight(start, end)  # the bar crosses the segment
    assert sensed.in_sight((2.0, 4.0), (2.0, 12.0))  # 1 m beside its end: radius + margin
    assert not sensed.in_sight((4.7, 4.0), (4.7, 12.0))  # 0.3 m beside it: too close
    # The robot's own cell is not judged: a robot standing within the clearance of what it
    # sensed (its cell blocked) still sees a target away from it.
    at = (8.0, 7.75)  # the blocked cells' lowest row (7.7-7.8 m)
    assert sensed.blocked[int(at[1] / sensed.cell_m), int(at[0] / sensed.cell_m)]
    assert sensed.in_sight(at, (8.0, 5.0))
    assert not sensed.in_sight((8.0, 7.85), (8.0, 5.0))  # the next cell down is blocked
    sensed.reset()
    assert sensed.in_sight(start, end) and not sensed.blocked.any()


def _plus_with_goals(
    goals: tuple[tuple[float, float], ...], stall: StallParams | None = None
) -> tuple[HVFFPlusPolicy, tuple[float, float]]:
    """``hvff+`` on an empty hidden field, reset, its plan's virtual goals replaced."""
    env = _hidden_env("convex", 0)
    plus = HVFFPlusPolicy.from_env(env, stall=stall)
    obs, info = env.reset(seed=0)
    plus.reset(obs, info, seed=0)
    assert plus.plan is not None
    plus.plan = dataclasses.replace(plus.plan, virtual_goals=goals)
    plus.target_index = 0
    gx, gy = info["goal"]
    return plus, (float(gx), float(gy))


def test_a_virtual_goal_is_reached_only_with_the_next_target_in_sensed_sight() -> None:
    # A virtual goal 0.45 m off (within hvff's 0.5 m reach) whose next target lies beyond a
    # bar sensed since the plan: hvff moves on; hvff+ keeps homing on the virtual goal
    # until the next target is in sight, or the robot stands within its radius of it.
    vg, after = (8.0, 7.0), (8.0, 12.0)
    plus, goal = _plus_with_goals((vg, after))
    plus.sensed_survey.add(_wall(8.1, 11.0, 8.0))  # its left end 0.1 m right of x = 8
    robot = (8.45, 7.0)
    assert math.dist(robot, vg) < plus.hvff_params.virtual_goal_reached_m
    assert not plus.sensed_survey.in_sight(robot, after)
    assert not plus._reached(robot, goal)
    assert plus._reached((8.2, 7.0), goal)  # within the robot radius (0.25 m)
    assert not plus._reached((8.7, 7.0), goal)  # beyond hvff's reach: never
    # Seen from the left of the virtual goal the next target is in sight: reached.
    plus.sensed_survey.reset()
    plus.sensed_survey.add(_wall(8.5, 11.0, 8.0))
    assert plus._reached((7.6, 7.0), goal)
    # The last virtual goal is judged against the real goal: a bar sensed across the way.
    plus.target_index = 1
    assert plus._reached((8.0, 11.6), goal)
    plus.sensed_survey.add(_wall(8.0, 12.0, 5.5)[:, ::-1])  # x = 5.5, y from 8 to 12
    assert goal[0] < 5.5 - 1.0 and 8.0 < goal[1] < 12.0
    assert not plus._reached((8.0, 11.6), goal)
    off, goal = _plus_with_goals((vg, after), StallParams(sighted_reach=False))
    off.sensed_survey.add(_wall(8.1, 11.0, 8.0))
    assert off._reached(robot, goal)


def test_sighted_reach_and_vo_descent_are_validated() -> None:
    for name in ("sighted_reach", "vo_descent"):
        with pytest.raises(TypeError, match=f"StallParams.{name} must be a bool"):
            StallParams(**{name: 1})  # type: ignore[arg-type]


def test_virtual_obstacle_must_leave_the_descent_to_the_first_virtual_goal_open() -> None:
    # SPSet05's lane: a wall ending 1.1 m left of the robot, the first virtual goal up and
    # to the left, the goal straight up. The paper's segment next to the robot (one
    # diameter ahead, one to either side) leaves a 0.6 m gap to the wall: the survey grid
    # still joins robot and virtual goal round its right end, but VFF's descent toward the
    # virtual goal rests below the segment (hvff+ stalled there again and again).
    ws = make_workspace((16.0, 16.0), (14.1, 1.9), (14.1, 14.0), [rect(12.5, 1.5, 13.0, 9.5)])
    km = known_map_of(ws)
    survey = GridSurvey(km)
    robot, goal, first = (14.1, 1.9), (14.1, 14.0), (13.8, 5.0)
    old = safe_virtual_obstacle(survey, km, robot, goal, first)
    assert old is not None and math.dist(*old) == pytest.approx(2.0 * km.robot_diameter_m)
    new = safe_virtual_obstacle(survey, km, robot, goal, first, descent=True)
    assert new is None or math.dist(*new) < math.dist(*old)
    if new is not None:  # whatever it keeps, the descent reaches the virtual goal
        cells = survey.cells_near(new, km.robot_radius_m + 0.2)
        grid = survey.free.copy()
        grid[cells[:, 0], cells[:, 1]] = False
        end = walk_descent(grid, survey.cell_m, robot, first)
        assert end is not None and end[1] <= 0.35
    # Where the segment stands clear of the way, both checks keep it whole.
    clear = safe_virtual_obstacle(survey, km, (14.5, 1.9), (14.5, 14.0), (15.4, 4.0), True)
    assert clear is not None and math.dist(*clear) == pytest.approx(2.0 * km.robot_diameter_m)
