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

from hvff_gym._config import is_int
from hvff_gym.envs.tally import EpisodeTally
from hvff_gym.workspace import Workspace

Overlay = Callable[[Any], None]
"""An overlay draws on a :class:`hvff_gym.render.Canvas` (world coordinates, metres)."""

RENDER_PX_RANGE = (64, 8192)
"""Accepted ``render_long_side_px`` [px]: the renderer's minimum, and a frame of at most
8192 x 8192 x 3 bytes (200 MB)."""


def check_render_arguments(
    render_modes: list[str], render_mode: str | None, render_long_side_px: Any
) -> None:
    """Refuse a ``render_mode`` not in ``render_modes`` (or None) and a
    ``render_long_side_px`` that is not an int in :data:`RENDER_PX_RANGE`.

    Raises:
        ValueError: naming the argument, the value given and the valid ones.
    """
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be one of {render_modes} or None, got {render_mode!r}")
    lo, hi = RENDER_PX_RANGE
    if not (is_int(render_long_side_px) and lo <= render_long_side_px <= hi):
        raise ValueError(
            f"render_long_side_px must be an int in [{lo}, {hi}], got "
            f"{render_long_side_px!r}; use e.g. 512"
        )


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


def navigation_scene(
    world: Any,
    ranges_m: np.ndarray,
    goal_xy: tuple[float, float],
    goal_radius_m: float,
    start_xy: tuple[float, float],
    tally: EpisodeTally,
) -> Any:
    """The ``hvff_gym.render.Scene`` of a navigation env's frame: the robot of ``world``
    (a :class:`hvff_gym.sim.world.World`), its rays of ``ranges_m`` (a ray at the sensor's
    maximum is drawn as no hit), goal, start, the episode's trail, and the moving obstacles
    with their short trails."""
    from hvff_gym.render import Scene

    x, y, heading = world.pose
    directions = world.ray_directions()
    return Scene(
        robot_xy=(x, y),
        robot_heading_rad=heading,
        goal_xy=goal_xy,
        goal_radius_m=goal_radius_m,
        start_xy=start_xy,
        ray_origin_xy=(x, y),
        ray_end_xy=np.array([x, y]) + directions * ranges_m[:, None],
        ray_hit=ranges_m < world.sensor.max_range_m,
        trail_xy=np.asarray(tally.trail, dtype=np.float64).reshape(-1, 2),
        collided=tally.collisions > 0,
        moving_polygons_xy=() if world.moving is None else tuple(world.moving.polygons()),
        moving_trails_xy=()
        if world.moving is None
        else tuple(np.asarray(t, dtype=np.float64) for t in world.moving.trails),
    )
