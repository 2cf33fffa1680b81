"""The interface every scripted policy shares, and the helpers they have in common.

A scripted policy is built from the env's a-priori map (:class:`~hvff_gym.envs.known_map.KnownMap`:
bounds, known obstacles, robot diameter, sensor geometry), e.g. ``VFFPolicy.from_env(env)``.
At each step it reads the ranges from the observation and the pose and goal from ``info``
(the robot's localisation, which the paper assumes solved), and nothing else: never the
simulator, never the unknown obstacles.

Every policy class declares what it reads, its *track* (:data:`Information`), and whether it
searches the map (:data:`Planner`), as the class attributes ``information`` and
``planner``; the benchmark groups and ranks policies by them (:func:`declared_track`). It
may also report per-episode counters (:meth:`ScriptedPolicy.episode_counters`, keys from
:data:`COUNTER_KEYS`) and every plan it made (:meth:`ScriptedPolicy.plan_history`), which
:func:`~hvff_gym.policies.rollout.rollout` collects at the end of the episode
(:func:`episode_counters`, :func:`plan_history` give the defaults for any policy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol, TypeVar, get_args, runtime_checkable

import gymnasium as gym
import numpy as np

from hvff_gym.envs.known_map import KnownMap

Info = dict[str, Any]
"""The env's ``info`` dict."""

_P = TypeVar("_P", bound="ScriptedPolicy")
_C = TypeVar("_C")


