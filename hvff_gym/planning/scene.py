"""The one input of every planning function: plain geometry of a walled field.

A :class:`Scene` is what planning needs to know and nothing more: the field size, the
obstacle polygons and the robot radius. It is frozen and hashable, so it serves as an
``functools.lru_cache`` key: build it once (``Workspace.scene()``, ``KnownMap.scene()``) and
every cached grid, search and region built from it is shared.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from shapely.geometry import Polygon

Point2 = tuple[float, float]
"""A point ``(x, y)`` [m]."""


@dataclass(frozen=True)
class Scene:
    """A walled rectangular field with polygonal obstacles and a disc robot.

    Attributes:
        size_m: Field size ``(W, H)`` [m]; the rectangle ``[0, W] x [0, H]`` is walled.
        obstacles: The obstacles a planner may see (e.g. the known ones only).
        robot_radius_m: Robot radius [m].
        source: Where the scene came from (a workspace file, ``"<known map of X>"``), for
            error messages only; it takes no part in equality or hashing.

    Raises:
        ValueError: for a size or radius that is not a finite number > 0, or an obstacle
            that is not a shapely ``Polygon``.
    """

    size_m: tuple[float, float]
    obstacles: tuple[Polygon, ...]
    robot_radius_m: float
    source: str = field(default="<scene>", compare=False)

    def __post_init__(self) -> None:
        w, h = (float(v) for v in self.size_m)
        if not (w > 0.0 and h > 0.0 and math.isfinite(w) and math.isfinite(h)):
            raise ValueError(
                f"{self.source}: Scene.size_m must be two finite numbers > 0, got {self.size_m!r}"
            )
        r = float(self.robot_radius_m)
        if not (r > 0.0 and math.isfinite(r)):
            raise ValueError(
                f"{self.source}: Scene.robot_radius_m must be a finite number "
                f"> 0, got {self.robot_radius_m!r}"
            )
        obstacles = tuple(self.obstacles)
        for k, poly in enumerate(obstacles):
            if not isinstance(poly, Polygon):
                raise ValueError(
                    f"{self.source}: Scene.obstacles[{k}] must be a shapely "
                    f"Polygon, got {type(poly).__name__}"
                )
        object.__setattr__(self, "size_m", (w, h))
        object.__setattr__(self, "robot_radius_m", r)
        object.__setattr__(self, "obstacles", obstacles)

    @classmethod
    def of(
        cls,
        size_m: tuple[float, float],
        obstacles: Iterable[Polygon],
        robot_radius_m: float,
        source: str = "<scene>",
    ) -> Scene:
        """A scene from any iterable of polygons."""
        return cls(
            size_m=size_m, obstacles=tuple(obstacles), robot_radius_m=robot_radius_m, source=source
        )

    def with_obstacles(self, obstacles: Iterable[Polygon]) -> Scene:
        """The same field and robot with other obstacles."""
        return Scene(self.size_m, tuple(obstacles), self.robot_radius_m, self.source)
