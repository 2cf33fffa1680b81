"""Per-episode metrics and their aggregates over the trials of one (workspace, policy).

Outcomes are exclusive: ``collision`` (a contact with a wall or a static obstacle; the env
terminates on it), else ``collision_moving`` (a contact with a moving obstacle, only in a
workspace that has them, :data:`MOVING_COLLISION_OUTCOME`), else ``success`` (goal reached),
else ``timeout`` (truncated at the step limit); ``error`` is an
episode that raised (the policy, or a worker that died twice under it, see
:mod:`hvff_gym.bench.runner`): it has no measurements, its traceback is in ``error``, and
it counts as a failure in the success rate and the BARN score, never as a success or a
timeout. Path length, path efficiency, time to goal and smoothness are averaged over the
*successful* episodes only (a robot stuck in a trap has a meaningless path length); they are
``None`` when no episode succeeded. Decision times are wall-clock, so they (and only they)
vary between runs.

A policy's own counters (:data:`hvff_gym.policies.base.COUNTER_KEYS`: re-plans, stalls, grid
fallback and planner steps, as its ``episode_counters()`` reports them at the end of the
episode) are columns of the episode, empty for a counter the policy does not report, and the
step counters are also given as a share of the episode's steps.

In a workspace with moving obstacles an episode also measures how close it came to them
(:class:`MovingProximity`): ``min_moving_distance_m``, the smallest distance between the
robot's edge and any moving obstacle after a step, and ``moving_danger_share``, the share of
its steps ending closer than :data:`DANGER_DISTANCE_M` (CrowdNav's "danger frequency",
Chen et al. 2019, whose discomfort distance is 0.2 m between the agents' edges); both are
None in a static workspace.

The BARN score is the navigation metric of the BARN challenge (Perille, Truong, Xiao and
Stone, "Benchmarking Metric Ground Navigation", SSRR 2020; the-barn-challenge's ``run.py``,
commit bf5a226, lines 184-187): per episode
``1[success] * OT / clip(AT, 2 OT, 8 OT)`` with ``OT`` the optimal time, the reference
length over the robot's maximum speed (``run.py``: ``path_length / 2`` for the Jackal's
2 m/s), and ``AT`` the episode's time. It lies in ``[0.125, 0.5]`` for a success (0.5 for
one at most twice the optimal time) and is 0 otherwise; a cell's score is its mean over
every trial.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hvff_gym.policies.base import COUNTER_KEYS, STEP_COUNTERS, PlanSummary

if TYPE_CHECKING:
    from hvff_gym.policies.rollout import Rollout

WILSON_Z = 1.959963984540054
"""Standard-normal quantile of a two-sided 95 % interval."""

MOVING_COLLISION_OUTCOME = "collision_moving"
"""The outcome of an episode that touched a moving obstacle (and no static one):
:func:`hvff_gym.policies.rollout.rollout`'s ``collision_moving``. ``collision`` stays the
static contacts only, so the two collision rates of :func:`aggregate` add up to all of them."""

ERROR_OUTCOME = "error"
"""The outcome of an episode that raised instead of ending (see :meth:`Episode.failed`)."""

DANGER_DISTANCE_M = 0.2
"""The comfort distance [m] between the robot's edge and a moving obstacle: a step ending
closer counts towards ``moving_danger_share`` (CrowdNav's discomfort distance, 0.2 m)."""

BARN_CLIP_LOW = 2.0
BARN_CLIP_HIGH = 8.0
"""The BARN score clips the episode's time to ``[2 OT, 8 OT]`` (``run.py``, line 187)."""


def barn_score(
    success: bool, reference_length_m: float | None, time_s: float | None, max_speed_mps: float
) -> float | None:
    """BARN's navigation score of one episode: ``1[success] * OT / clip(AT, 2 OT, 8 OT)``.

    Args:
        success: Whether the goal was reached without contact.
        reference_length_m: The reference (shortest feasible) length [m] of the episode.
        time_s: The episode's time AT [s] (read only on success).
        max_speed_mps: The robot's maximum speed [m/s]; ``OT = reference / max speed``.

    Returns:
        0.0 for a failed episode; for a success the score in ``[0.125, 0.5]``, or None if it
        has no reference length.

    Raises:
        ValueError: for a non-positive ``max_speed_mps``.
    """
    if max_speed_mps <= 0:
        raise ValueError(f"barn_score: max_speed_mps must be > 0, got {max_speed_mps}")
    if not success:
        return 0.0
    if reference_length_m is None or time_s is None or reference_length_m <= 0:
        return None
    optimal_s = reference_length_m / max_speed_mps
    clipped_s = min(max(time_s, BARN_CLIP_LOW * optimal_s), BARN_CLIP_HIGH * optimal_s)
    return float(optimal_s / clipped_s)


@dataclass(frozen=True)
class Episode:
    """What one episode measured.

    Attributes:
        workspace: Workspace name.
        policy: Policy spec.
        trial: Trial index k.
        seed: ``reset(seed=...)`` of the trial, ``S + k``.
        start_x_m, start_y_m, start_heading_rad: The jittered start pose (None for an
            ``error`` row, as every measurement below).
        outcome: ``"success"``, ``"collision"`` (static), ``"collision_moving"`` (a moving
            obstacle), ``"timeout"`` or ``"error"``.
        steps: Control steps taken.
        path_length_m: Distance driven [m].
        reference_length_m: The oracle's shortest feasible length from this start minus the
            goal radius [m] (None if the workspace has none at the oracle's margin).
        path_efficiency: ``reference_length_m / path_length_m`` if successful, else None.
        time_to_goal_s: Simulated time to the goal if successful [s], else None.
        smoothness_rad_per_m: Total absolute heading change / path length [rad/m].
        min_clearance_m: Smallest distance between the robot's edge and any obstacle [m].
        final_distance_m: Distance to the goal at the end [m].
        decision_ms_median, decision_ms_p99: Wall-clock time of ``policy.act`` [ms].
        barn_score: BARN's navigation score (:func:`barn_score`; None for an error row, or a
            success without a reference length).
        replans, stalls, sensed_replans, fallback_steps, planner_steps: The policy's
            counters at the end of the episode
            (:data:`~hvff_gym.policies.base.COUNTER_KEYS`); None where it reports none.
        fallback_share, planner_share: ``fallback_steps`` and ``planner_steps`` over the
            episode's steps (None where the counter is, or the episode took no step).
        min_moving_distance_m: Smallest distance between the robot's edge and any moving
            obstacle after a step [m] (0 at a contact; None in a workspace without moving
            obstacles, or an episode without a step).
        moving_danger_share: Share of the steps that ended closer than
            :data:`DANGER_DISTANCE_M` to a moving obstacle (None as above).
        error: The traceback of an ``error`` row, else ``""``.
    """

    workspace: str
    policy: str
    trial: int
    seed: int
    start_x_m: float | None
    start_y_m: float | None
    start_heading_rad: float | None
    outcome: str
    steps: int | None
    path_length_m: float | None
    reference_length_m: float | None
    path_efficiency: float | None
    time_to_goal_s: float | None
    smoothness_rad_per_m: float | None
    min_clearance_m: float | None
    final_distance_m: float | None
    decision_ms_median: float
    decision_ms_p99: float
    barn_score: float | None = None
    replans: int | None = None
    stalls: int | None = None
    sensed_replans: int | None = None
    sighted_holds: int | None = None
    vo_refusals: int | None = None
    fallback_steps: int | None = None
    planner_steps: int | None = None
    fallback_share: float | None = None
    planner_share: float | None = None
    min_moving_distance_m: float | None = None
    moving_danger_share: float | None = None
    error: str = ""

    def row(self) -> dict[str, Any]:
        """The episode as a flat dict (a row of ``episodes.csv``)."""
        return asdict(self)

    @classmethod
    def failed(cls, *, workspace: str, policy: str, trial: int, seed: int, error: str) -> Episode:
        """The row of an episode that raised: outcome ``error``, nothing measured.

        Args:
            workspace, policy, trial, seed: What the row names.
            error: The traceback (or the reason) as text; must not be empty.

        Raises:
            ValueError: for an empty ``error``.
        """
        if not error.strip():
            raise ValueError("Episode.failed: error must say what went wrong, got ''")
        return cls(
            workspace=workspace,
            policy=policy,
            trial=trial,
            seed=seed,
            start_x_m=None,
            start_y_m=None,
            start_heading_rad=None,
            outcome=ERROR_OUTCOME,
            steps=None,
            path_length_m=None,
            reference_length_m=None,
            path_efficiency=None,
            time_to_goal_s=None,
            smoothness_rad_per_m=None,
            min_clearance_m=None,
            final_distance_m=None,
            decision_ms_median=math.nan,
            decision_ms_p99=math.nan,
            barn_score=None,
            error=error,
        )


@dataclass
class EpisodeRun:
    """An episode's metrics plus what the report needs beyond them (not written to CSV).

    Attributes:
        episode: The metrics.
        decision_ms: Every step's decision time [ms].
        trajectory: The robot's positions ``(T, 2)`` [m] (trial 0 only, else empty).
        plans: Every plan the policy made in the episode, the one at the start first
            (trial 0 only; :func:`plans_of`): virtual goals and virtual obstacles.
        moving_paths: Each moving obstacle's centroid after every step, ``(k, T, 2)`` [m]
            (trial 0 of a workspace with moving obstacles only, else empty): they depend on
            the robot (``on_block``), so each episode has its own.
    """

    episode: Episode
    decision_ms: np.ndarray
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    plans: list[PlanSummary] = field(default_factory=list)
    moving_paths: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))


