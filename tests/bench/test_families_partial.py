"""The partial-map trap families: ``unknown-clutter`` and ``unknown-trap``."""

from __future__ import annotations

import itertools

import pytest

from hvff_gym.bench.families import (
    DEFAULT_FAMILIES,
    DRAWS,
    FAMILIES,
    HELD_OUT_SEED_MIN,
    PARTIAL_FAMILIES,
    family_of,
    family_workspace,
    is_held_out,
)
from hvff_gym.bench.families_partial import PARTIAL_DRAWS, meets_unknown
from hvff_gym.planning import DEFAULT_MARGIN_M, plan_path
from hvff_gym.planning.cspace import segment_clear
from hvff_gym.planning.search import path_exists
from hvff_gym.workspace import Workspace

SEEDS = (0, 1, 2, HELD_OUT_SEED_MIN, HELD_OUT_SEED_MIN + 1)


def _convex(ws: Workspace, i: int) -> bool:
    poly = ws.obstacles[i].polygon
    return abs(poly.convex_hull.area - poly.area) < 1e-9


def _known_plan_collides(ws: Workspace) -> bool:
    """Whether the plan over the known obstacles hits the real map (checked segment by
    segment on every obstacle, independently of meets_unknown)."""
    start, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    plan = plan_path(ws.scene(known_only=True), start, goal, DEFAULT_MARGIN_M)
    pts = [(float(x), float(y)) for x, y in plan.points]
    full = ws.scene()
    return not all(segment_clear(full, a, b) for a, b in itertools.pairwise(pts))


@pytest.mark.slow
@pytest.mark.parametrize("family", PARTIAL_FAMILIES)
def test_partial_families_are_solvable_partial_and_deterministic(family: str) -> None:
    for seed in SEEDS:
        ws = family_workspace(family, seed)
        assert ws == family_workspace(family, seed)
        assert ws.name == f"{family}-{seed}" and family_of(ws.name) == (family, seed)
        assert path_exists(
            ws.scene(),
            (ws.start.x, ws.start.y),
            (ws.goal.x, ws.goal.y),
            cell_m=0.05,
            margin_m=DEFAULT_MARGIN_M,
            approx="under",
        )
        assert ws.known_obstacles and ws.unknown_obstacles
        assert meets_unknown(ws) and _known_plan_collides(ws)
        assert ("held-out split" in ws.description) == is_held_out(family, seed)
        known = [i for i, o in enumerate(ws.obstacles) if o.known]
        unknown = [i for i, o in enumerate(ws.obstacles) if not o.known]
        if family == "unknown-clutter":  # the U trap on the map, convex clutter off it
            assert len(known) == 3 and all(_convex(ws, i) for i in unknown)
        else:  # convex boxes on the map, the U trap off it
            assert len(unknown) == 3 and len(known) >= 3
            assert all(_convex(ws, i) for i in known)


def test_meets_unknown_needs_an_unknown_obstacle_on_the_known_path() -> None:
    ws = family_workspace("unknown-trap", 1)
    assert meets_unknown(ws)
    assert not meets_unknown(Workspace.from_dict(_all_known(ws)))  # nothing unknown to meet
    # Hidden entirely, the known path is the straight line, which the trap crosses.
    assert meets_unknown(ws.with_map_hidden())


def _all_known(ws: Workspace) -> dict[str, object]:
    data = ws.to_dict()
    for o in data["obstacles"]:
        o["known"] = True
    return data


def test_defaults_and_mixed_keep_their_maps() -> None:
    assert set(PARTIAL_DRAWS) == set(PARTIAL_FAMILIES) <= set(FAMILIES)
    assert (*DRAWS, "procedural") == DEFAULT_FAMILIES
    assert not set(PARTIAL_FAMILIES) & set(DEFAULT_FAMILIES)
    for seed in range(12):
        assert "unknown-" not in family_workspace("mixed", seed).description
