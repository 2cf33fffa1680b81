"""Render every shipped workspace at its nominal start into one contact sheet (PNG).

    python examples/render_workspaces.py --out docs/images/workspaces.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import hvff_gym


def contact_sheet(columns: int = 5, tile_px: int = 256) -> np.ndarray:
    """Frames of all shipped workspaces at their nominal start, tiled row-major."""
    tiles = []
    for name in hvff_gym.shipped_workspace_names():
        env = gym.make(hvff_gym.envs.env_id(name), render_mode="rgb_array",
                       render_long_side_px=tile_px, start_jitter_m=0.0, heading_jitter_deg=0.0)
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
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = tile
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


def main() -> None:
    """Parse arguments, render, save."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images/workspaces.png"))
    args = parser.parse_args()
    import os

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    sheet = contact_sheet()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    pygame.image.save(pygame.surfarray.make_surface(sheet.swapaxes(0, 1)), str(args.out))
    print(f"wrote {args.out} ({sheet.shape[1]} x {sheet.shape[0]} px)")


if __name__ == "__main__":
    main()
