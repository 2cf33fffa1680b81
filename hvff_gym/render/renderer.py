"""The Renderer: draws a Scene of one workspace, then the overlays."""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hvff_gym.workspace import Workspace

if TYPE_CHECKING:
    import pygame

from hvff_gym.render.canvas import (
    Canvas,
    Overlay,
    PointLike,
    RenderMode,
    _load_pygame,
    _to_px,
)

# Palette: greys for the a-priori map, Okabe-Ito hues (colour-blind safe) for the rest.
_WALL = (58, 62, 70)
_FLOOR = (252, 252, 250)
_METRE_LINE = (236, 237, 240)
_KNOWN_FILL = (96, 101, 112)
_KNOWN_EDGE = (52, 56, 64)
_UNKNOWN_FILL = (255, 236, 209)
_UNKNOWN_HATCH = (235, 160, 60)
_UNKNOWN_EDGE = (213, 110, 0)
_START = (110, 120, 140)
_GOAL = (0, 158, 115)
_GOAL_FILL = (0, 158, 115, 70)
_TRAIL = (0, 114, 178)
_RAY_HIT = (232, 150, 128)
_RAY_MISS = (208, 211, 217)
_HIT_DOT = (213, 94, 0)
_ROBOT_FILL = (86, 180, 233)
_ROBOT_EDGE = (0, 64, 110)
_COLLIDED = (220, 20, 30)
_MOVING_FILL = (204, 121, 167)
_MOVING_EDGE = (120, 50, 95)
_MOVING_TRAIL = (204, 121, 167)


def _frame_surface(size_px: tuple[int, int]) -> pygame.Surface:
    """An opaque 32-bit surface: SDL blends translucent layers onto it far faster than onto
    24-bit RGB (0.16 ms against 2.9 ms for a 496 px square), which grid overlays need."""
    import pygame

    return pygame.Surface(size_px, 0, 32)


def _read_rgb(surface: pygame.Surface) -> np.ndarray:
    """The surface as a new ``(H, W, 3)`` uint8 array.

    One channel at a time from the raw buffer: ~0.4 ms for 512 x 512, against ~2 ms for
    ``pygame.image.tobytes(surface, "RGB")`` or a copy of ``surfarray.pixels3d``.
    """
    w, h = surface.get_size()
    raw = np.frombuffer(surface.get_buffer().raw, np.uint8).reshape(h, surface.get_pitch())
    px = raw[:, : 4 * w].reshape(h, w, 4)
    out = np.empty((h, w, 3), np.uint8)
    for k, shift in enumerate(surface.get_shifts()[:3]):
        byte = shift // 8 if sys.byteorder == "little" else 3 - shift // 8
        out[..., k] = px[..., byte]
    return out


