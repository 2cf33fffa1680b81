"""The overlay drawing surface: world coordinates (metres) onto a pygame surface."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Literal, TypeAlias

import numpy as np
from gymnasium.error import DependencyNotInstalled

if TYPE_CHECKING:
    import pygame

Color: TypeAlias = tuple[int, int, int] | tuple[int, int, int, int]
"""An RGB or RGBA colour, each channel an int in [0, 255]; alpha 255 is opaque."""

PointLike: TypeAlias = Sequence[float] | np.ndarray
"""A world point ``(x, y)`` [m]: a tuple, list or length-2 array."""

RenderMode: TypeAlias = Literal["human", "rgb_array"]

_PYGAME_MISSING = 'pygame is not installed, run `pip install "hvff-gym"` or `pip install pygame-ce`'
_MARKER_SHAPES = ("x", "+", "o")


def _load_pygame() -> None:
    """Import pygame (once), or raise the install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame  # noqa: F401
    except ImportError as exc:
        raise DependencyNotInstalled(_PYGAME_MISSING) from exc


def _to_px(origin_px: tuple[float, float], px_per_m: float, p: PointLike) -> tuple[int, int]:
    """World point -> pixel; the one place the y flip lives (besides its vectorised twin)."""
    x, y = float(p[0]), float(p[1])
    return round(origin_px[0] + x * px_per_m), round(origin_px[1] - y * px_per_m)


