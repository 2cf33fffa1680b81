"""Procedural workspaces: valid, solvable, clear at start and goal, deterministic per seed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString

from hvff_gym import (
    GenerationError,
    ProceduralParams,
    Workspace,
    generate_workspace,
)
from hvff_gym.planning import clusters, cspace, paths, search, traps
from hvff_gym.workspace import procedural
from hvff_gym.workspace.procedural import PASSAGE_MARGIN_M


def _ends(ws: Workspace) -> tuple[tuple[float, float], tuple[float, float]]:
    return (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)


def _exists(ws: Workspace, monotone: search.Monotone = None, **kwargs: Any) -> bool:
    return search.path_exists(ws.scene(), *_ends(ws), monotone, **kwargs)


def _path(
    ws: Workspace, monotone: search.Monotone = None, **kwargs: Any
) -> list[tuple[float, float]] | None:
    return search.shortest_path(ws.scene(), *_ends(ws), monotone, **kwargs)


# As tests/test_workspaces.py, on the generator's 0.1 m grid.
CELL_M = 0.1


def _is_concave(ws: Workspace, i: int) -> bool:
    poly = ws.obstacles[i].polygon
    return poly.convex_hull.area > poly.area * 1.05


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), difficulty=st.sampled_from([0.0, 0.5, 1.0]))
def test_generated_workspaces_are_valid_clear_and_solvable(seed: int, difficulty: float) -> None:
    params = ProceduralParams(difficulty=difficulty)
    ws = generate_workspace(seed, params)
    # Valid: it survives the file format's validation unchanged.
    assert Workspace.from_json(ws.to_json()) == ws
    assert ws.size_m == (16.0, 16.0) and ws.robot_diameter_m == 0.5
    assert ws.name == f"Procedural-{seed}"
    assert "procedural" in ws.description.lower() and f"seed {seed}," in ws.description
    s, g = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    assert math.dist(s, g) >= 8.0
    # Coordinates are rounded to the millimetre.
    assert cspace.clearance_m(ws.scene(), s) >= 0.75 - 1e-3
    assert cspace.clearance_m(ws.scene(), g) >= 0.75 - 1e-3
    # The shipped workspaces' solvability check, called as tests/test_workspaces.py does.
    assert _exists(ws, cell_m=CELL_M, margin_m=PASSAGE_MARGIN_M, approx="under")
    path = _path(ws, cell_m=CELL_M, margin_m=PASSAGE_MARGIN_M, approx="under")
    assert path is not None and paths.path_length(path) >= math.dist(s, g)
    # Passages between separate obstacles, and to the walls, are at least 1 m (or closed).
    solids = [poly for poly, _ in clusters.obstacle_clusters(ws.scene().obstacles)]
    walls = [LineString(seg) for seg in ws.wall_segments()]
    gaps = [a.distance(b) for i, a in enumerate(solids) for b in solids[i + 1 :]]
    gaps += [c.distance(w) for c in solids for w in walls]
    assert all(gap >= 1.0 - 2e-3 or gap < 1e-9 for gap in gaps)


def test_same_seed_same_workspace_and_other_seeds_differ() -> None:
    params = ProceduralParams(difficulty=0.7)
    a = generate_workspace(7, params)
    assert generate_workspace(7, params) == a
    assert generate_workspace(np.int64(7), params) == a
    others = [generate_workspace(k, params) for k in (8, 9, 10)]
    assert all(o.obstacles != a.obstacles for o in others)
    assert len({(o.start.x, o.start.y) for o in [a, *others]}) == 4


def test_a_generator_advances_and_is_reproducible() -> None:
    w1 = generate_workspace(np.random.default_rng(3))
    rng = np.random.default_rng(3)
    assert generate_workspace(rng) == w1
    assert generate_workspace(rng) != w1
    assert w1.name == "Procedural" and "Generator" in w1.description


def test_difficulty_brings_traps_onto_the_line_of_sight() -> None:
    seeds = range(15)
    easy = [generate_workspace(k, ProceduralParams(difficulty=0.0)) for k in seeds]
    hard = [generate_workspace(k, ProceduralParams(difficulty=1.0)) for k in seeds]

    def blocked(ws: Workspace) -> bool:
        return cspace.segment_crosses_obstacle(ws.scene(), *_ends(ws))

    def concave_share(wss: list[Workspace]) -> float:
        flags = [_is_concave(w, i) for w in wss for i in range(len(w.obstacles))]
        return sum(flags) / len(flags)

    assert sum(blocked(w) for w in hard) >= 12
    assert concave_share(hard) > concave_share(easy) + 0.3
    # A deep line-of-sight trap, as the paper's workspaces have, in most hard ones.
    deep = [
        t
        for w in hard
        if (t := traps.line_of_sight_trap(w.scene(), *_ends(w))) is not None
        and t.travel_in_pocket_m >= 1.0
    ]
    assert len(deep) >= 8


def test_obstacle_count_and_field_size_are_honoured() -> None:
    ws = generate_workspace(1, ProceduralParams(difficulty=0.0, obstacle_count=(0, 0)))
    assert ws.obstacles == ()
    ws = generate_workspace(
        1,
        ProceduralParams(
            difficulty=0.0, obstacle_count=(3, 3), size_m=(10.0, 12.0), min_start_goal_m=5.0
        ),
    )
    assert ws.size_m == (10.0, 12.0) and 1 <= len(ws.obstacles) <= 3


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"difficulty": 1.5}, "difficulty must be in"),
        ({"obstacle_count": (5, 2)}, "obstacle_count"),
        ({"min_start_goal_m": 30.0}, "cannot be met"),
        ({"cell_m": 0.5}, "cell_m"),
        ({"max_attempts": 0}, "max_attempts"),
        ({"difficulty": True}, "difficulty must be in"),
        ({"size_m": ("16", "16")}, "size_m"),
        ({"size_m": 16.0}, "size_m"),
        ({"obstacle_count": (True, True)}, "obstacle_count"),
        ({"obstacle_count": 3}, "obstacle_count"),
        ({"max_attempts": True}, "max_attempts"),
        ({"robot_diameter_m": 1e-200}, r"robot_diameter_m must be in \[0.01, 10\] m"),
    ],
)
def test_params_are_validated(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ProceduralParams(**kwargs)


def test_params_take_numpy_numbers_as_plain_ones() -> None:
    np = pytest.importorskip("numpy")
    p = ProceduralParams(
        difficulty=np.float32(0.25),
        obstacle_count=np.array([1, 3]),
        size_m=(np.int64(20), np.float32(18.0)),
        max_attempts=np.int64(9),
    )
    assert p == ProceduralParams(
        difficulty=0.25, obstacle_count=(1, 3), size_m=(20.0, 18.0), max_attempts=9
    )
    assert type(p.difficulty) is float and type(p.max_attempts) is int
    assert all(type(v) is int for v in p.obstacle_count)


def test_params_from_a_dict_reject_unknown_keys_and_accept_lists() -> None:
    p = ProceduralParams.from_mapping({"difficulty": 0.2, "obstacle_count": [1, 4]})
    assert p == ProceduralParams(difficulty=0.2, obstacle_count=(1, 4))
    with pytest.raises(ValueError, match="valid keys are"):
        ProceduralParams.from_mapping({"dificulty": 0.2})


def test_bad_seed_and_exhausted_attempts_raise(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(TypeError, match="int >= 0"):
        generate_workspace(-1)
    calls: list[Workspace] = []

    def never(ws: Workspace, cell_m: float = 0.1) -> bool:
        calls.append(ws)
        return False

    monkeypatch.setattr(procedural, "is_solvable", never)
    with pytest.raises(GenerationError, match="no solvable workspace in 3 attempts"):
        generate_workspace(0, ProceduralParams(max_attempts=3))
    assert len(calls) == 3
    assert len({w.obstacles for w in calls}) == 3  # each attempt is a fresh draw
