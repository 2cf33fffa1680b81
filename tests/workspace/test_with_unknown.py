"""Partially known maps: ``Workspace.with_unknown`` and its choice rule."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from hvff_gym.workspace import Workspace, load_workspace, shipped_workspace_names
from hvff_gym.workspace.partial import (
    UNKNOWN_CHOICE_TAG,
    fraction_text,
    split_partial_name,
    unknown_choice,
    unknown_count,
)

NAME_CHARS = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


def _flags(ws: Workspace) -> list[bool]:
    return [o.known for o in ws.obstacles]


@pytest.mark.parametrize("name", ["SPSet01", "SPSet04", "SPSet08"])
@pytest.mark.parametrize("fraction", [0.25, 0.5, 0.75])
def test_the_choice_follows_the_documented_rule(name: str, fraction: float) -> None:
    ws = load_workspace(name)
    n = len(ws.obstacles)
    partial = ws.with_unknown(fraction, 3)
    k = math.floor(fraction * n + 0.5)
    order = np.random.default_rng([3, UNKNOWN_CHOICE_TAG]).permutation(n)
    expected = sorted(int(i) for i in order[:k])
    assert [i for i, known in enumerate(_flags(partial)) if not known] == expected
    assert unknown_choice(ws, fraction, 3) == tuple(expected)
    # The physics is untouched: the same polygons, in the same order.
    assert [o.vertices for o in partial.obstacles] == [o.vertices for o in ws.obstacles]
    assert (partial.size_m, partial.start, partial.goal, partial.robot_diameter_m) == (
        ws.size_m,
        ws.start,
        ws.goal,
        ws.robot_diameter_m,
    )
    # The a-priori map loses exactly the chosen obstacles.
    assert partial.known_obstacles == tuple(
        o for i, o in enumerate(ws.obstacles) if i not in expected
    )
    assert len(partial.unknown_obstacles) == k
    assert partial.scene(known_only=True).obstacles == tuple(
        o.polygon for i, o in enumerate(ws.obstacles) if i not in expected
    )
    assert partial.name == f"{name}-u{100 * fraction:g}s3" and set(partial.name) <= NAME_CHARS
    assert f"{k} of its {n} known obstacles" in partial.description


def test_the_choice_is_seeded_and_nested() -> None:
    ws = load_workspace("SPSet01")  # 16 obstacles: 12870 ways to hide 8
    choices = {unknown_choice(ws, 0.5, seed) for seed in range(6)}
    assert len(choices) == 6, "different seeds should hide different obstacles"
    assert ws.with_unknown(0.5, 4) == ws.with_unknown(0.5, 4)
    for seed in range(4):
        small, large = set(unknown_choice(ws, 0.25, seed)), set(unknown_choice(ws, 0.75, seed))
        assert small < large  # a larger fraction hides a superset


def test_the_choice_is_the_same_in_another_process() -> None:
    code = (
        "from hvff_gym.workspace import load_workspace; from hvff_gym.workspace.partial "
        "import unknown_choice; print(unknown_choice(load_workspace('SPSet04'), 0.5, 11))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == str(unknown_choice(load_workspace("SPSet04"), 0.5, 11))


def test_zero_is_the_map_and_one_is_hide_map() -> None:
    ws = load_workspace("SPSet05")
    assert ws.with_unknown(0, 9) is ws and ws.with_unknown(0.0, 0) is ws
    for seed in (0, 5):
        assert ws.with_unknown(1, seed) == ws.with_map_hidden()
        assert ws.with_unknown(1.0, seed).name == "SPSet05-Hidden"


def test_only_known_obstacles_are_candidates() -> None:
    ws = load_workspace("SPSet02")
    half = ws.with_unknown(0.5, 1)  # 4 of 8 hidden
    again = half.with_unknown(0.5, 2)  # 2 of the 4 still known
    assert len(half.known_obstacles) == 4 and len(again.known_obstacles) == 2
    assert set(again.known_obstacles) <= set(half.known_obstacles)
    assert again.name == "SPSet02-u50s1-u50s2"
    # A map without known obstacles has nothing to choose from.
    hidden = ws.with_map_hidden()
    assert hidden.with_unknown(0.5, 0).obstacles == hidden.obstacles


def test_counts_round_half_up() -> None:
    assert [unknown_count(0.5, n) for n in (1, 2, 3, 5, 9)] == [1, 1, 2, 3, 5]
    assert unknown_count(0.1, 3) == 0 and unknown_count(0.9, 3) == 3
    assert unknown_count(1.0, 7) == 7 and unknown_count(0.0, 7) == 0


@pytest.mark.parametrize("bad", [-0.1, 1.5, math.nan, math.inf, True, "0.5", None])
def test_bad_fractions_are_refused(bad: object) -> None:
    ws = load_workspace("SPSet01")
    with pytest.raises(ValueError, match=r"must be a number in \[0, 1\], got"):
        ws.with_unknown(bad, 0)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [-1, 0.5, True, "3", None])
def test_bad_seeds_are_refused(bad: object) -> None:
    ws = load_workspace("SPSet01")
    with pytest.raises(ValueError, match="must be an int >= 0, got"):
        ws.with_unknown(0.5, bad)  # type: ignore[arg-type]


def test_numpy_numbers_are_accepted() -> None:
    ws = load_workspace("SPSet01")
    assert ws.with_unknown(np.float32(0.5), np.int64(2)) == ws.with_unknown(0.5, 2)


def test_names_read_back_and_survive_json() -> None:
    for name in shipped_workspace_names():
        ws = load_workspace(name)
        for fraction in (0.25, 0.125, 0.07):
            partial = ws.with_unknown(fraction, 1000000)
            assert split_partial_name(partial.name) == (name, fraction, 1000000)
            assert Workspace.from_json(partial.to_json()) == partial
        odd = split_partial_name(ws.with_unknown(1 / 3, 2).name)
        assert odd is not None and odd[0] == name and odd[1] == pytest.approx(1 / 3, rel=1e-15)
    assert fraction_text(0.5) == "0.5" and float(fraction_text(1 / 3)) == 1 / 3
    assert split_partial_name("split-u-7") is None
    assert split_partial_name("SPSet01-Hidden") is None
    assert split_partial_name("-u0.5s1") is None
    assert split_partial_name("room-u150s1") is None
    assert split_partial_name("X-u12p5s3") == ("X", 0.125, 3)
