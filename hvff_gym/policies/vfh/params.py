"""Parameters of :class:`~hvff_gym.policies.vfh.policy.VFHPlusPolicy` (Ulrich and Borenstein
1998).

Each field names its unit; the docstring says which are the paper's and which are ours. The
certainty grid and the steering limits are VFF's
(:class:`~hvff_gym.policies.vff.params.GridSteeringParams`), so ``vff`` and ``vfh+`` read
the same grid from the same readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from hvff_gym.policies.vff.params import GridSteeringParams


@dataclass(frozen=True)
class VFHPlusParams(GridSteeringParams):
    """Tuning of :class:`~hvff_gym.policies.vfh.policy.VFHPlusPolicy`.

    The certainty grid (``cell_m``, ``window_cells``, the diameter of the circular active
    window, ``certainty_increment``, ``certainty_decrement``, ``certainty_max``) and the
    steering limits (``turn_gain_per_s``, ``max_turn_rate_rad_s`` = Omega_max,
    ``max_speed_mps`` = V_max) are VFF's, :class:`GridSteeringParams`'; VFH+ also needs
    ``window_cells >= 3`` and the speed caps, if given, ``> 0``.

    Attributes:
        sector_deg: Angular resolution alpha of the polar histograms [deg]. Paper: 5 (72
            sectors).
        safety_distance_m: d_s, added to the robot radius for the enlargement angle
            (``r_{r+s} = r_r + d_s``) and the trajectory mask [m]. Ours, 0.1 m.
        near_weight: ``a`` of the magnitude ``m = c^2 (a - b d^2)``, with ``b`` chosen so
            that ``a - b d_max^2 = 1`` (the paper's condition, ``d_max`` the active
            window's radius): a cell next to the robot weighs ``a``, one at the window's
            rim 1. Ours, 5.
        threshold_low: tau_low of the binary histogram: a sector whose primary value falls
            below it turns free. Ours, 2000: a wall of certainty 15 straight ahead sums to
            about 2000 at 1.5 m, 3700 at 1.3 m and 5800 at 1 m. 250 and 600 (a wall at
            1.5 m blocks) left the robot short of goals 1.5 m from two walls on SPSet01
            (3 of 3 seeds timed out); 2000/4000 and 3000/6000 both reach them.
        threshold_high: tau_high: a sector whose primary value rises above it turns
            blocked; in between a sector keeps its previous value (hysteresis). Ours, 4000
            (a wall about 1.1 m ahead blocks).
        mask_certainty: Least certainty of a cell that blocks a turning trajectory in the
            masked histogram (the paper's ``c > tau``). Ours, 6 (two hits).
        wide_valley_sectors: s_max: a valley of more sectors is wide (candidates near its
            borders and the target), a narrower one narrow (its centre). Paper: 16 (80 deg
            at 5 deg sectors).
        target_weight: mu_1, cost of the candidate's distance to the target direction.
            Paper: 5.
        heading_weight: mu_2, cost of its distance to the robot's heading. Paper: 2.
        previous_weight: mu_3, cost of its distance to the previous chosen direction.
            Paper: 2. ``mu_1 > mu_2 + mu_3`` is required (the paper's condition for a
            goal-oriented robot).
        min_speed_mps: V_min of the speed law [m/s]. Ours, 0: the robot may stop to turn.
        density_limit: h_m of the speed law: the primary histogram's value in the direction
            of travel at which the speed falls to V_min. Ours, 8000 (twice tau_high).
    """

    sector_deg: float = 5.0
    safety_distance_m: float = 0.1
    near_weight: float = 5.0
    threshold_low: float = 2000.0
    threshold_high: float = 4000.0
    mask_certainty: float = 6.0
    wide_valley_sectors: int = 16
    target_weight: float = 5.0
    heading_weight: float = 2.0
    previous_weight: float = 2.0
    min_speed_mps: float = 0.0
    density_limit: float = 8000.0

    INT_FIELDS: ClassVar[tuple[str, ...]] = (*GridSteeringParams.INT_FIELDS, "wide_valley_sectors")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.window_cells < 3:
            raise ValueError(
                f"VFHPlusParams.window_cells must be odd and >= 3 (the robot's cell is the "
                f"centre), got {self.window_cells}"
            )
        for name in (
            "sector_deg",
            "turn_gain_per_s",
            "density_limit",
            "max_speed_mps",
            "max_turn_rate_rad_s",
        ):
            value = getattr(self, name)
            if value is not None and not value > 0.0:
                raise ValueError(f"VFHPlusParams.{name} must be > 0, got {value!r}")
        if not 360.0 / self.sector_deg == round(360.0 / self.sector_deg):
            raise ValueError(
                f"VFHPlusParams.sector_deg must divide 360, got {self.sector_deg!r}; "
                f"e.g. 5 (72 sectors)"
            )
        if not self.near_weight >= 1.0:
            raise ValueError(
                f"VFHPlusParams.near_weight must be >= 1 (the rim weighs 1), got "
                f"{self.near_weight!r}"
            )
        if not self.threshold_high >= self.threshold_low:
            raise ValueError(
                f"VFHPlusParams.threshold_high ({self.threshold_high}) must be >= "
                f"threshold_low ({self.threshold_low})"
            )
        if not self.target_weight > self.heading_weight + self.previous_weight:
            raise ValueError(
                f"VFHPlusParams: target_weight ({self.target_weight}) must exceed "
                f"heading_weight + previous_weight ({self.heading_weight} + "
                f"{self.previous_weight}), the paper's mu_1 > mu_2 + mu_3 for a "
                f"goal-oriented robot"
            )

    @property
    def sectors(self) -> int:
        """Number of sectors ``n = 360 / alpha``."""
        return round(360.0 / self.sector_deg)

    @property
    def sector_rad(self) -> float:
        """Sector width alpha [rad]."""
        return math.radians(self.sector_deg)

    @property
    def window_radius_m(self) -> float:
        """Radius ``d_max`` of the active window [m], ``(w_s - 1) / 2`` cells."""
        return 0.5 * (self.window_cells - 1) * self.cell_m
