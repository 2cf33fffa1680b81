"""The episode loop: one :func:`rollout` that every caller runs a policy to the end with.

``env.reset(seed=seed, options=options)``, ``policy.reset(obs, info, seed=seed)``, then
``act`` / ``env.step`` until the episode terminates, is truncated, or ``max_steps`` steps
have run. What a run yields is a :class:`Rollout`: the poses, the actions, each decision's
wall-clock time and the outcome; metrics (path length, smoothness, clearance, efficiency)
are computed from it afterwards (:func:`hvff_gym.bench.metrics.measure`), never inside the
loop. Anything that must happen at every step (a rendered frame, a label) goes through
``on_step``.

At the episode's last step the loop asks the policy what it did
(:func:`~hvff_gym.policies.base.episode_counters`,
:func:`~hvff_gym.policies.base.plan_history`; a policy without those methods reports no
counters and at most its current plan): the counters go into that step's ``info`` as
``info["policy"] = {"counters": {...}}`` (a copy of the env's ``info``, so what ``on_step``
sees last and ``Rollout.info`` hold them) and into ``Rollout.counters``; the plans into
``Rollout.plans``.

Policies with the pre-``seed=`` reset, ``reset(observation, info)``, still run for one
release: :func:`reset_policy` inspects the class's ``reset`` signature once (not a caught
``TypeError``, which would also swallow a ``TypeError`` raised inside a new-style reset and
reset the policy twice) and then calls it as the old benchmark did, ``seed(seed)`` first if
the policy has a ``seed`` method.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import gymnasium as gym
import numpy as np

from hvff_gym.policies.base import (
    Info,
    PlanReporter,
    PlanSummary,
    Policy,
    episode_counters,
    plan_history,
)

Outcome = Literal["success", "collision", "collision_moving", "timeout"]
"""How an episode ended; exclusive, in this order of precedence: ``collision`` (any contact
with a wall or static obstacle, even if the goal was reached), ``collision_moving`` (any
contact with a moving obstacle, ``info["collision_moving"]``; only in workspaces that have
them), ``success`` (the goal reached), ``timeout`` (none of these)."""


class LegacyPolicy(Protocol):
    """A policy with the pre-``seed=`` reset; :func:`rollout` still runs it (deprecated)."""

    def reset(self, observation: np.ndarray, info: Info) -> None:
        """Forget the previous episode."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The next action."""


AnyPolicy = Policy | LegacyPolicy
"""What :func:`rollout` accepts: a :class:`~hvff_gym.policies.base.Policy`, or for one
release a :class:`LegacyPolicy`."""


@dataclass(frozen=True)
class Step:
    """One control step, as :func:`rollout` hands it to ``on_step``.

    Attributes:
        index: Steps taken so far in the episode, this one included (1 for the first).
        observation: The observation after the step.
        action: The action taken.
        reward: The step's reward.
        terminated: Whether the episode terminated at this step.
        truncated: Whether it was truncated (by the env or by ``max_steps``).
        info: The ``info`` after the step.
        decision_ms: Wall-clock time of the ``act`` that chose ``action`` [ms].
    """

    index: int
    observation: np.ndarray
    action: np.ndarray
    reward: float
    terminated: bool
    truncated: bool
    info: Info
    decision_ms: float

    @property
    def done(self) -> bool:
        """Whether this is the episode's last step."""
        return self.terminated or self.truncated


@dataclass(frozen=True)
class Rollout:
    """One episode of a policy in an env.

    Attributes:
        observation: The last observation (to act on or inspect after a ``max_steps`` run).
        info: The last ``info`` (the reset's if no step was taken), with
            ``info["policy"] = {"counters": counters}`` added after the last step.
        poses: Every pose ``(x_m, y_m, heading_rad)``, the reset pose first, ``(T + 1, 3)``;
            with ``record=False`` only the reset pose and the last, ``(min(T + 1, 2), 3)``.
        actions: Every action taken, ``(T, 2)``; empty with ``record=False``.
        decision_ms: Wall-clock time of every ``act`` call [ms], ``(T,)``.
        outcome: ``"success"``, ``"collision"``, ``"collision_moving"`` or ``"timeout"``
            (see :data:`Outcome`).
        terminated: Whether the episode ended by termination (goal or contact).
        truncated: Whether it ended by a step limit (the env's or ``max_steps``).
        initial_plan: The policy's plan right after ``reset``, if it is a
            :class:`~hvff_gym.policies.base.PlanReporter` (else None).
        counters: The policy's counters at the end of the episode
            (:func:`~hvff_gym.policies.base.episode_counters`; ``{}`` if it reports none).
        plans: Every plan the policy made in the episode, first first
            (:func:`~hvff_gym.policies.base.plan_history`, read at the end).
    """

    observation: np.ndarray
    info: Info
    poses: np.ndarray
    actions: np.ndarray
    decision_ms: np.ndarray
    outcome: Outcome
    terminated: bool
    truncated: bool
    initial_plan: PlanSummary | None = None
    counters: dict[str, int] = field(default_factory=dict)
    plans: tuple[PlanSummary, ...] = ()

    @property
    def steps(self) -> int:
        """Control steps taken."""
        return int(self.decision_ms.shape[0])

    @property
    def success(self) -> bool:
        """The goal reached with no contact during the episode."""
        return self.outcome == "success"

    @property
    def collided(self) -> bool:
        """Whether any step had a contact (with a wall, a static or a moving obstacle)."""
        return self.outcome in ("collision", "collision_moving")


