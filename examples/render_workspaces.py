"""Render every shipped workspace at its nominal start into one contact sheet (PNG).

    python examples/render_workspaces.py                      # examples/out/workspaces.png
    python examples/render_workspaces.py --out sheets/ws      # sheets/ws.png
    python examples/render_workspaces.py --docs               # the docs' image

The file is always PNG: an ``--out`` without an extension gets ``.png``, another extension is
refused (pygame would pick the format from it, e.g. Targa). ``--docs`` regenerates the
tracked ``docs/images/workspaces.png``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

import hvff_gym

DEFAULT_OUT = Path("examples/out/workspaces.png")
"""Where the sheet goes without ``--out`` or ``--docs`` (relative to the working directory)."""

DOCS_IMAGE = Path(__file__).resolve().parents[1] / "docs" / "images" / "workspaces.png"
"""The docs' image (docs/images/workspaces.png), written with ``--docs``."""


def contact_sheet(columns: int = 5, tile_px: int = 256) -> np.ndarray:
    """Frames of all shipped workspaces at their nominal start, tiled row-major."""
    tiles = []
    for name in hvff_gym.shipped_workspace_names():
        env = gym.make(
            hvff_gym.envs.env_id(name),
            render_mode="rgb_array",
            render_long_side_px=tile_px,
            start_jitter_m=0.0,
            heading_jitter_deg=0.0,
        )
        env.reset(seed=0)
        frame = env.render()
        assert isinstance(frame, np.ndarray)
        tiles.append(_label(frame, name))
        env.close()
    rows = -(-len(tiles) // columns)
    h, w, _ = tiles[0].shape
    sheet = np.full((rows * h, columns * w, 3), 255, dtype=np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, columns)
        sheet[r * h : (r + 1) * h, c * w : (c + 1) * w] = tile
    return sheet


def _label(frame: np.ndarray, text: str) -> np.ndarray:
    """Write ``text`` into the top-left corner of ``frame`` (pygame's default font)."""
    import pygame

    surface = pygame.surfarray.make_surface(frame.swapaxes(0, 1))
    pygame.font.init()
    font = pygame.font.Font(None, 22)
    label = font.render(text, True, (20, 20, 20), (255, 255, 255))
    surface.blit(label, (10, 10))
    return np.ascontiguousarray(pygame.surfarray.array3d(surface).swapaxes(0, 1))


def png_path(text: str) -> Path:
    """An argparse type: ``text`` as a ``.png`` path (appended when it has no extension)."""
    path = Path(text)
    if path.suffix == "":
        return path.with_name(path.name + ".png")
    if path.suffix.lower() != ".png":
        raise argparse.ArgumentTypeError(
            f"writes PNG only, got {text!r} (pygame would choose the format from "
            f"{path.suffix!r}); give a name ending in .png, or none"
        )
    return path


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--out",
        type=png_path,
        default=None,
        help=f"the PNG to write (default: {DEFAULT_OUT}; .png is appended "
        f"to a name without an extension)",
    )
    where.add_argument(
        "--docs",
        action="store_true",
        help="regenerate the tracked docs/images/workspaces.png instead",
    )
    return parser


def output_path(args: argparse.Namespace) -> Path:
    """The file ``args`` asks for: ``--out``, the docs image with ``--docs``, else the default."""
    if args.docs:
        return DOCS_IMAGE
    return args.out if args.out is not None else DEFAULT_OUT


def main(argv: Sequence[str] | None = None) -> None:
    """Parse arguments, render, save."""
    out = output_path(build_parser().parse_args(argv))
    import os

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    sheet = contact_sheet()
    out.parent.mkdir(parents=True, exist_ok=True)
    pygame.image.save(pygame.surfarray.make_surface(sheet.swapaxes(0, 1)), str(out))
    print(f"wrote {out} ({sheet.shape[1]} x {sheet.shape[0]} px)")


if __name__ == "__main__":
    main()