@runtime_checkable
class Policy(Protocol):
    """What :func:`~hvff_gym.policies.rollout.rollout` (and so the benchmark) calls:
    ``reset`` at the start of an episode, ``act`` every step."""

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Forget the previous episode; ``observation`` and ``info`` come from ``env.reset``.

        ``seed`` is the episode's seed (the one ``env.reset`` got): a policy that draws
        random numbers (a GA's run) seeds them with it; None leaves that to the policy.
        """

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The next action, a ``float32`` array in the env's action space ``[-1, 1]^2``."""


Information = Literal["sensors", "known-map", "full-map"]
"""What a policy reads, its information track:

- ``"sensors"``: the range readings, the pose and the goal (the observation and ``info``);
- ``"known-map"``: also the a-priori known obstacles (``env.unwrapped.known_map``, or
  features computed from it), never the unknown ones;
- ``"full-map"``: every obstacle, known or not (the oracle): a reference, never a
  competitor.

A policy whose class declares nothing (a plugin) is shown as :data:`UNKNOWN`. A policy
that may read the known map declares ``"known-map"`` even where the map is empty
(``--hide-map``): the track is what it is allowed to read, not what a workspace offers.
"""

Planner = Literal["none", "local", "global"]
"""Whether a policy searches, and over what:

- ``"none"``: no search; the action follows from the readings and the policy's state by a
  rule or a network (VFF's forces, Bug2's m-line, PPO);
- ``"local"``: a search over options around the robot (DWA's admissible arcs, VFH+'s
  candidate valleys, TangentBug's local tangent graph);
- ``"global"``: a search over the map from the robot to the goal (a visibility-graph or
  grid path, a GA's evolved path, or a cost-to-go field the policy reads).
"""

INFORMATION_TRACKS: tuple[Information, ...] = get_args(Information)
"""The information tracks, in the order the benchmark's reports list them."""

PLANNERS: tuple[Planner, ...] = get_args(Planner)
"""The planner kinds."""

UNKNOWN = "unknown"
"""The track and planner of a policy whose class declares none (listed after every track)."""

TRACK_ORDER: tuple[str, ...] = (*INFORMATION_TRACKS, UNKNOWN)
"""The order in which the reports group policies: sensors, known-map, full-map, unknown."""


@dataclass(frozen=True)
class Track:
    """What a policy declares it reads and how it plans (:func:`declared_track`).

    Attributes:
        information: One of :data:`INFORMATION_TRACKS`, or :data:`UNKNOWN`.
        planner: One of :data:`PLANNERS`, or :data:`UNKNOWN`.
    """

    information: str
    planner: str


def declared_track(policy: Any) -> Track:
    """The ``information`` and ``planner`` a policy class (or instance) declares.

    An attribute that is missing is :data:`UNKNOWN` (a plugin that declares nothing).

    Raises:
        ValueError: for a declared value outside the vocabulary, naming the class, the
            attribute, the value and the valid ones.
    """
    cls = policy if isinstance(policy, type) else type(policy)
    values = []
    for attribute, valid in (("information", INFORMATION_TRACKS), ("planner", PLANNERS)):
        value = getattr(cls, attribute, UNKNOWN)
        if value != UNKNOWN and value not in valid:
            raise ValueError(
                f"{cls.__module__}.{cls.__qualname__}.{attribute} = {value!r} is not one of "
                f"{', '.join(map(repr, valid))}; declare one of them "
                f"(hvff_gym.policies.base.{attribute.capitalize()}) or leave it out"
            )
        values.append(str(value))
    return Track(information=values[0], planner=values[1])


COUNTER_KEYS: tuple[str, ...] = (
    "replans",
    "stalls",
    "sensed_replans",
    "sighted_holds",
    "vo_refusals",
    "fallback_steps",
    "planner_steps",
)
"""The per-episode counters a policy may report (:meth:`ScriptedPolicy.episode_counters`):

- ``replans``: re-plans made after the start (stalls, a target reached into a trap);
- ``stalls``: re-plans called by a stall (no progress toward the target);
- ``sensed_replans``: re-plans called by obstacles sensed on the way (``hvff+``);
- ``sighted_holds``: steps on which a virtual goal within reach was not counted reached,
  the next target being out of sight on the sensed map (``hvff+``'s
  ``StallParams.sighted_reach``);
- ``vo_refusals``: virtual-obstacle sizes its safety check refused (``hvff+``: by default
  because they closed VFF's descent toward the first virtual goal, ``StallParams.vo_descent``;
  up to three a placement);
- ``fallback_steps``: steps steered along a grid-fallback path;
- ``planner_steps``: steps steered toward a planner's point (a virtual goal, a graph
  vertex) rather than the goal itself.

A policy reports the ones it has; a key it does not report stays empty in the outputs.
"""

STEP_COUNTERS: tuple[str, ...] = ("fallback_steps", "planner_steps")
"""The counters that count steps, reported also as a share of the episode's steps."""


Point = tuple[float, float]
"""A position ``(x_m, y_m)`` [m]."""


@dataclass(frozen=True)
class PlanSummary:
    """What a policy planned, as the benchmark's figures draw it.

    Attributes:
        virtual_goals: Virtual goals ``(x_m, y_m)`` in the order the robot visits them.
        virtual_obstacle_segment: The virtual obstacle's end points, if one was placed.
    """

    virtual_goals: tuple[Point, ...] = ()
    virtual_obstacle_segment: tuple[Point, Point] | None = None


@runtime_checkable
class PlanReporter(Protocol):
    """Optional: a policy that reports its plan (HVFF's virtual goals and obstacle).

    :func:`~hvff_gym.policies.rollout.rollout` asks right after ``reset`` and keeps the
    answer in ``Rollout.initial_plan``; the benchmark draws it for trial 0.
    """

    def plan_summary(self) -> PlanSummary | None:
        """The current plan (None before the first ``reset``)."""


@runtime_checkable
class EpisodeReporter(Protocol):
    """Optional: a policy that reports what it did in an episode (read at its end).

    :class:`ScriptedPolicy` has both methods with their defaults; :func:`episode_counters`
    and :func:`plan_history` give the same defaults for a policy that has neither.
    """

    def episode_counters(self) -> dict[str, int]:
        """This episode's counters, keys from :data:`COUNTER_KEYS` (``{}``: none)."""

    def plan_history(self) -> list[PlanSummary]:
        """Every plan of this episode, in the order they were made (the first first)."""


def _default_plan_history(policy: Any) -> list[PlanSummary]:
    summary = getattr(policy, "plan_summary", None)
    plan = summary() if callable(summary) else None
    return [plan] if isinstance(plan, PlanSummary) else []


def episode_counters(policy: Any) -> dict[str, int]:
    """``policy.episode_counters()`` checked, or ``{}`` for a policy without the method.

    Raises:
        ValueError: naming the policy's class, for a key outside :data:`COUNTER_KEYS` (with
            the valid ones) or a value that is not an int >= 0.
    """
    method = getattr(policy, "episode_counters", None)
    counters = method() if callable(method) else {}
    name = type(policy).__name__
    if not isinstance(counters, dict):
        raise ValueError(
            f"{name}.episode_counters() must return a dict[str, int], got {type(counters).__name__}"
        )
    for key, value in counters.items():
        if key not in COUNTER_KEYS:
            raise ValueError(
                f"{name}.episode_counters(): unknown counter {key!r}; valid: "
                f"{', '.join(COUNTER_KEYS)}"
            )
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"{name}.episode_counters(): {key} must be an int >= 0, got {value!r}")
    return {k: int(counters[k]) for k in COUNTER_KEYS if k in counters}


