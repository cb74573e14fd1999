"""The GPS sky over an imported city: which satellites a receiver sees, its DOP, its multipath.

Constellation (documented assumption): 30 GPS satellites in the 6 GPS
orbital planes inclined 55 deg, right ascensions 60 deg apart, 5 satellites a
plane 72 deg apart, adjacent planes phased 12 deg (a Walker 30/6/1 pattern:
the real constellation flies about 31 in the 6 planes, unevenly; GPS only,
no GLONASS / Galileo / BeiDou, so a multi-constellation receiver would see
2-3 times as many). Circular orbits of radius 26 560 km, period half a sidereal
day (43 082 s), the Earth turning under them; time 0 is an arbitrary epoch.

A satellite is *above the mask* when its elevation is at least
:data:`ELEVATION_MASK_DEG`, and *in view* when the straight line of sight
from the receiver towards it clears every building (an exact python-fcl
query: a 5 cm capsule 1.5 km long through the city's broad phase,
:meth:`protocol.obstacles.ObstacleSet.segment_free`). From the satellites in
view: the geometry matrix G (unit lines of sight in ENU and a clock column),
Q = (G^T G)^-1, HDOP = sqrt(Q_ee + Q_nn), VDOP = sqrt(Q_uu). No 3-D fix with
fewer than :data:`MIN_SATELLITES` in view or PDOP over :data:`MAX_PDOP`.

The receiver's error (what :class:`sitl.sensors.SensorSuite` adds): white
noise UERE x DOP (UERE = ``autopilot.messages.GPS_UERE_M``, so GPS_RAW_INT's HDOP
is this HDOP in open sky), plus a multipath error - reflections off the walls
that hide the sky - modelled as a slow Gauss-Markov error (time constant
:data:`MULTIPATH_TIME_CONSTANT_S`) whose 1 sigma per horizontal axis is
:data:`MULTIPATH_M_AT_HIDDEN_SKY` x the hidden fraction of the satellites
above the mask (half of it vertically). The sky is recomputed at
:data:`SKY_RATE_HZ` (or after the receiver moves more than
:data:`SKY_RECOMPUTE_M`): shading changes on the scale of metres, not of one
10 Hz fix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ORBIT_RADIUS_M = 26_560e3
ORBIT_PERIOD_S = 43_082.0
EARTH_RATE_RADPS = 7.2921151467e-5
EARTH_RADIUS_M = 6_371e3
PLANES = 6
PER_PLANE = 5
INCLINATION_DEG = 55.0
PHASE_STEP_DEG = 12.0
ELEVATION_MASK_DEG = 5.0
MIN_SATELLITES = 4
MAX_PDOP = 20.0
LINE_OF_SIGHT_M = 1500.0
MULTIPATH_M_AT_HIDDEN_SKY = 4.0
"""1-sigma multipath error per horizontal axis with every satellite above the mask hidden, m."""
MULTIPATH_TIME_CONSTANT_S = 5.0
SKY_RATE_HZ = 2.0
SKY_RECOMPUTE_M = 2.0


def satellite_directions_enu(lat_deg: float, lon_deg: float, t_s: float) -> np.ndarray:
    """Unit vectors (30, 3) from a receiver at ``lat_deg``, ``lon_deg`` to every satellite, ENU."""
    n = 2 * math.pi / ORBIT_PERIOD_S
    inc = math.radians(INCLINATION_DEG)
    out = np.empty((PLANES * PER_PLANE, 3))
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    rx = EARTH_RADIUS_M * np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon),
                                    math.sin(lat)])
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.array([-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)])
    up = rx / np.linalg.norm(rx)
    theta = EARTH_RATE_RADPS * t_s
    k = 0
    for p in range(PLANES):
        raan = math.radians(60.0 * p) - theta  # in the Earth-fixed frame
        for s in range(PER_PLANE):
            u = math.radians(360.0 / PER_PLANE * s + PHASE_STEP_DEG * p) + n * t_s
            x, y = math.cos(u), math.sin(u)
            pos = ORBIT_RADIUS_M * np.array([
                x * math.cos(raan) - y * math.cos(inc) * math.sin(raan),
                x * math.sin(raan) + y * math.cos(inc) * math.cos(raan),
                y * math.sin(inc),
            ])
            los = pos - rx
            los /= np.linalg.norm(los)
            out[k] = (los @ east, los @ north, los @ up)
            k += 1
    return out


def dops(directions: np.ndarray) -> tuple[float, float, float]:
    """(HDOP, VDOP, PDOP) of the unit lines of sight (n, 3) in ENU; inf with fewer than 4."""
    if len(directions) < 4:
        return math.inf, math.inf, math.inf
    g = np.column_stack([-directions, np.ones(len(directions))])
    try:
        q = np.linalg.inv(g.T @ g)
    except np.linalg.LinAlgError:
        return math.inf, math.inf, math.inf
    h, v = math.sqrt(max(q[0, 0] + q[1, 1], 0.0)), math.sqrt(max(q[2, 2], 0.0))
    return h, v, math.hypot(h, v)


@dataclass(frozen=True)
class SkyView:
    """What the receiver sees at one place and time."""

    above_mask: int
    in_view: int
    hdop: float
    vdop: float
    pdop: float

    @property
    def hidden_fraction(self) -> float:
        return 0.0 if self.above_mask == 0 else 1.0 - self.in_view / self.above_mask

    @property
    def has_fix(self) -> bool:
        return self.in_view >= MIN_SATELLITES and self.pdop <= MAX_PDOP


class CitySky:
    """Satellites in view over a city (module docstring), cached per :data:`SKY_RATE_HZ`."""

    def __init__(self, obstacle_set, lat_deg: float, lon_deg: float, epoch_s: float = 0.0):
        self.obstacles = obstacle_set
        self.lat_deg, self.lon_deg = float(lat_deg), float(lon_deg)
        self.epoch_s = float(epoch_s)
        self._last: tuple[float, np.ndarray, SkyView] | None = None
        self.computations = 0

    def view(self, position_m, t_s: float) -> SkyView:
        """The sky at ``position_m`` (ENU) at simulated time ``t_s`` (cached, see the docstring)."""
        p = np.asarray(position_m, dtype=float)
        if self._last is not None:
            t0, p0, v = self._last
            if t_s - t0 < 1.0 / SKY_RATE_HZ and float(np.linalg.norm(p - p0)) < SKY_RECOMPUTE_M:
                return v
        v = self.compute(p, t_s)
        self._last = (t_s, p.copy(), v)
        return v

    def compute(self, p: np.ndarray, t_s: float) -> SkyView:
        self.computations += 1
        dirs = satellite_directions_enu(self.lat_deg, self.lon_deg, self.epoch_s + t_s)
        up = dirs[dirs[:, 2] >= math.sin(math.radians(ELEVATION_MASK_DEG))]
        a = (float(p[0]), float(p[1]), float(p[2]))
        clear = [u for u in up if self.obstacles.segment_free(
            a, (a[0] + LINE_OF_SIGHT_M * u[0], a[1] + LINE_OF_SIGHT_M * u[1], a[2] + LINE_OF_SIGHT_M * u[2]),
            0.05)]
        h, v, pd = dops(np.array(clear).reshape(-1, 3))
        return SkyView(len(up), len(clear), h, v, pd)


__all__ = ["CitySky", "ELEVATION_MASK_DEG", "MAX_PDOP", "MIN_SATELLITES", "MULTIPATH_M_AT_HIDDEN_SKY",
           "SkyView", "dops", "satellite_directions_enu"]
