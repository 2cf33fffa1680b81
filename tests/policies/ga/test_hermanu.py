"""Hermanu et al.'s GA: the encoding, each operator, fitness order, determinism, planning."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym.envs import env_id, unwrap
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.ga import (
    HermanuGAPolicy,
    HermanuParams,
    HermanuResult,
    orientations_feasible,
    plan_hermanu,
    planning_grid,
)
from hvff_gym.policies.ga.grid import PlanningGrid
from hvff_gym.policies.ga.hermanu import (
    COLUMN_WISE,
    ROW_WISE,
    hermanu_encoding,
    lines_between,
    transposed,
)
from hvff_gym.policies.rollout import rollout

Cell = tuple[int, int]


def _grid(art: str) -> PlanningGrid:
    """A planning grid from rows of '.' (free) and '#' (blocked), row 0 first."""
    free = np.array([[ch == "." for ch in line] for line in art.split()], dtype=bool)
    return PlanningGrid.from_free(free, cell_m=1.0, margin_m=0.1)


OPEN5 = _grid("\n".join(["....."] * 5))

# Only a y-monotone (row-wise) path joins (1, 1) to (10, 10): cross row 4 at columns 9-11,
# then row 7 at columns 0-2, a serpentine whose column goes back.
SERPENTINE = _grid(
    """
    ............
    ............
    ............
    ............
    #########...
    ............
    ............
    ...#########
    ............
    ............
    ............
    ............
    """
)


def _chromosome(orientation: int, rows: list[int], cols: list[int]) -> np.ndarray:
    return np.array([orientation, *rows, *cols], dtype=np.int64)


def _walked(cells: list[Cell]) -> list[Cell]:
    """Every cell a corner list passes (axis-aligned legs), start to goal."""
    out = [cells[0]]
    for (r0, c0), (r1, c1) in itertools.pairwise(cells):
        assert r0 == r1 or c0 == c1, "a leg must be along a row or a column"
        n = max(abs(r1 - r0), abs(c1 - c0))
        for k in range(1, n + 1):
            out.append((r0 + k * np.sign(r1 - r0), c0 + k * np.sign(c1 - c0)))
    return [(int(r), int(c)) for r, c in out]


# ------------------------------------------------------------------------------ encoding


def test_a_chromosome_is_the_orientation_gene_then_both_sections() -> None:
    enc = hermanu_encoding(OPEN5, (0, 1), (3, 4), HermanuParams(population_size=6))
    assert enc.rows.lines.tolist() == [0, 1, 2, 3] and enc.cols.lines.tolist() == [1, 2, 3, 4]
    assert (enc.rows.first, enc.rows.last, enc.cols.first, enc.cols.last) == (1, 4, 0, 3)
    pop = enc.initial(np.random.default_rng(0))
    assert pop.shape == (6, 1 + 4 + 4)
    assert pop[:, 0].tolist() == [0, 1, 0, 1, 0, 1]  # both orientations from the start
    assert (pop[:, 1] == 1).all() and (pop[:, 4] == 4).all()  # row section: start, goal col
    assert (pop[:, 5] == 0).all() and (pop[:, 8] == 3).all()  # column section: rows


def test_lines_between_runs_either_way_and_doubles_a_zero_span() -> None:
    assert lines_between(2, 5).tolist() == [2, 3, 4, 5]
    assert lines_between(5, 2).tolist() == [5, 4, 3, 2]
    assert lines_between(3, 3).tolist() == [3, 3]


def test_decode_row_wise_and_column_wise() -> None:
    enc = hermanu_encoding(OPEN5, (0, 0), (4, 4))
    row = _chromosome(ROW_WISE, [0, 2, 2, 4, 4], [0, 0, 3, 3, 4])
    col = _chromosome(COLUMN_WISE, [0, 2, 2, 4, 4], [0, 0, 3, 3, 4])
    # Row-wise: row 0 runs to column 2, rows 1-2 stay there, row 2 runs to column 4, ...
    assert enc.decode(row) == [(0, 0), (0, 2), (1, 2), (2, 2), (2, 4), (3, 4), (4, 4)]
    # Column-wise: column 1 runs down to row 3, columns 2-3 stay, column 3 runs to row 4.
    assert enc.decode(col) == [(0, 0), (0, 1), (3, 1), (3, 2), (3, 3), (4, 3), (4, 4)]


def test_fitness_counts_blocked_cells_of_the_expressed_section_and_its_length() -> None:
    grid = _grid(".....\n.....\n.....\n.#...\n.....")  # (3, 1) blocked
    enc = hermanu_encoding(grid, (0, 0), (4, 4), HermanuParams(blocked_penalty=100.0))
    row = _chromosome(ROW_WISE, [0, 2, 2, 4, 4], [0, 0, 3, 3, 4])
    col = _chromosome(COLUMN_WISE, [0, 2, 2, 4, 4], [0, 0, 3, 3, 4])  # passes (3, 1)
    costs, blocked = enc.evaluate(np.stack([row, col]))
    assert blocked.tolist() == [0, 1]
    assert costs.tolist() == [8.0, 108.0]  # Manhattan 8 each; + 100 per blocked cell
    assert (3, 1) in _walked(enc.decode(col))


def test_zero_span_section_is_one_run_along_the_line() -> None:
    grid = _grid(".....\n.....\n..#..\n.....\n.....")
    enc = hermanu_encoding(grid, (2, 0), (2, 4))
    straight = _chromosome(ROW_WISE, [0, 4], [2, 2, 2, 2, 2])
    around = _chromosome(COLUMN_WISE, [0, 4], [2, 3, 3, 3, 2])  # via row 3
    costs, blocked = enc.evaluate(np.stack([straight, around]))
    assert blocked.tolist() == [1, 0] and costs.tolist() == [104.0, 6.0]
    assert enc.decode(straight) == [(2, 0), (2, 4)]


def test_fitness_orders_feasible_short_then_feasible_long_then_blocked() -> None:
    grid = _grid("......\n......\n..##..\n......\n......\n......")
    enc = hermanu_encoding(grid, (0, 0), (5, 5))
    short = _chromosome(ROW_WISE, [0, 5, 5, 5, 5, 5], [0] * 5 + [5])
    long = _chromosome(COLUMN_WISE, [0] * 5 + [5], [0, 5, 0, 0, 0, 5])  # down, up, down
    blocked = _chromosome(ROW_WISE, [0, 0, 3, 3, 5, 5], [0] * 5 + [5])
    costs, n_blocked = enc.evaluate(np.stack([blocked, long, short]))
    assert n_blocked.tolist() == [1, 0, 0]
    assert np.argsort(costs).tolist() == [2, 1, 0]
    assert costs[2] == 10.0  # the Manhattan distance: the shortest a staircase can be


# ----------------------------------------------------------------------------- operators


def _breed(params: HermanuParams, a: np.ndarray, b: np.ndarray, seed: int = 0) -> np.ndarray:
    enc = hermanu_encoding(OPEN5, (0, 0), (4, 4), params)
    pop = np.stack([a, b])
    n = 40
    return enc.breed(np.random.default_rng(seed), pop, np.zeros(n, int), np.ones(n, int))


A_ROW = _chromosome(ROW_WISE, [0, 1, 1, 1, 4], [0, 1, 1, 1, 4])
B_ROW = _chromosome(ROW_WISE, [0, 3, 3, 3, 4], [0, 3, 3, 3, 4])


def _cut(child: np.ndarray, a: np.ndarray, b: np.ndarray) -> int:
    """The one-point cut that makes ``child`` from ``a`` and ``b`` (fails if none does)."""
    cuts = [c for c in range(1, a.shape[0] - 1) if (child == np.r_[a[:c], b[c:]]).all()]
    assert cuts, f"{child} is no one-point child of {a} and {b}"
    return cuts[0]


def test_crossover_is_one_point_on_the_expressed_section_of_the_first_parent() -> None:
    kids = _breed(HermanuParams(crossover_rate=1.0, mutation_rate=0.0, flip_rate=0.0), A_ROW, B_ROW)
    cuts = set()
    for kid in kids:
        assert kid[0] == ROW_WISE
        np.testing.assert_array_equal(kid[6:], A_ROW[6:])  # the carried section: a's
        cuts.add(_cut(kid[1:6], A_ROW[1:6], B_ROW[1:6]))
    assert cuts == {1, 2, 3}


def test_a_column_wise_first_parent_recombines_its_column_section_only() -> None:
    a = A_ROW.copy()
    a[0] = COLUMN_WISE
    kids = _breed(HermanuParams(crossover_rate=1.0, mutation_rate=0.0, flip_rate=0.0), a, B_ROW)
    assert (kids[:, 0] == COLUMN_WISE).all()
    np.testing.assert_array_equal(kids[:, 1:6], np.tile(a[1:6], (kids.shape[0], 1)))
    # b's column section is carried (b is row-wise), but it still is what the cut takes.
    assert {_cut(kid[6:], a[6:], B_ROW[6:]) for kid in kids} == {1, 2, 3}


def test_without_crossover_mutation_or_flip_a_child_is_its_first_parent() -> None:
    kids = _breed(HermanuParams(crossover_rate=0.0, mutation_rate=0.0, flip_rate=0.0), A_ROW, B_ROW)
    np.testing.assert_array_equal(kids, np.tile(A_ROW, (kids.shape[0], 1)))


def test_shift_mutation_moves_interior_genes_of_the_expressed_section_only() -> None:
    params = HermanuParams(
        crossover_rate=0.0, mutation_rate=1.0, shift_fraction=1.0, max_shift_cells=1, flip_rate=0
    )
    kids = _breed(params, A_ROW, B_ROW)
    assert (kids[:, 1] == 0).all() and (kids[:, 5] == 4).all()  # the fixed ends
    assert (np.abs(kids[:, 2:5] - A_ROW[2:5]) <= 1).all()
    assert (kids[:, 2:5] != A_ROW[2:5]).any()
    np.testing.assert_array_equal(kids[:, 6:], np.tile(A_ROW[6:], (kids.shape[0], 1)))


def test_value_mutation_draws_a_free_value_of_the_line() -> None:
    params = HermanuParams(crossover_rate=0.0, mutation_rate=1.0, shift_fraction=0.0, flip_rate=0)
    enc = hermanu_encoding(SERPENTINE, (1, 1), (10, 10), params)
    pop = enc.initial(np.random.default_rng(0))[:2]
    pop[:, 0] = ROW_WISE
    kids = enc.breed(np.random.default_rng(1), pop, np.zeros(30, int), np.ones(30, int))
    rows = kids[:, enc.row_slice]
    for i, r in enumerate(enc.rows.lines.tolist()[1:-1], start=1):
        assert SERPENTINE.free[r, rows[:, i]].all()  # row 4: only columns 9-11, row 7: 0-2
    assert set(rows[:, 3].tolist()) <= {9, 10, 11}  # the gene of row 4 (lines start at 1)
    assert set(rows[:, 6].tolist()) <= {0, 1, 2}  # row 7


def test_the_flip_mutation_switches_the_expressed_section() -> None:
    kids = _breed(HermanuParams(crossover_rate=0.0, mutation_rate=0.0, flip_rate=1.0), A_ROW, B_ROW)
    assert (kids[:, 0] == COLUMN_WISE).all()
    np.testing.assert_array_equal(kids[:, 1:], np.tile(A_ROW[1:], (kids.shape[0], 1)))


# ------------------------------------------------------------------------------ planning


def test_each_orientation_succeeds_exactly_where_its_monotone_path_exists() -> None:
    start, goal = (1, 1), (10, 10)
    flipped = transposed(SERPENTINE)
    assert orientations_feasible(SERPENTINE, start, goal) == (True, False)
    assert orientations_feasible(flipped, start, goal) == (False, True)
    for grid, axis in ((SERPENTINE, "row"), (flipped, "column")):
        results = [plan_hermanu(grid, start, goal, np.random.default_rng(k)) for k in range(4)]
        found = [r for r in results if r.feasible]
        assert len(found) >= 3 and all(r.orientation == axis for r in found)
        for r in found:
            cells = _walked(r.cells)
            assert cells[0] == start and cells[-1] == goal
            assert all(grid.free[c] for c in cells)


# The start's pocket opens toward column 0 and the goal's toward row 11: every path turns
# back in x once and in y once, so neither orientation can express it.
TWO_POCKETS = _grid(
    """
    .####.......
    ....#.......
    ....#.......
    ....#.......
    .####.......
    ............
    ............
    .......#####
    .......#....
    .......#....
    .......#....
    ............
    """
)


def test_never_feasible_where_neither_monotone_path_exists() -> None:
    assert orientations_feasible(TWO_POCKETS, (2, 2), (9, 9)) == (False, False)
    params = HermanuParams(generations=50)  # never feasible: every run goes the distance
    for k in range(3):
        result = plan_hermanu(TWO_POCKETS, (2, 2), (9, 9), np.random.default_rng(k), params)
        assert not result.feasible and result.generations_run == 50


def test_plans_an_optimal_staircase_on_an_open_grid() -> None:
    grid = _grid("\n".join(["." * 20] * 20))
    for k in range(4):
        r = plan_hermanu(grid, (1, 2), (18, 15), np.random.default_rng(k))
        assert isinstance(r, HermanuResult) and r.feasible
        cells = _walked(r.cells)
        assert cells[0] == (1, 2) and cells[-1] == (18, 15)
        assert r.cost <= 1.2 * (17 + 13)  # within 20 % of the Manhattan distance


def test_same_seed_same_run_another_seed_another_run() -> None:
    a = plan_hermanu(SERPENTINE, (1, 1), (10, 10), np.random.default_rng(5))
    b = plan_hermanu(SERPENTINE, (1, 1), (10, 10), np.random.default_rng(5))
    assert a == b
    enc = hermanu_encoding(SERPENTINE, (1, 1), (10, 10))
    p1, p2 = enc.initial(np.random.default_rng(5)), enc.initial(np.random.default_rng(6))
    np.testing.assert_array_equal(p1, enc.initial(np.random.default_rng(5)))
    assert not np.array_equal(p1, p2)


def test_params_validate() -> None:
    with pytest.raises(ValueError, match="flip_rate"):
        HermanuParams(flip_rate=1.5)
    with pytest.raises(ValueError, match="max_shift_cells"):
        HermanuParams(max_shift_cells=0)
    with pytest.raises(ValueError, match="blocked_penalty"):
        HermanuParams(blocked_penalty=float("nan"))
    with pytest.raises(ValueError, match="elite"):
        HermanuParams(elite=60)


# -------------------------------------------------------------------------------- policy


class _Recorder:
    """A canvas that records what is drawn."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[object, ...]]] = []

    def polyline(self, *args: object) -> None:
        self.calls.append(("polyline", args))

    def text(self, *args: object) -> None:
        self.calls.append(("text", args))