def plans_of(run: Rollout) -> list[PlanSummary]:
    """Every plan of an episode that has something to draw, in order: ``run.plans`` (the
    policy's ``plan_history``), with the plan at the start (``run.initial_plan``) put first
    if the history does not begin with it (a policy without ``plan_history`` reports its
    last plan only)."""
    plans = list(run.plans)
    if run.initial_plan is not None and (not plans or plans[0] != run.initial_plan):
        plans.insert(0, run.initial_plan)
    return [p for p in plans if p.virtual_goals or p.virtual_obstacle_segment is not None]


def _distance_to_edges(point: np.ndarray, polygons: list[np.ndarray]) -> float:
    """Distance [m] from ``point`` to the nearest edge of any of ``polygons`` (``(n_i, 2)``
    vertices each). The robot's centre never enters an obstacle (the episode ends at the
    contact, with the robot's edge still outside), so the edges are the obstacle's surface."""
    a = np.concatenate([np.asarray(v, dtype=np.float64) for v in polygons])
    b = np.concatenate([np.roll(np.asarray(v, dtype=np.float64), -1, axis=0) for v in polygons])
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    along = np.einsum("ij,ij->i", point - a, ab)
    t = np.clip(np.divide(along, length2, out=np.zeros_like(along), where=length2 > 0), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * ab - point).T)))


