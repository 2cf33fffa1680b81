"""The smallest ``python -m baselines.imitation train`` command lines the tests run."""

from __future__ import annotations

from pathlib import Path

TINY_FLAGS: dict[str, str] = {
    "--known-map": "cost",
    "--window-cells": "3",
    "--rounds": "1",
    "--bc-episodes": "1",
    "--episodes-per-round": "1",
    "--difficulties": "0.5",
    "--validation-episodes": "1",
    "--validation-difficulties": "0.5",
    "--net-arch": "16",
    "--bc-epochs": "1",
    "--epochs": "1",
    "--max-steps": "100",
}
"""A run of one map per set, a 3 x 3 window and a net of 16 units, a few seconds long."""


def tiny_train_args(out: Path, *extra: str, **flags: str | None) -> list[str]:
    """``train --out OUT`` with :data:`TINY_FLAGS`, each of ``flags`` over them
    (``bc_episodes="2"`` sets ``--bc-episodes 2``, None leaves the flag out), then ``extra``
    (switches such as ``--hide-map``, or flags to add)."""
    merged = dict(TINY_FLAGS)
    for name, value in flags.items():
        key = "--" + name.replace("_", "-")
        if value is None:
            merged.pop(key, None)
        else:
            merged[key] = value
    args = ["train", "--out", str(out)]
    for key, value in merged.items():
        args += [key, value]
    return [*args, *extra]
