"""NavigationEnv: a differential-drive robot with a range-sensor ring in a pymunk workspace.

``step`` and ``reset`` are templates of hooks (HighwayEnv's, Minigrid's): a subclass
overrides one hook, never ``step`` or ``reset``. The reward lives in
:mod:`hvff_gym.envs.rewards`, the episode settings and starts in :mod:`hvff_gym.envs.episode`,
the action's parsing in :mod:`hvff_gym.envs.actions`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hvff_gym._config import coerce_config
from hvff_gym.envs.actions import wheel_speeds_mps
from hvff_gym.envs.episode import (
    MAX_HEADING_JITTER_DEG,
    EpisodeConfig,
    EpisodeSettings,
    OnCollision,
    StepOutcome,
    check_start_away_from_goal,
    load_workspace_argument,
    plan_start,
    unchanged_on_error,
)
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.envs.limits import default_max_episode_steps
from hvff_gym.envs.observations import sensor_observation_space
from hvff_gym.envs.rendering import (
    RENDER_PX_RANGE,
    Overlay,
    RenderingMixin,
    check_render_arguments,
    navigation_scene,
)
from hvff_gym.envs.rewards import (
    RewardConfig,
    progress_distance,
    progress_field,
    reward_signals,
    total_reward,
    weighted_terms,
    zero_terms,
)
from hvff_gym.envs.tally import EpisodeTally
from hvff_gym.envs.vector_kernels import observe_row
from hvff_gym.planning.distance_field import GoalDistanceField
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig
from hvff_gym.sim.world import World
from hvff_gym.workspace import Workspace
from hvff_gym.workspace.partial import check_unknown_fraction, check_unknown_seed

__all__ = [
    "MAX_HEADING_JITTER_DEG",
    "RENDER_PX_RANGE",
    "EpisodeConfig",
    "NavigationEnv",
    "Overlay",
    "RewardConfig",
    "StepOutcome",
]


class NavigationEnv(EpisodeSettings, RenderingMixin, gym.Env[np.ndarray, np.ndarray]):
    """## Description

    A circular differential-drive robot must reach a goal in a walled 2-D workspace with
    polygonal obstacles, some of them concave traps, sensing its surroundings with a ring of
    range sensors. It reproduces the navigation problem of *Autonomous Mobile Robot
    Navigation Using Hybrid Virtual Force Field Concept* (HVFF); the workspaces are
    reconstructions of that paper's search spaces (see each workspace's description). The
    world is simulated in pymunk: walls and obstacles are static segments, the robot a
    dynamic disc driven through joints with bounded force, so contacts hold and the robot
    never passes through a wall. Contacts are reported by pymunk's collision handling.

    Scripted policies (VFF, HVFF) and learned ones act through the same interface. The
    robot's localisation is assumed solved, as in the paper: pose and goal are in ``info``.
    The a-priori map that a policy may use (bounds, *known* obstacles, robot and sensor
    geometry) is ``env.unwrapped.known_map``; unknown obstacles are only sensed.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: left and right wheel speed as a fraction of
    ``drive.max_wheel_speed_mps`` (v_max, default 0.5 m/s). The wheels follow the command
    within ``drive.max_wheel_accel_mps2`` (default 1 m/s^2). Any array-like of two real
    numbers is accepted (any int or float dtype, any shape with two elements). Finite actions
    outside ``[-1, 1]`` are clipped; NaN or inf, or anything that is not two real numbers
    (complex, strings, bools, dicts, sets, generators), raises ``ValueError`` and leaves the
    env unchanged.

    ## Observation Space

    ``Box(low, high, (N + 5,), float32)`` with N the number of rays (default 24):

    | Index     | Observation                                         | Unit | Min | Max |
    |-----------|-----------------------------------------------------|------|-----|-----|
    | 0 .. N-1  | range of ray k / ``sensor.max_range_m``             | -    | 0   | 1   |
    | N         | distance to goal / field diagonal                   | -    | 0   | 1   |
    | N + 1     | sin of goal bearing in the robot frame              | -    | -1  | 1   |
    | N + 2     | cos of goal bearing in the robot frame              | -    | -1  | 1   |
    | N + 3     | forward speed / v_max (clipped)                     | -    | -1  | 1   |
    | N + 4     | turn rate / (2 v_max / wheel base) (clipped)        | -    | -1  | 1   |

    Ray k points at ``sensor.ray_angles_rad[k]`` from the heading (default: every 15 deg,
    ray 0 straight ahead, counter-clockwise). Ranges are measured from the robot's centre;
    a ray that hits nothing reads 1. Sensor noise and dropout, when configured, are drawn
    from the env's ``np_random``. The goal bearing is counter-clockwise positive.

    ## Rewards

    The reward is the sum of named terms, weighted by ``reward`` (a
    :class:`~hvff_gym.envs.rewards.RewardConfig`); ``info["rewards"]`` holds each weighted
    term (all 0.0 after ``reset``):

    - ``progress``: ``progress_per_m`` (1.0) times the decrease in goal distance [m], the
      straight-line distance or, with ``reward={"progress_metric": "geodesic"}``, the
      collision-free path length (computed once per workspace and goal, all obstacles);
    - ``collision``: ``collision`` (-10) on a step with any contact;
    - ``success``: ``success`` (+10) on the step that reaches the goal;
    - ``time``: ``time_per_step`` (-0.01) on every step.

    A subclass adds a term by overriding ``_reward_terms`` (see :mod:`hvff_gym.envs.rewards`).

    ## Starting State

    The workspace's start pose, jittered with ``np_random``: position uniformly within
    ``start_jitter_m`` (0.25 m) and heading within ``+-heading_jitter_deg`` (15 deg),
    redrawn until collision-free and outside the goal disc; so ``reset(seed=k)`` is trial k.
    Both jitters may be 0. ``reset(options={"start": (x, y, heading_deg), "goal": (x, y)})``
    places either exactly (no jitter): three and two real numbers, ``|heading_deg| <= 360``;
    a start or goal outside the field or in collision, or a start already within
    ``goal_radius_m`` of the goal, raises ``ValueError``. A ``reset`` that raises leaves the
    env exactly as it was: the running episode, and ``np_random``, even with a ``seed``.

    ## Episode End

    - Termination: the robot's centre is within ``goal_radius_m`` (0.3 m) of the goal
      (``info["is_success"] = True``).
    - Termination: a contact with a wall or obstacle, unless ``collision="continue"``
      (``EpisodeConfig.on_collision``).
    - Termination: a contact with a moving obstacle (``info["collision_moving"]``), unless
      ``collision_moving="continue"`` (``EpisodeConfig.on_collision_moving``).
    - Truncation: ``max_episode_steps`` steps (``env.unwrapped.max_episode_steps``, also
      ``env.spec.max_episode_steps``). The default fits a path three times the start-goal
      distance at 0.25 m/s, rounded up to 100 steps (1,600 for SPSet08); a shipped
      workspace's id carries it in its registered spec, ``HVFF-Custom-v0`` computes it for
      the ``workspace=`` given. ``gym.make(id, max_episode_steps=N)`` truncates at exactly
      N, above or below the default; so does ``NavigationEnv(..., max_episode_steps=N)``.
      One limit holds: the env truncates on its own counter, and Gymnasium's ``TimeLimit``
      (if any) on the same step (see :mod:`hvff_gym.envs.limits`).

    ## Arguments

    ```python
    import gymnasium as gym
    import hvff_gym

    env = gym.make("HVFF-SPSet08-v0", render_mode="rgb_array")
    env = gym.make("HVFF-Custom-v0", workspace="path/to/room.json",
                   sensor={"num_rays": 32, "noise_std_m": 0.02}, collision="continue")
    env = gym.make("HVFF-SPSet08-v0", max_episode_steps=3000)  # env.spec says 3000
    env = gym.make("HVFF-SPSet08-v0", unknown_fraction=0.5)  # half the map unknown
    ```

    - ``workspace`` (required): a shipped name, a path to a workspace file, or a
      ``Workspace``. Its start must be farther than ``goal_radius_m`` from its goal.
    - ``render_mode``: ``"rgb_array"`` (no display needed) or ``"human"`` (a window).
    - ``drive``, ``sensor``, ``reward``: a config dataclass or a dict of its fields.
    - ``goal_radius_m`` (> 0), ``collision`` (``"terminate"`` or ``"continue"``),
      ``start_jitter_m`` (>= 0), ``heading_jitter_deg`` (0 to 180), ``max_episode_steps``
      (an int >= 1; None: the default above), ``collision_moving`` (as ``collision``, for
      moving obstacles): the episode settings, validated by
      :class:`~hvff_gym.envs.episode.EpisodeConfig` (``collision`` is its ``on_collision``,
      ``collision_moving`` its ``on_collision_moving``).
    - ``episode``: the same settings as an ``EpisodeConfig`` or a dict of its fields,
      instead of the five keywords (giving a keyword other than its default as well raises
      ``ValueError``). ``env.unwrapped.episode`` holds them, with the step limit in force.
    - ``render_long_side_px`` (an int, 64 to 8192; default 512).
    - ``unknown_fraction`` (0 to 1; default 0): the paper's *partially known* environment.
      That share of the workspace's known obstacles is marked unknown
      (:meth:`~hvff_gym.workspace.Workspace.with_unknown`: rounded half up, a seeded choice,
      nested across fractions): physically present and sensed, but gone from
      ``known_map``, so only the oracle still reads them. 1 is ``--hide-map``'s map; the
      env's ``workspace`` is the partial map (named ``<name>-u<percent>s<seed>``, or
      ``<name>-Hidden`` for 1).
    - ``unknown_seed`` (an int >= 0; default None, that is 0): the seed of that choice. The
      choice is made once, at construction, so the map is the same on every ``reset``
      (``HVFF-Random-v0`` makes it per map, see its docstring).

    Numbers may be Python or numpy scalars (``np.float32`` as well as ``np.float64``); bools
    and strings are refused. Every argument is checked here, not at the first ``step`` or
    ``render``.

    ## Version History

    - v0: initial release.

    ## Notes

    - ``env.unwrapped.goal_xy`` is the episode's goal and ``env.unwrapped.is_free(x, y)``
      tells whether the robot fits at a point (inside the field, clear of every obstacle);
      :func:`hvff_gym.envs.unwrap` reaches the env through any wrappers, typed.
    - Info keys: ``pose`` (x, y, heading_rad), ``goal`` (x, y), ``distance_to_goal``,
      ``is_success``, ``collision`` (a contact this step), ``collisions`` (steps with a
      contact so far), ``path_length_m``, ``clearance_m`` (rim to nearest edge now),
      ``min_clearance_m`` (its minimum over the episode), ``time_s``, ``rewards``.
      In a workspace with moving obstacles also ``collision_moving`` (a contact with one
      this step; ``collision`` and ``collisions`` count walls and static obstacles only)
      and ``moving_obstacles`` (each one's centroid ``(x, y)`` [m] now, in file order).
    - Moving obstacles (:mod:`hvff_gym.sim.moving`): the range sensor sees them and
      ``clearance_m`` measures to them; the known map never holds them; the
      ``collision`` reward term applies to their contacts as well. Each reset draws one
      int from ``np_random`` for their random walks (only in such workspaces). The batched
      vector env refuses them: ``gym.make_vec(id, n, vectorization_mode="sync")``.
    - The physics allows a small overlap during contact, reported as a negative
      ``clearance_m``: below 0.01 m at any wheel speed (worst measured 0.0097 m, over 1,000
      random drives into the shipped workspaces' walls and obstacles at each of 0.5, 2 and
      5 m/s), because the world shortens its physics substep for fast robots (50 substeps
      of 0.002 s at 5 m/s: such a step costs about 4x the default one).
    - ``progress_metric="geodesic"`` builds a 0.1 m grid over the whole field at the first
      reset of each workspace and goal: about 10 ms for the shipped 16 m fields, 2 s for
      200 x 200 m and 9 s for 400 x 400 m (it grows with the area; the env itself builds in
      well under a second up to the loader's 1,000 m limit).
    - ``info["time_s"]`` is ``steps * drive.control_dt_s`` rounded to 9 decimals, so it prints
      as 51.8, not 51.800000000000004.
    - The shipped ids' registered limits are counted in steps for the default 0.1 s control
      step; with another ``drive.control_dt_s``, pass ``max_episode_steps`` as well.
    - ``gym.make(id, max_episode_steps=-1)`` (Gymnasium's "no ``TimeLimit``") keeps the
      env's default limit; there is no unlimited episode, pass a large N instead. Wrapping
      an env in a ``TimeLimit`` by hand, outside ``gym.make``, only shortens episodes: pass
      ``max_episode_steps`` to the constructor instead.
    - Pickling keeps the robot's pose and velocities and rebuilds the pymunk space: contact
      impulses cached inside pymunk are not kept, so an unpickled env pressed against a
      wall may differ from the original in the last bits.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium's convention; copied per instance
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
    }

    _WORKSPACE_STATE: tuple[str, ...] = (
        "workspace",
        "known_map",
        "world",
        "_scene",
        "_inv_diag",
        "_goal",
        "_start_xy",
    )
    """What :meth:`_install_workspace` sets; ``reset`` puts it back if it fails."""

    def __init__(
        self,
        workspace: str | Workspace | None = None,
        render_mode: Literal["human", "rgb_array"] | None = None,
        *,
        drive: DriveConfig | Mapping[str, Any] | None = None,
        sensor: RangeSensorConfig | Mapping[str, Any] | None = None,
        reward: RewardConfig | Mapping[str, Any] | None = None,
        episode: EpisodeConfig | Mapping[str, Any] | None = None,
        goal_radius_m: float = EpisodeConfig.goal_radius_m,
        collision: OnCollision = EpisodeConfig.on_collision,
        start_jitter_m: float = EpisodeConfig.start_jitter_m,
        heading_jitter_deg: float = EpisodeConfig.heading_jitter_deg,
        max_episode_steps: int | None = None,
        collision_moving: OnCollision = EpisodeConfig.on_collision_moving,
        render_long_side_px: int = 512,
        unknown_fraction: float = 0.0,
        unknown_seed: int | None = None,
    ) -> None:
        check_render_arguments(self.metadata["render_modes"], render_mode, render_long_side_px)
        self.unknown_fraction = check_unknown_fraction(
            unknown_fraction, f"{type(self).__name__}(unknown_fraction=...)"
        )
        """Share of the workspace's known obstacles marked unknown (:meth:`_partial_map`)."""
        self.unknown_seed = (
            None
            if unknown_seed is None
            else check_unknown_seed(unknown_seed, f"{type(self).__name__}(unknown_seed=...)")
        )
        """Seed of that choice, or None for the default (see Arguments)."""
        config = EpisodeConfig.from_arguments(
            episode,
            goal_radius_m=goal_radius_m,
            collision=collision,
            start_jitter_m=start_jitter_m,
            heading_jitter_deg=heading_jitter_deg,
            max_episode_steps=max_episode_steps,
            collision_moving=collision_moving,
        )
        self.drive = coerce_config(drive, DriveConfig, "NavigationEnv(drive=...)")
        self.sensor = coerce_config(sensor, RangeSensorConfig, "NavigationEnv(sensor=...)")
        self.reward_config = coerce_config(reward, RewardConfig, "NavigationEnv(reward=...)")
        self.episode = config
        first = self._partial_map(load_workspace_argument(workspace), 0)
        check_start_away_from_goal(first, config.goal_radius_m)
        self.step_limit_given = config.max_episode_steps is not None
        if config.max_episode_steps is None:
            self.episode = config.with_max_episode_steps(
                default_max_episode_steps(first, self.drive)
            )
        self.render_mode = render_mode
        self.render_long_side_px = int(render_long_side_px)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.drive.control_dt_s}
        self._install_workspace(first)

        n = self.sensor.num_rays
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = sensor_observation_space(n)

        self._v_max = self.drive.max_wheel_speed_mps
        self._omega_max = self.known_map.max_turn_rate_rad_s
        self._inv_range = 1.0 / self.sensor.max_range_m
        self.overlays: list[Overlay] = []
        self._renderer: Any = None
        self._ranges = np.full(n, self.sensor.max_range_m)
        self._field: GoalDistanceField | None = None
        self._time_table: list[float] = []
        self.tally = EpisodeTally(self._start_xy)
        """The running episode's counters and distances (an ``EpisodeTally``)."""

    def is_free(self, x: float, y: float) -> bool:
        """Whether the robot fits at ``(x, y)`` [m]: inside the field, clear of every wall
        and obstacle (known or not); the test ``reset`` applies to starts and goals."""
        return self.world.is_free(x, y)

    # ------------------------------------------------------------------ Gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; see the class docstring's Starting State.

        Template: :meth:`_next_workspace`, then :meth:`_plan_episode`, then the episode is
        installed; :meth:`_observe` and :meth:`_info` as in ``step``.

        Raises:
            ValueError: for bad ``options``; the env is then exactly as before the call.
        """
        with unchanged_on_error(self, self._WORKSPACE_STATE):
            super().reset(seed=seed)
            workspace = self._next_workspace()
            if workspace is not self.workspace:
                # Installed before the options are checked, which they are against it.
                self._install_workspace(workspace)
            x, y, heading, goal, field = self._plan_episode(options)
        # Nothing below can fail on valid input: the episode is installed as a whole.
        self._field = field
        self._goal = goal
        self._start_xy = (x, y)
        # Drawn only where obstacles move, so that every static env's np_random is unchanged.
        motion_seed = 0 if self.world.moving is None else int(self.np_random.integers(2**63))
        self.world.reset(x, y, heading, motion_seed)
        self.tally = EpisodeTally((x, y))
        clearance = self._sense()
        obs = self._observe()
        outcome = StepOutcome(False, False, self.tally.progress_m, clearance)
        info = self._info(outcome, zero_terms(self.reward_config.weights))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Advance one control step (``drive.control_dt_s``); see Episode End.

        Template: :meth:`_apply_action`, :meth:`_simulate`, :meth:`_sense`,
        :meth:`_observe`, :meth:`_reward_terms` (summed), :meth:`_is_terminated`,
        :meth:`_is_truncated`, :meth:`_info`.

        Raises:
            ValueError: for an action that is not two finite real numbers; the env is then
                unchanged.
        """
        wheels_mps = self._apply_action(action)
        collided = self._simulate(wheels_mps)
        collided_moving = self.world.moving is not None and self.world.in_moving_contact
        progress_before_m = self.tally.progress_m
        clearance = self._sense()
        obs = self._observe()
        reached = self.tally.distance_m <= self.goal_radius_m
        self.tally.success = self.tally.success or reached
        outcome = StepOutcome(collided, reached, progress_before_m, clearance, collided_moving)
        terms = self._reward_terms(outcome)
        terminated = self._is_terminated(outcome)
        truncated = self._is_truncated(terminated)
        info = self._info(outcome, terms)
        if self.render_mode == "human":
            self.render()
        return obs, total_reward(terms), terminated, truncated, info

    def _render_scene(self) -> Any:
        """What the renderer draws this frame: robot, goal, rays, trail (a ``render.Scene``)."""
        return navigation_scene(
            self.world, self._ranges, self._goal, self.goal_radius_m, self._start_xy, self.tally
        )

    # ------------------------------------------------------------------ step hooks

    def _apply_action(self, action: Any) -> tuple[float, float]:
        """The ``(left, right)`` wheel speeds [m/s] that ``action`` commands; changes nothing.

        Raises:
            ValueError: for an action that is not two finite real numbers.
        """
        return wheel_speeds_mps(action, self._v_max)

    def _simulate(self, wheels_mps: tuple[float, float]) -> bool:
        """One control step of physics and odometry; whether a contact happened."""
        x0, y0, _ = self.world.pose
        collided = self.world.step(wheels_mps)
        x, y, _ = self.world.pose
        self.tally.record_move((x0, y0), (x, y), collided)
        return collided

    def _sense(self) -> float:
        """Read the sensors and distances after a step (or at ``reset``); the clearance [m]."""
        self._ranges = self.world.ranges(self.np_random)
        x, y, _ = self.world.pose
        distance = math.hypot(self._goal[0] - x, self._goal[1] - y)
        progress = progress_distance(self._field, x, y, distance, self.tally.progress_m)
        clearance = self.world.clearance_m()
        self.tally.record_sensing(distance, progress, clearance)
        return clearance

    def _observe(self) -> np.ndarray:
        """The observation vector (see Observation Space) of the current state."""
        world = self.world
        x, y, heading = world.pose
        v, omega = world.velocity
        goal_x, goal_y = self._goal
        obs = np.empty(self._ranges.shape[0] + 5, dtype=np.float32)
        # One compiled call, the operations of observations.sensor_observation (tested).
        observe_row(
            self._ranges, x, y, heading, v, omega, goal_x, goal_y, self.tally.distance_m,
            self._inv_diag, self._inv_range, self._v_max, self._omega_max, obs,
        )  # fmt: skip
        return obs

    def _reward_terms(self, outcome: StepOutcome) -> dict[str, float]:
        """The weighted reward terms of a step, keyed like ``reward_config.weights``.

        The reward is their sum and ``info["rewards"]`` shows them, so a subclass adds a
        term in one place: ``return {**super()._reward_terms(outcome), "name": value}``.
        """
        signals = reward_signals(
            outcome.progress_before_m,
            self.tally.progress_m,
            outcome.collided or outcome.collided_moving,
            outcome.reached,
        )
        return weighted_terms(self.reward_config.term_weights, signals)

    def _is_terminated(self, outcome: StepOutcome) -> bool:
        """Goal reached, or a contact with ``on_collision="terminate"`` (with a moving
        obstacle: ``on_collision_moving``)."""
        episode = self.episode
        return (
            outcome.reached
            or (outcome.collided and episode.on_collision == "terminate")
            or (outcome.collided_moving and episode.on_collision_moving == "terminate")
        )

    def _is_truncated(self, terminated: bool) -> bool:
        """The step limit reached, and the episode not terminated."""
        return not terminated and self.tally.steps >= self.max_episode_steps

    def _info(self, outcome: StepOutcome, rewards: dict[str, float]) -> dict[str, Any]:
        """The documented ``info`` dict (see Notes)."""
        tally = self.tally
        info: dict[str, Any] = {
            "pose": self.world.pose,
            "goal": self._goal,
            "distance_to_goal": tally.distance_m,
            "is_success": outcome.reached,
            "collision": outcome.collided,
            "collisions": tally.collisions,
            "path_length_m": tally.path_length_m,
            "clearance_m": outcome.clearance_m,
            "min_clearance_m": tally.min_clearance_m,
            "time_s": self._time_s(tally.steps),
            "rewards": rewards,
        }
        moving = self.world.moving
        if moving is not None:  # only where obstacles move: other envs' info stays as it was
            info["collision_moving"] = outcome.collided_moving
            info["moving_obstacles"] = moving.poses()
        return info

    def _time_s(self, steps: int) -> float:
        """``round(steps * drive.control_dt_s, 9)``, each step count's rounded once per env
        (the table grows as the episodes do)."""
        table = self._time_table
        if steps < len(table):
            return table[steps]
        value = round(steps * self.drive.control_dt_s, 9)
        if steps == len(table):
            table.append(value)
        return value

    # ------------------------------------------------------------------ reset hooks

    def _next_workspace(self) -> Workspace:
        """The workspace of the next episode: this one (a subclass may draw another from
        ``np_random``, already seeded, and pass it through :meth:`_partial_map`)."""
        return self.workspace

    def _partial_map(self, workspace: Workspace, default_seed: int) -> Workspace:
        """``workspace`` with ``unknown_fraction`` of its known obstacles marked unknown
        (:meth:`Workspace.with_unknown`), chosen with ``unknown_seed`` or, if that is None,
        ``default_seed``; ``workspace`` itself for a fraction of 0."""
        seed = default_seed if self.unknown_seed is None else self.unknown_seed
        return workspace.with_unknown(self.unknown_fraction, seed)

    def _install_workspace(self, workspace: Workspace) -> None:
        """Build everything derived from ``workspace`` (the names in ``_WORKSPACE_STATE``).

        Raises:
            ValueError: if its start is within ``goal_radius_m`` of its goal.
        """
        check_start_away_from_goal(workspace, self.goal_radius_m)
        self.workspace = workspace
        self.known_map = KnownMap.from_workspace(
            workspace, self.sensor, self.drive, self.goal_radius_m
        )
        self.world = World(workspace.sim_scene(), self.drive, self.sensor)
        self._scene = workspace.scene()  # all obstacles: the geodesic progress's ground truth
        self._inv_diag = 1.0 / workspace.diagonal_m
        self._goal = (workspace.goal.x, workspace.goal.y)
        self._start_xy = (workspace.start.x, workspace.start.y)

    def _plan_episode(
        self, options: dict[str, Any] | None
    ) -> tuple[float, float, float, tuple[float, float], GoalDistanceField | None]:
        """Validate ``options`` and draw the start: ``(x, y, heading_rad, goal, field)``.

        Changes nothing but ``np_random`` (which ``reset`` restores if this raises).
        """
        x, y, heading, goal = plan_start(
            options, self.workspace, self.episode, self.np_random, self.is_free
        )
        field = progress_field(self.reward_config, self._scene, goal, self._field)
        return x, y, heading, goal, field

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame surfaces and windows do not pickle
        return state
