"""Obstacle shapes of a city (ENU metres): axis-aligned boxes, oriented boxes, triangle meshes.

Plain values: the scenario loader makes them, :mod:`protocol.obstacles` turns
them into collision objects, the simulator's world and the map pictures draw
on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Box:
    """Axis-aligned solid box from ``min_m`` to ``min_m + size_m`` (ENU m)."""

    min_m: tuple[float, float, float]
    size_m: tuple[float, float, float]

    @property
    def max_m(self) -> tuple[float, float, float]:
        return tuple(a + b for a, b in zip(self.min_m, self.size_m, strict=True))


@dataclass(frozen=True)
class OrientedBox:
    """Solid box of ``size_m`` centred at ``center_m``, rotated by roll/pitch/yaw (deg, ZYX)."""

    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MeshObstacle:
    """A triangle mesh (OBJ/STL) in metres, scaled then shifted by ``offset_m``."""

    path: Path
    scale: float = 1.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class BuildingMesh:
    """One building of an imported city (``gcs city import``): a triangle mesh in ENU metres.

    ``source_id`` is the building's id in the file it came from (a CityJSON
    key, a CityGML ``gml:id``, ``way/123`` in OpenStreetMap), so errors name
    a building as the city's owner knows it. ``closed`` says the mesh is a
    watertight solid: only then can a point be *inside* it
    (:func:`protocol.mesh_solid.points_inside`). Compared by identity: the
    arrays are views into the city file's arrays.
    """

    source_id: str
    vertices_m: np.ndarray
    """(n, 3) float, ENU metres."""
    triangles: np.ndarray
    """(k, 3) int indices into ``vertices_m``."""
    closed: bool = True

    @property
    def min_m(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.vertices_m.min(axis=0))

    @property
    def max_m(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.vertices_m.max(axis=0))


Obstacle = Box | OrientedBox | MeshObstacle | BuildingMesh


def _fmt(p) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in p) + ")"


def describe_obstacle(o: Obstacle, index: int | None = None) -> str:
    """A name for an obstacle in an error message: a building by its source id, a box by its extent."""
    if isinstance(o, BuildingMesh):
        return f"building {o.source_id}"
    if isinstance(o, MeshObstacle):
        return f"mesh {o.path.name}" + (f" (obstacle #{index})" if index is not None else "")
    tag = f"#{index} " if index is not None else ""
    if isinstance(o, Box):
        return f"box {tag}(min {_fmt(o.min_m)}, size {_fmt(o.size_m)})"
    return f"oriented box {tag}(centre {_fmt(o.center_m)}, size {_fmt(o.size_m)})"


def extend_to_ground(o: Obstacle) -> Obstacle:
    """Make an axis-aligned box solid down to z = 0 (the city README's rule)."""
    if isinstance(o, Box) and o.min_m[2] > 0:
        top = o.min_m[2] + o.size_m[2]
        return Box((o.min_m[0], o.min_m[1], 0.0), (o.size_m[0], o.size_m[1], top))
    return o


__all__ = ["Box", "BuildingMesh", "MeshObstacle", "Obstacle", "OrientedBox", "describe_obstacle",
           "extend_to_ground"]
