"""The shipped BARN worlds: packed grids, BARN's start/goal/robot, path lengths, licence."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from hvff_gym.workspace.barn import (
    BARN_WORLDS,
    barn_workspace,
    check_world,
    grid,
    path_length_m,
    source,
)


def test_every_world_is_a_64_by_30_grid_walled_on_three_sides() -> None:
    for world in (0, 150, 299):
        cells = grid(world)
        assert cells.shape == (64, 30)
        assert cells[0].all() and cells[:, 0].all() and cells[:, -1].all()  # BARN's box
        assert (~cells[-1]).sum() >= 20  # open towards the goal


def test_worlds_get_more_cluttered_in_barns_order() -> None:
    # BARN orders its worlds by difficulty; the cells of the first and last 50 show it.
    first = np.mean([grid(i).sum() for i in range(0, 90, 30)])
    last = np.mean([grid(i).sum() for i in range(210, 300, 30)])
    assert last > first


def test_a_world_has_barns_start_goal_and_jackal() -> None:
    ws = barn_workspace(7)
    assert ws.name == "BARN-7" and ws.robot_diameter_m == 0.43
    # BARN's (-2.25, 3) and (-2.25, 13) with the field from (-5.5, -1): 1 m around the box.
    assert (ws.start.x, ws.start.y, ws.start.heading_deg) == (3.25, 4.0, 90.0)
    assert (ws.goal.x, ws.goal.y) == (3.25, 14.0)
    assert ws.size_m == (6.5, 15.0)
    assert "MIT licence" in ws.description


def test_path_lengths_are_barns_at_least_the_straight_line() -> None:
    lengths = [path_length_m(i) for i in range(BARN_WORLDS)]
    assert min(lengths) >= 10.0 and max(lengths) < 25.0
    assert source().startswith("github.com/Daffan/the-barn-challenge@")


def test_the_mit_notice_ships_beside_the_data() -> None:
    notice = (resources.files("hvff_gym.workspace") / "data" / "barn" / "LICENSE-BARN").read_text()
    assert notice.startswith("MIT License") and "Permission is hereby granted" in notice


@pytest.mark.parametrize("bad", [-1, 300, 1.5, True, "3"])
def test_a_bad_world_index_names_the_range(bad: object) -> None:
    with pytest.raises(ValueError, match=r"world must be .*0\.\.299"):
        check_world(bad)