class MovingProximity:
    """A :func:`~hvff_gym.policies.rollout.rollout` ``on_step`` callback that records, after
    every step, the distance between the robot's edge and the nearest moving obstacle.

    Args:
        world: The env's :class:`~hvff_gym.sim.world.World` (its ``moving`` obstacles and
            ``radius_m``); a world without moving obstacles records nothing.
    """

    def __init__(self, world: Any) -> None:
        self._world = world
        self.distances_m: list[float] = []
        self.centres: list[tuple[tuple[float, float], ...]] = []
        """Each moving obstacle's centroid after every step [m] (the figures' paths)."""

    def __call__(self, step: Any) -> None:
        """Record the distance and the obstacles' centroids after ``step`` (a
        :class:`~hvff_gym.policies.rollout.Step`)."""
        moving = self._world.moving
        if moving is None or not len(moving):
            return
        self.centres.append(moving.poses())
        centre = np.asarray(step.info["pose"][:2], dtype=np.float64)
        self.distances_m.append(
            max(0.0, _distance_to_edges(centre, moving.polygons()) - float(self._world.radius_m))
        )

    def paths(self) -> np.ndarray:
        """The centroids recorded, ``(k, T, 2)`` [m] for ``k`` obstacles over ``T`` steps
        (``(0, 0, 2)`` if none was)."""
        if not self.centres:
            return np.zeros((0, 0, 2))
        return np.asarray(self.centres, dtype=np.float64).transpose(1, 0, 2)

    def summary(self) -> tuple[float | None, float | None]:
        """``(min_moving_distance_m, moving_danger_share)`` of the steps recorded, or
        ``(None, None)`` if none was."""
        if not self.distances_m:
            return None, None
        d = np.asarray(self.distances_m)
        return float(d.min()), float(np.mean(d < DANGER_DISTANCE_M))


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    The bounds are clamped so that ``0 <= lo <= successes / trials <= hi <= 1`` holds
    exactly in floating point, with ``lo == 0`` for no success and ``hi == 1`` for all: the
    formula's rounding otherwise puts a bound a few 1e-17 past the rate (0/3 gave a lower
    bound of 5.6e-17), and an error bar ``rate - lo`` turns negative.

    Raises:
        ValueError: if ``trials < 1`` or ``successes`` is not in ``[0, trials]``.
    """
    if trials <= 0:
        raise ValueError(f"wilson_interval: trials must be >= 1, got {trials}")
    if not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval: successes must be in [0, {trials}], got {successes}")
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    lo = 0.0 if successes == 0 else min(p, max(0.0, centre - half))
    hi = 1.0 if successes == trials else max(p, min(1.0, centre + half))
    return lo, hi


def smoothness_rad_per_m(headings_rad: np.ndarray, path_length_m: float) -> float | None:
    """Mean absolute heading change per metre: ``sum |wrap(dh)| / path length``."""
    if path_length_m <= 1e-9 or headings_rad.size < 2:
        return None
    dh = np.diff(headings_rad)
    dh = np.arctan2(np.sin(dh), np.cos(dh))
    return float(np.sum(np.abs(dh)) / path_length_m)


def measure(
    run: Rollout,
    *,
    workspace: str,
    policy: str,
    trial: int,
    seed: int,
    goal_radius_m: float,
    full_reference_length_m: float | None,
    max_speed_mps: float,
    proximity: MovingProximity | None = None,
) -> Episode:
    """An episode's metrics, from its :class:`~hvff_gym.policies.rollout.Rollout`.

    Args:
        run: The episode (recorded: every pose is needed for the smoothness).
        workspace, policy, trial, seed: What the row names.
        goal_radius_m: The env's goal radius [m].
        full_reference_length_m: The oracle's shortest feasible length from the start to the
            goal centre [m] (None if it has none; only read for a successful episode).
        max_speed_mps: The robot's maximum speed [m/s], for the BARN score's optimal time.
        proximity: What :class:`MovingProximity` recorded in the episode (None, or nothing
            recorded, for a workspace without moving obstacles).
    """
    x0, y0, h0 = (float(v) for v in run.poses[0])
    info = run.info
    path_m = float(info["path_length_m"])
    success = run.outcome == "success"
    reference = efficiency = None
    if success and full_reference_length_m is not None:
        reference = full_reference_length_m - goal_radius_m
        efficiency = reference / path_m if path_m > 0 else None
    times = run.decision_ms
    time_to_goal = float(info["time_s"]) if success else None
    counters: dict[str, Any] = {k: run.counters.get(k) for k in COUNTER_KEYS}
    for key in STEP_COUNTERS:
        steps = counters[key]
        share = steps / run.steps if steps is not None and run.steps else None
        counters[key.removesuffix("_steps") + "_share"] = share
    min_moving_m, danger_share = (None, None) if proximity is None else proximity.summary()
    return Episode(
        workspace=workspace,
        policy=policy,
        trial=trial,
        seed=seed,
        start_x_m=x0,
        start_y_m=y0,
        start_heading_rad=h0,
        outcome=run.outcome,
        steps=run.steps,
        path_length_m=path_m,
        reference_length_m=reference,
        path_efficiency=efficiency,
        time_to_goal_s=time_to_goal,
        smoothness_rad_per_m=smoothness_rad_per_m(run.poses[:, 2], path_m),
        min_clearance_m=float(info["min_clearance_m"]),
        final_distance_m=float(info["distance_to_goal"]),
        decision_ms_median=float(np.median(times)) if times.size else math.nan,
        decision_ms_p99=float(np.percentile(times, 99)) if times.size else math.nan,
        barn_score=barn_score(success, reference, time_to_goal, max_speed_mps),
        min_moving_distance_m=min_moving_m,
        moving_danger_share=danger_share,
        **counters,
    )


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def aggregate_counters(episodes: list[Episode]) -> dict[str, Any]:
    """The policy's counters over the episodes that report them.

    Returns:
        ``{counter: {"episodes", "total", "mean", "max"}}`` for each counter of
        :data:`~hvff_gym.policies.base.COUNTER_KEYS` that at least one episode reports
        (``episodes``: how many; the others over those), plus for the step counters
        ``mean_share``, the mean of the per-episode shares of the steps; ``{}`` for a policy
        that reports none.
    """
    out: dict[str, Any] = {}
    for key in COUNTER_KEYS:
        values = [v for e in episodes if (v := getattr(e, key)) is not None]
        if not values:
            continue
        entry: dict[str, Any] = {
            "episodes": len(values),
            "total": int(sum(values)),
            "mean": float(np.mean(values)),
            "max": int(max(values)),
        }
        if key in STEP_COUNTERS:
            share_key = key.removesuffix("_steps") + "_share"
            shares = [v for e in episodes if (v := getattr(e, share_key)) is not None]
            entry["mean_share"] = float(np.mean(shares)) if shares else None
        out[key] = entry
    return out


def aggregate(runs: list[EpisodeRun]) -> dict[str, Any]:
    """The ``summary.json`` entry of one (workspace, policy) from its episodes' runs.

    ``success_rate``, ``collision_rate``, ``collision_moving_rate``, ``timeout_rate`` and
    ``error_rate`` sum to 1 over every trial: ``collision_rate`` counts the contacts with a
    wall or a static obstacle only (outcome ``collision``, as before moving obstacles
    existed) and ``collision_moving_rate`` those with a moving obstacle (outcome
    ``collision_moving``; always 0 in a static workspace), so every contact is their sum (an
    episode touching both counts as ``collision``, see
    :func:`~hvff_gym.policies.rollout.rollout`). ``errors`` counts the episodes that
    raised; ``barn_score`` is the mean BARN score over every trial (an error scoring 0),
    None if a success has no reference length. ``counters`` is :func:`aggregate_counters`;
    ``successes_with_fallback`` counts the successes whose ``fallback_steps`` is above 0
    (None if the policy reports no ``fallback_steps``).

    Where an episode measured its distance to the moving obstacles (a workspace that has
    them, :class:`MovingProximity`), two more keys: ``min_moving_distance_m``, the smallest
    over the episodes, and ``moving_danger_share``, the mean of the episodes'
    ``moving_danger_share``; a static workspace's entry has neither, as before.
    """
    eps = [r.episode for r in runs]
    n = len(eps)
    ok = [e for e in eps if e.outcome == "success"]
    lo, hi = wilson_interval(len(ok), n)
    lengths = [e.path_length_m for e in ok if e.path_length_m is not None]
    clearances = [e.min_clearance_m for e in eps if e.min_clearance_m is not None]
    # An errored episode scores 0, as it counts against the success rate; a success without
    # a reference length leaves the cell without a score (it cannot be scored honestly).
    scored = [0.0 if e.outcome == ERROR_OUTCOME else e.barn_score for e in eps]
    scores = [v for v in scored if v is not None]
    effs = [e.path_efficiency for e in ok if e.path_efficiency is not None]
    smooth = [e.smoothness_rad_per_m for e in ok if e.smoothness_rad_per_m is not None]
    times = np.concatenate([r.decision_ms for r in runs]) if runs else np.zeros(0)
    moving_min = [v for e in eps if (v := e.min_moving_distance_m) is not None]
    danger = [v for e in eps if (v := e.moving_danger_share) is not None]
    moving: dict[str, Any] = (
        {"min_moving_distance_m": min(moving_min), "moving_danger_share": _mean(danger)}
        if moving_min
        else {}
    )
    return {
        "trials": n,
        "successes": len(ok),
        "success_rate": len(ok) / n,
        "success_ci95": [lo, hi],
        "collision_rate": sum(e.outcome == "collision" for e in eps) / n,
        "collision_moving_rate": sum(e.outcome == MOVING_COLLISION_OUTCOME for e in eps) / n,
        "timeout_rate": sum(e.outcome == "timeout" for e in eps) / n,
        "errors": sum(e.outcome == ERROR_OUTCOME for e in eps),
        "error_rate": sum(e.outcome == ERROR_OUTCOME for e in eps) / n,
        "path_length_m": _mean(lengths),
        "path_length_std_m": float(np.std(lengths, ddof=1)) if len(lengths) > 1 else None,
        "path_efficiency": _mean(effs),
        "time_to_goal_s": _mean([e.time_to_goal_s for e in ok if e.time_to_goal_s is not None]),
        "smoothness_rad_per_m": _mean(smooth),
        "min_clearance_m": min(clearances) if clearances else None,
        "barn_score": float(np.mean(scores)) if scores and len(scores) == n else None,
        "decision_ms_median": float(np.median(times)) if times.size else None,
        "decision_ms_p99": float(np.percentile(times, 99)) if times.size else None,
        "counters": aggregate_counters(eps),
        "successes_with_fallback": (
            sum((e.fallback_steps or 0) > 0 for e in ok)
            if any(e.fallback_steps is not None for e in eps)
            else None
        ),
        **moving,
    }
