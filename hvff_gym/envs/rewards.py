"""The reward: named terms, each a weight of :class:`RewardConfig` times a signal.

A term is defined in one place: a weight field whose metadata names the term
(``field(..., metadata={"term": "<name>"})``), and the term's signal in
:func:`reward_signals`. :func:`weighted_terms` and :func:`total_reward` are generic over the
names, and ``info["rewards"]`` shows every weighted term. A subclass of the env adds a term by
overriding ``NavigationEnv._reward_terms`` (see its docstring).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property
from types import MappingProxyType
from typing import Literal

from hvff_gym._config import check_finite, plain_numbers
from hvff_gym.planning.distance_field import GoalDistanceField
from hvff_gym.planning.scene import Scene

ProgressMetric = Literal["euclidean", "geodesic"]
"""Which distance the ``progress`` term measures."""


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the named reward terms (``info["rewards"]`` shows each weighted term).

    Attributes:
        progress_per_m: Reward per metre of decrease in distance to the goal (term
            ``progress``).
        collision: Reward for a step with a contact (a penalty: negative; term
            ``collision``).
        success: Reward for reaching the goal (term ``success``).
        time_per_step: Reward per step (a penalty: negative; term ``time``).
        progress_metric: Which distance ``progress`` measures: ``"euclidean"`` (straight
            line, the paper's attraction, which leads into traps) or ``"geodesic"``
            (collision-free path length,
            :class:`~hvff_gym.planning.distance_field.GoalDistanceField`, a potential-based
            shaping that points out of traps; the shipped PPO agents train with it).
    """

    progress_per_m: float = field(default=1.0, metadata={"term": "progress"})
    collision: float = field(default=-10.0, metadata={"term": "collision"})
    success: float = field(default=10.0, metadata={"term": "success"})
    time_per_step: float = field(default=-0.01, metadata={"term": "time"})
    progress_metric: ProgressMetric = "euclidean"

    def __post_init__(self) -> None:
        plain_numbers(self, ("progress_per_m", "collision", "success", "time_per_step"))
        if self.progress_metric not in ("euclidean", "geodesic"):
            raise ValueError(
                f"RewardConfig.progress_metric must be 'euclidean' or 'geodesic', "
                f"got {self.progress_metric!r}"
            )
        check_finite(
            "RewardConfig.",
            ((f.name, getattr(self, f.name)) for f in fields(self) if f.name != "progress_metric"),
            minimum=None,
        )

    @property
    def weights(self) -> dict[str, float]:
        """Each term's weight, keyed by term name, in the order of the fields (a new dict)."""
        return dict(self._weights)

    @cached_property
    def term_weights(self) -> Mapping[str, float]:
        """:attr:`weights` as one read-only mapping, made once per config (what every step
        of the env reads; ``weights`` copies)."""
        return MappingProxyType(dict(self._weights))

    def __getstate__(self) -> dict[str, object]:
        state = dict(self.__dict__)
        state.pop("term_weights", None)  # a mappingproxy does not pickle; rebuilt on use
        return state

    @cached_property
    def _weights(self) -> tuple[tuple[str, float], ...]:
        # Read once per config (it is frozen): dataclasses.fields on every step cost about a
        # tenth of an env step.
        return tuple(
            (f.metadata["term"], getattr(self, f.name))
            for f in fields(self)
            if "term" in f.metadata
        )


def reward_signals(
    progress_before_m: float, progress_after_m: float, collided: bool, reached: bool
) -> dict[str, float]:
    """The unweighted signal of every term that applies this step.

    A term that does not apply is left out (its weighted term is then 0.0), so that a
    negative weight never shows as ``-0.0``.

    Args:
        progress_before_m: The progress distance before the step [m] (inf: unmeasurable).
        progress_after_m: The progress distance after it [m].
        collided: A contact during the step.
        reached: The goal is reached.
    """
    signals: dict[str, float] = {}
    # No progress is measured from an unmeasurable (inf) distance, never inf - x.
    if math.isfinite(progress_before_m) and math.isfinite(progress_after_m):
        signals["progress"] = progress_before_m - progress_after_m
    if collided:
        signals["collision"] = 1.0
    if reached:
        signals["success"] = 1.0
    signals["time"] = 1.0
    return signals


def weighted_terms(weights: Mapping[str, float], signals: Mapping[str, float]) -> dict[str, float]:
    """``weight * signal`` for every weight (0.0 where no signal), in the weights' order.

    Raises:
        ValueError: for a signal without a weight, naming it and the weights there are.
    """
    if signals.keys() <= weights.keys():  # the usual case, tested without building sets
        return {
            name: weight * signals[name] if name in signals else 0.0
            for name, weight in weights.items()
        }
    unknown = sorted(set(signals) - set(weights))
    raise ValueError(
        f"reward signal(s) {unknown} have no weight; the weighted terms are "
        f"{list(weights)}: add a RewardConfig field with metadata "
        f"{{'term': name}}"
    )


def zero_terms(weights: Mapping[str, float]) -> dict[str, float]:
    """Every term at 0.0: ``info["rewards"]`` after ``reset``."""
    return dict.fromkeys(weights, 0.0)


def total_reward(terms: Mapping[str, float]) -> float:
    """The reward: the sum of the terms, left to right in their order."""
    # Started at -0.0, the additive identity of floats, the sum is bitwise the expression
    # terms[0] + terms[1] + ... (a start of 0.0 would turn an all -0.0 sum into 0.0).
    return float(sum(terms.values(), -0.0))


def progress_field(
    config: RewardConfig,
    scene: Scene,
    goal_xy: tuple[float, float],
    cached: GoalDistanceField | None = None,
) -> GoalDistanceField | None:
    """The geodesic distance field the ``progress`` term measures toward ``goal_xy``, or
    None when ``config.progress_metric`` is ``"euclidean"``.

    ``cached`` (the previous episode's field) is returned when it is for the same scene
    object and goal, so a field is built once per workspace and goal.

    Raises:
        ValueError: if the field cannot be built around the goal.
    """
    if config.progress_metric == "euclidean":
        return None
    if cached is not None and cached.scene is scene and cached.goal_xy == goal_xy:
        return cached
    return GoalDistanceField(scene, goal_xy)


def progress_distance(
    field: GoalDistanceField | None,
    x_m: float,
    y_m: float,
    straight_m: float,
    previous_m: float,
) -> float:
    """The distance the ``progress`` term measures at ``(x_m, y_m)`` [m]: ``straight_m``
    without a field, else the field's geodesic distance; ``previous_m`` where the field has
    none (only when pressed into an obstacle by more than one cell)."""
    if field is None:
        return straight_m
    d = field.distance_m(x_m, y_m)
    return d if math.isfinite(d) else previous_m
