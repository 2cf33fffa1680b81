"""Episode settings (:class:`EpisodeConfig`) and the start of an episode: options, jitter.

Imports neither pymunk nor gymnasium: the env hands in its ``np_random`` and a free-space
test, so that the rules for a start live here once.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym

from hvff_gym._config import check_finite, coerce_config, is_real
from hvff_gym.envs.limits import check_max_episode_steps
from hvff_gym.workspace import MAX_HEADING_DEG, StartPose, Workspace, load_workspace

OnCollision = Literal["terminate", "continue"]
"""What a contact with a wall or obstacle does to the episode."""
ON_COLLISION_CHOICES: tuple[OnCollision, ...] = ("terminate", "continue")
"""The valid :attr:`EpisodeConfig.on_collision` values."""
MAX_HEADING_JITTER_DEG = 180.0
"""Largest ``heading_jitter_deg`` [deg]: +-180 already draws every heading."""
START_DRAWS = 100
"""Jittered starts tried before falling back to the nominal start."""


@dataclass(frozen=True)
class EpisodeConfig:
    """How an episode starts and ends (validated here, once, for every env).

    ``NavigationEnv(episode=...)`` takes one (or a dict of its fields); the loose keyword
    arguments of ``gym.make`` (``goal_radius_m=``, ``collision=``, ``start_jitter_m=``,
    ``heading_jitter_deg=``, ``max_episode_steps=``) build one as well, see
    :meth:`from_arguments`.

    Attributes:
        goal_radius_m: The goal is reached within this distance of its centre [m], > 0.
        on_collision: ``"terminate"`` ends the episode at a contact, ``"continue"`` goes on
            (the keyword argument is ``collision=``).
        start_jitter_m: Start position drawn uniformly within this radius of the workspace's
            start [m], >= 0.
        heading_jitter_deg: Start heading drawn within +- this of the workspace's [deg],
            0 to 180.
        max_episode_steps: Truncation after this many steps, an int >= 1; None: the
            workspace's default (:mod:`hvff_gym.envs.limits`). An env's own
            ``env.unwrapped.episode`` always holds the limit in force. Through ``gym.make``
            of a shipped id this field holds over the id's registered limit (its
            ``TimeLimit`` is set to it); giving ``gym.make``'s own ``max_episode_steps=``
            as well, with another value, raises ``ValueError``.
        on_collision_moving: The same for a contact with a moving obstacle (the keyword
            argument is ``collision_moving=``; only workspaces with moving obstacles have
            such contacts).
    """

    goal_radius_m: float = 0.3
    on_collision: OnCollision = "terminate"
    start_jitter_m: float = 0.25
    heading_jitter_deg: float = 15.0
    max_episode_steps: int | None = None
    on_collision_moving: OnCollision = "terminate"

    def __post_init__(self) -> None:
        if self.on_collision not in ON_COLLISION_CHOICES:
            raise ValueError(
                f"EpisodeConfig.on_collision (the collision= argument) must be "
                f"'terminate' or 'continue', got {self.on_collision!r}; "
                f"'continue' keeps the episode going after a contact"
            )
        if self.on_collision_moving not in ON_COLLISION_CHOICES:
            raise ValueError(
                f"EpisodeConfig.on_collision_moving (the collision_moving= argument) must be "
                f"'terminate' or 'continue', got {self.on_collision_moving!r}; "
                f"'continue' keeps the episode going after a contact with a moving obstacle"
            )
        check_finite(
            "EpisodeConfig.",
            (
                ("goal_radius_m", self.goal_radius_m),
                ("start_jitter_m", self.start_jitter_m),
                ("heading_jitter_deg", self.heading_jitter_deg),
            ),
            strict=False,
        )
        if self.goal_radius_m <= 0:
            raise ValueError(
                f"EpisodeConfig.goal_radius_m must be > 0, got "
                f"{self.goal_radius_m!r}; use e.g. 0.3 (metres)"
            )
        if self.heading_jitter_deg > MAX_HEADING_JITTER_DEG:
            raise ValueError(
                f"EpisodeConfig.heading_jitter_deg must be in "
                f"[0, {MAX_HEADING_JITTER_DEG:g}] (+-180 deg already covers "
                f"every heading), got {self.heading_jitter_deg!r}"
            )
        for name in ("goal_radius_m", "start_jitter_m", "heading_jitter_deg"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.max_episode_steps is not None:
            object.__setattr__(
                self, "max_episode_steps", check_max_episode_steps(self.max_episode_steps)
            )

    @classmethod
    def from_arguments(
        cls,
        episode: EpisodeConfig | Mapping[str, Any] | None = None,
        *,
        goal_radius_m: float = 0.3,
        collision: OnCollision = "terminate",
        start_jitter_m: float = 0.25,
        heading_jitter_deg: float = 15.0,
        max_episode_steps: int | None = None,
        collision_moving: OnCollision = "terminate",
    ) -> EpisodeConfig:
        """The config of ``episode=`` or, without it, of the loose keyword arguments.

        Args:
            episode: A config, a dict of its fields, or None (then the keywords apply).
            goal_radius_m: The keyword arguments of ``gym.make``, this one and the five
                below (``collision`` is ``on_collision``, ``collision_moving`` is
                ``on_collision_moving``).
            collision: See ``goal_radius_m``.
            start_jitter_m: See ``goal_radius_m``.
            heading_jitter_deg: See ``goal_radius_m``.
            max_episode_steps: See ``goal_radius_m``.
            collision_moving: See ``goal_radius_m``.

        Raises:
            ValueError: for a bad value (naming the field, the value and the fix), an unknown
                key in a dict, or a keyword that differs from its default while
                ``episode=`` is given too (say each setting once).
            TypeError: for an ``episode`` that is neither a config, a dict nor None.
        """
        loose: dict[str, Any] = {
            "goal_radius_m": goal_radius_m,
            "on_collision": collision,
            "start_jitter_m": start_jitter_m,
            "heading_jitter_deg": heading_jitter_deg,
            "max_episode_steps": max_episode_steps,
            "on_collision_moving": collision_moving,
        }
        if episode is None:
            return cls(**loose)
        config = coerce_config(
            dict(episode) if isinstance(episode, Mapping) else episode,
            cls,
            "NavigationEnv(episode=...)",
        )
        defaults = cls()
        for name, value in loose.items():
            default = getattr(defaults, name)
            if value is not default and value != default:
                keyword = name.removeprefix("on_")
                raise ValueError(
                    f"NavigationEnv: {keyword}={value!r} and episode= are both "
                    f"given; put {name} into episode= (or drop episode=)"
                )
        return config

    def as_keywords(self) -> dict[str, Any]:
        """The settings under the names of ``gym.make``'s keyword arguments.

        The order and names are those of ``summary.json``'s ``config.env`` (a contract):
        ``max_episode_steps``, ``goal_radius_m``, ``start_jitter_m``, ``heading_jitter_deg``,
        ``collision``; then ``collision_moving`` only when it is not the default
        ``"terminate"`` (so that no summary written before moving obstacles changes).
        """
        keywords: dict[str, Any] = {
            "max_episode_steps": self.max_episode_steps,
            "goal_radius_m": self.goal_radius_m,
            "start_jitter_m": self.start_jitter_m,
            "heading_jitter_deg": self.heading_jitter_deg,
            "collision": self.on_collision,
        }
        if self.on_collision_moving != "terminate":
            keywords["collision_moving"] = self.on_collision_moving
        return keywords

    def with_max_episode_steps(self, steps: int) -> EpisodeConfig:
        """This config with another step limit (validated)."""
        return dataclasses.replace(self, max_episode_steps=steps)


@dataclass(frozen=True)
class StepOutcome:
    """What a control step did, as the hooks after ``_simulate`` read it.

    Attributes:
        collided: A contact with a wall or static obstacle during the step
            (``info["collision"]``).
        reached: The robot's centre is within ``goal_radius_m`` of the goal.
        progress_before_m: The progress distance before the step [m] (see
            ``RewardConfig.progress_metric``); the distance after it is the env's current.
        clearance_m: Rim to the nearest edge after the step [m].
        collided_moving: A contact with a moving obstacle during the step
            (``info["collision_moving"]``).
    """

    collided: bool
    reached: bool
    progress_before_m: float
    clearance_m: float
    collided_moving: bool = False


EPISODE_KEYWORDS = (
    "goal_radius_m",
    "collision",
    "start_jitter_m",
    "heading_jitter_deg",
    "max_episode_steps",
    "collision_moving",
)
"""The loose keyword arguments that :meth:`EpisodeConfig.from_arguments` takes."""


def check_start_away_from_goal(workspace: Workspace, goal_radius_m: float) -> None:
    """Refuse a workspace whose nominal start already reaches the goal.

    Raises:
        ValueError: naming the workspace, the distance and the fix.
    """
    d = math.hypot(workspace.goal.x - workspace.start.x, workspace.goal.y - workspace.start.y)
    if d <= goal_radius_m:
        raise ValueError(
            f"workspace {workspace.name!r} ({workspace.source}): the start is "
            f"{d:.3g} m from the goal, within goal_radius_m={goal_radius_m:g}"
            f", so every episode would end before it began; lower "
            f"goal_radius_m below {d:.3g} or move the goal"
        )


def parse_point(value: Any, key: str, size: int) -> tuple[float, ...]:
    """``reset(options={key: value})`` as ``size`` finite floats (3: x, y, heading_deg).

    Raises:
        ValueError: for anything but a list, tuple or array of ``size`` finite real numbers.
    """
    form = "(x, y, heading_deg)" if size == 3 else "(x, y)"
    # A string is iterable, but "123" is not the point (1, 2, 3).
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise ValueError(
            f"reset(options={{'{key}': ...}}) must be {form}, a list, tuple "
            f"or array of {size} numbers, got {value!r}"
        )
    items = list(np.asarray(value).reshape(-1)) if isinstance(value, np.ndarray) else list(value)
    if not all(is_real(v) for v in items):
        raise ValueError(
            f"reset(options={{'{key}': ...}}) must be {form}: {size} real numbers, got {value!r}"
        )
    out = tuple(float(v) for v in items)
    if len(out) != size or not all(math.isfinite(v) for v in out):
        raise ValueError(
            f"reset(options={{'{key}': ...}}) must be {size} finite numbers {form}, got {value!r}"
        )
    return out


def draw_start(
    rng: np.random.Generator,
    start: StartPose,
    goal_xy: tuple[float, float],
    config: EpisodeConfig,
    is_free: Callable[[float, float], bool],
) -> tuple[float, float, float]:
    """A jittered start ``(x, y, heading_rad)``: free, and outside the goal disc.

    Redrawn up to :data:`START_DRAWS` times; then the nominal start, which the workspace's
    validation keeps collision-free and the env keeps outside its own goal disc.
    """
    for _ in range(START_DRAWS):
        radius = config.start_jitter_m * math.sqrt(rng.random())
        angle = 2.0 * math.pi * rng.random()
        x = start.x + radius * math.cos(angle)
        y = start.y + radius * math.sin(angle)
        heading = start.heading_rad + math.radians(config.heading_jitter_deg) * (
            2.0 * rng.random() - 1.0
        )
        # A start inside the goal disc would end the episode before it began.
        if is_free(x, y) and math.hypot(goal_xy[0] - x, goal_xy[1] - y) > config.goal_radius_m:
            return x, y, heading
    return start.x, start.y, start.heading_rad


def plan_start(
    options: Mapping[str, Any] | None,
    workspace: Workspace,
    config: EpisodeConfig,
    rng: np.random.Generator,
    is_free: Callable[[float, float], bool],
) -> tuple[float, float, float, tuple[float, float]]:
    """Validate ``reset``'s ``options`` and draw the start: ``(x, y, heading_rad, goal)``.

    Draws from ``rng`` only for a jittered start (:func:`draw_start`).

    Raises:
        ValueError: for an unknown key, a malformed point, a start or goal where the robot
            does not fit (``is_free``), or a start already within ``goal_radius_m``.
    """
    options = dict(options) if options else {}
    unknown = sorted(set(options) - {"start", "goal"}, key=str)
    if unknown:
        raise ValueError(
            f"reset(options=...): unknown key(s) {unknown}; valid keys are "
            f"'start' (x, y, heading_deg) and 'goal' (x, y)"
        )

    def check_free(x: float, y: float, key: str) -> None:
        if not is_free(x, y):
            raise ValueError(
                f"reset(options={{'{key}': ...}}): ({x:g}, {y:g}) is outside the "
                f"field or the robot (radius {workspace.robot_radius_m:g} m) "
                f"would overlap an obstacle or wall there; choose a free point"
            )

    goal = (workspace.goal.x, workspace.goal.y)
    if "goal" in options:
        gx, gy = parse_point(options["goal"], "goal", 2)
        check_free(gx, gy, "goal")
        goal = (gx, gy)
    if "start" in options:
        x, y, heading_deg = parse_point(options["start"], "start", 3)
        if abs(heading_deg) > MAX_HEADING_DEG:
            raise ValueError(
                f"reset(options={{'start': ...}}): heading_deg must be within "
                f"[-{MAX_HEADING_DEG:g}, {MAX_HEADING_DEG:g}], got "
                f"{heading_deg!r}"
            )
        check_free(x, y, "start")
        heading = math.radians(heading_deg)
    else:
        x, y, heading = draw_start(rng, workspace.start, goal, config, is_free)
    if math.hypot(goal[0] - x, goal[1] - y) <= config.goal_radius_m:
        raise ValueError(
            f"reset(options=...): start ({x:g}, {y:g}) is already within "
            f"goal_radius_m of the goal {goal}; move one of them"
        )
    return x, y, heading, goal


RngState = tuple[Any, Any, Any]
"""What :func:`save_rng` keeps: the generator, its bit generator's state, its seed."""


