"""Config dataclasses from the forms users pass them in: the dataclass, a dict, or None."""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import fields
from typing import Any, TypeVar

_Config = TypeVar("_Config")


def is_real(value: Any) -> bool:
    """Whether ``value`` is a real number: a Python or numpy int or float, never a bool.

    ``np.float32`` counts as well as ``np.float64`` (which subclasses ``float``); ``True`` is
    an ``int`` to Python but not a number in a config.
    """
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_int(value: Any) -> bool:
    """Whether ``value`` is a Python or numpy integer, never a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def coerce_config(value: Any, cls: type[_Config], where: str) -> _Config:
    """``value`` as a ``cls``: itself, ``cls(**value)`` for a dict of its fields (as from YAML
    or ``gym.make`` kwargs), or ``cls()`` for None.

    Args:
        value: What the user passed.
        cls: The (dataclass) config type.
        where: How the user spelled the argument, for messages, e.g. ``"NavigationEnv(drive=...)"``.

    Raises:
        ValueError: naming unknown keys and listing the valid ones.
        TypeError: for anything else.
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(value) - names)
        if unknown:
            raise ValueError(
                f"{where}: unknown key(s) {unknown} for {cls.__name__}; valid "
                f"keys are {sorted(names)}"
            )
        return cls(**value)
    raise TypeError(f"{where} must be a {cls.__name__} or a dict, got {type(value).__name__}")


def check_ints(where: str, items: Iterable[tuple[str, Any, int]]) -> None:
    """Check that every value is an integer (:func:`is_int`) at least its bound.

    Args:
        where: Prefix of the field names in messages, e.g. ``"VFFParams."``.
        items: ``(field name, value, least allowed value)`` triples.

    Raises:
        ValueError: ``"<where><name> must be an int >= <least>, got <value>"`` for the first
            value that is not.
    """
    for name, value, least in items:
        if not is_int(value) or value < least:
            raise ValueError(f"{where}{name} must be an int >= {least}, got {value!r}")


def check_finite(
    where: str,
    items: Iterable[tuple[str, Any]],
    minimum: float | None = 0.0,
    *,
    strict: bool = True,
) -> None:
    """Check that every value is a finite real number (:func:`is_real`) above ``minimum``.

    Args:
        where: Prefix of the field names in messages, e.g. ``"DriveConfig."``.
        items: ``(field name, value)`` pairs.
        minimum: Values must be above it (``> minimum`` if ``strict``, else ``>=``); None
            checks finiteness only.
        strict: See ``minimum``.

    Raises:
        ValueError: ``"<where><name> must be a finite number > 0, got <value>"`` for the
            first value that is not.
    """
    op = ">" if strict else ">="
    bound = "" if minimum is None else f" {op} {minimum:g}"
    for name, value in items:
        ok = is_real(value) and math.isfinite(value)
        if ok and minimum is not None:
            ok = value > minimum if strict else value >= minimum
        if not ok:
            raise ValueError(f"{where}{name} must be a finite number{bound}, got {value!r}")


def plain_numbers(config: Any, names: Iterable[str]) -> None:
    """Store the named fields of a frozen dataclass as plain Python ``int`` or ``float``.

    Numpy scalars are accepted as config values; stored as Python numbers they compare,
    hash, print and dump to JSON (``dataclasses.asdict``) like the numbers a user typed.
    Values that are not real numbers are left for the caller's validation to report.
    """
    for name in names:
        value = getattr(config, name)
        if is_int(value):
            object.__setattr__(config, name, int(value))
        elif is_real(value):
            object.__setattr__(config, name, float(value))
