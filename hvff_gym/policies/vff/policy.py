"""The VFF policy (Section 3.1, Models 20-27), after Borenstein and Koren (1989).

Every step the policy

1. updates a :class:`~hvff_gym.policies.vff.certainty_grid.CertaintyGrid` from the range
   readings (section 3.1.1);
2. sums the repulsion of the occupied cells of a ``w_s x w_s`` active window around the
   robot (Models 22-25), plus any extra sources a subclass adds;
3. adds the attraction toward the current target (Models 20-21);
4. turns the resultant (Models 26-27) into a steering command: turn toward it, drive forward
   slower the larger the heading error and the less free space lies ahead.

Plain VFF is purely sensor-based: it reads the ranges from the observation and the pose and
goal from ``info`` and never the a-priori map's obstacles. Like every potential field it is
trapped by concave obstacles on the line of sight (section 3.1.2, Fig. 2); escaping them is
HVFF's job (``hvff_gym.policies.hvff``), which subclasses this policy through two hooks:
:meth:`VFFPolicy.current_target` (a virtual goal) and :meth:`VFFPolicy.extra_sources`
(virtual obstacles as extra repulsive cells).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, Information, Planner, ScriptedPolicy, wrap_angle
from hvff_gym.policies.vff._force_kernel import constant_weights, free_travel, window_offsets
from hvff_gym.policies.vff.certainty_grid import CertaintyGrid
from hvff_gym.policies.vff.params import VFFParams

Vector = tuple[float, float]
"""A 2-D vector or point ``(x, y)`` in the world frame."""

_NO_SOURCES = (np.zeros((0, 2)), np.zeros(0))


@dataclass(frozen=True)
class VFFState:
    """What :class:`VFFPolicy` computed in its last step, for debugging and drawing.

    Attributes:
        position: Robot position ``(x, y)`` [m].
        heading_rad: Robot heading [rad].
        target: The point the attraction pulled toward ``(x, y)`` [m] (the goal in VFF).
        window: The active window as half-open cell bounds ``(row0, row1, col0, col1)``.
        window_m: The active window as ``(x0, y0, x1, y1)`` [m].
        attraction: Attractive force (Models 20-21).
        repulsion: Repulsive force, window cells plus extra sources (Models 22-25).
        resultant: Attraction plus repulsion (Models 26-27).
        heading_error_rad: Resultant direction minus heading, wrapped to (-pi, pi].
        free_distance_m: Free travel straight ahead before the robot would touch a sensed
            point or an occupied cell [m] (``inf`` if none is in the corridor).
        forward_mps: Commanded forward speed [m/s].
        turn_rad_s: Commanded turn rate [rad/s].
    """

    position: Vector
    heading_rad: float
    target: Vector
    window: tuple[int, int, int, int]
    window_m: tuple[float, float, float, float]
    attraction: Vector
    repulsion: Vector
    resultant: Vector
    heading_error_rad: float
    free_distance_m: float
    forward_mps: float
    turn_rad_s: float


class VFFPolicy(ScriptedPolicy):
    """Virtual Force Field navigation (paper section 3.1; Borenstein and Koren 1989).

    Args:
        known_map: The a-priori map; VFF uses only the field size (for the grid), the robot
            radius, the sensor geometry and the drive limits, never the obstacles.
        params: Tuning; see :class:`VFFParams`.

    Attributes:
        params: The parameters.
        grid: The certainty grid over the whole field.
        state: What the last :meth:`act` computed (None before the first step).

    Subclasses (HVFF) change the navigation through two hooks: :meth:`current_target`
    (where the attraction pulls) and :meth:`extra_sources` (repulsive points on top of the
    active window's cells, e.g. virtual obstacles). Both are called once per :meth:`act`.

    Example:
        >>> import gymnasium as gym, hvff_gym
        >>> env = gym.make("HVFF-SPSet01-v0")
        >>> obs, info = env.reset(seed=0)
        >>> policy = VFFPolicy.from_env(env)
        >>> policy.reset(obs, info, seed=0)
        >>> action = policy.act(obs, info)
    """

    name = "vff"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "none"

    def __init__(self, known_map: KnownMap, params: VFFParams | None = None) -> None:
        super().__init__(known_map)
        params = self.checked_params(params, VFFParams)
        self.params = params
        self.grid = CertaintyGrid.for_params(known_map.size_m, params, self.max_range_m)
        self._v_max, self._omega_max = self.capped_speeds(
            params.max_speed_mps, params.max_turn_rate_rad_s
        )
        self._corridor_m = known_map.robot_radius_m + params.corridor_margin_m
        self.state: VFFState | None = None

    # ------------------------------------------------------------------ hooks for HVFF

    def current_target(self, observation: np.ndarray, info: Info) -> Vector:
        """The point the attraction pulls toward this step: VFF's is the goal.

        HVFF overrides this to return a virtual goal while one is active.

        Args:
            observation: The current observation.
            info: The current ``info`` (pose, goal).

        Returns:
            The target ``(x, y)`` [m].
        """
        gx, gy = info["goal"]
        return float(gx), float(gy)

    def extra_sources(
        self, x: float, y: float, heading_rad: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Repulsive point sources on top of the active window's cells: none in VFF.

        Each source acts exactly like an occupied cell (Models 22-25: the same law, the
        same gain) and limits the forward speed like a sensed point, so a virtual obstacle
        can be rasterised into points spaced about one cell apart with a certainty each.
        They are not restricted to the active window; return only the ones that should act.

        Args:
            x: Robot x [m].
            y: Robot y [m].
            heading_rad: Robot heading [rad].

        Returns:
            Positions ``(K, 2)`` [m] and certainty values ``(K,)`` (floats, may exceed
            ``certainty_max``); ``K = 0`` for none.
        """
        return _NO_SOURCES

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Forget the previous episode: an empty certainty grid, no state (VFF draws no
        random numbers, so ``seed`` is unused)."""
        self.grid.reset()
        self.state = None

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Update the grid, sum the forces, steer along the resultant.

        Args:
            observation: The env's observation (the ranges are used).
            info: The env's ``info`` (``pose`` and ``goal`` are used).

        Returns:
            ``float32`` wheel command ``(left, right)`` in ``[-1, 1]``.
        """
        p = self.params
        pose = info["pose"]
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        ends, hit = self.hit_points(observation, info)
        self.grid.update((x, y), ends, hit)

        # The active window's occupied cells, as offsets robot -> cell centre [m].
        window = self.grid.window(x, y, p.window_cells)
        row0, row1, col0, col1 = window
        # Compiled: the numpy of np.nonzero and the offsets, element by element.
        off_x, off_y, certainty = window_offsets(
            self.grid.values, row0, row1, col0, col1, p.cell_m, x, y
        )
        extra_xy, extra_c = self.extra_sources(x, y, heading)
        if len(extra_xy):
            extra_xy = np.asarray(extra_xy, dtype=np.float64).reshape(-1, 2)
            off_x = np.concatenate((off_x, extra_xy[:, 0] - x))
            off_y = np.concatenate((off_y, extra_xy[:, 1] - y))
            certainty = np.concatenate((certainty, np.asarray(extra_c, dtype=np.float64)))

        target = self.current_target(observation, info)
        f_att = self.attraction(x, y, target)
        f_rep = self._repulsion(heading, off_x, off_y, certainty)
        # Models 26-27: the resultant steers the robot.
        f_res = (f_att[0] + f_rep[0], f_att[1] + f_rep[1])

        error = wrap_angle(math.atan2(f_res[1], f_res[0]) - heading)
        hits = ends[hit]
        free = self._free_distance(
            heading,
            np.concatenate((off_x, hits[:, 0] - x)),
            np.concatenate((off_y, hits[:, 1] - y)),
        )
        forward, turn = self._steer(error, free)
        self.state = VFFState(
            position=(x, y),
            heading_rad=heading,
            target=target,
            window=window,
            window_m=(col0 * p.cell_m, row0 * p.cell_m, col1 * p.cell_m, row1 * p.cell_m),
            attraction=f_att,
            repulsion=f_rep,
            resultant=f_res,
            heading_error_rad=error,
            free_distance_m=free,
            forward_mps=forward,
            turn_rad_s=turn,
        )
        return self.wheel_command(forward, turn)

    # ------------------------------------------------------------------ the forces

    def attraction(self, x: float, y: float, target: Vector) -> Vector:
        """Models 20-21: F_ct times the unit vector from the robot toward the target.

        Args:
            x: Robot x [m].
            y: Robot y [m].
            target: The target ``(x, y)`` [m].

        Returns:
            The attractive force ``(fx, fy)``; zero at the target itself.
        """
        dx, dy = target[0] - x, target[1] - y
        d_target = math.hypot(dx, dy)  # Model 6
        if d_target < 1e-9:
            return 0.0, 0.0
        k = self.params.attraction_gain / d_target
        return k * dx, k * dy

    def repulsion(
        self, x: float, y: float, heading_rad: float, sources_xy: np.ndarray, certainty: np.ndarray
    ) -> Vector:
        """Models 22-25: the sum of the pushes of point sources (cells) on a robot at (x, y).

        Each source pushes along the unit vector from it to the robot. ``"constant"``
        (B&K): a source of certainty ``c`` at distance ``d`` pushes with ``F_cr c / d^2``
        (Model 22's ``Fcr / 3`` is folded into ``repulsion_gain_m2``). ``"paper"``: Model
        24 makes F_cr depend on the source, ``F_cr = k * 3 rel_angle / d``, and Model 22
        divides it by 3 again, so a source pushes with ``k rel_angle c / d^3``.

        Table 1 defines ``rel_angle`` as the "orientation of active sensor relative to
        robot head". Read literally (0 straight ahead, pi behind) it would make an obstacle
        dead ahead repel least and one behind most, which no obstacle avoidance can mean;
        we read it as the angular distance from the robot's tail, ``pi - |bearing|`` [rad],
        so an obstacle dead ahead repels most and one straight behind not at all. The
        paper's ``c_ij`` is binary; ours is the certainty value, as in B&K. The paper
        measures from the robot's grid line (``x_grid``); we measure from the robot's
        position, as B&K do, so the force does not jump when the robot changes cell.

        Args:
            x: Robot x [m].
            y: Robot y [m].
            heading_rad: Robot heading [rad] (for the paper's ``rel_angle``).
            sources_xy: Source positions ``(K, 2)`` [m], e.g. occupied cell centres.
            certainty: Certainty value of each source ``(K,)``.

        Returns:
            The repulsive force ``(fx, fy)``; zero without sources.
        """
        xy = np.asarray(sources_xy, dtype=np.float64).reshape(-1, 2)
        return self._repulsion(
            heading_rad,
            xy[:, 0] - x,
            xy[:, 1] - y,
            np.asarray(certainty, dtype=np.float64).reshape(-1),
        )

    def _repulsion(
        self, heading_rad: float, off_x: np.ndarray, off_y: np.ndarray, certainty: np.ndarray
    ) -> Vector:
        """:meth:`repulsion` from offsets robot -> source [m] (what :meth:`act` has)."""
        if certainty.shape[0] == 0:
            return 0.0, 0.0
        p = self.params
        # Model 25: d_obstacle, clamped so that a cell under the robot stays finite.
        if p.repulsion == "constant":
            # Models 22-23, constant F_cr: magnitude F_cr c / d^2 along -offset / d (Model
            # 25's clamped d; compiled, numpy's operations element by element).
            weight = constant_weights(
                np.asarray(off_x, dtype=np.float64),
                np.asarray(off_y, dtype=np.float64),
                np.asarray(certainty, dtype=np.float64),
                p.min_cell_distance_m,
                p.repulsion_gain_m2,
            )
        else:
            d = np.maximum(np.sqrt(off_x * off_x + off_y * off_y), p.min_cell_distance_m)
            # Model 24: F_cr = k * 3 rel_angle / d; Models 22-23: F_cr / 3 * c / d^2.
            bearing = np.arctan2(off_y, off_x) - heading_rad
            rel_angle = math.pi - np.abs(np.arctan2(np.sin(bearing), np.cos(bearing)))
            f_cr = p.paper_repulsion_gain_m3 * 3.0 * rel_angle / d
            weight = certainty * (f_cr / 3.0 / (d * d * d))
        return -float(weight @ off_x), -float(weight @ off_y)

    # ------------------------------------------------------------------ steering

    def _free_distance(self, heading_rad: float, off_x: np.ndarray, off_y: np.ndarray) -> float:
        """How far the robot can drive straight ahead before touching a point [m].

        A point at ``(along, lateral)`` in the robot frame is in the way if ``|lateral|`` is
        under the corridor half-width ``w``; the robot's rim reaches it after
        ``along - sqrt(w^2 - lateral^2)``.

        Args:
            heading_rad: Robot heading [rad].
            off_x: x offsets robot -> point [m].
            off_y: y offsets robot -> point [m].

        Returns:
            The free travel [m], ``inf`` if no point is in the corridor.
        """
        # Compiled (_force_kernel.free_travel): numpy's operations, element by element.
        return free_travel(
            math.cos(heading_rad),
            math.sin(heading_rad),
            self._corridor_m,
            np.asarray(off_x, dtype=np.float64),
            np.asarray(off_y, dtype=np.float64),
        )

    def _steer(self, error_rad: float, free_m: float) -> tuple[float, float]:
        """B&K's steering law, turn rate ``K_s * error``, and our speed law.

        Forward speed falls with the heading error (``cos(error)^n``, zero from 90 deg: the
        robot turns on the spot toward a resultant behind it) and with the free travel ahead
        (linearly from ``slow_distance_m`` to zero at ``stop_distance_m``): it never drives
        into what it has sensed.
        """
        p = self.params
        turn = min(max(p.turn_gain_per_s * error_rad, -self._omega_max), self._omega_max)
        heading_factor = max(0.0, math.cos(error_rad)) ** p.speed_heading_exponent
        room = (free_m - p.stop_distance_m) / (p.slow_distance_m - p.stop_distance_m)
        forward = self._v_max * heading_factor * min(max(room, 0.0), 1.0)
        return forward, turn

    # ------------------------------------------------------------------ drawing

    def draw(self, canvas: Any) -> None:
        """Draw the active window's certainty values, its outline, the target and forces.

        Forces are drawn from the robot, one metre per unit of force (the attraction's
        length is F_ct m); longer arrows are shortened to 3 m, keeping their direction.
        Colours (Okabe-Ito): certainty and repulsion vermilion, attraction green, resultant
        blue, window outline grey.

        Args:
            canvas: A :class:`hvff_gym.render.Canvas`.
        """
        st = self.state
        if st is None:
            return
        row0, row1, col0, col1 = st.window
        x0, y0, x1, y1 = st.window_m
        canvas.grid(
            self.grid.values[row0:row1, col0:col1],
            (x0, y0),
            self.params.cell_m,
            (213, 94, 0),
            alpha_max=200,
        )
        canvas.polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], (90, 90, 90), width_px=1)
        canvas.marker(st.target, (0, 158, 115), size_px=7, shape="+")
        for vector, color in (
            (st.attraction, (0, 158, 115)),
            (st.repulsion, (213, 94, 0)),
            (st.resultant, (0, 114, 178)),
        ):
            canvas.arrow(st.position, _clip_length(vector, 3.0), color, width_px=3)


def _clip_length(v: Vector, max_m: float) -> Vector:
    """``v`` shortened to at most ``max_m``, direction kept."""
    n = math.hypot(v[0], v[1])
    if n <= max_m:
        return v
    return v[0] * max_m / n, v[1] * max_m / n
