"""What the autopilot knows of the place it flies: geographic origin, truck pad, fence, city map.

A real vehicle is told these (home, the landing pad's size, the geofence, the
map it plans returns on); the SITL derives them from the scenario file once,
with :meth:`Site.from_scenario`, and the autopilot never sees the scenario
itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.smart_rtl import ReturnMap
from protocol.geodesy import GeoOrigin
from protocol.scenario import Bounds, Scenario


@dataclass(frozen=True)
class Site:
    origin: GeoOrigin
    truck_m: np.ndarray
    """Centre of the truck's pad top (ENU m): the launch and landing point."""
    pad_half_m: tuple[float, float]
    """Half the pad's size along x and y."""
    bounds: Bounds
    """The geofence (and the ceiling)."""
    return_map: ReturnMap | None = None
    """The city as obstacles, for shortcutting returns (None: returns fly the trail as recorded)."""

    @classmethod
    def from_scenario(cls, scenario: Scenario, with_map: bool = True) -> Site:
        truck = scenario.truck
        return cls(scenario.home, np.array(truck.position_m, dtype=float),
                   (truck.pad_size_m[0] / 2, truck.pad_size_m[1] / 2), scenario.bounds,
                   ReturnMap.from_scenario(scenario) if with_map else None)

    def ground_z_at(self, p: np.ndarray) -> float:
        """The ground the autopilot knows: the truck pad's top over the pad, else z = 0."""
        dx, dy = abs(p[0] - self.truck_m[0]), abs(p[1] - self.truck_m[1])
        if dx <= self.pad_half_m[0] and dy <= self.pad_half_m[1]:
            return float(self.truck_m[2])
        return 0.0


__all__ = ["Site"]
