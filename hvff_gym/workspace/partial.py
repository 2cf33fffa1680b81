"""Partially known maps: a seeded share of a workspace's known obstacles marked unknown.

The paper's robot navigates a *partially known* environment (its Step V): the areas likely to
trap it are on its a-priori map, other obstacles it meets only through its sensors. A file
marks such obstacles ``"known": false``; :meth:`Workspace.with_unknown
<hvff_gym.workspace.model.Workspace.with_unknown>` (implemented here) makes a partial map of
any workspace, so that one map can be measured from fully known to fully unknown.

The choice rule, stated once (:func:`unknown_choice`):

- the candidates are the obstacles known now, numbered in file order (``n`` of them); the
  field's four walls are not obstacles and are always on the map;
- ``k = floor(fraction * n + 0.5)`` of them (rounded half up) become unknown: the first ``k``
  of ``np.random.default_rng([seed, UNKNOWN_CHOICE_TAG]).permutation(n)``. numpy's generator
  is the same on every platform and in every process, so the choice is too;
- for one seed the choices are nested: a larger fraction hides a superset of a smaller one's,
  so a curve over fractions compares the same map losing more and more of itself;
- the obstacles themselves (vertices, order, physics) never change, only ``known``.

Names stay within ``[A-Za-z0-9_-]`` (they become env names and file names in the benchmark's
outputs): ``fraction`` 0 returns the workspace itself, 1 is :meth:`~hvff_gym.workspace.model.
Workspace.with_map_hidden` (``<name>-Hidden``: every obstacle unknown, whatever the seed),
anything in between is ``<name>-u<percent>s<seed>`` with ``p`` for a decimal point
(``SPSet08-u50s0`` for 0.5, ``SPSet08-u12p5s3`` for 0.125), the description naming the
obstacles chosen. :func:`split_partial_name` reads such a name back.

Imports neither gymnasium nor pymunk.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

import numpy as np

from hvff_gym._config import is_int, is_real
from hvff_gym.workspace.model import HIDDEN_SUFFIX, Workspace

UNKNOWN_CHOICE_TAG = 0x756E6B
"""Second word of the choice's seed, ``default_rng([seed, UNKNOWN_CHOICE_TAG])`` ("unk"): a
stream of its own, so that the choice for seed ``s`` is unrelated to what
``generate_workspace(s)`` (``default_rng(s)``) or a trap family (``default_rng([s, <tag>])``)
drew for the map itself, and ``HVFF-Random-v0`` can use the map's seed for both."""

_SUFFIX = re.compile(r"-u(?P<percent>[0-9pe-]+)s(?P<seed>[0-9]+)$")


def check_unknown_fraction(
    value: Any, where: str = "Workspace.with_unknown(fraction=...)"
) -> float:
    """``value`` as a float in ``[0, 1]``.

    Raises:
        ValueError: naming ``where``, the value and what is accepted.
    """
    if not (is_real(value) and math.isfinite(value) and 0.0 <= value <= 1.0):
        raise ValueError(
            f"{where}: the share of known obstacles to mark unknown must be a number in "
            f"[0, 1], got {value!r}; 0 keeps the map as it is, 1 hides every obstacle "
            f"(as --hide-map)"
        )
    return float(value)


def check_unknown_seed(value: Any, where: str = "Workspace.with_unknown(seed=...)") -> int:
    """``value`` as an int ``>= 0``.

    Raises:
        ValueError: naming ``where``, the value and what is accepted.
    """
    if not (is_int(value) and value >= 0):
        raise ValueError(
            f"{where}: the seed of the choice of unknown obstacles must be an int >= 0, "
            f"got {value!r}"
        )
    return int(value)


def unknown_count(fraction: float, candidates: int) -> int:
    """How many of ``candidates`` known obstacles ``fraction`` marks unknown (rounded half
    up: ``floor(fraction * candidates + 0.5)``)."""
    return min(candidates, math.floor(fraction * candidates + 0.5))


