"""pygame rendering of a navigation scene, and the overlay hook.

The env hands a :class:`Scene` (plain numbers and arrays) to a :class:`Renderer`, which
draws the workspace, the robot, its trail and its sensor rays, then calls each *overlay*
in order. An overlay is any ``Callable[[Canvas], None]``; it draws in world coordinates
(metres) through the :class:`Canvas` methods, so a policy can show its own state (a
certainty grid, virtual obstacles, force vectors) without the env knowing about policies
and without the policy importing pygame::

    def show_target(canvas: Canvas) -> None:
        canvas.circle((3.0, 4.0), 0.3, (0, 158, 115, 90))       # translucent disc
        canvas.arrow((3.0, 4.0), (1.0, 0.5), (204, 121, 167))   # a 1.1 m force vector

    frame = renderer.render(scene, overlays=[show_target])

pygame is imported only when a frame is drawn, so ``import hvff_gym`` never pulls it in.
``rgb_array`` draws on an off-screen ``pygame.Surface`` and needs no display; only
``human`` opens a window.
"""

from hvff_gym.render.canvas import Canvas, Color, Overlay, PointLike
from hvff_gym.render.renderer import Renderer, Scene

__all__ = ["Canvas", "Color", "Overlay", "PointLike", "Renderer", "Scene"]
