"""What an episode of :class:`~hvff_gym.envs.navigation.NavigationEnv` has done so far.

One :class:`EpisodeTally` per episode (:class:`BatchTally`: N of them as arrays, for the
vector env), made new by every ``reset``: the step and contact
counts, the distance driven, the trail, and the distances the observation, the reward and
``info`` read. Keeping them in one object means an episode is started in one place and a
hook that needs one of them reads it by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

Point = tuple[float, float]


@dataclass
class EpisodeTally:
    """The running episode's counters and distances.

    Attributes:
        start_xy: Where the episode started [m].
        steps: Control steps taken.
        collisions: Steps with a contact (``info["collisions"]``).
        path_length_m: Distance the robot's centre has driven [m].
        success: Whether the goal has been reached in this episode.
        distance_m: Straight-line distance from the robot's centre to the goal now [m].
        progress_m: The distance the progress reward measures now [m] (straight-line or
            geodesic, ``RewardConfig.progress_metric``); inf until first measured.
        min_clearance_m: The smallest rim-to-edge clearance seen [m].
        trail: The centre's positions, the start first [m].
    """

    start_xy: Point
    steps: int = 0
    collisions: int = 0
    path_length_m: float = 0.0
    success: bool = False
    distance_m: float = 0.0
    progress_m: float = math.inf
    min_clearance_m: float = math.inf
    trail: list[Point] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.trail:
            self.trail.append(self.start_xy)

    def record_move(self, before: Point, after: Point, collided: bool) -> None:
        """One control step from ``before`` to ``after`` [m], with or without a contact."""
        self.path_length_m += math.hypot(after[0] - before[0], after[1] - before[1])
        self.trail.append(after)
        self.steps += 1
        if collided:
            self.collisions += 1

    def record_sensing(self, distance_m: float, progress_m: float, clearance_m: float) -> None:
        """The distances measured after a step (or at ``reset``)."""
        self.distance_m = distance_m
        self.progress_m = progress_m
        self.min_clearance_m = min(self.min_clearance_m, clearance_m)


class BatchTally:
    """:class:`EpisodeTally` of N sub-envs as arrays, for the vector env (one row each).

    Args:
        num_envs: Rows.
        num_rays: Rays of the sensor (the ``ranges`` columns).

    Attributes:
        goal: ``(N, 2)`` goals [m]; ranges: ``(N, rays)`` last ranges [m]; nearest: ``(N,)``
            distance to the nearest segment [m]; distance, progress, min_clearance,
            path_length: ``(N,)`` as :class:`EpisodeTally`'s ``*_m`` fields; steps,
            collisions: ``(N,)`` int64; inv_diag, omega_max: ``(N,)`` the observation's
            scales; fields: each sub-env's geodesic field or None; trails: each sub-env's
            trail (kept only when rendering).
    """

    def __init__(self, num_envs: int, num_rays: int) -> None:
        n = num_envs
        self.goal = np.zeros((n, 2))
        self.ranges = np.zeros((n, num_rays))
        self.nearest = np.zeros(n)
        self.distance = np.zeros(n)
        self.progress = np.zeros(n)
        self.min_clearance = np.zeros(n)
        self.path_length = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.collisions = np.zeros(n, dtype=np.int64)
        self.inv_diag = np.zeros(n)
        self.omega_max = np.zeros(n)
        self.fields: list[Any] = [None] * n
        self.trails: list[list[Point]] = [[] for _ in range(n)]

    def install(self, i: int, env: Any, keep_trail: bool) -> None:
        """Row ``i`` from single env ``env`` right after its reset."""
        tally = env.tally
        self.goal[i] = env._goal
        self.distance[i] = tally.distance_m
        self.progress[i] = tally.progress_m
        self.min_clearance[i] = tally.min_clearance_m
        self.path_length[i] = 0.0
        self.steps[i] = 0
        self.collisions[i] = 0
        self.inv_diag[i] = env._inv_diag
        self.omega_max[i] = env._omega_max
        self.fields[i] = env._field
        self.ranges[i] = env._ranges
        if keep_trail:
            self.trails[i] = [env._start_xy]

    def episode_tally(self, i: int, start_xy: Point) -> EpisodeTally:
        """Row ``i`` as an :class:`EpisodeTally` (to render a sub-env)."""
        return EpisodeTally(
            start_xy=start_xy,
            steps=int(self.steps[i]),
            collisions=int(self.collisions[i]),
            path_length_m=float(self.path_length[i]),
            distance_m=float(self.distance[i]),
            progress_m=float(self.progress[i]),
            min_clearance_m=float(self.min_clearance[i]),
            trail=list(self.trails[i]),
        )
