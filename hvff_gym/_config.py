"""Config dataclasses from the forms users pass them in: the dataclass, a dict, or None."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any, TypeVar

_Config = TypeVar("_Config")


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
            raise ValueError(f"{where}: unknown key(s) {unknown} for {cls.__name__}; valid "
                             f"keys are {sorted(names)}")
        return cls(**value)
    raise TypeError(f"{where} must be a {cls.__name__} or a dict, got {type(value).__name__}")
