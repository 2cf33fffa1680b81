"""The example scripts through their ``main(argv)``, with tiny step budgets, ``rgb_array`` only.

Each writes into ``tmp_path``; none opens a window or touches the tracked ``docs/images``.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

import pytest

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
ROOT = Path(__file__).resolve().parents[2]


def _example(name: str) -> ModuleType:
    return importlib.import_module(name)


def _exit_message(main: object, argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as info:
        main(argv)  # type: ignore[operator]
    assert info.value.code == 2
    return capsys.readouterr().err


# ---------------------------------------------------------------------- run_episode.py


def test_run_episode_animates_a_workspace_file(room: Path, tmp_path: Path) -> None:
    pytest.importorskip("PIL", reason="the GIF needs the plot extra")
    out = tmp_path / "out"
    _example("run_episode").main(
        ["--workspace", str(room), "--out", str(out), "--max-steps", "13", "--gif-every", "4"]
    )
    assert (out / "my_room.png").read_bytes().startswith(PNG_MAGIC)
    from PIL import Image

    with Image.open(out / "my_room.gif") as gif:
        assert gif.n_frames == 4  # steps 4, 8 and 12, and the last one, 13


@pytest.mark.parametrize("value", ["0", "-3", "two"])
def test_run_episode_wants_a_positive_gif_every(
    value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _exit_message(_example("run_episode").main, ["--gif-every", value], capsys)
    assert f"argument --gif-every: must be a positive integer (1, 2, ...), got {value!r}" in err


def test_an_unknown_workspace_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    err = _exit_message(_example("run_episode").main, ["--workspace", "SPSet99"], capsys)
    assert "argument --workspace:" in err and "SPSet08" in err  # the valid names
    err = _exit_message(_example("run_episode").main, ["--workspace", "nope/room.json"], capsys)
    assert "argument --workspace:" in err and "no such file" in err


# ------------------------------------------------------------------- hvff_animation.py


def test_hvff_animation_animates_a_workspace_file(room: Path, tmp_path: Path) -> None:
    pytest.importorskip("PIL", reason="the GIF needs the plot extra")
    out = tmp_path / "out"
    _example("hvff_animation").main(
        ["--workspace", str(room), "--out", str(out), "--max-steps", "10", "--every", "5"]
    )
    assert (out / "my_room-hvff.png").read_bytes().startswith(PNG_MAGIC)
    assert (out / "my_room-hvff.gif").stat().st_size > 0


@pytest.mark.parametrize("flag", ["--every", "--max-steps"])
def test_hvff_animation_wants_positive_counts(
    flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _exit_message(_example("hvff_animation").main, [flag, "-1"], capsys)
    assert f"argument {flag}: must be a positive integer (1, 2, ...), got '-1'" in err


# ----------------------------------------------------------------- render_workspaces.py


def test_render_workspaces_writes_png_whatever_the_name(tmp_path: Path) -> None:
    render = _example("render_workspaces")
    render.main(["--out", str(tmp_path / "x" / "ws")])
    assert not (tmp_path / "x" / "ws").exists()  # pygame would have written Targa there
    assert (tmp_path / "x" / "ws.png").read_bytes().startswith(PNG_MAGIC)
    render.main(["--out", str(tmp_path / "sheet.PNG")])
    assert (tmp_path / "sheet.PNG").read_bytes().startswith(PNG_MAGIC)


def test_render_workspaces_refuses_other_formats(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _exit_message(
        _example("render_workspaces").main, ["--out", str(tmp_path / "ws.tga")], capsys
    )
    assert "argument --out: writes PNG only" in err and "ws.tga" in err
    assert not list(tmp_path.iterdir())


def test_render_workspaces_leaves_the_docs_image_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    render = _example("render_workspaces")
    docs = ROOT / "docs" / "images" / "workspaces.png"
    before = docs.stat().st_mtime_ns
    monkeypatch.chdir(tmp_path)
    render.main([])
    assert (tmp_path / "examples" / "out" / "workspaces.png").read_bytes().startswith(PNG_MAGIC)
    assert not (tmp_path / "docs").exists() and docs.stat().st_mtime_ns == before
    # --docs regenerates the tracked image, wherever it is run from.
    assert render.output_path(render.build_parser().parse_args(["--docs"])) == docs