def save_rng(env: gym.Env[Any, Any]) -> RngState:
    """What ``reset`` may change in ``env``'s generator: the object, its state, its seed.

    So that a ``reset`` that raises leaves ``np_random`` exactly as it was, even with a seed.
    """
    rng = env._np_random
    return (rng, None if rng is None else rng.bit_generator.state, env._np_random_seed)


@contextlib.contextmanager
def unchanged_on_error(env: gym.Env[Any, Any], names: tuple[str, ...]) -> Iterator[None]:
    """Run the block; if it raises, put back ``env``'s attributes ``names`` and its
    ``np_random`` (:func:`save_rng`) as they were before it, and re-raise."""
    saved_rng = save_rng(env)
    saved = {name: getattr(env, name) for name in names}
    try:
        yield
    except BaseException:
        for name, value in saved.items():
            setattr(env, name, value)
        restore_rng(env, saved_rng)
        raise


def restore_rng(env: gym.Env[Any, Any], saved: RngState) -> None:
    """Put back what :func:`save_rng` kept."""
    rng, state, seed = saved
    env._np_random = rng
    if rng is not None:
        rng.bit_generator.state = state
    env._np_random_seed = seed


def load_workspace_argument(workspace: str | Workspace | None) -> Workspace:
    """The env's ``workspace=`` argument, loaded (:func:`hvff_gym.workspace.load_workspace`).

    Raises:
        TypeError: if it is missing, with the ways to give one.
        WorkspaceError: for an unknown name or an invalid file (naming file and field).
    """
    if workspace is None:
        raise TypeError(
            "NavigationEnv (HVFF-Custom-v0) needs workspace=: a shipped name, a path to a "
            'workspace file or a Workspace, e.g. gym.make("HVFF-Custom-v0", '
            'workspace="SPSet08") or gym.make("HVFF-Custom-v0", '
            'workspace="my_room.json"); a shipped workspace also has its own id, '
            'e.g. gym.make("HVFF-SPSet08-v0")'
        )
    return load_workspace(workspace)


