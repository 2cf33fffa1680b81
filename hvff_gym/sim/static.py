"""What a world derives from its scene's static geometry alone, built once and shared.

The segment table, the range sensor's bucket grid and the union of the obstacles depend on
the :class:`~hvff_gym.sim.scene.SimScene` (and the sensor's range) and on nothing an episode
changes, yet building them is the bulk of building a :class:`~hvff_gym.sim.world.World` on a
large workspace (the bucket grid of 10,000 edges takes about 1.5 s). :func:`static_geometry`
builds them once per scene and range and hands the same object to every world on an equal
scene: the N sub-envs of a vector env, a second ``gym.make`` of the same file, an env's
reset. Nothing here is ever written after it is built.

The pymunk ``Space`` is not here: it is rebuilt at every reset (determinism, as Gymnasium's
LunarLander), from static shapes each world keeps (a shape lives in one space at a time).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from hvff_gym.sim.scene import SimScene
from hvff_gym.sim.sensor import RayCaster, scene_segments

__all__ = ["StaticGeometry", "prepared_solid", "static_geometry"]


@dataclass(frozen=True, eq=False)
class StaticGeometry:
    """The static geometry of one scene, for one sensor range; shared, never written.

    Attributes:
        segments: Every wall and obstacle edge, ``(M, 4)`` rows ``x0, y0, x1, y1`` [m]
            (:func:`~hvff_gym.sim.sensor.scene_segments`).
        caster: The range sensor's bucketed segments (a
            :class:`~hvff_gym.sim.sensor.RayCaster`).
        solid_wkb: Every obstacle's polygon in one geometry, as WKB (exact doubles):
            :func:`prepared_solid` gives each world its own prepared copy, since GEOS does not
            promise that one prepared geometry may be queried from several threads.
    """

    segments: np.ndarray
    caster: RayCaster
    solid_wkb: bytes

    @classmethod
    def build(cls, scene: SimScene, max_range_m: float) -> StaticGeometry:
        """Build the static geometry of ``scene`` for a sensor of ``max_range_m`` [m]."""
        segments = scene_segments(scene)
        caster = RayCaster(segments, scene.size_m, max_range_m)
        solid = shapely.union_all([Polygon(v) for v in scene.obstacles])
        return cls(segments, caster, shapely.to_wkb(solid))


_CACHE: weakref.WeakKeyDictionary[SimScene, dict[float, StaticGeometry]] = (
    weakref.WeakKeyDictionary()
)
"""Built geometries by scene (by value: equal scenes share one) and range. An entry lives as
long as the scene it was first built for, which ``Workspace.sim_scene`` keeps on its
workspace: a procedural env's discarded workspaces take theirs along."""


def static_geometry(scene: SimScene, max_range_m: float) -> StaticGeometry:
    """The static geometry of ``scene`` for a sensor of ``max_range_m`` [m], built at the
    first call and shared by every later call with an equal scene and range."""
    try:
        by_range = _CACHE.get(scene)
    except TypeError:  # an unhashable hand-built SimScene (lists for tuples): not cached
        return StaticGeometry.build(scene, max_range_m)
    if by_range is None:
        by_range = _CACHE[scene] = {}
    geometry = by_range.get(max_range_m)
    if geometry is None:
        geometry = by_range[max_range_m] = StaticGeometry.build(scene, max_range_m)
    return geometry


def prepared_solid(geometry: StaticGeometry) -> Any:
    """A prepared copy of ``geometry``'s obstacle union, one per world, for point tests."""
    solid = shapely.from_wkb(geometry.solid_wkb)
    shapely.prepare(solid)
    return solid
