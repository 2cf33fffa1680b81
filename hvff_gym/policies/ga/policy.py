"""The GA baselines as benchmark policies: plan offline on the known map, then track.

:class:`GeislerGAPolicy` (``ga-geisler``) and :class:`SedighiGAPolicy` (``ga-sedighi``) run
one GA at :meth:`GAPolicy.reset` from ``info["pose"]`` to ``info["goal"]`` on the known
map's grid (:func:`~hvff_gym.policies.ga.grid.planning_grid`, built once per map and cached),
turn the cell path into metres, shorten it by :func:`hvff_gym.planning.paths.smooth_path` on the
known map at the grid's margin, and drive it with the oracle's
:class:`~hvff_gym.policies.tracking.PurePursuitTracker`. If the GA found no feasible path
the robot stays put and the episode times out: a failure, as in the paper, whose success
rates count GA runs that reached the goal. The GA's random numbers are seeded through
``reset(obs, info, seed=...)``, which the benchmark gives the trial's seed (as it gives the
env), so 15 trials are 15 GA runs; ``seed=None`` reuses the last seed given (0 at first).
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.paths import smooth_path
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy
from hvff_gym.policies.ga.evolve import GAResult
from hvff_gym.policies.ga.geisler import GeislerParams, plan_geisler
from hvff_gym.policies.ga.grid import (
    DEFAULT_CELL_M,
    DEFAULT_MARGIN_M,
    Cell,
    PlanningGrid,
    planning_grid,
)
from hvff_gym.policies.ga.sedighi import SedighiParams, plan_sedighi
from hvff_gym.policies.tracking import PurePursuitParams, PurePursuitTracker


class GAPolicy(ScriptedPolicy):
    """Base of the GA baselines (see the module docstring).

    Args:
        known_map: The env's a-priori map (never the unknown obstacles).
        cell_m: Grid cell [m] (:data:`~hvff_gym.policies.ga.grid.DEFAULT_CELL_M`).
        margin_m: Clearance beyond the robot radius of free cells [m].
        tracker_params: Tracker tuning.
    """

    name = "ga"

    def __init__(
        self,
        known_map: KnownMap,
        *,
        cell_m: float = DEFAULT_CELL_M,
        margin_m: float = DEFAULT_MARGIN_M,
        tracker_params: PurePursuitParams | None = None,
    ) -> None:
        super().__init__(known_map)
        self.grid: PlanningGrid = planning_grid(known_map, float(cell_m), float(margin_m))
        self.tracker = PurePursuitTracker(
            known_map.drive, known_map.robot_diameter_m, tracker_params
        )
        self._seed = 0
        self.plan_feasible = False
        """Whether the last GA run found a feasible path."""
        self.planned_path = np.zeros((0, 2))
        """The path driven ``(K, 2)`` [m] (empty if none was feasible)."""
        self.planning_time_s = math.nan
        """Wall time of the last GA run [s]."""
        self.generations_run = 0
        """Generations of the last GA run."""
        self.result: GAResult | None = None
        """The last GA run's best chromosome, decoded."""

    def seed(self, seed: int | None) -> None:
        """Deprecated: pass the seed to :meth:`reset` (``reset(obs, info, seed=s)``).

        Seeds the next GA run (None means 0); kept for one release.
        """
        warnings.warn(
            f"{type(self).__name__}.seed(s) is deprecated: seed the GA run "
            f"through reset(observation, info, seed=s)",
            DeprecationWarning,
            stacklevel=2,
        )
        self._seed = 0 if seed is None else int(seed)

    def _run(self, start: Cell, goal: Cell, rng: np.random.Generator) -> GAResult:
        raise NotImplementedError

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Run the GA from ``info["pose"]`` to ``info["goal"]`` and start tracking its path.

        Args:
            observation: Unused (the GA plans on the known map).
            info: ``pose`` and ``goal`` are used.
            seed: Seeds this GA run; None reuses the last seed given (0 at first), so
                episodes reset without one all rerun the same GA.
        """
        if seed is not None:
            self._seed = int(seed)
        x, y, _ = (float(v) for v in info["pose"])
        gx, gy = (float(v) for v in info["goal"])
        rng = np.random.default_rng(self._seed)
        t0 = time.perf_counter()
        start = self.grid.nearest_free(self.grid.cell_of((x, y)))
        goal = self.grid.nearest_free(self.grid.cell_of((gx, gy)))
        if start is None or goal is None:
            self.result = GAResult([], False, math.inf, 0)
        else:
            self.result = self._run(start, goal, rng)
        self.planning_time_s = time.perf_counter() - t0
        self.generations_run = self.result.generations_run
        self.plan_feasible = self.result.feasible
        if not self.plan_feasible:
            self.planned_path = np.zeros((0, 2))
            return
        raw = [(x, y), *(self.grid.centre(c) for c in self.result.cells), (gx, gy)]
        smooth = smooth_path(self.known_map.scene(), raw, self.grid.margin_m)
        self.planned_path = np.asarray(smooth, dtype=np.float64).reshape(-1, 2)
        self.tracker.set_path(self.planned_path)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Track the planned path; stand still (zero action) if there is none."""
        if not self.plan_feasible:
            return np.zeros(2, dtype=np.float32)
        forward, turn = self.tracker.command(info["pose"])
        return self.wheel_command(forward, turn)

    def draw(self, canvas: Any) -> None:
        """Overlay: the planned path (green), or a note that the GA found none."""
        if self.planned_path.shape[0] >= 2:
            canvas.polyline(self.planned_path, (0, 158, 115, 130), 5)
        text = (
            f"{self.name}: {'path' if self.plan_feasible else 'NO feasible path'} after "
            f"{self.generations_run} generations"
        )
        canvas.text((0.2, self.known_map.size_m[1] - 0.2), text, (0, 0, 0), 16)


class GeislerGAPolicy(GAPolicy):
    """Geisler and Manikas (2002): row-by-row value-encoded GA (y-monotone paths only).

    Args:
        known_map: The env's a-priori map.
        params: GA parameters.
        **kwargs: ``cell_m``, ``margin_m``, ``tracker_params`` of :class:`GAPolicy`.
    """

    name = "ga-geisler"
    information: ClassVar[Information] = "known-map"
    planner: ClassVar[Planner] = "global"

    def __init__(
        self, known_map: KnownMap, params: GeislerParams | None = None, **kwargs: Any
    ) -> None:
        super().__init__(known_map, **kwargs)
        self.params = self.checked_params(params, GeislerParams)

    def _run(self, start: Cell, goal: Cell, rng: np.random.Generator) -> GAResult:
        return plan_geisler(self.grid, start, goal, rng, self.params)


class SedighiGAPolicy(GAPolicy):
    """Sedighi et al. (2004): via-point GA, any direction, length and turns minimised.

    Args:
        known_map: The env's a-priori map.
        params: GA parameters.
        **kwargs: ``cell_m``, ``margin_m``, ``tracker_params`` of :class:`GAPolicy`.
    """

    name = "ga-sedighi"
    information: ClassVar[Information] = "known-map"
    planner: ClassVar[Planner] = "global"

    def __init__(
        self, known_map: KnownMap, params: SedighiParams | None = None, **kwargs: Any
    ) -> None:
        super().__init__(known_map, **kwargs)
        self.params = self.checked_params(params, SedighiParams)

    def _run(self, start: Cell, goal: Cell, rng: np.random.Generator) -> GAResult:
        return plan_sedighi(self.grid, start, goal, rng, self.params)
