"""The world the vehicle flies in: the ground, the truck's pad, and the city's buildings.

Contact rules (the vehicle's reference point is its centre of mass; the
collision shape is a sphere of ``scenario.limits.vehicle_radius_m``):

* **Surfaces**: the ground z = 0 and the truck pad's top (over the pad
  footprint). The vehicle never sinks below the surface under it. Touching
  down levels it (yaw kept), stops it and makes it *landed*; a landed vehicle
  stays put until its thrust exceeds its weight.
* **Hard landing**: touching a surface faster than
  ``WorldParams.hard_landing_speed_mps`` (3 m/s down) is a crash.
* **Buildings**: a sphere touching any city obstacle is a crash, and so is
  hitting the side of the truck pad below its top. A crash freezes the
  vehicle where it hit (motors off) and records a :class:`CrashEvent`.

Cost: a numba broad phase measures the distance to every obstacle's
axis-aligned bounding box (exact for ``Box`` obstacles, conservative for
oriented boxes and meshes; ~0.5 us for the 68-box city) and then skips the
steps in which the vehicle cannot reach the nearest box even accelerating
flat out (:func:`steps_clear`, at most 0.5 s). Only when a box is within the
vehicle radius does the exact python-fcl test (the geometry of
:mod:`protocol.obstacles`) run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import fcl
import numpy as np
from numba import njit

from protocol.geometry import rpy_deg_to_matrix
from protocol.obstacles import load_mesh_triangles, to_fcl
from protocol.scenario import Box, BuildingMesh, MeshObstacle, Obstacle, OrientedBox, Scenario
from sitl.dynamics import IX_POS, IX_QUAT, IX_RATE, IX_VEL

# Contact kernel return codes.
CONTACT_NONE = 0
CONTACT_TOUCHDOWN = 1
CONTACT_HARD_LANDING = 2
CONTACT_PAD_SIDE = 3
CONTACT_BUILDING_CANDIDATE = 4

PAD_TOP_TOLERANCE_M = 0.05
"""Contact with the pad's box within this of its top is landing, not a crash."""


@dataclass(frozen=True)
class WorldParams:
    vehicle_radius_m: float = 0.3
    hard_landing_speed_mps: float = 3.0


@dataclass(frozen=True)
class CrashEvent:
    """The vehicle hit something; it is frozen at ``position_m`` with motors off."""

    t_s: float
    position_m: tuple[float, float, float]
    speed_mps: float
    kind: str
    """"building", "truck" (the side of the pad) or "ground" (hard landing)."""
    obstacle_index: int | None = None
    """Index into ``scenario.obstacles`` for a building crash."""
    obstacle: Obstacle | None = None

    def describe(self) -> str:
        x, y, z = self.position_m
        building = (f"building {self.obstacle.source_id}" if isinstance(self.obstacle, BuildingMesh)
                    else f"building #{self.obstacle_index}")
        what = {"building": building, "truck": "truck",
                "ground": "ground (hard landing)"}.get(self.kind, self.kind)
        return f"CRASH into {what} at ({x:.1f}, {y:.1f}, {z:.1f}) m, {self.speed_mps:.1f} m/s"


def obstacle_aabb(o: Obstacle) -> np.ndarray:
    """[xmin, ymin, zmin, xmax, ymax, zmax] of an obstacle."""
    if isinstance(o, Box):
        return np.array([*o.min_m, *o.max_m], dtype=float)
    if isinstance(o, OrientedBox):
        half = np.asarray(o.size_m, dtype=float) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        pts = corners @ rpy_deg_to_matrix(o.rpy_deg).T + np.asarray(o.center_m, dtype=float)
    elif isinstance(o, MeshObstacle):
        pts, _ = load_mesh_triangles(o)
    elif isinstance(o, BuildingMesh):
        pts = np.asarray(o.vertices_m, dtype=float)
    else:
        raise TypeError(f"unknown obstacle type {type(o).__name__}")
    return np.concatenate([pts.min(axis=0), pts.max(axis=0)])


@njit(cache=True)
def surface_height(pad, px, py):
    """Height of the surface under (px, py): the pad top over its footprint, else 0."""
    if pad[0] <= px <= pad[3] and pad[1] <= py <= pad[4]:
        return pad[5]
    return 0.0


@njit(cache=True)
def box_distance(b, px, py, pz):
    """Euclidean distance from a point to an AABB (0 inside)."""
    dx = max(b[0] - px, 0.0, px - b[3])
    dy = max(b[1] - py, 0.0, py - b[4])
    dz = max(b[2] - pz, 0.0, pz - b[5])
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def nearest_box(aabbs, px, py, pz):
    """(distance, index) of the nearest AABB; (inf, -1) when there are none."""
    best = np.inf
    idx = -1
    for i in range(aabbs.shape[0]):
        d = box_distance(aabbs[i], px, py, pz)
        if d < best:
            best = d
            idx = i
    return best, idx


