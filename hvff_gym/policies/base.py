"""The interface every scripted policy shares, and the helpers they have in common.

A scripted policy is built from the env's a-priori map (:class:`~hvff_gym.envs.known_map.KnownMap`:
bounds, known obstacles, robot diameter, sensor geometry), e.g. ``VFFPolicy.from_env(env)``.
At each step it reads the ranges from the observation and the pose and goal from ``info``
(the robot's localisation, which the paper assumes solved), and nothing else: never the
simulator, never the unknown obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar, runtime_checkable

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


class ScriptedPolicy:
    """Base class of the scripted policies: holds the a-priori map and the sensor layout.

    Args:
        known_map: The a-priori map the policy may use (never the unknown obstacles).
    """

    name = "scripted"
    """Short name used by the benchmark's policy registry."""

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
        ends = np.stack((x + r * np.cos(angles), y + r * np.sin(angles)), axis=1)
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
