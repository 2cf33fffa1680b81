"""hvff-workspace import: a validated file out, bad input as one line and exit status 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from hvff_gym.workspace import load_workspace
from hvff_gym.workspace.importers.cli import main

MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"


def scen(tmp_path: Path) -> Path:
    (tmp_path / "m.map").write_text(MAP)
    path = tmp_path / "m.map.scen"
    path.write_text("version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t4\n0\tm.map\t4\t3\t3\t0\t0\t2\t4\n")
    return path


def test_import_writes_a_file_that_loads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out" / "m.json"
    argv = ["import", "movingai", str(scen(tmp_path)), "-o", str(out), "--scenario", "1"]
    assert main([*argv, "--cell-size-m", "0.8", "--robot-diameter-m", "0.4"]) == 0
    ws = load_workspace(out)
    assert (ws.name, ws.robot_diameter_m, ws.size_m) == ("m-1", 0.4, pytest.approx((3.2, 2.4)))
    assert (ws.start.x, ws.goal.x) == pytest.approx((2.8, 0.4))  # scenario 1: right to left
    assert "wrote" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--scenario", "5"], "scenario: the file has 2 scenarios"),
        (["--tolerance-m", "0.1"], "--tolerance-m: not an option of 'movingai'"),
        (["--cell-size-m", "-1"], "must be > 0"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], match: str
) -> None:
    out = tmp_path / "x.json"
    with pytest.raises(SystemExit) as info:
        main(["import", "movingai", str(scen(tmp_path)), "-o", str(out), *extra])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
    assert not out.exists()


def test_start_and_goal_options_are_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "w.world"
    world.write_text("<sdf><world name='w'></world></sdf>")
    with pytest.raises(SystemExit):
        main(["import", "barn", str(world), "-o", str(tmp_path / "w.json"), "--start", "1,x"])
    assert "--start: expected X,Y[,HEADING_DEG]" in capsys.readouterr().err
