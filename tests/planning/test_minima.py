"""Local minima of the goal distance over free cells (hvff_gym.planning.minima)."""

from __future__ import annotations

import numpy as np
from shapely.geometry import box

from hvff_gym.planning.grid import free_grid
from hvff_gym.planning.minima import descent_field
from hvff_gym.planning.scene import Scene


def test_open_field_descends_to_the_target() -> None:
    scene = Scene.of((8.0, 8.0), [], 0.25)
    free = free_grid(scene, 0.1)
    field = descent_field(free, 0.1, (6.03, 6.07))
    end = field.end_of((1.0, 1.0), free)
    assert end is not None and end[1] < 0.1
    assert len(field.minima()) == 1


def test_bar_face_on_is_a_minimum_and_a_bar_off_the_line_is_not() -> None:
    scene = Scene.of((10.0, 10.0), [box(2.0, 5.0, 8.0, 5.3)], 0.25)
    free = free_grid(scene, 0.1, 0.2)
    field = descent_field(free, 0.1, (5.0, 8.5))
    end = field.end_of((5.0, 1.5), free)
    assert end is not None and end[1] > 3.0  # rests in front of the bar
    assert abs(end[0][0] - 5.0) < 0.2 and end[0][1] < 5.0
    beside = descent_field(free, 0.1, (9.0, 8.5))  # a goal beside the bar: straight past it
    end_side = beside.end_of((9.5, 1.5), free)
    assert end_side is not None and end_side[1] < 0.35


def test_end_is_minus_one_at_blocked_cells() -> None:
    scene = Scene.of((6.0, 6.0), [box(2.0, 2.0, 4.0, 4.0)], 0.25)
    free = free_grid(scene, 0.1)
    field = descent_field(free, 0.1, (1.0, 1.0))
    assert np.all(field.end[~free] == -1) and np.all(field.end[free] >= 0)