class Canvas:
    """The surface overlays draw on, in world coordinates (metres, y up).

    Points are ``(x, y)`` in metres; radii and arrow vectors are in metres; widths and
    marker sizes are in pixels, so lines stay legible at any scale. Colours are RGB or
    RGBA tuples of ints; an alpha below 255 blends the shape onto what is already drawn.
    Drawing outside the image is clipped. Overlays receive a Canvas and must not keep it
    beyond the call.

    Methods: :meth:`line`, :meth:`polyline`, :meth:`polygon` (filled or outlined, concave
    allowed), :meth:`circle`, :meth:`marker` (fixed pixel size), :meth:`arrow` (a vector in
    metres), :meth:`grid` (a 2-D array as translucent cells), :meth:`text`, plus
    :meth:`to_px` and :attr:`px_per_m` for overlays that need the scale.
    """

    def __init__(
        self, surface: pygame.Surface, origin_px: tuple[float, float], px_per_m: float
    ) -> None:
        """Wrap ``surface`` with a world-to-pixel transform.

        Args:
            surface: The pygame surface to draw on.
            origin_px: Pixel position of the world origin (the field's bottom-left corner).
            px_per_m: Scale [pixels per metre].
        """
        self._surface = surface
        self._ox, self._oy = float(origin_px[0]), float(origin_px[1])
        self._ppm = float(px_per_m)

    @property
    def px_per_m(self) -> float:
        """Scale [pixels per metre]."""
        return self._ppm

    @property
    def size_px(self) -> tuple[int, int]:
        """Image size ``(width, height)`` [pixels]."""
        return self._surface.get_width(), self._surface.get_height()

    def to_px(self, p: PointLike) -> tuple[int, int]:
        """The pixel ``(column, row)`` of a world point.

        Args:
            p: World point ``(x, y)`` [m].

        Returns:
            The pixel, rounded; rows grow downwards.
        """
        return _to_px((self._ox, self._oy), self._ppm, p)

    def _px(self, points: Sequence[PointLike] | np.ndarray) -> np.ndarray:
        """World points ``(K, 2)`` -> integer pixels ``(K, 2)``, vectorised."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty_like(pts)
        out[:, 0] = self._ox + pts[:, 0] * self._ppm
        out[:, 1] = self._oy - pts[:, 1] * self._ppm
        return np.rint(out).astype(np.int64)

    def _draw(
        self,
        color: Color,
        px: np.ndarray,
        pad: int,
        draw: Callable[[pygame.Surface, Color, np.ndarray], object],
    ) -> None:
        """Call ``draw(surface, color, offset)``, through a temporary SRCALPHA surface if
        ``color`` is translucent (pygame.draw writes alpha instead of blending it)."""
        if len(color) == 3 or color[3] >= 255:
            draw(self._surface, color, np.zeros(2, dtype=np.int64))
            return
        if color[3] <= 0 or px.size == 0:
            return
        import pygame

        w, h = self.size_px
        left, top = max(int(px[:, 0].min()) - pad, 0), max(int(px[:, 1].min()) - pad, 0)
        right, bottom = min(int(px[:, 0].max()) + pad + 1, w), min(int(px[:, 1].max()) + pad + 1, h)
        if right <= left or bottom <= top:
            return
        layer = pygame.Surface((right - left, bottom - top), pygame.SRCALPHA)
        draw(layer, color, np.array([left, top], dtype=np.int64))
        self._surface.blit(layer, (left, top))

    def line(self, p0: PointLike, p1: PointLike, color: Color, width_px: int = 1) -> None:
        """Draw a straight segment.

        Args:
            p0: Start [m].
            p1: End [m].
            color: RGB or RGBA.
            width_px: Line width [px].
        """
        self.polyline([p0, p1], color, width_px)

    def polyline(
        self,
        points: Sequence[PointLike] | np.ndarray,
        color: Color,
        width_px: int = 1,
        closed: bool = False,
    ) -> None:
        """Draw connected segments through ``points``; fewer than two points draw nothing.

        Args:
            points: Vertices, a sequence of ``(x, y)`` or an array ``(K, 2)`` [m].
            color: RGB or RGBA.
            width_px: Line width [px].
            closed: Also join the last point to the first.
        """
        import pygame

        px = self._px(points)
        if len(px) < 2:
            return
        self._draw(
            color,
            px,
            width_px,
            lambda s, c, o: pygame.draw.lines(s, c, closed, (px - o).tolist(), width_px),
        )

    def polygon(
        self, points: Sequence[PointLike] | np.ndarray, color: Color, width_px: int = 0
    ) -> None:
        """Draw a simple polygon (concave allowed), filled or outlined.

        Args:
            points: Vertices, not closed, a sequence of ``(x, y)`` or an array ``(K, 2)`` [m].
            color: RGB or RGBA (alpha blends, e.g. for virtual obstacles).
            width_px: 0 fills the polygon; a positive value draws its outline that wide [px].
        """
        import pygame

        px = self._px(points)
        if len(px) < 3:
            return
        self._draw(
            color,
            px,
            width_px,
            lambda s, c, o: pygame.draw.polygon(s, c, (px - o).tolist(), width_px),
        )

    def circle(self, center: PointLike, radius_m: float, color: Color, width_px: int = 0) -> None:
        """Draw a circle of a radius given in metres (at least one pixel).

        Args:
            center: Centre [m].
            radius_m: Radius [m].
            color: RGB or RGBA.
            width_px: 0 fills the disc; a positive value draws its rim that wide [px].
        """
        import pygame

        c_px = self._px([center])
        r_px = max(1, round(radius_m * self._ppm))
        self._draw(
            color,
            np.vstack([c_px - r_px, c_px + r_px]),
            1,
            lambda s, c, o: pygame.draw.circle(s, c, (c_px[0] - o).tolist(), r_px, width_px),
        )

    def marker(
        self, p: PointLike, color: Color, size_px: int = 5, shape: Literal["x", "+", "o"] = "x"
    ) -> None:
        """Draw a fixed-size marker that does not scale with the field.

        Args:
            p: Position [m].
            color: RGB or RGBA.
            size_px: Half the marker's extent (its radius) [px].
            shape: ``"x"`` (diagonal cross), ``"+"`` (upright cross) or ``"o"`` (ring).

        Raises:
            ValueError: if ``shape`` is not one of the three.
        """
        import pygame

        if shape not in _MARKER_SHAPES:
            raise ValueError(
                f"Canvas.marker: unknown shape {shape!r}; use one of "
                f"{', '.join(repr(s) for s in _MARKER_SHAPES)}"
            )
        c = self._px([p])[0]
        k = int(size_px)
        width = max(1, k // 3)

        def draw(s: pygame.Surface, col: Color, o: np.ndarray) -> None:
            x, y = (c - o).tolist()
            if shape == "o":
                pygame.draw.circle(s, col, (x, y), k, width)
                return
            pairs = (
                (((x - k, y - k), (x + k, y + k)), ((x - k, y + k), (x + k, y - k)))
                if shape == "x"
                else (((x - k, y), (x + k, y)), ((x, y - k), (x, y + k)))
            )
            for a, b in pairs:
                pygame.draw.line(s, col, a, b, width)

        self._draw(color, np.vstack([c - k, c + k]), width, draw)

    def arrow(
        self, origin: PointLike, vector_m: PointLike, color: Color, width_px: int = 2
    ) -> None:
        """Draw an arrow from ``origin`` along ``vector_m``; nothing if it is under a pixel.

        Args:
            origin: Tail [m].
            vector_m: The arrow as a vector [m] (e.g. a force scaled to metres).
            color: RGB or RGBA.
            width_px: Shaft width [px]; the head grows with it.
        """
        import pygame

        tail = np.array([float(origin[0]), float(origin[1])])
        tip = tail + np.array([float(vector_m[0]), float(vector_m[1])])
        px = self._px([tail, tip]).astype(np.float64)
        d = px[1] - px[0]
        length = float(np.hypot(d[0], d[1]))
        if length < 1.0:
            return
        u = d / length
        n = np.array([-u[1], u[0]])
        head = min(max(7.0, 3.5 * width_px), length)
        base = px[1] - u * head
        head_pts = np.rint([px[1], base + n * 0.45 * head, base - n * 0.45 * head]).astype(int)
        shaft_end = np.rint(px[1] - u * 0.8 * head).astype(int)
        tail_px = px[0].astype(int)

        def draw(s: pygame.Surface, col: Color, o: np.ndarray) -> None:
            if head < length:
                pygame.draw.line(s, col, (tail_px - o).tolist(), (shaft_end - o).tolist(), width_px)
            pygame.draw.polygon(s, col, (head_pts - o).tolist())

        self._draw(color, np.vstack([tail_px, head_pts]), width_px, draw)

    def grid(
        self,
        values: np.ndarray,
        origin_xy: PointLike,
        cell_m: float,
        color: Color,
        alpha_max: int = 160,
    ) -> None:
        """Draw a 2-D array of non-negative values as translucent cells of one colour.

        Cell ``(i, j)`` is ``values[j, i]`` (row ``j`` is the y index, column ``i`` the x
        index) and covers ``[x0 + i*cell_m, x0 + (i+1)*cell_m] x [y0 + j*cell_m, ...]``.
        Its alpha is ``alpha_max * value / values.max()``; zero, negative and non-finite
        values are transparent, and an all-zero grid draws nothing.

        Args:
            values: Array of shape ``(rows, cols)``, e.g. a certainty grid.
            origin_xy: ``(x0, y0)``, the grid's bottom-left corner [m].
            cell_m: Cell side [m].
            color: RGB; an alpha channel, if given, is ignored (``alpha_max`` rules).
            alpha_max: Alpha of the largest value, 0-255.

        Raises:
            ValueError: if ``values`` is not 2-D or ``cell_m`` is not positive.
        """
        import pygame

        v = np.asarray(values, dtype=np.float64)
        if v.ndim != 2:
            raise ValueError(
                f"Canvas.grid: values must be 2-D (rows=y, cols=x), got shape {v.shape}"
            )
        if not cell_m > 0.0:
            raise ValueError(f"Canvas.grid: cell_m must be positive, got {cell_m!r}")
        v = np.where(np.isfinite(v) & (v > 0.0), v, 0.0)
        top = float(v.max()) if v.size else 0.0
        if top <= 0.0:
            return
        rows, cols = v.shape
        # surfarray indexes [x, y] with y down; row j = 0 is the bottom, hence the flip.
        alpha = np.rint(np.clip(v / top, 0.0, 1.0) * np.clip(alpha_max, 0, 255)).astype(np.uint8)
        cells = pygame.Surface((cols, rows), pygame.SRCALPHA)
        cells.fill((*color[:3], 0))
        view = pygame.surfarray.pixels_alpha(cells)
        view[:] = alpha.T[:, ::-1]
        del view  # releases the surface lock
        x0, y0 = float(origin_xy[0]), float(origin_xy[1])
        (left, top_px), (right, bottom) = self._px(
            [(x0, y0 + rows * cell_m), (x0 + cols * cell_m, y0)]
        ).tolist()
        if right <= left or bottom <= top_px:
            return
        self._surface.blit(
            pygame.transform.scale(cells, (right - left, bottom - top_px)), (left, top_px)
        )

    def text(
        self,
        p: PointLike,
        s: str,
        color: Color,
        size_px: int = 14,
        anchor: Literal["topleft", "center"] = "topleft",
    ) -> None:
        """Write a line of text in pygame's default font; silently skipped without fonts.

        Args:
            p: Anchor position [m].
            s: The text.
            color: RGB or RGBA.
            size_px: Font size [px].
            anchor: Whether ``p`` is the text's top-left corner or its centre.
        """
        font = _font(int(size_px))
        if font is None or not s:
            return
        label = font.render(s, True, color[:3])
        if len(color) == 4:
            label.set_alpha(color[3])
        rect = label.get_rect()
        setattr(rect, anchor, self.to_px(p))
        self._surface.blit(label, rect)


Overlay: TypeAlias = Callable[[Canvas], None]
"""Anything that draws on a :class:`Canvas`; called once per frame, after the scene."""

_FONTS: dict[int, pygame.font.Font | None] = {}


def _font(size_px: int) -> pygame.font.Font | None:
    """pygame's default font at ``size_px``, cached; None where fonts are unavailable."""
    if size_px not in _FONTS:
        import pygame

        try:
            import pygame.font

            if not pygame.font.get_init():
                pygame.font.init()
            _FONTS[size_px] = pygame.font.Font(None, size_px)
        except (ImportError, NotImplementedError, OSError, pygame.error):
            _FONTS[size_px] = None
    return _FONTS[size_px]
