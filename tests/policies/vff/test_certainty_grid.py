"""CertaintyGrid: hits gain, crossed cells lose, max-range readings mark nothing (section 3.1.1)."""

from __future__ import annotations

import numpy as np
import pytest

from hvff_gym.policies.vff.certainty_grid import CertaintyGrid


def tiny() -> CertaintyGrid:
    """1.0 x 0.5 m in 0.1 m cells: 5 rows (y) x 10 columns (x)."""
    return CertaintyGrid(
        (1.0, 0.5), cell_m=0.1, increment=3, decrement=1, max_value=15, max_beam_m=1.0
    )


ROBOT = (0.05, 0.25)  # centre of cell (row 2, col 0)


def beam(end_x: float, hit: bool) -> tuple[np.ndarray, np.ndarray]:
    """One beam along row 2, from ROBOT to x = end_x."""
    return np.array([[end_x, 0.25]]), np.array([hit])


def test_layout_rows_are_y_and_cols_are_x() -> None:
    grid = tiny()
    assert grid.values.shape == (5, 10) == grid.shape
    assert grid.cell_index(0.95, 0.05) == (0, 9)
    assert grid.cell_index(0.05, 0.45) == (4, 0)
    assert grid.cell_center(4, 0) == pytest.approx((0.05, 0.45))
    assert grid.cell_index(-3.0, 7.0) == (4, 0)  # clipped to the grid


def test_hit_raises_the_hit_cell_and_crossed_cells_fall_to_a_floor_of_zero() -> None:
    grid = tiny()
    grid.values[2, 0:5] = [5, 0, 1, 2, 3]
    grid.values[3, :] = 7  # a row no beam touches
    grid.update(ROBOT, *beam(0.55, hit=True))
    expected = np.zeros((5, 10), dtype=np.int32)
    expected[2, 0:6] = [4, 0, 0, 1, 2, 3]
    expected[3, :] = 7
    np.testing.assert_array_equal(grid.values, expected)


def test_hit_cell_is_capped() -> None:
    grid = tiny()
    grid.values[2, 5] = 14
    grid.update(ROBOT, *beam(0.55, hit=True))
    assert grid.values[2, 5] == 15
    grid.update(ROBOT, *beam(0.55, hit=True))
    assert grid.values[2, 5] == 15


def test_max_range_reading_marks_no_hit_but_its_cells_still_lose() -> None:
    grid = tiny()
    grid.values[2, :] = 4
    grid.update(ROBOT, *beam(0.55, hit=False))
    expected = np.array([3, 3, 3, 3, 3, 3, 4, 4, 4, 4])  # end cell (col 5) included
    np.testing.assert_array_equal(grid.values[2], expected)
    assert grid.values.sum() == expected.sum()


def test_cells_change_once_per_scan_and_hits_win_over_crossings() -> None:
    grid = tiny()
    grid.values[2, :] = 6
    # Beam A hits at col 5; beam B, also along row 2, passes through col 5 to col 9.
    # Beam C repeats B: crossed cells still lose only once.
    ends = np.array([[0.55, 0.25], [0.95, 0.25], [0.95, 0.25]])
    grid.update(ROBOT, ends, np.array([True, False, False]))
    np.testing.assert_array_equal(grid.values[2], [5, 5, 5, 5, 5, 9, 5, 5, 5, 5])
    # Two beams hitting the same cell count once.
    grid.update(ROBOT, np.array([[0.55, 0.25], [0.56, 0.26]]), np.array([True, True]))
    assert grid.values[2, 5] == 12


def test_diagonal_beam_crosses_the_cells_on_its_line() -> None:
    grid = CertaintyGrid((1.0, 1.0), cell_m=0.1, max_beam_m=2.0)
    grid.values[:] = 2
    # From the centre of (0, 0) to the centre of (6, 3): slope 2, no corner on the line.
    grid.update((0.05, 0.05), np.array([[0.35, 0.65]]), np.array([True]))
    lowered = {(int(r), int(c)) for r, c in np.argwhere(grid.values == 1)}
    assert lowered == {(0, 0), (1, 0), (1, 1), (2, 1), (3, 1), (3, 2), (4, 2), (5, 2), (5, 3)}
    assert grid.values[6, 3] == 5
    assert (grid.values == 2).sum() == 100 - 10


def test_hit_on_the_field_wall_or_just_outside_counts_in_the_border_cell() -> None:
    grid = tiny()
    # y = H exactly (the top wall) and a noisy reading 2 cm beyond the right wall.
    grid.update((0.55, 0.25), np.array([[0.55, 0.5], [1.02, 0.25]]), np.array([True, True]))
    assert grid.values[4, 5] == 3
    assert grid.values[2, 9] == 3
    assert grid.values.sum() == 6


def test_no_hit_beam_beyond_the_field_touches_no_field_cell_outside_its_path() -> None:
    grid = tiny()
    grid.values[:] = 1
    # A dropout reading: max range straight through the right wall.
    grid.update((0.55, 0.25), np.array([[1.5, 0.25]]), np.array([False]))
    np.testing.assert_array_equal(grid.values[2], [1, 1, 1, 1, 1, 0, 0, 0, 0, 0])
    assert grid.values.sum() == 50 - 5


def test_reset_clears_and_values_is_a_live_view() -> None:
    grid = tiny()
    grid.update(ROBOT, *beam(0.55, hit=True))
    view = grid.values
    grid.reset()
    assert not view.any()
    assert grid.values is view


def test_window_is_centred_on_the_robot_cell_and_clipped() -> None:
    grid = CertaintyGrid((16.0, 16.0))
    assert grid.window(8.05, 8.05, 33) == (64, 97, 64, 97)
    assert grid.window(0.3, 15.9, 33) == (143, 160, 0, 20)


def test_bad_arguments_raise_with_the_value() -> None:
    with pytest.raises(ValueError, match=r"cell_m must be a finite number > 0, got -0\.1"):
        CertaintyGrid((1.0, 1.0), cell_m=-0.1)
    with pytest.raises(ValueError, match=r"increment must be an int >= 0, got 1\.5"):
        CertaintyGrid((1.0, 1.0), increment=1.5)  # type: ignore[arg-type]
    grid = tiny()
    with pytest.raises(ValueError, match=r"origin \(2, 0.25\) is outside the field"):
        grid.update((2.0, 0.25), *beam(0.55, hit=True))
    with pytest.raises(ValueError, match="2 beam ends but 1 hit flags"):
        grid.update(ROBOT, np.zeros((2, 2)) + 0.3, np.array([True]))


def test_for_params_builds_the_grid_the_policy_parameters_describe() -> None:
    from hvff_gym.policies.vff import VFFParams
    from hvff_gym.policies.vfh import VFHPlusParams

    for params in (
        VFFParams(cell_m=0.2, certainty_increment=4, certainty_decrement=2, certainty_max=9),
        VFHPlusParams(cell_m=0.25, certainty_increment=2, certainty_decrement=0),
    ):
        grid = CertaintyGrid.for_params((2.0, 1.0), params, 1.5)
        assert (grid.cell_m, grid.increment, grid.decrement, grid.max_value) == (
            params.cell_m,
            params.certainty_increment,
            params.certainty_decrement,
            params.certainty_max,
        )
        assert grid.max_beam_m == 1.5 and grid.size_m == (2.0, 1.0)
        assert grid.shape == (round(1.0 / params.cell_m), round(2.0 / params.cell_m))
        assert not grid.values.any()
