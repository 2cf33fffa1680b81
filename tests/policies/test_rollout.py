"""The one episode loop: outcomes, decision times, callbacks, the old reset signature."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies import HVFFPolicy, PathFollowerPolicy, VFFPolicy
from hvff_gym.policies.base import Info, PlanReporter, PlanSummary
from hvff_gym.policies.rollout import Rollout, Step, reset_policy, rollout

OPEN = hvff_gym.Workspace.from_dict(
    {
        "format": "hvff-workspace/1",
        "name": "Open",
        "size_m": [10.0, 10.0],
        "start": {"x": 2.0, "y": 2.0, "heading_deg": 45.0},
        "goal": {"x": 8.0, "y": 8.0},
        "obstacles": [
            {"vertices": [[4.5, 4.5], [5.5, 4.5], [5.5, 5.5], [4.5, 5.5]], "known": True}
        ],
    }
)
AHEAD = np.array([1.0, 1.0], dtype=np.float32)
SPIN = np.array([-1.0, 1.0], dtype=np.float32)


class Constant:
    """Always the same action; counts its resets and the seeds they got."""

    def __init__(self, action: np.ndarray, sleep_s: float = 0.0) -> None:
        self.action = action
        self.sleep_s = sleep_s
        self.seeds: list[int | None] = []

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        self.seeds.append(seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        if self.sleep_s:
            time.sleep(self.sleep_s)
        return self.action


# ------------------------------------------------------------------------------ outcomes


def test_reaching_the_goal_is_a_success() -> None:
    env = NavigationEnv(OPEN)
    run = rollout(env, Constant(AHEAD), options={"start": (7.0, 8.0, 0.0)})
    assert run.outcome == "success" and run.success and not run.collided
    assert run.terminated and not run.truncated and run.info["is_success"]
    assert 1 <= run.steps < 40 and run.poses.shape == (run.steps + 1, 3)
    assert run.actions.shape == (run.steps, 2) and run.decision_ms.shape == (run.steps,)
    np.testing.assert_allclose(run.poses[0], (7.0, 8.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(run.poses[-1], run.info["pose"])


def test_a_contact_is_a_collision() -> None:
    env = NavigationEnv(OPEN)
    run = rollout(env, Constant(AHEAD), options={"start": (2.0, 1.0, -90.0)})  # at the wall
    assert run.outcome == "collision" and run.collided and not run.success
    assert run.terminated and run.info["collision"] and not run.info["is_success"]


def test_a_contact_outranks_reaching_the_goal_later() -> None:
    # collision="continue": the robot scrapes the wall, then reaches the goal beside it.
    ws = OPEN.to_dict()
    ws["goal"] = {"x": 0.5, "y": 5.0}
    env = NavigationEnv(hvff_gym.Workspace.from_dict(ws), collision="continue")
    run = rollout(env, Constant(AHEAD), options={"start": (0.5, 2.0, 100.0)})
    assert run.info["is_success"] and run.info["collisions"] > 0  # both happened
    assert run.outcome == "collision" and not run.success


def test_the_step_limit_and_max_steps_are_a_timeout() -> None:
    env = gym.make("HVFF-Custom-v0", workspace=OPEN, max_episode_steps=15)
    run = rollout(env, Constant(SPIN), seed=0)
    assert run.outcome == "timeout" and run.truncated and not run.terminated
    assert run.steps == 15
    short = rollout(env, Constant(SPIN), seed=0, max_steps=4)
    assert short.outcome == "timeout" and short.truncated and short.steps == 4
    np.testing.assert_array_equal(short.poses, run.poses[:5])  # the same first steps
    with pytest.raises(ValueError, match="max_steps must be an int >= 1"):
        rollout(env, Constant(SPIN), max_steps=0)


# ------------------------------------------------------------------------------ timing


def test_decision_times_are_measured_around_act() -> None:
    env = gym.make("HVFF-Custom-v0", workspace=OPEN, max_episode_steps=6)
    run = rollout(env, Constant(SPIN, sleep_s=0.003), seed=0)
    assert run.decision_ms.shape == (6,) and run.decision_ms.dtype == np.float64
    assert np.all(run.decision_ms >= 3.0) and np.all(run.decision_ms < 1000.0)
    fast = rollout(env, Constant(SPIN), seed=0)
    assert np.all(fast.decision_ms >= 0.0) and np.median(fast.decision_ms) < 3.0


# ------------------------------------------------------------------------------ callbacks


def test_on_step_sees_every_step_and_record_false_keeps_the_ends() -> None:
    env = gym.make("HVFF-SPSet01-v0", max_episode_steps=25)
    steps: list[Step] = []
    full = rollout(env, VFFPolicy.from_env(env), seed=3, on_step=steps.append)
    assert [s.index for s in steps] == list(range(1, full.steps + 1))
    assert [s.done for s in steps] == [False] * (full.steps - 1) + [True]
    np.testing.assert_array_equal(np.array([s.action for s in steps]), full.actions)
    np.testing.assert_array_equal([s.decision_ms for s in steps], full.decision_ms)
    assert steps[-1].info is full.info and steps[-1].observation is full.observation
    lean = rollout(env, VFFPolicy.from_env(env), seed=3, record=False)
    assert lean.poses.shape == (2, 3) and lean.actions.shape == (0, 2)
    np.testing.assert_array_equal(lean.poses, full.poses[[0, -1]])
    assert lean.outcome == full.outcome and lean.steps == full.steps


def test_the_seed_reaches_env_and_policy() -> None:
    env = gym.make("HVFF-SPSet01-v0", max_episode_steps=3)
    policy = Constant(SPIN)
    a, b = rollout(env, policy, seed=7), rollout(env, policy)
    assert policy.seeds == [7, None]
    np.testing.assert_array_equal(a.poses[0], env.reset(seed=7)[1]["pose"])
    assert isinstance(b, Rollout)


# ------------------------------------------------------------------------------ plans


def test_a_plan_reporter_s_plan_is_kept_as_planned_at_reset() -> None:
    env = gym.make("HVFF-SPSet08-v0", max_episode_steps=5)
    hvff = HVFFPolicy.from_env(env)
    assert isinstance(hvff, PlanReporter) and hvff.plan_summary() is None
    run = rollout(env, hvff, seed=0)
    plan = run.initial_plan
    assert isinstance(plan, PlanSummary) and len(plan.virtual_goals) >= 1
    assert hvff.plan is not None
    assert plan.virtual_goals == tuple(hvff.plan.virtual_goals)
    assert plan == hvff.plan_summary()
    vff, oracle = VFFPolicy.from_env(env), PathFollowerPolicy.from_env(env)
    assert not isinstance(vff, PlanReporter) and not isinstance(oracle, PlanReporter)
    assert rollout(env, vff, seed=0).initial_plan is None


# ------------------------------------------------------------------------------ counters


class Counting(Constant):
    """Reports counters that depend on the episode (as the HVFF policies will), and two
    plans: the one at reset and a re-plan made at the third step."""

    FIRST = PlanSummary(virtual_goals=((3.0, 3.0),))
    SECOND = PlanSummary(virtual_goals=((4.0, 6.0), (6.0, 7.0)), virtual_obstacle_segment=None)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        super().reset(observation, info, seed=seed)
        self.steps = 0
        self.plans = [self.FIRST]

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        self.steps += 1
        if self.steps == 3:
            self.plans.append(self.SECOND)
        return super().act(observation, info)

    def plan_summary(self) -> PlanSummary:
        return self.plans[-1]

    def plan_history(self) -> list[PlanSummary]:
        return list(self.plans)

    def episode_counters(self) -> dict[str, int]:
        return {"replans": len(self.plans) - 1, "planner_steps": self.steps - 1}


def test_counters_and_plans_are_read_at_the_end_of_the_episode() -> None:
    env = gym.make("HVFF-Custom-v0", workspace=OPEN, max_episode_steps=7)
    steps: list[Step] = []
    run = rollout(env, Counting(SPIN), seed=0, on_step=steps.append)
    assert run.steps == 7
    assert run.counters == {"replans": 1, "planner_steps": 6}
    assert run.info["policy"] == {"counters": {"replans": 1, "planner_steps": 6}}
    assert steps[-1].info is run.info and all("policy" not in s.info for s in steps[:-1])
    assert run.initial_plan == Counting.FIRST
    assert run.plans == (Counting.FIRST, Counting.SECOND)
    # The next episode starts from zero: the counters are the policy's, per episode.
    short = rollout(env, Counting(SPIN), seed=0, max_steps=2)
    assert short.counters == {"replans": 0, "planner_steps": 1}
    assert short.plans == (Counting.FIRST,)


def test_a_policy_without_the_methods_reports_nothing_and_its_plan() -> None:
    env = gym.make("HVFF-Custom-v0", workspace=OPEN, max_episode_steps=4)
    run = rollout(env, Constant(SPIN), seed=0)
    assert run.counters == {} and run.plans == () and run.info["policy"] == {"counters": {}}

    class Reporter(Constant):
        def plan_summary(self) -> PlanSummary:
            return Counting.SECOND

    assert rollout(env, Reporter(SPIN), seed=0).plans == (Counting.SECOND,)
    # A scripted policy has both methods, with these defaults.
    vff = VFFPolicy.from_env(env)
    assert vff.episode_counters() == {} and vff.plan_history() == []


@pytest.mark.parametrize(
    ("counters", "message"),
    [
        ({"replan": 1}, "unknown counter 'replan'; valid: replans, stalls"),
        ({"stalls": -1}, "stalls must be an int >= 0, got -1"),
        ({"stalls": 1.5}, "stalls must be an int >= 0, got 1.5"),
        ({"stalls": True}, "stalls must be an int >= 0, got True"),
    ],
)
def test_a_counter_outside_the_contract_is_refused(counters: dict[str, Any], message: str) -> None:
    class Bad(Constant):
        def episode_counters(self) -> dict[str, Any]:
            return counters

    env = gym.make("HVFF-Custom-v0", workspace=OPEN, max_episode_steps=2)
    with pytest.raises(ValueError, match=rf"Bad\.episode_counters\(\): {message}"):
        rollout(env, Bad(SPIN), seed=0)


# ------------------------------------------------------------------------------ old reset


class OldStyle:
    """The pre-``seed=`` contract: ``seed(s)`` then ``reset(obs, info)``."""

    def __init__(self) -> None:
        self.calls: list[Any] = []

    def seed(self, seed: int) -> None:
        self.calls.append(("seed", seed))

    def reset(self, observation: np.ndarray, info: Info) -> None:
        self.calls.append("reset")

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        return SPIN


def test_a_policy_with_the_old_reset_still_runs() -> None:
    env = gym.make("HVFF-SPSet01-v0", max_episode_steps=3)
    old = OldStyle()
    assert rollout(env, old, seed=5).steps == 3
    assert rollout(env, old).steps == 3  # no seed: seed() is not called
    assert old.calls == [("seed", 5), "reset", "reset"]


def test_a_type_error_inside_a_new_style_reset_is_not_swallowed() -> None:
    class Broken:
        resets = 0

        def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
            self.resets += 1
            raise TypeError("a bug inside reset")

        def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
            return SPIN

    broken = Broken()
    obs, info = gym.make("HVFF-SPSet01-v0").reset(seed=0)
    with pytest.raises(TypeError, match="a bug inside reset"):
        reset_policy(broken, obs, info, 0)
    assert broken.resets == 1  # called once, not retried the old way


def test_rollout_imported_from_base_still_works_with_a_warning() -> None:
    import hvff_gym.policies.base as base

    with pytest.deprecated_call(match="import it from hvff_gym.policies.rollout"):
        old = base.rollout
    assert old is rollout