def _points_array(value: object, name: str) -> np.ndarray:
    """``value`` as a float ``(K, 2)`` array; an empty input gives ``(0, 2)``."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.size == 0:
        return arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(
            f"Scene: {name} must have shape (K, 2) (one x, y row per point), got {arr.shape}"
        )
    return arr


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything dynamic that one frame shows; the env builds one per ``render()``.

    Arrays are converted with ``np.asarray`` (no copy if already float64/bool) and their
    shapes checked on construction; ``eq=False`` because the fields hold arrays. Example::

        Scene(robot_xy=(x, y), robot_heading_rad=theta, goal_xy=(gx, gy), goal_radius_m=0.3,
              start_xy=(sx, sy), ray_origin_xy=(x, y), ray_end_xy=ends, ray_hit=ranges < max_m,
              trail_xy=np.asarray(trail), collided=False)

    Attributes:
        robot_xy: Robot centre [m].
        robot_heading_rad: Robot heading, counter-clockwise from +x [rad].
        goal_xy: Goal centre [m].
        goal_radius_m: Radius of the goal region drawn around ``goal_xy`` [m].
        start_xy: Where this episode started [m].
        ray_origin_xy: Where the range sensor's rays start [m].
        ray_end_xy: Each ray's end point, shape ``(N, 2)`` [m]; ``N`` may be 0.
        ray_hit: Shape ``(N,)`` bool; True where the ray hit something before max range.
        trail_xy: The robot centre's past positions, oldest first, shape ``(K, 2)`` [m].
        collided: Whether the robot is touching an obstacle or wall now.
        moving_polygons_xy: Each moving obstacle's vertices now, ``(n_i, 2)`` [m].
        moving_trails_xy: Each moving obstacle's recent centroids, oldest first, ``(K_i, 2)``
            [m] (drawn as a short trail).
    """

    robot_xy: tuple[float, float]
    robot_heading_rad: float
    goal_xy: tuple[float, float]
    goal_radius_m: float
    start_xy: tuple[float, float]
    ray_origin_xy: tuple[float, float]
    ray_end_xy: np.ndarray
    ray_hit: np.ndarray
    trail_xy: np.ndarray
    collided: bool
    moving_polygons_xy: tuple[np.ndarray, ...] = ()
    moving_trails_xy: tuple[np.ndarray, ...] = ()

    def __post_init__(self) -> None:
        ends = _points_array(self.ray_end_xy, "ray_end_xy")
        hits = np.asarray(self.ray_hit, dtype=bool).reshape(-1)
        trail = _points_array(self.trail_xy, "trail_xy")
        if hits.shape[0] != ends.shape[0]:
            raise ValueError(
                f"Scene: ray_hit has {hits.shape[0]} entries but ray_end_xy has "
                f"{ends.shape[0]} rays; pass one bool per ray"
            )
        object.__setattr__(self, "ray_end_xy", ends)
        object.__setattr__(self, "ray_hit", hits)
        object.__setattr__(self, "trail_xy", trail)


