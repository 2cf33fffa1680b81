"""The interface every scripted policy shares, and the helpers they have in common.

A scripted policy is built from the env's a-priori map (:class:`~hvff_gym.known_map.KnownMap`:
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


@runtime_checkable
class Policy(Protocol):
    """What the benchmark calls: ``reset`` at the start of an episode, ``act`` every step."""

    def reset(self, observation: np.ndarray, info: Info) -> None:
        """Forget the previous episode; ``observation`` and ``info`` come from ``env.reset``."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The next action, a ``float32`` array in the env's action space ``[-1, 1]^2``."""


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
            raise TypeError(f"{cls.__name__}.from_env needs an hvff_gym NavigationEnv "
                            f"(env.unwrapped.known_map), got {type(env.unwrapped).__name__}")
        return cls(known_map, **kwargs)

    def reset(self, observation: np.ndarray, info: Info) -> None:
        """Forget the previous episode."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The next action; subclasses implement it."""
        raise NotImplementedError

    def draw(self, canvas: Any) -> None:
        """Overlay hook: draw the policy's state on a :class:`hvff_gym.render.Canvas`.

        Register it with ``env.unwrapped.add_overlay(policy.draw)``.
        """

    # ------------------------------------------------------------------ helpers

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
            raise FloatingPointError(f"{type(self).__name__}: non-finite command "
                                     f"v={forward_mps!r}, omega={turn_rad_s!r}")
        return np.array([left / scale, right / scale], dtype=np.float32)


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to ``(-pi, pi]``."""
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


@dataclass(frozen=True)
class Rollout:
    """One episode of a policy in an env.

    Attributes:
        info: The last ``info``.
        poses: Every pose ``(x, y, heading_rad)``, the reset pose first, ``(T + 1, 3)``.
        actions: Every action taken, ``(T, 2)``.
        collided: Whether any step had a contact.
        terminated: Whether the episode ended by termination (goal or collision).
        truncated: Whether it ended by the step limit.
    """

    info: Info
    poses: np.ndarray
    actions: np.ndarray
    collided: bool
    terminated: bool
    truncated: bool

    @property
    def success(self) -> bool:
        """The goal reached with no contact during the episode."""
        return bool(self.info["is_success"]) and not self.collided


def rollout(env: gym.Env, policy: Policy, seed: int | None = None,
            options: dict[str, Any] | None = None) -> Rollout:
    """Run one episode: ``env.reset(seed, options)``, ``policy.reset``, then ``act``/``step``."""
    obs, info = env.reset(seed=seed, options=options)
    policy.reset(obs, info)
    poses = [info["pose"]]
    actions = []
    collided = terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(obs, info)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        collided = collided or bool(info["collision"])
        poses.append(info["pose"])
    return Rollout(info=info, poses=np.asarray(poses, dtype=np.float64),
                   actions=np.asarray(actions, dtype=np.float32).reshape(-1, 2),
                   collided=collided, terminated=terminated, truncated=truncated)
