"""Arguments of the vector env checked once: constructor settings, reset seeds, reset masks.

Each function raises the error a user of :class:`~hvff_gym.envs.vector.NavigationVectorEnv`
sees, naming the argument, the value and what it accepts, before any state changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from gymnasium.vector import AutoresetMode

from hvff_gym.envs.episode import EpisodeConfig

__all__ = [
    "VectorSettings",
    "check_given_limit",
    "fold_step_limit",
    "reset_rows",
    "reset_seeds",
]


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


@dataclass(frozen=True)
class VectorSettings:
    """The vector env's own arguments, checked (see ``NavigationVectorEnv``'s Arguments).

    Attributes:
        num_envs: Sub-envs, >= 1.
        render_mode: ``"rgb_array"`` or None.
        autoreset_mode: The Gymnasium autoreset mode.
        threads: Stepping threads, >= 1.
        max_episode_steps: The step limit passed on to every sub-env, or None (make_vec's
            ``-1``, "no TimeLimit", becomes None).
    """

    num_envs: int
    render_mode: str | None
    autoreset_mode: AutoresetMode
    threads: int
    max_episode_steps: int | None

    @classmethod
    def check(
        cls,
        owner: str,
        num_envs: Any,
        render_mode: Any,
        autoreset_mode: Any,
        threads: Any,
        max_episode_steps: Any,
    ) -> VectorSettings:
        """The settings, or a ``ValueError`` naming ``owner`` (the class), the argument and
        the value."""
        if not _is_int(num_envs) or num_envs < 1:
            raise ValueError(f"{owner}: num_envs must be an int >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"{owner}: render_mode must be 'rgb_array' or None, got {render_mode!r} "
                f"(a vector env renders one frame per env)"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"{owner}: autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                f"got {autoreset_mode!r}"
            ) from None
        if not _is_int(threads) or threads < 1:
            raise ValueError(f"{owner}: threads must be an int >= 1, got {threads!r}")
        # make_vec passes max_episode_steps=-1 through as gym.make's "no TimeLimit".
        limit = None if max_episode_steps == -1 else max_episode_steps
        return cls(int(num_envs), render_mode, mode, int(threads), limit)

    @property
    def limit_kwargs(self) -> dict[str, Any]:
        """``{"max_episode_steps": ...}`` for the sub-envs, empty without a limit."""
        return (
            {} if self.max_episode_steps is None else {"max_episode_steps": self.max_episode_steps}
        )


def reset_seeds(seed: int | Sequence[int | None] | None, num_envs: int) -> list[int | None]:
    """Each sub-env's reset seed: None for all, ``seed + i`` for an int, or the list itself.

    Raises:
        ValueError: for a list whose length is not ``num_envs``.
    """
    if seed is None:
        return [None] * num_envs
    if _is_int(seed):
        return [int(cast(int, seed)) + i for i in range(num_envs)]
    seeds = list(cast("Sequence[int | None]", seed))
    if len(seeds) != num_envs:
        raise ValueError(f"reset(seed=[...]) needs num_envs={num_envs} seeds, got {len(seeds)}")
    return seeds


def reset_rows(
    options: dict[str, Any] | None, num_envs: int, first_reset: bool
) -> tuple[list[int], dict[str, Any] | None]:
    """The rows a ``reset`` resets, from ``options["reset_mask"]`` (all rows without one),
    and the options passed on to the sub-envs (a copy, without the mask).

    Raises:
        ValueError: for a mask that is not a bool array of shape ``(num_envs,)`` or selects
            no row.
        RuntimeError: for a partial mask before every sub-env was reset once.
    """
    options = dict(options) if options else None
    if options is None or "reset_mask" not in options:
        return list(range(num_envs)), options
    mask = options.pop("reset_mask")
    if not (isinstance(mask, np.ndarray) and mask.shape == (num_envs,) and mask.dtype == np.bool_):
        raise ValueError(
            f"options['reset_mask'] must be a bool numpy array of shape ({num_envs},), got {mask!r}"
        )
    if not mask.any():
        raise ValueError("options['reset_mask'] must select at least one env")
    rows = [int(i) for i in np.flatnonzero(mask)]
    if first_reset and len(rows) < num_envs:
        raise RuntimeError("reset() every sub-env once before resetting some of them")
    return rows, options


def fold_step_limit(
    limit: dict[str, Any], kwargs: dict[str, Any]
) -> tuple[dict[str, Any], int | None]:
    """The step-limit keywords for the sub-envs, and the limit ``episode=`` carries (or None).

    ``make_vec`` passes the registered limit (the workspace's default) beside any
    ``episode=``, a pair ``NavigationEnv`` refuses: the limit goes into the episode config
    (``kwargs["episode"]`` becomes an ``EpisodeConfig``), unless that carries its own, which
    then holds, as with ``gym.make``. Raises what ``EpisodeConfig`` raises for a bad one.
    """
    if kwargs.get("episode") is None:
        return limit, None
    config = EpisodeConfig.from_arguments(kwargs["episode"])
    given = config.max_episode_steps
    if given is None and limit:
        config = config.with_max_episode_steps(limit["max_episode_steps"])
    kwargs["episode"] = config
    return {}, given


def check_given_limit(owner: str, limit: dict[str, Any], given: int, default: int) -> None:
    """Refuse a limit passed as ``max_episode_steps`` (other than the workspace's
    ``default``, which ``make_vec`` passes) beside another one in ``episode=``."""
    passed = limit["max_episode_steps"]
    if passed not in (given, default):
        raise ValueError(
            f"{owner}: max_episode_steps={passed} and a step limit of {given} in episode= "
            f"are both given; give it once"
        )