@functools.cache
def _reset_takes_seed(policy_type: type[Any]) -> bool:
    """Whether ``policy_type.reset`` accepts ``seed=`` (a keyword or ``**kwargs``).

    A signature that cannot be read counts as the current contract.
    """
    try:
        params = inspect.signature(policy_type.reset).parameters.values()
    except (AttributeError, TypeError, ValueError):
        return True
    return any(
        p.kind is p.VAR_KEYWORD
        or (p.name == "seed" and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD))
        for p in params
    )


def reset_policy(policy: AnyPolicy, observation: np.ndarray, info: Info, seed: int | None) -> None:
    """``policy.reset(observation, info, seed=seed)``, or the old contract for a
    :class:`LegacyPolicy`: ``policy.seed(seed)`` if it has a ``seed`` method and ``seed``
    is not None, then ``policy.reset(observation, info)``.

    Which one is decided once per class, from the signature of its ``reset``.
    """
    if _reset_takes_seed(type(policy)):
        policy.reset(observation, info, seed=seed)  # type: ignore[call-arg]
        return
    seed_method = getattr(policy, "seed", None)
    if seed is not None and callable(seed_method):
        seed_method(seed)
    policy.reset(observation, info)


def _pose(info: Info) -> tuple[float, float, float]:
    x_m, y_m, heading_rad = info["pose"]
    return float(x_m), float(y_m), float(heading_rad)


def rollout(
    env: gym.Env,
    policy: AnyPolicy,
    seed: int | None = None,
    *,
    options: dict[str, Any] | None = None,
    max_steps: int | None = None,
    on_step: Callable[[Step], None] | None = None,
    record: bool = True,
) -> Rollout:
    """Run one episode of ``policy`` in ``env`` to its end.

    Args:
        env: An hvff_gym env (its ``info`` has ``pose``, ``collision`` and ``is_success``),
            wrapped or not.
        policy: Reset with ``seed`` at the start (see :func:`reset_policy`).
        seed: Passed to ``env.reset`` and to ``policy.reset`` (a GA's run is seeded by it).
        options: Passed to ``env.reset`` (e.g. ``{"start": (x, y, heading_deg)}``).
        max_steps: End the episode after this many steps (counted as truncated), if the env
            has not ended it before; None: the env's own limit only.
        on_step: Called after every step with its :class:`Step` (e.g. to render a frame).
        record: Keep every pose and action; False keeps only the reset pose and the last
            (decision times are always kept).

    Returns:
        The :class:`Rollout`.

    Raises:
        ValueError: if ``max_steps`` is given and not >= 1, or the policy reports a counter
            or plan outside the contract (:func:`~hvff_gym.policies.base.episode_counters`).
    """
    if max_steps is not None and not (isinstance(max_steps, int) and max_steps >= 1):
        raise ValueError(f"rollout: max_steps must be an int >= 1 or None, got {max_steps!r}")
    obs, info = env.reset(seed=seed, options=options)
    reset_policy(policy, obs, info, seed)
    initial_plan = policy.plan_summary() if isinstance(policy, PlanReporter) else None
    poses = [_pose(info)]
    actions: list[np.ndarray] = []
    decision_ms: list[float] = []
    touched = touched_moving = terminated = truncated = False
    counters: dict[str, int] = {}
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(obs, info)
        decision_ms.append((time.perf_counter() - t0) * 1e3)
        obs, reward, terminated, truncated, info = env.step(action)
        if max_steps is not None and len(decision_ms) >= max_steps and not terminated:
            truncated = True
        touched = touched or bool(info["collision"])
        touched_moving = touched_moving or bool(info.get("collision_moving", False))
        if terminated or truncated:
            counters = episode_counters(policy)
            info = {**info, "policy": {"counters": dict(counters)}}
        if record:
            poses.append(_pose(info))
            actions.append(action)
        if on_step is not None:
            on_step(
                Step(
                    index=len(decision_ms),
                    observation=obs,
                    action=action,
                    reward=float(reward),
                    terminated=bool(terminated),
                    truncated=bool(truncated),
                    info=info,
                    decision_ms=decision_ms[-1],
                )
            )
    if not record and decision_ms:
        poses.append(_pose(info))
    outcome: Outcome = (
        "collision"
        if touched
        else "collision_moving"
        if touched_moving
        else "success"
        if info["is_success"]
        else "timeout"
    )
    return Rollout(
        observation=obs,
        info=info,
        poses=np.asarray(poses, dtype=np.float64),
        actions=np.asarray(actions, dtype=np.float32).reshape(-1, 2),
        decision_ms=np.asarray(decision_ms, dtype=np.float64),
        outcome=outcome,
        terminated=bool(terminated),
        truncated=bool(truncated),
        initial_plan=initial_plan,
        counters=counters,
        plans=tuple(plan_history(policy)),
    )
