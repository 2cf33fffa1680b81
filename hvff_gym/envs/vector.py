"""NavigationVectorEnv: N navigation envs stepped as one batch (Gymnasium's vector_entry_point).

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds it for every
HVFF id. Resets go through N ordinary single envs (their starts, workspaces and generators);
steps do the work once for all N: one compiled physics call (:class:`~hvff_gym.sim.batch.
WorldBatch`), one compiled ray cast, observations, rewards and episode ends as array
operations. For the same seeds and actions every value equals, bitwise, what N single envs
from ``gym.make(id)`` give (``tests/envs/test_vector_equivalence.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hvff_gym.envs.limits import default_max_episode_steps
from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.envs.tally import BatchTally
from hvff_gym.envs.vector_args import (
    VectorSettings,
    check_given_limit,
    fold_step_limit,
    reset_rows,
    reset_seeds,
)
from hvff_gym.envs.vector_info import batch_info, final_entries, navigation_info
from hvff_gym.envs.vector_kernels import (
    checked_wheel_commands,
    finish_step,
    observe,
    term_codes,
)
from hvff_gym.sim.batch import WorldBatch
from hvff_gym.sim.sensor import apply_noise

__all__ = ["NavigationVectorEnv"]


def _hypots(d: np.ndarray) -> list[float]:
    """Python's ``math.hypot`` of every row ``(dx, dy)`` of ``d`` (n, 2)."""
    return list(map(math.hypot, d[:, 0].tolist(), d[:, 1].tolist()))


class NavigationVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """## Description

    ``num_envs`` copies of :class:`~hvff_gym.envs.navigation.NavigationEnv` in one
    ``gymnasium.vector.VectorEnv`` that steps them as a batch. Made by
    ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``; the
    spaces, rewards and episode ends are the single env's (see its docstring).

    Workspaces with moving obstacles are batched as well (the compiled step plans and moves
    them, :class:`~hvff_gym.sim.batch.WorldBatch`); ``info`` then has ``collision_moving``
    (bool) and ``moving_obstacles`` (``(N, k, 2)`` float64 centroids, where
    ``SyncVectorEnv`` gives an object array of the single envs' tuples).

    ## Equivalence with single envs

    Sub-env ``i`` is the single env ``gym.make(id, **kwargs)`` reset with seed ``seed + i``
    (``reset(seed=[...])`` gives each its own): observations, rewards, terminations,
    truncations and every info value are bitwise equal, resets inside episodes included.
    As with ``gym.make``, a given ``max_episode_steps`` (the registered one, passed by
    ``make_vec``, or your own) also acts as Gymnasium's ``TimeLimit``: the last step is
    truncated even when it terminates.

    ## Autoreset

    ``autoreset_mode`` (``metadata["autoreset_mode"]``): ``AutoresetMode.NEXT_STEP`` (the
    default: the step after an episode's end resets that sub-env, ignoring its action, with
    reward 0), ``SAME_STEP`` (reset within the ending step; ``info["final_obs"]`` and
    ``info["final_info"]`` hold the episode's last observation and info) or ``DISABLED``
    (reset ended sub-envs with ``reset(options={"reset_mask": mask})``). A string
    (``"NextStep"``) works too.

    ## Info

    Batched as Gymnasium's vector envs do: each key an array of ``num_envs`` rows, with a
    boolean ``_key`` mask; ``rewards`` a dict of such arrays. Unlike ``SyncVectorEnv``, which
    makes object arrays of the single env's tuples, ``pose`` is a ``(N, 3)`` and ``goal`` a
    ``(N, 2)`` float64 array.

    ## Arguments

    ```python
    import gymnasium as gym
    import hvff_gym

    envs = gym.make_vec("HVFF-SPSet08-v0", num_envs=64, vectorization_mode="vector_entry_point")
    envs = gym.make_vec("HVFF-Custom-v0", num_envs=8, vectorization_mode="vector_entry_point",
                        workspace="Fig2-UTrap", autoreset_mode="SameStep")
    ```

    - ``num_envs``: an int >= 1.
    - ``render_mode``: ``"rgb_array"``; ``render()`` returns a tuple of frames, one per env.
    - ``autoreset_mode``: see Autoreset.
    - ``threads`` (default 1): threads that step the physics and cast the rays, each for a
      contiguous share of the sub-envs (from 16 sub-envs on). A sub-env is always stepped by
      one thread, so results do not depend on it; ``2`` uses both cores of a 2-core machine.
    - every other argument as ``NavigationEnv`` (``workspace``, ``drive``, ``sensor``,
      ``reward``, ``episode``, ``collision``, ``max_episode_steps``, ...). A subclass of the
      single env (another reward term, another hook) is not batched: use ``"sync"``.

    ## Notes

    - Each sub-env keeps its own pymunk Space (one Space holding all robots was measured
      slower and not bitwise equal: ``benchmarks/perf_vector.py --spaces``).
    - ``render()`` costs what N single renders cost; ``num_envs`` above a few dozen renders
      slowly.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium's convention; copied per instance
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    _last_obs: np.ndarray

    def __init__(
        self,
        num_envs: int = 1,
        workspace: Any = None,
        render_mode: Literal["rgb_array"] | None = None,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        threads: int = 1,
        **kwargs: Any,
    ) -> None:
        self._setup(num_envs, render_mode, autoreset_mode, max_episode_steps, threads)
        limit, given = fold_step_limit(self._limit, kwargs)
        self._envs = [
            NavigationEnv(workspace, "rgb_array" if render_mode else None, **limit, **kwargs)
            for _ in range(self.num_envs)
        ]
        if given is not None and self._limit:
            first = self._envs[0]
            default = default_max_episode_steps(first.workspace, first.drive)
            check_given_limit(type(self).__name__, self._limit, given, default)
        self._build()

    # ------------------------------------------------------------------ construction

    def _setup(
        self,
        num_envs: int,
        render_mode: str | None,
        autoreset_mode: AutoresetMode | str,
        max_episode_steps: int | None,
        threads: int,
    ) -> None:
        settings = VectorSettings.check(
            type(self).__name__, num_envs, render_mode, autoreset_mode, threads, max_episode_steps
        )
        self._threads = settings.threads
        self.num_envs = settings.num_envs
        self.render_mode = settings.render_mode
        self.autoreset_mode = settings.autoreset_mode
        self._time_limit = settings.max_episode_steps is not None
        self._limit = settings.limit_kwargs

    def _build(self) -> None:
        first = self._envs[0]
        n = self.num_envs
        self.metadata = {
            **self.metadata,
            "render_fps": first.metadata["render_fps"],
            "autoreset_mode": self.autoreset_mode,
        }
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        assert isinstance(self.single_observation_space, spaces.Box)
        self.max_episode_steps = first.max_episode_steps
        self._v_max = first._v_max
        self._inv_range = first._inv_range
        self._goal_radius_m = first.goal_radius_m
        self._terminate_on_collision = first.episode.on_collision == "terminate"
        self._terminate_on_collision_moving = first.episode.on_collision_moving == "terminate"
        self._weights = first.reward_config.weights
        self._geodesic = first.reward_config.progress_metric == "geodesic"
        self._codes, self._code_weights = term_codes(self._weights)
        self._all_active = np.ones(n, dtype=np.bool_)
        self._all_rows = list(range(n))
        self._sensor = first.sensor
        dt = first.drive.control_dt_s
        self._time_table = np.array(
            [round(k * dt, 9) for k in range(self.max_episode_steps + 2)], dtype=np.float64
        )
        self._control_dt_s = dt
        self._batch = WorldBatch([env.world for env in self._envs], threads=self._threads)
        self._movers: tuple[list[Any], np.ndarray, int] | None = None
        rays = first.sensor.num_rays
        self._obs_shape = (n, rays + 5)
        self._tally = BatchTally(n, rays)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._needs_reset = True

    @property
    def envs(self) -> tuple[NavigationEnv, ...]:
        """The single envs that reset the sub-envs (their step state is not kept current)."""
        return tuple(self._envs)

    def _install(self, i: int) -> None:
        """Take sub-env i's state right after its reset."""
        env = self._envs[i]
        self._batch.attach(i, env.world)
        if self._movers is not None and self._movers[0][i] is not env.world.moving:
            self._movers = None
        self._tally.install(i, env, keep_trail=self.render_mode is not None)

    def _reset_one(
        self, i: int, seed: int | None, options: dict[str, Any] | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self._envs[i].reset(seed=seed, options=options)
        self._install(i)
        return obs, info

    # ------------------------------------------------------------------ Gymnasium API

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (or those of ``options["reset_mask"]``), as ``SyncVectorEnv``.

        ``seed``: None (fresh entropy), an int (sub-env i gets ``seed + i``) or a list of
        ``num_envs`` seeds or Nones.

        Raises:
            ValueError: for a bad seed list, reset mask or option (the sub-env's error).
        """
        n = self.num_envs
        seeds = reset_seeds(seed, n)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
        rows, options = reset_rows(options, n, self._needs_reset)
        obs = (
            self._last_obs.copy()
            if not self._needs_reset
            else np.zeros(self._obs_shape, dtype=np.float32)
        )
        infos = []
        for i in rows:
            obs[i], info = self._reset_one(i, seeds[i], options)
            infos.append(info)
        self._autoreset[rows] = False
        self._needs_reset = False
        self._last_obs = obs
        return obs.copy(), batch_info(infos, rows, n)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env (see Autoreset); results batched as ``SyncVectorEnv``'s.

        Raises:
            RuntimeError: before the first ``reset``, or in ``DISABLED`` mode for a sub-env
                whose episode has ended and was not reset.
            ValueError: for actions that are not ``(num_envs, 2)`` finite real numbers; the
                env is then unchanged.
        """
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        mode = self.autoreset_mode
        resetting = self._autoreset.copy() if mode == AutoresetMode.NEXT_STEP else None
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                f"sub-envs {np.flatnonzero(self._autoreset).tolist()} have ended: reset them "
                f"with reset(options={{'reset_mask': mask}}) (autoreset_mode DISABLED)"
            )
        some_reset = resetting is not None and bool(resetting.any())
        active = ~resetting if resetting is not None else self._all_active
        cmd = self._wheel_commands(actions, active)

        batch = self._batch
        before = batch.pose[:, :2].copy()
        # Physics and the noise-free ranges (World.ranges, NavigationEnv._sense) in one pass.
        touched = batch.advance(cmd, active, self._tally.ranges, self._tally.nearest)
        touched_moving = batch.moving_touched(active)
        pose = batch.pose
        # Python's math.hypot (numpy's and numba's differ from it in the last bit), mapped
        # over the columns as lists (a third faster than unpacking rows in a comprehension).
        if some_reset:
            rows = np.flatnonzero(active).tolist()
            moved = before[rows] - pose[rows, :2]
            self._tally.path_length[rows] += _hypots(moved)
        else:
            rows = self._all_rows
            moved = before - pose[:, :2]
            self._tally.path_length += _hypots(moved)
        if self.render_mode is not None:
            for i in rows:
                self._tally.trails[i].append((float(pose[i, 0]), float(pose[i, 1])))

        if self._sensor.is_noisy:
            for i in rows:
                apply_noise(self._tally.ranges[i], self._sensor, self._envs[i].np_random)
        progress_before = self._tally.progress.copy()
        to_goal = (
            (self._tally.goal[rows] - pose[rows, :2])
            if some_reset
            else (self._tally.goal - pose[:, :2])
        )
        distances = _hypots(to_goal)
        if some_reset:
            self._tally.distance[rows] = distances
        else:
            self._tally.distance[:] = distances
        if self._geodesic:
            self._tally.progress[rows] = self._progress_distances(rows, progress_before)
        else:
            self._tally.progress[:] = self._tally.distance
        obs = np.empty(self._obs_shape, dtype=np.float32)
        observe(
            self._tally.ranges,
            pose,
            batch.velocity,
            self._tally.goal,
            self._tally.distance,
            self._tally.inv_diag,
            self._inv_range,
            self._v_max,
            self._tally.omega_max,
            obs,
        )
        clearance = np.zeros(n)
        reached = np.zeros(n, dtype=np.bool_)
        term_rows = np.zeros((len(self._codes), n))
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        finish_step(
            active,
            touched,
            touched_moving,
            progress_before,
            self._tally.progress,
            self._tally.distance,
            self._tally.nearest,
            batch.radius_m,
            self._tally.steps,
            self._tally.collisions,
            self._tally.min_clearance,
            self._codes,
            self._code_weights,
            self._goal_radius_m,
            self._terminate_on_collision,
            self._terminate_on_collision_moving,
            self.max_episode_steps,
            self._time_limit,
            clearance,
            reached,
            term_rows,
            reward,
            terminated,
            truncated,
        )
        terms = dict(zip(self._weights, term_rows, strict=True))

        outcome = {
            "reached": reached,
            "touched": touched,
            "touched_moving": touched_moving,
            "clearance": clearance,
            "terms": terms,
        }
        extra: dict[str, Any] = {}
        done = terminated | truncated
        if some_reset:
            assert resetting is not None
            reset_rows = np.flatnonzero(resetting).tolist()
            reward[reset_rows] = 0.0
            terminated[reset_rows] = False
            truncated[reset_rows] = False
            self._reset_rows(reset_rows, obs, outcome)
            done = terminated | truncated
        elif mode == AutoresetMode.SAME_STEP and done.any():
            done_rows = np.flatnonzero(done).tolist()
            extra = final_entries(obs, self._info(outcome), done_rows)
            self._reset_rows(done_rows, obs, outcome)
        self._autoreset = done
        info = {**extra, **self._info(outcome)}
        self._last_obs = obs
        return obs.copy(), reward, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``rgb_array`` frame per sub-env, as ``SyncVectorEnv.render`` returns them."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' to "
                "gym.make_vec"
            )
            return None
        return tuple(self._render_one(i) for i in range(self.num_envs))

    def _render_one(self, i: int) -> np.ndarray:
        """Sub-env ``i``'s frame: its state written back into it, then its own ``render``."""
        env = self._envs[i]
        self._batch.write_back(i)
        env._ranges = self._tally.ranges[i].copy()
        env.tally = self._tally.episode_tally(i, env._start_xy)
        frame = env.render()
        assert frame is not None
        return frame

    def close_extras(self, **kwargs: Any) -> None:
        """Close the sub-envs' renderers and the stepping threads."""
        self._batch.close()
        for env in self._envs:
            env.close()

    # ------------------------------------------------------------------ internals

    def _wheel_commands(self, actions: Any, active: np.ndarray) -> np.ndarray:
        """``actions`` as wheel speeds [m/s], as ``actions.wheel_speeds_mps`` per row."""
        return checked_wheel_commands(actions, active, self._v_max, self.num_envs)

    def _progress_distances(self, rows: list[int], previous: np.ndarray) -> Any:
        """``NavigationEnv._progress_distance`` of the given rows."""
        if not self._geodesic:
            return self._tally.distance[rows]
        out = []
        pose = self._batch.pose
        for i in rows:
            d = self._tally.fields[i].distance_m(float(pose[i, 0]), float(pose[i, 1]))
            out.append(d if math.isfinite(d) else float(previous[i]))
        return out

    def _reset_rows(self, rows: list[int], obs: np.ndarray, outcome: dict[str, Any]) -> None:
        """Reset these sub-envs now: their rows of ``obs`` and ``outcome`` become the reset's."""
        for i in rows:
            obs[i], info = self._reset_one(i, None, None)
            outcome["reached"][i] = info["is_success"]
            outcome["touched"][i] = info["collision"]
            outcome["touched_moving"][i] = info.get("collision_moving", False)
            outcome["clearance"][i] = info["clearance_m"]
            for name, value in info["rewards"].items():
                outcome["terms"][name][i] = value

    def _info(self, outcome: dict[str, Any]) -> dict[str, Any]:
        """The batched ``info`` (``NavigationEnv._info``, every row present)."""
        info = navigation_info(
            self._batch.pose,
            self._tally.goal,
            self._tally.steps,
            self._time_table,
            self._control_dt_s,
            {
                "distance_to_goal": self._tally.distance,
                "collisions": self._tally.collisions,
                "path_length_m": self._tally.path_length,
                "min_clearance_m": self._tally.min_clearance,
            },
            outcome,
        )
        self._moving_info(info, outcome["touched_moving"])
        self._extra_info(info)
        return info

    def _moving_info(self, info: dict[str, Any], touched_moving: np.ndarray) -> None:
        """``collision_moving`` and ``moving_obstacles`` (``NavigationEnv._info``'s), for the
        rows whose workspace has moving obstacles: ``(N, k, 2)`` centroids when every row has
        the same number k, else an object array of the single env's tuples."""
        if self._movers is None:  # after an install: which rows move, and how many
            movers = [env.world.moving for env in self._envs]
            mask = np.array([m is not None for m in movers], dtype=np.bool_)
            counts = {len(m) for m in movers if m is not None}
            k = counts.pop() if mask.all() and len(counts) == 1 else -1
            self._movers = (movers, mask, k)
        movers, mask, k = self._movers
        if not mask.any():
            return
        info["collision_moving"] = touched_moving & mask
        info["_collision_moving"] = mask.copy()
        if k >= 0:
            centres = np.empty((self.num_envs, k, 2))
            self._batch.moving_centres(centres)
            info["moving_obstacles"] = centres
        else:
            poses = np.full(self.num_envs, None, dtype=object)
            for i, m in enumerate(movers):
                if m is not None:
                    poses[i] = m.poses()
            info["moving_obstacles"] = poses
        info["_moving_obstacles"] = mask.copy()

    def _extra_info(self, info: dict[str, Any]) -> None:
        """Hook: a subclass adds its keys (with masks) to the batched info."""