def _open_workspace() -> hvff_gym.Workspace:
    return hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "HermanuOpen",
            "size_m": [8.0, 8.0],
            "start": {"x": 1.5, "y": 1.5, "heading_deg": 0.0},
            "goal": {"x": 6.5, "y": 5.5},
            "obstacles": [],
        }
    )


def test_policy_registered_plans_drives_and_draws_on_an_open_map() -> None:
    assert SCRIPTED_POLICIES["ga-hermanu"] is HermanuGAPolicy
    env = gym.make("HVFF-Custom-v0", workspace=_open_workspace())
    policy = HermanuGAPolicy.from_env(env)
    run = rollout(env, policy, seed=0)
    assert policy.plan_feasible and run.outcome == "success"
    assert isinstance(policy.result, HermanuResult)
    assert policy.result.orientation in ("row", "column")
    canvas = _Recorder()
    policy.draw(canvas)
    texts = [str(a[1]) for kind, a in canvas.calls if kind == "text"]
    assert [kind for kind, _ in canvas.calls].count("polyline") == 2
    assert any(f"{policy.result.orientation}-wise" in t for t in texts)


def test_policy_on_spset02_finds_no_row_wise_path_as_geisler() -> None:
    # SPSet02 has no y-monotone path: a row-wise chromosome is never feasible there, so a
    # feasible plan, if any, is column-wise.
    env = gym.make(env_id("SPSet02"))
    grid = planning_grid(unwrap(env).known_map)
    ws = unwrap(env).workspace
    s, g = grid.cell_of((ws.start.x, ws.start.y)), grid.cell_of((ws.goal.x, ws.goal.y))
    assert orientations_feasible(grid, s, g) == (False, True)
    params = HermanuParams(flip_rate=0.0)
    r = plan_hermanu(grid, s, g, np.random.default_rng(0), params)
    assert not r.feasible or r.orientation == "column"
