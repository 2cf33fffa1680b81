"""Tests for hvff_gym.render: frames, obstacle drawing, the overlay Canvas, lazy pygame."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import pytest

import hvff_gym
from hvff_gym.render import Canvas, Overlay, Renderer, Scene
from hvff_gym.render import renderer as render

# A 16 x 8 m field. The known U opens upwards: its pocket is x in [6, 8], y in [3, 6].
U_VERTICES = [[5, 2], [9, 2], [9, 6], [8, 6], [8, 3], [6, 3], [6, 6], [5, 6]]
UNKNOWN_VERTICES = [[11, 4], [13, 4], [13, 5.5], [11, 5.5]]


def _workspace(size_m: tuple[float, float] = (16.0, 8.0), obstacles: bool = True) -> Any:
    w, h = size_m
    return hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "RenderTest",
            "size_m": [w, h],
            "start": {"x": 1.5, "y": 1.5, "heading_deg": 0.0},
            "goal": {"x": w - 1.5, "y": h - 1.5},
            "obstacles": [
                {"vertices": U_VERTICES, "known": True},
                {"vertices": UNKNOWN_VERTICES, "known": False},
            ]
            if obstacles
            else [],
        }
    )


WS = _workspace()


def _scene(
    robot_xy: tuple[float, float] = (2.5, 1.3),
    heading_rad: float = 0.0,
    rays: bool = False,
    trail: bool = False,
    collided: bool = False,
) -> Scene:
    if rays:  # one ray that hits at 1 m to the right, one that misses 2 m upwards
        ends = np.array([[robot_xy[0] + 1.0, robot_xy[1]], [robot_xy[0], robot_xy[1] + 2.0]])
        hits = np.array([True, False])
    else:
        ends, hits = np.zeros((0, 2)), np.zeros(0, dtype=bool)
    trail_xy = (
        np.stack([np.linspace(1.5, robot_xy[0], 500), np.full(500, robot_xy[1])], axis=1)
        if trail
        else np.zeros((0, 2))
    )
    return Scene(
        robot_xy=robot_xy,
        robot_heading_rad=heading_rad,
        goal_xy=(14.5, 6.5),
        goal_radius_m=0.4,
        start_xy=(1.5, 1.5),
        ray_origin_xy=robot_xy,
        ray_end_xy=ends,
        ray_hit=hits,
        trail_xy=trail_xy,
        collided=collided,
    )


def _pixel(renderer: Renderer, frame: np.ndarray, xy: tuple[float, float]) -> tuple[int, ...]:
    col, row = renderer.to_px(xy)
    return tuple(int(c) for c in frame[row, col])


def _rgb(r: Renderer, scene: Scene, overlays: Sequence[Overlay] = ()) -> np.ndarray:
    frame = r.render(scene, overlays)
    assert isinstance(frame, np.ndarray)
    return frame


@pytest.fixture
def renderer() -> Iterator[Renderer]:
    r = Renderer(WS, "rgb_array", render_fps=30)
    yield r
    r.close()


# ------------------------------------------------------------------ frame basics


@pytest.mark.parametrize(
    ("size_m", "long_side"),
    [((16.0, 8.0), 512), ((8.0, 16.0), 512), ((10.0, 10.0), 300), ((20.0, 5.0), 800)],
)
def test_frame_shape_and_dtype(size_m: tuple[float, float], long_side: int) -> None:
    r = Renderer(_workspace(size_m, obstacles=False), "rgb_array", 30, long_side_px=long_side)
    frame = _rgb(r, _scene())
    assert frame.dtype == np.uint8
    h, w, c = frame.shape
    assert c == 3
    assert max(h, w) == long_side
    assert (w, h) == r.size_px
    # The short side follows the aspect ratio up to the wall margin.
    short_expected = long_side * min(size_m) / max(size_m)
    assert abs(min(h, w) - short_expected) <= 0.05 * long_side
    assert (w > h) == (size_m[0] > size_m[1])
    assert frame.flags.writeable and frame.flags.c_contiguous


def test_frame_is_not_blank(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene(rays=True, trail=True))
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) >= 10


def test_field_corners_and_walls(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene())
    h, w, _ = frame.shape
    assert tuple(frame[1, 1]) == render._WALL  # the margin around the field is wall
    assert tuple(frame[h - 2, w - 2]) == render._WALL
    assert renderer.to_px((0.0, 0.0))[1] > renderer.to_px((0.0, 8.0))[1]  # y up -> rows down
    assert _pixel(renderer, frame, (0.5, 0.5)) == render._FLOOR


# ------------------------------------------------------------------ obstacles


def test_concave_known_obstacle_filled_correctly(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene())
    for inside in [(5.5, 4.5), (8.5, 4.5), (7.5, 2.5), (5.3, 5.7)]:  # both arms and the base
        assert _pixel(renderer, frame, inside) == render._KNOWN_FILL, inside
    for pocket in [(6.5, 4.5), (7.5, 5.5), (6.5, 3.5)]:
        assert _pixel(renderer, frame, pocket) == render._FLOOR, pocket


def test_known_and_unknown_obstacles_differ(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene())

    def patch(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
        (c0, r0), (c1, r1) = renderer.to_px((x0, y1)), renderer.to_px((x1, y0))
        return frame[r0:r1, c0:c1].reshape(-1, 3)

    unknown = patch(11.3, 4.2, 12.7, 5.3)
    known = patch(5.2, 2.2, 5.8, 5.8)
    assert len(unknown) > 100 and len(known) > 100
    assert np.all(known == render._KNOWN_FILL)
    assert not np.any(np.all(unknown == render._KNOWN_FILL, axis=1))
    # Hatched: both the pale fill and the hatch colour are present inside.
    assert np.any(np.all(unknown == render._UNKNOWN_FILL, axis=1))
    assert np.any(np.all(unknown == render._UNKNOWN_HATCH, axis=1))
    # The outline is orange on the obstacle's bottom edge.
    assert _pixel(renderer, frame, (12.0, 4.0)) == render._UNKNOWN_EDGE


# ------------------------------------------------------------------ dynamic parts


def test_robot_drawn_where_scene_says(renderer: Renderer) -> None:
    a = _rgb(renderer, _scene(robot_xy=(2.5, 1.3)))
    b = _rgb(renderer, _scene(robot_xy=(3.8, 1.3)))
    assert _pixel(renderer, a, (2.5, 1.3)) != _pixel(renderer, b, (2.5, 1.3))
    # Robot body beside the heading line (heading 0 = +x): the fill colour.
    assert _pixel(renderer, a, (2.5, 1.2)) == render._ROBOT_FILL
    assert _pixel(renderer, b, (3.8, 1.2)) == render._ROBOT_FILL
    assert _pixel(renderer, b, (2.5, 1.2)) == render._FLOOR


def test_heading_line_points_along_heading(renderer: Renderer) -> None:
    r_m = WS.robot_radius_m
    east = _rgb(renderer, _scene(robot_xy=(3.0, 1.5), heading_rad=0.0))
    north = _rgb(renderer, _scene(robot_xy=(3.0, 1.5), heading_rad=np.pi / 2))
    ahead_east, ahead_north = (3.0 + 0.6 * r_m, 1.5), (3.0, 1.5 + 0.6 * r_m)
    assert _pixel(renderer, east, ahead_east) == render._ROBOT_EDGE
    assert _pixel(renderer, east, ahead_north) == render._ROBOT_FILL
    assert _pixel(renderer, north, ahead_north) == render._ROBOT_EDGE
    assert _pixel(renderer, north, ahead_east) == render._ROBOT_FILL


def test_collision_outlines_robot_red(renderer: Renderer) -> None:
    def red_count(collided: bool) -> int:
        frame = _rgb(renderer, _scene(robot_xy=(3.0, 1.5), collided=collided))
        (c0, r0), (c1, r1) = renderer.to_px((2.5, 2.0)), renderer.to_px((3.5, 1.0))
        box = frame[r0:r1, c0:c1].reshape(-1, 3)
        return int(np.all(box == render._COLLIDED, axis=1).sum())

    assert red_count(False) == 0
    assert red_count(True) > 20


def test_rays_hits_dotted_and_trail_drawn(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene(robot_xy=(3.0, 1.3), rays=True, trail=True))
    assert _pixel(renderer, frame, (4.0, 1.3)) == render._HIT_DOT  # the hit ray's end
    assert _pixel(renderer, frame, (3.0, 3.3)) != render._HIT_DOT  # the miss ray's end
    assert _pixel(renderer, frame, (3.0, 2.5)) == render._RAY_MISS
    assert _pixel(renderer, frame, (2.0, 1.3)) == render._TRAIL


def test_goal_circle_uses_goal_radius(renderer: Renderer) -> None:
    frame = _rgb(renderer, _scene())
    inside, outside = _pixel(renderer, frame, (14.5, 6.75)), _pixel(renderer, frame, (14.5, 7.2))
    assert inside != render._FLOOR and inside[1] > inside[0]  # translucent green
    assert outside == render._FLOOR


def test_scene_validates_ray_shapes() -> None:
    with pytest.raises(ValueError, match="ray_hit has 1 entries but ray_end_xy has 2 rays"):
        Scene(
            (1, 1),
            0.0,
            (5, 5),
            0.3,
            (1, 1),
            (1, 1),
            np.zeros((2, 2)),
            np.array([True]),
            np.zeros((0, 2)),
            False,
        )
    with pytest.raises(ValueError, match=r"trail_xy must have shape \(K, 2\)"):
        Scene(
            (1, 1),
            0.0,
            (5, 5),
            0.3,
            (1, 1),
            (1, 1),
            np.zeros((0, 2)),
            np.zeros(0, bool),
            np.zeros((4, 3)),
            False,
        )
    empty = Scene(
        (1, 1), 0.0, (5, 5), 0.3, (1, 1), (1, 1), np.zeros(0), np.zeros(0), np.zeros(0), False
    )
    assert empty.ray_end_xy.shape == (0, 2) and empty.trail_xy.shape == (0, 2)


def test_renderer_validates_arguments() -> None:
    with pytest.raises(ValueError, match="'human' or 'rgb_array'"):
        Renderer(WS, "rgb", 30)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="render_fps"):
        Renderer(WS, "rgb_array", 0)
    with pytest.raises(ValueError, match="long_side_px"):
        Renderer(WS, "rgb_array", 30, long_side_px=10)


# ------------------------------------------------------------------ overlays and Canvas


def test_overlay_draws_and_frames_are_deterministic(renderer: Renderer) -> None:
    spot = (10.5, 2.5)  # off the faint 1 m lines
    colour = (200, 0, 200)
    plain1 = _rgb(renderer, _scene(rays=True, trail=True))
    plain2 = _rgb(renderer, _scene(rays=True, trail=True))
    drawn = _rgb(
        renderer, _scene(rays=True, trail=True), overlays=[lambda c: c.circle(spot, 0.5, colour)]
    )
    plain3 = _rgb(renderer, _scene(rays=True, trail=True))
    assert np.array_equal(plain1, plain2)
    assert np.array_equal(plain1, plain3)  # the overlay did not leak into the cache
    assert _pixel(renderer, plain1, spot) == render._FLOOR
    assert _pixel(renderer, drawn, spot) == colour
    assert _pixel(renderer, drawn, (10.5, 2.9)) == colour
    assert _pixel(renderer, drawn, (10.5, 3.2)) == render._FLOOR  # radius is 0.5 m
    changed = np.any(drawn != plain1, axis=2)
    rows, cols = np.nonzero(changed)
    c, r = renderer.to_px(spot)
    assert abs(cols.mean() - c) < 2 and abs(rows.mean() - r) < 2


def test_overlays_draw_in_order(renderer: Renderer) -> None:
    frame = _rgb(
        renderer,
        _scene(),
        overlays=[
            lambda c: c.circle((10.0, 2.0), 0.5, (255, 0, 0)),
            lambda c: c.circle((10.0, 2.0), 0.2, (0, 0, 255)),
        ],
    )
    assert _pixel(renderer, frame, (10.0, 2.0)) == (0, 0, 255)
    assert _pixel(renderer, frame, (10.0, 2.35)) == (255, 0, 0)


def test_translucent_polygon_blends(renderer: Renderer) -> None:
    square = [(10.0, 1.0), (11.0, 1.0), (11.0, 2.0), (10.0, 2.0)]
    frame = _rgb(renderer, _scene(), overlays=[lambda c: c.polygon(square, (0, 0, 255, 128))])
    r, g, b = _pixel(renderer, frame, (10.5, 1.5))
    floor = render._FLOOR
    assert abs(r - floor[0] / 2) <= 2 and abs(g - floor[1] / 2) <= 2
    assert abs(b - (floor[2] + 255) / 2) <= 2


def test_canvas_transform_matches_renderer(renderer: Renderer) -> None:
    seen: dict[str, Any] = {}

    def probe(canvas: Canvas) -> None:
        seen["px"] = canvas.to_px((3.25, 4.5))
        seen["ppm"] = canvas.px_per_m

    _rgb(renderer, _scene(), overlays=[probe])
    assert seen["px"] == renderer.to_px((3.25, 4.5))
    assert seen["ppm"] == pytest.approx(renderer.px_per_m)
    assert renderer.px_per_m == pytest.approx((512 - 2 * 8) / 16)


def test_grid_draws_where_values_are_positive(renderer: Renderer) -> None:
    values = np.zeros((4, 6))  # rows = y, cols = x
    values[1, 3] = 1.0  # cell x in [x0+3, x0+4], y in [y0+1, y0+2]
    values[2, 5] = 2.0
    origin, cell = (9.0, 0.25), 1.0  # cell centres off the 1 m lines
    base = _rgb(renderer, _scene())
    frame = _rgb(
        renderer,
        _scene(),
        overlays=[lambda c: c.grid(values, origin, cell, (255, 0, 0), alpha_max=200)],
    )

    def at(i: int, j: int, img: np.ndarray) -> np.ndarray:
        xy = (origin[0] + (i + 0.5) * cell, origin[1] + (j + 0.5) * cell)
        return np.array(_pixel(renderer, img, xy), dtype=int)

    weak, strong = at(3, 1, frame), at(5, 2, frame)
    assert tuple(at(3, 1, base)) == render._FLOOR
    assert weak[0] > weak[1] + 40  # reddened
    assert strong[1] < weak[1] - 40  # twice the value, more opaque
    assert abs(strong[1] - render._FLOOR[1] * (1 - 200 / 255)) <= 2  # the max gets alpha_max
    for i, j in [(1, 3), (0, 0), (3, 2), (4, 1)]:  # transposed cell and zero cells
        assert np.array_equal(at(i, j, frame), at(i, j, base)), (i, j)
    changed = np.any(frame != base, axis=2)
    assert 1.8 * renderer.px_per_m**2 < changed.sum() < 2.2 * renderer.px_per_m**2


def test_grid_of_zeros_draws_nothing_and_rejects_bad_input(renderer: Renderer) -> None:
    base = _rgb(renderer, _scene())
    frame = _rgb(
        renderer, _scene(), overlays=[lambda c: c.grid(np.zeros((3, 3)), (1, 1), 0.5, (255, 0, 0))]
    )
    assert np.array_equal(base, frame)
    with pytest.raises(ValueError, match="2-D"):
        _rgb(renderer, _scene(), overlays=[lambda c: c.grid(np.zeros(3), (0, 0), 1, (0, 0, 0))])
    with pytest.raises(ValueError, match="cell_m"):
        _rgb(
            renderer, _scene(), overlays=[lambda c: c.grid(np.ones((2, 2)), (0, 0), 0.0, (0, 0, 0))]
        )


def test_line_polyline_marker_arrow_text(renderer: Renderer) -> None:
    black = (0, 0, 0)

    def overlay(c: Canvas) -> None:
        c.line((10.0, 1.0), (12.0, 1.0), black, 3)
        c.polyline([(10.0, 2.0), (11.0, 2.0), (11.0, 3.0)], black, 3)
        c.marker((13.5, 1.5), black, size_px=6, shape="+")
        c.arrow((10.0, 7.0), (3.0, 0.0), black, 3)
        c.text((1.0, 7.5), "hvff", black, size_px=20)

    base = _rgb(renderer, _scene())
    frame = _rgb(renderer, _scene(), overlays=[overlay])
    for xy in [(11.0, 1.0), (10.5, 2.0), (11.0, 2.5), (13.5, 1.5), (11.0, 7.0), (12.9, 7.0)]:
        assert _pixel(renderer, frame, xy) == black, xy
    assert _pixel(renderer, frame, (13.2, 7.0)) != black  # the arrow ends at its vector
    (c0, r0), (c1, r1) = renderer.to_px((1.0, 7.5)), renderer.to_px((2.5, 7.0))
    text_box = np.any(frame[r0:r1, c0:c1] != base[r0:r1, c0:c1], axis=2)
    assert text_box.sum() > 20
    with pytest.raises(ValueError, match="unknown shape 'star'"):
        _rgb(renderer, _scene(), overlays=[lambda c: c.marker((1, 1), black, shape="star")])  # type: ignore[arg-type]


# ------------------------------------------------------------------ lifecycle, lazy import


def test_close_twice_is_safe_and_render_after_close_works(renderer: Renderer) -> None:
    first = _rgb(renderer, _scene())
    renderer.close()
    renderer.close()
    again = _rgb(renderer, _scene())
    assert np.array_equal(first, again)


def _run(*parts: str) -> subprocess.CompletedProcess[str]:
    """Run the dedented, joined code parts in a fresh interpreter with an empty environment."""
    code = "\n".join(textwrap.dedent(part) for part in parts)
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env={}, timeout=120
    )


_SCENE_CODE = """
    import numpy as np
    import hvff_gym
    from hvff_gym.render import Renderer, Scene
    ws = hvff_gym.Workspace.from_dict({
        "format": "hvff-workspace/1", "name": "Sub", "size_m": [16, 16],
        "start": {"x": 1, "y": 1, "heading_deg": 0}, "goal": {"x": 14.5, "y": 14.5},
        "obstacles": [{"vertices": [[3, 3], [5, 3], [5, 5]], "known": False}]})
    scene = Scene((1.0, 1.0), 0.0, (14.5, 14.5), 0.4, (1.0, 1.0), (1.0, 1.0),
                  np.zeros((0, 2)), np.zeros(0, dtype=bool), np.zeros((0, 2)), False)
