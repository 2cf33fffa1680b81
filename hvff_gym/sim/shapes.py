"""The pymunk pieces a world is built from: collision types, shape categories, the Space.

:class:`~hvff_gym.sim.world.World` builds a new Space at every reset from these (the module
notes there say why the robot is a disc driven through a control body and why walls and
obstacles are segments), and :class:`~hvff_gym.sim.shared_space.SharedSpace` builds its one
Space of N robots from the same pieces, so that the two differ in nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pymunk

from hvff_gym.sim.config import DriveConfig

ROBOT_COLLISION_TYPE = 1
"""pymunk collision type of the robot's shape."""
STATIC_COLLISION_TYPE = 2
"""pymunk collision type of walls and obstacles."""
MOVING_COLLISION_TYPE = 3
"""pymunk collision type of moving obstacles."""
ROBOT_CATEGORY = 0b01
"""ShapeFilter category bit of the robot (so range queries can skip it)."""
STATIC_CATEGORY = 0b10
"""ShapeFilter category bit of walls and obstacles."""
MOVING_CATEGORY = 0b100
"""ShapeFilter category bit of moving obstacles."""
# pymunk's stubs type these properties as overloaded methods; they are plain properties.
_SET_COLLISION_TYPE = cast(
    Callable[[pymunk.Shape, int], None], cast(property, pymunk.Shape.collision_type).fset
)
_SET_FILTER = cast(
    Callable[[pymunk.Shape, pymunk.ShapeFilter], None], cast(property, pymunk.Shape.filter).fset
)
_SET_FRICTION = cast(
    Callable[[pymunk.Shape, float], None], cast(property, pymunk.Shape.friction).fset
)


def new_space() -> pymunk.Space:
    """An empty pymunk ``Space`` as every world's: 20 solver iterations, 1 mm contact slop."""
    space = pymunk.Space()
    space.iterations = 20
    # Defaults are tuned for pixels; in metres they would allow 0.1 m of overlap.
    space.collision_slop = 0.001
    return space


def static_shapes(segments: np.ndarray) -> list[Any]:
    """A static body and a ``Segment`` shape for each of ``segments`` (``(M, 4)`` rows
    ``x0, y0, x1, y1`` [m]), not yet in a space: ``[body, *shapes]``.

    Built lean: the property setters called directly skip pymunk's per-attribute hook.
    """
    static = pymunk.Body(body_type=pymunk.Body.STATIC)
    static_filter = pymunk.ShapeFilter(categories=STATIC_CATEGORY)
    shapes: list[Any] = [static]
    for x0, y0, x1, y1 in segments.tolist():
        seg = pymunk.Segment(static, (x0, y0), (x1, y1), 0.0)
        _SET_COLLISION_TYPE(seg, STATIC_COLLISION_TYPE)
        _SET_FILTER(seg, static_filter)
        _SET_FRICTION(seg, 0.3)
        shapes.append(seg)
    return shapes


def add_robot(
    space: pymunk.Space, drive: DriveConfig, radius_m: float, mask: int
) -> tuple[pymunk.Body, pymunk.Circle, pymunk.Body]:
    """Add a robot at the origin, at rest, to ``space``: ``(body, shape, control body)``.

    A disc of ``radius_m`` [m] and ``drive.robot_mass_kg``, colliding with the shape
    categories in ``mask``, and the kinematic control body that drives it through a pivot
    and a gear joint of bounded force (see :mod:`hvff_gym.sim.world`).
    """
    mass = drive.robot_mass_kg
    body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0.0, radius_m))
    shape = pymunk.Circle(body, radius_m)
    shape.collision_type = ROBOT_COLLISION_TYPE
    shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=mask)
    shape.friction = 0.3
    shape.elasticity = 0.0
    control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
    pivot.max_bias = 0.0  # correct velocity only, never pull toward the control body
    pivot.max_force = drive.max_drive_force_n
    gear = pymunk.GearJoint(control, body, 0.0, 1.0)
    gear.max_bias = 0.0
    gear.max_force = drive.max_drive_torque_nm
    space.add(body, shape, control, pivot, gear)
    return body, shape, control


def place_robot(
    space: pymunk.Space,
    body: pymunk.Body,
    control: pymunk.Body,
    x_m: float,
    y_m: float,
    heading_rad: float,
) -> None:
    """Put a robot of :func:`add_robot` and its control body at the pose ``(x_m [m], y_m [m],
    heading_rad [rad])``, its shape reindexed there."""
    body.position = (x_m, y_m)
    body.angle = heading_rad
    control.position = (x_m, y_m)
    control.angle = heading_rad
    space.reindex_shapes_for_body(body)
