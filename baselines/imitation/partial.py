"""Training on partially known maps: a random share of each map's obstacles unknown.

The paper's robot knows some obstacles a priori and meets the others through its sensors
only. A student trained on fully known maps has never met an obstacle that its known-map
window does not show; :class:`UnknownFractions` gives each training (and validation) map a
random unknown fraction instead, so the window (built from ``env.unwrapped.known_map``,
which never holds an unknown obstacle) shows only what is known and the range sensor shows
the rest.

The draw (:meth:`UnknownFractions.draw`): with probability ``zero_share`` exactly 0 (the
full-map case, so that it stays trained), else uniform in ``[low, high]``. The env then
marks ``floor(fraction * n + 0.5)`` of the map's ``n`` known obstacles unknown, chosen with
the map's own seed (:meth:`hvff_gym.Workspace.with_unknown`, as ``HVFF-Random-v0`` does for
its ``unknown_fraction``). Training episodes draw from the run's seeded generator; a
validation episode's fraction is a function of its ``reset`` seed alone
(:meth:`UnknownFractions.for_episode`), so every run of the same settings validates on the
same maps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from hvff_gym.workspace.partial import check_unknown_fraction

VALIDATION_FRACTION_TAG = 0x56414C
"""Second word of a validation episode's fraction seed, ``default_rng([seed, TAG])``
("VAL"): a stream of its own, unrelated to the map drawn from the same seed."""

DEFAULT_ZERO_SHARE = 0.25
"""Share of the maps drawn fully known (fraction exactly 0) when the range is given."""


@dataclass(frozen=True)
class UnknownFractions:
    """How the unknown fraction of each map is drawn.

    Attributes:
        low: Least fraction of the uniform part, in ``[0, 1]``.
        high: Largest fraction of the uniform part, in ``[low, 1]``.
        zero_share: Probability of a fully known map (fraction exactly 0), in ``[0, 1]``.
    """

    low: float = 0.0
    high: float = 1.0
    zero_share: float = DEFAULT_ZERO_SHARE

    def __post_init__(self) -> None:
        for name in ("low", "high", "zero_share"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 <= value <= 1):
                raise ValueError(
                    f"UnknownFractions.{name} must be a number in [0, 1], got {value!r}"
                )
        if self.low > self.high:
            raise ValueError(
                f"UnknownFractions: need low <= high, got {self.low!r} > {self.high!r}; "
                f"give the range as LOW,HIGH (e.g. 0,1)"
            )

    @classmethod
    def parse(cls, text: str, zero_share: float = DEFAULT_ZERO_SHARE) -> UnknownFractions:
        """``"0,1"`` (``LOW,HIGH``) as fractions with ``zero_share``.

        Raises:
            ValueError: naming the text and the expected form.
        """
        parts = text.split(",")
        try:
            low, high = (float(p) for p in parts)
        except ValueError:
            raise ValueError(
                f"unknown fraction range {text!r}: give LOW,HIGH in [0, 1], e.g. 0,1"
            ) from None
        return cls(low, high, zero_share)

    @classmethod
    def from_config(
        cls, fraction_range: tuple[float, float] | None, zero_share: float
    ) -> UnknownFractions | None:
        """A run config's ``unknown_fraction_range`` and ``unknown_zero_share`` as fractions
        (None: fully known maps); validates them."""
        if fraction_range is None:
            return None
        low, high = fraction_range
        return cls(float(low), float(high), zero_share)

    def draw(self, rng: np.random.Generator) -> float:
        """One map's fraction: 0 with probability ``zero_share``, else uniform in
        ``[low, high]`` (two draws from ``rng`` either way, so the stream does not depend
        on the outcome)."""
        zero = rng.random() < self.zero_share
        value = float(rng.uniform(self.low, self.high))
        return 0.0 if zero else value

    def for_episode(self, seed: int) -> float:
        """The fraction of the episode ``reset(seed=seed)`` of a validation set, from
        ``default_rng([seed, VALIDATION_FRACTION_TAG])`` alone."""
        return self.draw(np.random.default_rng([int(seed), VALIDATION_FRACTION_TAG]))

    def to_dict(self) -> dict[str, float]:
        """The fields (for ``run.json``)."""
        return {"low": self.low, "high": self.high, "zero_share": self.zero_share}


def set_unknown_fraction(env: gym.Env, fraction: float) -> None:
    """Make ``env``'s next ``reset`` mark ``fraction`` of the new map's obstacles unknown.

    ``env.unwrapped`` must be an ``hvff_gym`` navigation env (its ``unknown_fraction`` is
    read at every reset, the choice seeded by the map's own seed on ``HVFF-Random-v0``).

    Raises:
        TypeError: for an env without ``unknown_fraction``.
        ValueError: for a fraction outside ``[0, 1]``.
    """
    inner: Any = env.unwrapped
    if not hasattr(inner, "unknown_fraction"):
        raise TypeError(
            f"set_unknown_fraction: {type(inner).__name__} has no unknown_fraction; "
            f"need an hvff_gym navigation env"
        )
    inner.unknown_fraction = check_unknown_fraction(fraction, "set_unknown_fraction")


class RandomUnknownFraction(gym.Wrapper[Any, Any, Any, Any]):
    """Draws a new unknown fraction (:class:`UnknownFractions`) before every ``reset``.

    Wrap the navigation env itself (inside any observation wrapper), so that the map the
    wrappers above read at ``reset`` is already the partial one. ``info["unknown_fraction"]``
    reports the episode's fraction.

    Args:
        env: An ``hvff_gym`` navigation env.
        fractions: How to draw.
        seed: Seeds the wrapper's own generator.
    """

    def __init__(self, env: gym.Env, fractions: UnknownFractions, seed: int = 0) -> None:
        super().__init__(env)
        self.fractions = fractions
        self.rng = np.random.default_rng([int(seed), VALIDATION_FRACTION_TAG + 1])
        self.fraction = 0.0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Draw the fraction, then reset the env on its new map."""
        self.fraction = self.fractions.draw(self.rng)
        set_unknown_fraction(self.env, self.fraction)
        obs, info = self.env.reset(seed=seed, options=options)
        info["unknown_fraction"] = self.fraction
        return obs, info