"""


def test_pygame_is_imported_only_when_a_frame_is_drawn() -> None:
    done = _run(
        """
        import sys
        import hvff_gym.render
        assert "pygame" not in sys.modules, "import hvff_gym.render imported pygame"
    """,
        _SCENE_CODE,
        """
        r = Renderer(ws, "rgb_array", 30)
        assert "pygame" not in sys.modules, "Renderer() imported pygame"
        frame = r.render(scene)
        assert "pygame" in sys.modules
        import pygame
        assert not pygame.display.get_init()
        print(frame.shape)
    """,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "(512, 512, 3)"
    assert "Hello from the pygame community" not in done.stdout  # support prompt hidden


def test_missing_pygame_raises_dependency_not_installed() -> None:
    done = _run(
        """
        import sys
        sys.modules["pygame"] = None  # makes `import pygame` raise ImportError
    """,
        _SCENE_CODE,
        """
        from gymnasium.error import DependencyNotInstalled
        try:
            Renderer(ws, "rgb_array", 30).render(scene)
        except DependencyNotInstalled as exc:
            print(exc)
        else:
            raise SystemExit("no error")
    """,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == (
        'pygame is not installed, run `pip install "hvff-gym"` or `pip install pygame-ce`'
    )


def test_human_mode_with_dummy_video_driver() -> None:
    done = _run(
        """
        import os
        os.environ["SDL_VIDEODRIVER"] = "dummy"
    """,
        _SCENE_CODE,
        """
        import time
        import pygame
        r = Renderer(ws, "human", render_fps=20)
        t0 = time.perf_counter()
        outs = [r.render(scene) for _ in range(5)]
        elapsed = time.perf_counter() - t0
        assert outs == [None] * 5
        assert pygame.display.get_init()
        assert pygame.display.get_surface().get_size() == r.size_px
        r.close()
        assert not pygame.display.get_init()
        r.close()
        print(f"{elapsed:.3f}")
    """,
    )
    assert done.returncode == 0, done.stderr
    assert float(done.stdout) >= 4 / 20 * 0.9  # throttled by the clock at render_fps


def test_start_marker_follows_the_scene(renderer: Renderer) -> None:
    here = _rgb(renderer, _scene())
    moved = _rgb(renderer, dataclasses.replace(_scene(), start_xy=(3.5, 6.5)))
    assert _pixel(renderer, here, (1.5, 1.5)) == render._START
    assert _pixel(renderer, moved, (1.5, 1.5)) == render._FLOOR
    assert _pixel(renderer, moved, (3.5, 6.5)) == render._START
    assert np.array_equal(_rgb(renderer, _scene()), here)  # and back again