def unknown_choice(workspace: Workspace, fraction: float, seed: int) -> tuple[int, ...]:
    """The indices (into ``workspace.obstacles``, sorted) of the obstacles that
    ``with_unknown(fraction, seed)`` marks unknown (see the module docstring's rule).

    Raises:
        ValueError: for a fraction outside ``[0, 1]`` or a seed that is not an int >= 0.
    """
    fraction = check_unknown_fraction(fraction)
    seed = check_unknown_seed(seed)
    candidates = [i for i, o in enumerate(workspace.obstacles) if o.known]
    k = unknown_count(fraction, len(candidates))
    order = np.random.default_rng([seed, UNKNOWN_CHOICE_TAG]).permutation(len(candidates))
    return tuple(sorted(candidates[int(j)] for j in order[:k]))


def fraction_text(fraction: float) -> str:
    """A fraction as names and tables spell it: the shortest of ``%g`` and ``repr`` that
    reads back as the same float (``0.5``, ``0.25``, ``0.30000000000000004``)."""
    text = f"{fraction:g}"
    return text if float(text) == fraction else repr(float(fraction))


def percent_text(fraction: float) -> str:
    """A fraction as a name spells it: the percentage, ``p`` for its decimal point (``50``,
    ``12p5``); :func:`split_partial_name` reads back the same float for a short percentage
    and one within a rounding error of it otherwise (1/3 as ``33p33333333333333``)."""
    text = f"{100.0 * fraction:g}"
    if float(text) / 100.0 != fraction:
        text = repr(100.0 * fraction)
    return text.replace(".", "p")


def partial_name(name: str, fraction: float, seed: int) -> str:
    """``<name>-u<percent>s<seed>``: the name of a partial map with ``0 < fraction < 1``."""
    return f"{name}-u{percent_text(fraction)}s{seed}"


def split_partial_name(name: str) -> tuple[str, float, int] | None:
    """``("SPSet08", 0.5, 3)`` from ``"SPSet08-u50s3"``; None for a name without that
    suffix (``-Hidden`` is not read here: it is
    :data:`~hvff_gym.workspace.model.HIDDEN_SUFFIX`)."""
    match = _SUFFIX.search(name)
    if match is None:
        return None
    try:
        fraction = float(match["percent"].replace("p", ".")) / 100.0
    except ValueError:
        return None
    if not 0.0 < fraction < 1.0 or match.start() == 0:
        return None
    return name[: match.start()], fraction, int(match["seed"])


def base_name(name: str) -> str:
    """The workspace a partial map's name was made from: ``SPSet08`` from ``SPSet08-u50s0``,
    ``SPSet08-Hidden`` or ``SPSet08-u50s0-u25s1`` (every suffix of this module removed)."""
    while True:
        if name.endswith(HIDDEN_SUFFIX) and len(name) > len(HIDDEN_SUFFIX):
            name = name.removesuffix(HIDDEN_SUFFIX)
            continue
        split = split_partial_name(name)
        if split is None:
            return name
        name = split[0]


def with_unknown(workspace: Workspace, fraction: float, seed: int) -> Workspace:
    """:meth:`Workspace.with_unknown <hvff_gym.workspace.model.Workspace.with_unknown>`."""
    fraction = check_unknown_fraction(fraction)
    seed = check_unknown_seed(seed)
    if fraction == 0.0:
        return workspace
    if fraction == 1.0:
        return workspace.with_map_hidden()
    chosen = unknown_choice(workspace, fraction, seed)
    candidates = sum(o.known for o in workspace.obstacles)
    hidden = set(chosen)
    which = ", ".join(map(str, chosen)) if chosen else "none"
    return dataclasses.replace(
        workspace,
        name=partial_name(workspace.name, fraction, seed),
        description=(
            f"{workspace.name} with {len(chosen)} of its {candidates} known obstacles "
            f"marked unknown (fraction {fraction_text(fraction)}, seed {seed}; obstacles "
            f"{which}). {workspace.description}"
        ),
        obstacles=tuple(
            dataclasses.replace(o, known=False) if i in hidden else o
            for i, o in enumerate(workspace.obstacles)
        ),
    )
