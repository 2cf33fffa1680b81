"""Rendering and overlays of :class:`~hvff_gym.envs.navigation.NavigationEnv`.

A mixin, so that the env's module holds the episode logic: :meth:`RenderingMixin.render`
draws what the env's ``_render_scene`` hook describes, through the lazily imported pygame
:class:`~hvff_gym.render.Renderer` (``rgb_array`` needs no display), plus the overlays that
policies add in world coordinates.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from hvff_gym.workspace import Workspace

Overlay = Callable[[Any], None]
"""An overlay draws on a :class:`hvff_gym.render.Canvas` (world coordinates, metres)."""

RENDER_PX_RANGE = (64, 8192)
"""Accepted ``render_long_side_px`` [px]: the renderer's minimum, and a frame of at most
8192 x 8192 x 3 bytes (200 MB)."""


class RenderingMixin:
    """``render``, ``close`` and overlays for an env that provides ``_render_scene``.

    The env sets ``render_mode``, ``render_long_side_px``, ``workspace``, ``overlays`` (a
    list) and ``_renderer`` (None until the first frame), and has Gymnasium's ``metadata``.
    """

    metadata: dict[str, Any]
    render_mode: str | None
    render_long_side_px: int
    workspace: Workspace
    overlays: list[Overlay]
    _renderer: Any

    def _render_scene(self) -> Any:
        """The ``hvff_gym.render.Scene`` to draw this frame (the env's hook)."""
        raise NotImplementedError

    def render(self) -> np.ndarray | None:
        """Draw the workspace, robot, rays, trail and overlays (see ``add_overlay``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode="
                "'rgb_array' or 'human' to gym.make"
            )
            return None
        from hvff_gym.render import Renderer

        if self._renderer is not None and self._renderer.workspace is not self.workspace:
            # It caches the static drawing of another workspace (HVFF-Random-v0 resets).
            self._renderer.close()
            self._renderer = None
        if self._renderer is None:
            mode: Literal["human", "rgb_array"] = (
                "human" if self.render_mode == "human" else "rgb_array"
            )
            self._renderer = Renderer(
                self.workspace, mode, self.metadata["render_fps"], self.render_long_side_px
            )
        scene = self._render_scene()
        frame: np.ndarray | None = self._renderer.render(scene, self.overlays)
        return frame

    def close(self) -> None:
        """Close the window, if any; safe to call more than once."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ overlays

    def add_overlay(self, overlay: Overlay) -> None:
        """Draw ``overlay(canvas)`` on top of every frame, after the env's own drawing.

        The canvas draws in world coordinates (metres), so policies can show their state
        without knowing about pygame or the env's internals.
        """
        self.overlays.append(overlay)

    def remove_overlay(self, overlay: Overlay) -> None:
        """Stop drawing ``overlay``."""
        self.overlays.remove(overlay)