class EpisodeSettings:
    """The env's read-only views of its :class:`EpisodeConfig` (``self.episode``), and the
    running episode's goal (``self._goal``); a mixin of the env."""

    episode: EpisodeConfig
    _goal: tuple[float, float]
    step_limit_given: bool = False
    """Whether the step limit was given to the constructor (``max_episode_steps=`` or
    ``episode=``) rather than the workspace's default; ``SyncStepLimit`` keeps a given one."""

    @property
    def max_episode_steps(self) -> int:
        """The step limit: an episode is truncated after this many steps (see Episode End)."""
        steps = self.episode.max_episode_steps
        assert steps is not None  # resolved in __init__
        return steps

    @max_episode_steps.setter
    def max_episode_steps(self, value: int) -> None:
        self.episode = self.episode.with_max_episode_steps(value)

    @property
    def goal_radius_m(self) -> float:
        """The goal is reached within this distance of its centre [m]."""
        return self.episode.goal_radius_m

    @property
    def start_jitter_m(self) -> float:
        """Start positions are drawn within this radius of the workspace's start [m]."""
        return self.episode.start_jitter_m

    @property
    def heading_jitter_deg(self) -> float:
        """Start headings are drawn within +- this of the workspace's [deg]."""
        return self.episode.heading_jitter_deg

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The goal of the running episode (the workspace's, or ``reset``'s option) [m]."""
        return self._goal
