"""Obstacle shapes of a city (ENU metres): axis-aligned boxes, oriented boxes, triangle meshes.

Plain values: the scenario loader makes them, :mod:`protocol.obstacles` turns
them into collision objects, the simulator's world and the map pictures draw
on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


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


Obstacle = Box | OrientedBox | MeshObstacle


def extend_to_ground(o: Obstacle) -> Obstacle:
    """Make an axis-aligned box solid down to z = 0 (the city README's rule)."""
    if isinstance(o, Box) and o.min_m[2] > 0:
        top = o.min_m[2] + o.size_m[2]
        return Box((o.min_m[0], o.min_m[1], 0.0), (o.size_m[0], o.size_m[1], top))
    return o


__all__ = ["Box", "MeshObstacle", "Obstacle", "OrientedBox", "extend_to_ground"]
