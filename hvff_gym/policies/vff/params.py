"""Parameters of :class:`~hvff_gym.policies.vff.policy.VFFPolicy` (Section 3.1, Models 20-27),
and :class:`GridSteeringParams`, what they share with VFH+'s
(:class:`~hvff_gym.policies.vfh.params.VFHPlusParams`): the certainty grid and the steering
limits.

Each field names its unit; the docstring says which are the paper's and which are ours.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar, Literal

from hvff_gym._config import check_finite, check_ints

_GRID_INTS = ("window_cells", "certainty_increment", "certainty_decrement", "certainty_max")
_SPEED_CAPS = ("max_turn_rate_rad_s", "max_speed_mps")


@dataclass(frozen=True)
class GridSteeringParams:
    """What VFF and VFH+ share: the certainty grid they build from the range readings, and
    the limits they steer within. Both read the same grid from the same readings by default.

    Sources: "B&K" is Borenstein and Koren's VFF (1989) and their histogramic in-motion
    mapping (1991), which the paper follows for the grid; "ours" marks a value they leave
    open, with the reason for it.

    Attributes:
        cell_m: Certainty grid cell side [m]. B&K: 10 cm.
        window_cells: Side (VFF; VFH+: diameter) ``w_s`` of the active window [cells], odd.
            B&K: 33 (3.3 m).
        certainty_increment: Gain of a hit cell per reading. B&K (1991): 3.
        certainty_decrement: Loss of a crossed cell per reading. B&K (1991): 1.
        certainty_max: Cap of a cell's certainty. B&K (1991): 15.
        turn_gain_per_s: K_s of B&K's steering law ``omega = K_s * heading error`` [1/s]
            (VFH+: the error to the chosen direction). Ours, 2: the drive's limit (2 rad/s)
            is reached at a 57 deg error, so the robot turns about as sharply as it can when
            it must; for VFF 1 and 3 reach the goal on SPSet01 as often (8 of 8 seeds each).
        max_turn_rate_rad_s: Turn rate limit [rad/s]; None: the drive's ``2 v_max / b``.
        max_speed_mps: Forward speed limit [m/s]; None: the drive's v_max.
    """

    cell_m: float = 0.1
    window_cells: int = 33
    certainty_increment: int = 3
    certainty_decrement: int = 1
    certainty_max: int = 15
    turn_gain_per_s: float = 2.0
    max_turn_rate_rad_s: float | None = None
    max_speed_mps: float | None = None

    INT_FIELDS: ClassVar[tuple[str, ...]] = _GRID_INTS
    """The integer fields (each ``>= 1``; ``certainty_decrement >= 0``)."""

    TEXT_FIELDS: ClassVar[tuple[str, ...]] = ()
    """Fields that are not numbers (a subclass checks them itself)."""

    def __post_init__(self) -> None:
        name = type(self).__name__
        check_ints(
            f"{name}.",
            (
                (f, getattr(self, f), 0 if f == "certainty_decrement" else 1)
                for f in self.INT_FIELDS
            ),
        )
        if self.window_cells % 2 == 0:
            raise ValueError(
                f"{name}.window_cells must be odd (the robot's cell is the centre), got "
                f"{self.window_cells}; use {self.window_cells + 1}"
            )
        numbers = [
            (f.name, getattr(self, f.name))
            for f in fields(self)
            if f.name not in (*self.INT_FIELDS, *self.TEXT_FIELDS)
            and not (f.name in _SPEED_CAPS and getattr(self, f.name) is None)
        ]
        check_finite(f"{name}.", numbers, strict=False)
        if not self.cell_m > 0:
            raise ValueError(f"{name}.cell_m must be > 0, got {self.cell_m!r}")


@dataclass(frozen=True)
class VFFParams(GridSteeringParams):
    """Parameters of :class:`VFFPolicy`; forces are dimensionless, as in the paper.

    The certainty grid and the steering limits are :class:`GridSteeringParams`' (``cell_m``,
    ``window_cells``, ``certainty_increment``, ``certainty_decrement``, ``certainty_max``,
    ``turn_gain_per_s``, ``max_turn_rate_rad_s``, ``max_speed_mps``). "B&K" is Borenstein
    and Koren, whom the paper follows for the repulsion; "ours" marks a value the paper and
    B&K leave open, with the reason for it.

    Attributes:
        repulsion: ``"constant"`` (default): B&K's constant F_cr, Models 22-23 with
            ``F_cr = repulsion_gain_m2``. ``"paper"``: the paper's Model 24, ``F_cr = 3
            rel_angle / d_obstacle``, scaled by ``paper_repulsion_gain_m3``, with
            ``rel_angle`` read as ``pi - |bearing of the cell from the heading|`` (see
            :meth:`VFFPolicy.repulsion` for why).
        repulsion_gain_m2: F_cr of the constant law: a cell of certainty c at distance d
            pushes with ``F_cr c / d^2``. Ours, 0.002: a wall filled at certainty 15
            pushes with about ``F_cr (15 / cell_m) pi / h`` at distance h, which balances
            the unit attraction at h = 0.95 m. Measured (rim to wall): driving face-on at
            a wall the robot closes to 0.4 m and settles back at 0.85 m; sliding along one
            at speed it keeps 0.4-0.65 m. 0.0015-0.003 reach the goal on SPSet01 from 15 of
            15 seeds, 0.004 from 13 (two time out in front of a passage).
        paper_repulsion_gain_m3: Scale k of Model 24, ``F_cr = k * 3 rel_angle / d``; with
            Model 22's ``F_cr / 3`` a cell pushes with ``k rel_angle c / d^3``. Ours,
            0.00045: equal to the constant law for a cell 0.7 m dead ahead
            (``k = 0.7 m * repulsion_gain_m2 / pi``).
        attraction_gain: F_ct, magnitude of the attraction toward the target. The paper's
            Models 20-21 are a unit vector: 1.
        min_cell_distance_m: Distances to cells are clamped to at least this [m], so a
            cell under the robot cannot produce an infinite force. Ours: half a cell.
        speed_heading_exponent: Forward speed scales with ``max(0, cos(error))`` to this
            power, so the robot turns on the spot toward a resultant behind it. Ours: 1.
        corridor_margin_m: Extra half-width, beyond the robot's radius, of the corridor
            ahead in which sensed points and occupied cells limit the forward speed [m].
            Ours, 0.02: wider corridors stop the robot beside corners it would clear.
        stop_distance_m: Free travel ahead at which the forward speed reaches 0 [m].
            Ours, 0.05: the linear slow-down below brakes at under 1 m/s^2, so the robot
            comes to rest before this.
        slow_distance_m: Free travel ahead below which the forward speed falls linearly to
            0 at ``stop_distance_m`` [m]. Ours, 0.8: braking starts well before contact
            (stopping from v_max takes 0.125 m at the drive's 1 m/s^2).
    """

    repulsion: Literal["constant", "paper"] = "constant"
    repulsion_gain_m2: float = 0.002
    paper_repulsion_gain_m3: float = 0.00045
    attraction_gain: float = 1.0
    min_cell_distance_m: float = 0.05
    speed_heading_exponent: float = 1.0
    corridor_margin_m: float = 0.02
    stop_distance_m: float = 0.05
    slow_distance_m: float = 0.8

    TEXT_FIELDS: ClassVar[tuple[str, ...]] = ("repulsion",)

    def __post_init__(self) -> None:
        if self.repulsion not in ("constant", "paper"):
            raise ValueError(
                f"VFFParams.repulsion must be 'constant' or 'paper', got {self.repulsion!r}"
            )
        super().__post_init__()
        if not self.min_cell_distance_m > 0:
            raise ValueError(
                f"VFFParams.min_cell_distance_m must be > 0, got {self.min_cell_distance_m!r}"
            )
        if not self.slow_distance_m > self.stop_distance_m:
            raise ValueError(
                f"VFFParams.slow_distance_m ({self.slow_distance_m}) must "
                f"exceed stop_distance_m ({self.stop_distance_m})"
            )