def plan_history(policy: Any) -> list[PlanSummary]:
    """``policy.plan_history()``, or for a policy without it ``[policy.plan_summary()]``
    (if it is a :class:`PlanReporter` with a plan), else ``[]``.

    Raises:
        ValueError: naming the policy's class, if an entry is not a :class:`PlanSummary`.
    """
    method = getattr(policy, "plan_history", None)
    plans = list(method()) if callable(method) else _default_plan_history(policy)
    for plan in plans:
        if not isinstance(plan, PlanSummary):
            raise ValueError(
                f"{type(policy).__name__}.plan_history() must return PlanSummary entries, "
                f"got {type(plan).__name__}"
            )
    return plans


class ScriptedPolicy:
    """Base class of the scripted policies: holds the a-priori map and the sensor layout.

    A subclass that the benchmark registers declares its own ``information`` and
    ``planner`` (:data:`Information`, :data:`Planner`); this base declares neither, so that
    none is inherited by mistake.

    Args:
        known_map: The a-priori map the policy may use (never the unknown obstacles).
    """

    name = "scripted"
    """Short name used by the benchmark's policy registry."""

    information: ClassVar[Information]
    """What the policy reads (:data:`Information`)."""

    planner: ClassVar[Planner]
    """Whether it searches, and over what (:data:`Planner`)."""

    def __init__(self, known_map: KnownMap) -> None:
        self.known_map = known_map
        self.ray_angles_rad = known_map.sensor.ray_angles_rad
        self.max_range_m = known_map.sensor.max_range_m

    @classmethod
    def from_env(cls: type[_P], env: gym.Env, **kwargs: Any) -> _P:
        """Build the policy from ``env.unwrapped.known_map`` (and nothing else of the env)."""
        known_map = getattr(env.unwrapped, "known_map", None)
        if not isinstance(known_map, KnownMap):
            raise TypeError(
                f"{cls.__name__}.from_env needs an hvff_gym NavigationEnv "
                f"(env.unwrapped.known_map), got {type(env.unwrapped).__name__}"
            )
        return cls(known_map, **kwargs)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Forget the previous episode (``seed``: see :meth:`Policy.reset`)."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The next action; subclasses implement it."""
        raise NotImplementedError

    def episode_counters(self) -> dict[str, int]:
        """This episode's counters (keys from :data:`COUNTER_KEYS`); none by default."""
        return {}

    def plan_history(self) -> list[PlanSummary]:
        """Every plan of this episode, first first; by default the current plan alone
        (``[plan_summary()]``) if the policy reports one, else ``[]``."""
        return _default_plan_history(self)

    def draw(self, canvas: Any) -> None:
        """Overlay hook: draw the policy's state on a :class:`hvff_gym.render.Canvas`.

        Register it with ``env.unwrapped.add_overlay(policy.draw)``.
        """

    # ------------------------------------------------------------------ helpers

    def checked_params(self, value: _C | None, kind: type[_C], argument: str = "params") -> _C:
        """A constructor argument that holds a parameter dataclass: ``kind()`` if None.

        Args:
            value: What the caller passed.
            kind: The dataclass it must be an instance of.
            argument: The argument's name, for the message.

        Returns:
            ``value``, or ``kind()`` (its defaults) if ``value`` is None.

        Raises:
            TypeError: if ``value`` is neither None nor a ``kind``, naming the policy class,
                the argument, what was passed and how to build the right one.
        """
        if value is None:
            return kind()
        if not isinstance(value, kind):
            raise TypeError(
                f"{type(self).__name__}({argument}=...) must be a {kind.__name__}, got "
                f"{type(value).__name__}; build one with {kind.__name__}(...)"
            )
        return value

    def capped_speeds(
        self, max_speed_mps: float | None, max_turn_rate_rad_s: float | None
    ) -> tuple[float, float]:
        """The drive's forward speed and turn rate limits, each lowered to a policy's cap.

        Args:
            max_speed_mps: The policy's forward speed cap [m/s]; None: the drive's v_max.
            max_turn_rate_rad_s: Its turn rate cap [rad/s]; None: the drive's ``2 v_max / b``.

        Returns:
            ``(v_max_mps, omega_max_rad_s)``, never above the drive's limits.
        """
        v_drive = self.known_map.drive.max_wheel_speed_mps
        omega_drive = self.known_map.max_turn_rate_rad_s
        v_max = v_drive if max_speed_mps is None else min(max_speed_mps, v_drive)
        omega_max = (
            omega_drive if max_turn_rate_rad_s is None else min(max_turn_rate_rad_s, omega_drive)
        )
        return v_max, omega_max

    def ranges_m(self, observation: np.ndarray) -> np.ndarray:
        """The range readings [m] from an observation (the first N entries, de-normalised)."""
        n = self.ray_angles_rad.shape[0]
        return np.asarray(observation[:n], dtype=np.float64) * self.max_range_m

    def hit_points(self, observation: np.ndarray, info: Info) -> tuple[np.ndarray, np.ndarray]:
        """World coordinates of every ray's end ``(N, 2)`` and a mask of real hits ``(N,)``.

        A reading at max range is no hit (nothing within range along that ray).
        """
        x, y, heading = info["pose"]
        r = self.ranges_m(observation)
        angles = self.ray_angles_rad + heading
        ends = np.empty((angles.shape[0], 2))  # np.stack's values, without its overhead
        ends[:, 0] = x + r * np.cos(angles)
        ends[:, 1] = y + r * np.sin(angles)
        return ends, r < self.max_range_m - 1e-9

    def wheel_command(self, forward_mps: float, turn_rad_s: float) -> np.ndarray:
        """Unicycle command -> normalised wheel speeds, scaled down to stay in ``[-1, 1]``.

        Scaling both wheels together keeps the commanded curvature when a wheel saturates.
        """
        v_max = self.known_map.drive.max_wheel_speed_mps
        half_base = 0.5 * self.known_map.robot_diameter_m
        left = (forward_mps - turn_rad_s * half_base) / v_max
        right = (forward_mps + turn_rad_s * half_base) / v_max
        scale = max(1.0, abs(left), abs(right))
        if not (math.isfinite(left) and math.isfinite(right)):
            raise FloatingPointError(
                f"{type(self).__name__}: non-finite command v={forward_mps!r}, omega={turn_rad_s!r}"
            )
        return np.array([left / scale, right / scale], dtype=np.float32)


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to ``(-pi, pi]``."""
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def __getattr__(name: str) -> Any:
    """``Rollout`` and ``rollout`` moved to :mod:`hvff_gym.policies.rollout`; importing them
    from here still works for one release, with a :class:`DeprecationWarning`."""
    if name in ("Rollout", "rollout"):
        import importlib
        import warnings

        module = importlib.import_module("hvff_gym.policies.rollout")
        warnings.warn(
            f"hvff_gym.policies.base.{name} moved: import it from hvff_gym.policies.rollout",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