SAFE_SPEED_MARGIN_MPS = 20.0
"""Speed the vehicle could gain within ``MAX_SKIP_STEPS`` steps: |a| <= T_max / m + g < 40 m/s^2
for the Hummingbird (thrust/weight 3), over 0.5 s."""
MAX_SKIP_STEPS = 250


@njit(cache=True)
def steps_clear(distance_m, radius_m, speed_mps, dt_s):
    """Physics steps the vehicle cannot reach a box ``distance_m`` away in (broad-phase skip)."""
    n = (distance_m - radius_m) / ((speed_mps + SAFE_SPEED_MARGIN_MPS) * dt_s) - 1.0
    return min(max(math.floor(n), 0.0), float(MAX_SKIP_STEPS))


@njit(cache=True)
def flight_contact(x, pad, aabbs, radius, hard_speed):
    """Contact check after a flying step; returns (code, obstacle index, nearest box distance).

    On touchdown the state is put on the surface, levelled (yaw kept) and
    stopped here; a crash is left to the caller to freeze.
    """
    px = x[IX_POS]
    py = x[IX_POS + 1]
    pz = x[IX_POS + 2]
    # Pad sides: the pad's box touched below its top.
    if box_distance(pad, px, py, pz) <= radius and pz < pad[5] - PAD_TOP_TOLERANCE_M:
        if not (pad[0] <= px <= pad[3] and pad[1] <= py <= pad[4]):
            return 3, -1, 0.0
    h = surface_height(pad, px, py)
    if pz <= h:
        if -x[IX_VEL + 2] > hard_speed:
            x[IX_POS + 2] = h
            return 2, -1, 0.0
        x[IX_POS + 2] = h
        for i in range(IX_VEL, IX_VEL + 3):
            x[i] = 0.0
        for i in range(IX_RATE, IX_RATE + 3):
            x[i] = 0.0
        # Level the attitude, keep the heading.
        qw = x[IX_QUAT]
        qx = x[IX_QUAT + 1]
        qy = x[IX_QUAT + 2]
        qz = x[IX_QUAT + 3]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        x[IX_QUAT] = math.cos(0.5 * yaw)
        x[IX_QUAT + 1] = 0.0
        x[IX_QUAT + 2] = 0.0
        x[IX_QUAT + 3] = math.sin(0.5 * yaw)
        return 1, -1, 0.0
    if aabbs.shape[0] == 0:
        return 0, -1, np.inf
    d, idx = nearest_box(aabbs, px, py, pz)
    if d <= radius:
        return 4, idx, d
    return 0, -1, d


class World:
    """Ground, truck pad and buildings of a scenario, with the contact rules above."""

    def __init__(self, scenario: Scenario, params: WorldParams | None = None):
        self.scenario = scenario
        self.params = params or WorldParams(vehicle_radius_m=scenario.limits.vehicle_radius_m)
        if not self.params.vehicle_radius_m > 0:
            raise ValueError(f"WorldParams.vehicle_radius_m = {self.params.vehicle_radius_m}: must be > 0")
        self.obstacles = tuple(scenario.obstacles)
        pad = scenario.truck.pad
        self.pad = np.array([*pad.min_m, *pad.max_m], dtype=float)
        self.aabbs = (np.array([obstacle_aabb(o) for o in self.obstacles])
                      if self.obstacles else np.zeros((0, 6)))
        self._fcl: dict[int, fcl.CollisionObject] = {}
        self._exact_boxes = np.array([isinstance(o, Box) for o in self.obstacles], dtype=bool)

    def surface_height_m(self, x: float, y: float) -> float:
        return float(surface_height(self.pad, float(x), float(y)))

    def touches_obstacle(self, position_m, index: int) -> bool:
        """Exact test: does the vehicle sphere at ``position_m`` touch obstacle ``index``?"""
        if self._exact_boxes[index]:
            b = self.aabbs[index]
            return bool(box_distance(b, *map(float, position_m)) <= self.params.vehicle_radius_m)
        obj = self._fcl.get(index)
        if obj is None:
            obj = self._fcl[index] = to_fcl(self.obstacles[index])
        probe = fcl.CollisionObject(fcl.Sphere(self.params.vehicle_radius_m),
                                    fcl.Transform(np.asarray(position_m, dtype=float)))
        req = fcl.CollisionRequest()
        res = fcl.CollisionResult()
        return fcl.collide(probe, obj, req, res) > 0

    def colliding_obstacle(self, position_m) -> int | None:
        """Index of an obstacle the vehicle sphere touches at ``position_m``, else None."""
        r = self.params.vehicle_radius_m
        px, py, pz = (float(v) for v in position_m)
        for i in range(len(self.obstacles)):
            if box_distance(self.aabbs[i], px, py, pz) <= r and self.touches_obstacle(position_m, i):
                return i
        return None