class Renderer:
    """Draws a :class:`Scene` of one workspace, plus overlays, at a fixed scale.

    The walls, obstacles and start marker are drawn once and cached, so a frame costs
    one blit plus the dynamic parts. Known obstacles are filled grey; unknown ones
    (physically present but not on the robot's a-priori map) are pale orange, hatched,
    with an orange outline.

    Attributes:
        workspace: The workspace drawn.
        render_mode: ``"rgb_array"`` returns frames; ``"human"`` shows them in a window.
        render_fps: Frame rate a ``human`` window is throttled to [Hz].
    """

    def __init__(
        self,
        workspace: Workspace,
        render_mode: RenderMode,
        render_fps: float,
        long_side_px: int = 512,
    ) -> None:
        """Set up the scale; pygame is not imported until the first frame.

        Args:
            workspace: The workspace to draw.
            render_mode: ``"rgb_array"`` or ``"human"``.
            render_fps: Frame rate for ``human`` mode [Hz].
            long_side_px: Image size along the field's longer side [px]; the other side
                follows the aspect ratio. Both include a wall margin.

        Raises:
            ValueError: on an unknown mode, a non-positive fps or a too small image.
        """
        if render_mode not in ("human", "rgb_array"):
            raise ValueError(
                f"Renderer: unknown render_mode {render_mode!r}; use 'human' or 'rgb_array'"
            )
        if not (
            isinstance(render_fps, (int, float)) and math.isfinite(render_fps) and render_fps > 0
        ):
            raise ValueError(
                f"Renderer: render_fps must be a positive number, got {render_fps!r}; use e.g. 30"
            )
        if isinstance(long_side_px, bool) or not isinstance(long_side_px, int) or long_side_px < 64:
            raise ValueError(
                f"Renderer: long_side_px must be an int >= 64, got {long_side_px!r}; use e.g. 512"
            )
        self.workspace = workspace
        self.render_mode: RenderMode = render_mode
        self.render_fps = float(render_fps)
        w_m, h_m = workspace.size_m
        self._margin = max(4, round(long_side_px / 64))
        self._ppm = (long_side_px - 2 * self._margin) / max(w_m, h_m)
        self._size = (
            round(w_m * self._ppm) + 2 * self._margin,
            round(h_m * self._ppm) + 2 * self._margin,
        )
        self._origin = (float(self._margin), self._margin + h_m * self._ppm)
        self._static: pygame.Surface | None = None
        self._background: pygame.Surface | None = None
        self._background_start: tuple[float, float] | None = None
        self._frame: pygame.Surface | None = None
        self._window: pygame.Surface | None = None
        self._clock: pygame.time.Clock | None = None

    @property
    def size_px(self) -> tuple[int, int]:
        """Frame size ``(width, height)`` [px]; an rgb_array frame has shape ``(h, w, 3)``."""
        return self._size

    @property
    def px_per_m(self) -> float:
        """Scale [pixels per metre]."""
        return self._ppm

    def to_px(self, p: PointLike) -> tuple[int, int]:
        """The pixel ``(column, row)`` of a world point in this renderer's frames.

        Args:
            p: World point ``(x, y)`` [m].

        Returns:
            The pixel, rounded; index an rgb_array frame as ``frame[row, column]``.
        """
        return _to_px(self._origin, self._ppm, p)

    def render(self, scene: Scene, overlays: Sequence[Overlay] = ()) -> np.ndarray | None:
        """Draw one frame: the scene, then each overlay in order.

        Args:
            scene: The dynamic state to show.
            overlays: Callables that draw on the frame's :class:`Canvas`, last on top.

        Returns:
            ``(H, W, 3)`` uint8 RGB for ``rgb_array``; None for ``human``.

        Raises:
            DependencyNotInstalled: if pygame is missing.
        """
        _load_pygame()
        import pygame

        if self._frame is None:
            self._frame = _frame_surface(self._size)
        frame = self._frame
        frame.blit(self._background_for(scene.start_xy), (0, 0))
        canvas = Canvas(frame, self._origin, self._ppm)
        self._draw_dynamic(canvas, frame, scene)
        for overlay in overlays:
            overlay(canvas)
        if self.render_mode == "rgb_array":
            return _read_rgb(frame)
        if self._window is None:
            pygame.display.init()
            self._window = pygame.display.set_mode(self._size)
            pygame.display.set_caption(f"hvff_gym: {self.workspace.name}")
            self._clock = pygame.time.Clock()
        self._window.blit(frame, (0, 0))
        pygame.event.pump()
        assert self._clock is not None
        self._clock.tick(self.render_fps)
        pygame.display.flip()
        return None

    def close(self) -> None:
        """Close the window if one was opened and drop cached surfaces; safe to repeat."""
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None
            self._clock = None
        self._static = self._background = self._frame = None
        self._background_start = None

    # ------------------------------------------------------------------ drawing

    def _background_for(self, start_xy: tuple[float, float]) -> pygame.Surface:
        """The cached static layer; the start marker is redrawn only when the start moves."""
        start = (float(start_xy[0]), float(start_xy[1]))
        if self._background is None or self._background_start != start:
            if self._static is None:
                self._static = self._draw_static()
            self._background = self._static.copy()
            canvas = Canvas(self._background, self._origin, self._ppm)
            canvas.circle(start, self.workspace.robot_radius_m, _START, 1)
            canvas.marker(start, _START, size_px=max(3, round(0.12 * self._ppm)), shape="+")
            self._background_start = start
        return self._background

    def _draw_static(self) -> pygame.Surface:
        ws = self.workspace
        surface = _frame_surface(self._size)
        surface.fill(_WALL)  # the margin around the field reads as the wall's thickness
        canvas = Canvas(surface, self._origin, self._ppm)
        w_m, h_m = ws.size_m
        canvas.polygon([(0, 0), (w_m, 0), (w_m, h_m), (0, h_m)], _FLOOR)
        if self._ppm >= 8:  # a faint 1 m grid lets readers judge distances
            for x in range(1, math.ceil(w_m)):
                canvas.line((x, 0), (x, h_m), _METRE_LINE)
            for y in range(1, math.ceil(h_m)):
                canvas.line((0, y), (w_m, y), _METRE_LINE)
        for p0, p1 in ws.wall_segments():
            canvas.line(p0, p1, _KNOWN_EDGE, 2)
        for obstacle in ws.known_obstacles:
            canvas.polygon(obstacle.vertices, _KNOWN_FILL)
            canvas.polygon(obstacle.vertices, _KNOWN_EDGE, 2)
        for obstacle in ws.unknown_obstacles:
            canvas.polygon(obstacle.vertices, _UNKNOWN_FILL)
            self._hatch(surface, canvas._px(obstacle.vertices))
            canvas.polygon(obstacle.vertices, _UNKNOWN_EDGE, 2)
        return surface

    def _hatch(self, surface: pygame.Surface, poly_px: np.ndarray) -> None:
        """Diagonal hatching clipped to a polygon (drawn on a layer, masked by the polygon)."""
        import pygame

        left, top = poly_px.min(axis=0)
        w, h = (poly_px.max(axis=0) - (left, top) + 1).tolist()
        layer = pygame.Surface((w, h), pygame.SRCALPHA)
        spacing = max(5, round(self._margin * 0.9))
        for k in range(-h, w, spacing):
            pygame.draw.line(layer, (*_UNKNOWN_HATCH, 255), (k, h), (k + h, 0), 1)
        mask = pygame.Surface((w, h), pygame.SRCALPHA)
        pygame.draw.polygon(mask, (255, 255, 255, 255), (poly_px - (left, top)).tolist())
        layer.blit(mask, (0, 0), special_flags=pygame.BLEND_RGBA_MULT)
        surface.blit(layer, (int(left), int(top)))

    def _draw_dynamic(self, canvas: Canvas, frame: pygame.Surface, scene: Scene) -> None:
        import pygame

        canvas.circle(scene.goal_xy, scene.goal_radius_m, _GOAL_FILL)
        canvas.circle(scene.goal_xy, scene.goal_radius_m, _GOAL, 2)
        canvas.marker(scene.goal_xy, _GOAL, size_px=max(3, round(0.12 * self._ppm)), shape="x")
        canvas.polyline(scene.trail_xy, _TRAIL, 2)
        for trail in scene.moving_trails_xy:
            canvas.polyline(trail, _MOVING_TRAIL, 2)
        for polygon in scene.moving_polygons_xy:
            canvas.polygon(polygon, _MOVING_FILL)
            canvas.polygon(polygon, _MOVING_EDGE, 2)
        if len(scene.ray_end_xy):
            origin = canvas.to_px(scene.ray_origin_xy)
            ends = canvas._px(scene.ray_end_xy).tolist()
            hits = scene.ray_hit.tolist()
            for end, hit in zip(ends, hits, strict=True):  # misses first, so hits stay on top
                if not hit:
                    pygame.draw.aaline(frame, _RAY_MISS, origin, end)
            for end, hit in zip(ends, hits, strict=True):
                if hit:
                    pygame.draw.aaline(frame, _RAY_HIT, origin, end)
            dot = max(2, round(0.06 * self._ppm))
            for end, hit in zip(ends, hits, strict=True):
                if hit:
                    pygame.draw.circle(frame, _HIT_DOT, end, dot)
        centre = canvas.to_px(scene.robot_xy)
        r_px = max(2, round(self.workspace.robot_radius_m * self._ppm))
        edge = _COLLIDED if scene.collided else _ROBOT_EDGE
        pygame.draw.aacircle(frame, _ROBOT_FILL, centre, r_px)
        pygame.draw.aacircle(frame, edge, centre, r_px, 3 if scene.collided else 2)
        nose = (
            centre[0] + r_px * math.cos(scene.robot_heading_rad),
            centre[1] - r_px * math.sin(scene.robot_heading_rad),
        )
        pygame.draw.line(frame, edge, centre, nose, 2)
