"""How long a flight takes and what energy it costs: the one model both processes predict with.

The ground station predicts each leg before upload (``gcs.mission.builder``)
and the vehicle's commander predicts its way home when a return starts
(``autopilot.commander``); both fly the same guidance limits, so they share
this model instead of two copies that could drift apart. The physics and its
constants are ``protocol.airframe``'s (docs/PHYSICS.md).

Time: a straight path segment takes ``max(L / v_cruise, dz_up / v_climb,
dz_down / v_descent)`` (the guidance caps the vertical speed on sloped
segments), a takeoff climbs at ``climb_speed_mps``, a landing descends at
``land_speed_mps`` and its last ``land_slow_height_m`` at
``land_final_speed_mps``. On top of that, :meth:`predict` adds what the
guidance's speed profile costs: at each corner between path segments the
fillet speed ``v_c = min(v, sqrt(a_lat r))`` (``r`` the fillet radius for the
corner tolerance) is reached by braking and left by accelerating at
``accel_mps2``, ``(v - v_c)^2 / (a v)`` more than flying straight through; a
path flown from the hover after the takeoff accelerates (``v / (2 a)``), one
ending above the truck before the landing stops (half a balcony stop); the
ground station adds a measured ``stop_overhead_s`` per balcony.

Energy: each piece is flown at its steady ground velocity ``v`` in the
forecast wind ``w`` (air-relative ``v - w``) with the mass on board
(airframe + pack + parcels): thrust ``T = m g e_z + c (v - w)`` (weight and
linear drag), rotor shaft power ``4 kM w_r^3 (2 pi / 60)`` at ``w_r^2 = |T| /
(4 kF)`` plus the thrust's work on the air ``T . (v - w)`` (climb and
parasite power, as the simulator integrates it), electrical load = shaft /
drive efficiency + avionics, and the cells also give the ``I^2 R`` heat of
the pack's internal resistance at its nominal voltage. Accelerations are left
out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from protocol.airframe import (
    AVIONICS_POWER_W,
    DRAG_N_PER_MPS,
    DRIVE_EFFICIENCY,
    GRAVITY_MPS2,
    HUMMINGBIRD,
    STOCK_PACK,
    BatteryPack,
    pack_current_a,
    rotor_shaft_power_w,
    vehicle_mass_kg,
)

SEGMENT_KINDS = ("takeoff", "land", "path")
"""How a segment is flown: vertical climb, vertical landing, or followed at cruise speed."""


@dataclass(frozen=True)
class FlightModel:
    """Flight time and energy of the Hummingbird with its pack in the forecast wind.

    Speeds are the guidance's limits; :meth:`for_scenario` takes the pack and
    the wind from a scenario.
    """

    empty_mass_kg: float = vehicle_mass_kg(STOCK_PACK)
    """Airframe + pack, no parcel."""
    pack: BatteryPack = STOCK_PACK
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Forecast steady wind, ENU (turbulence averages out of the mean power)."""
    drag_n_per_mps: float = DRAG_N_PER_MPS
    drive_efficiency: float = DRIVE_EFFICIENCY
    """Shaft power / electrical power (motor and ESC)."""
    avionics_power_w: float = AVIONICS_POWER_W
    climb_speed_mps: float = 2.5
    """Vertical speed limit climbing: NAV_TAKEOFF and sloped path segments (WPNAV_SPEED_UP)."""
    descent_speed_mps: float = 1.5
    """Vertical speed limit descending on path segments (the guidance's descent limit)."""
    land_speed_mps: float = 1.5
    """NAV_LAND descent down to ``land_slow_height_m`` (WPNAV_SPEED_DN), then the final speed."""
    land_final_speed_mps: float = 0.5
    land_slow_height_m: float = 5.0
    stop_overhead_s: float = 8.0
    """Extra time of a stop at a balcony over flying through it (measured on the SITL)."""
    accel_mps2: float = 2.5
    """The guidance's along-path acceleration and braking."""
    lateral_accel_mps2: float = 3.0
    """The guidance's centripetal acceleration on corner fillets."""
    corner_tolerance_m: float = 0.4
    """The guidance's largest distance of a fillet from the planned lines."""

    def __post_init__(self) -> None:
        for name in ("empty_mass_kg", "drive_efficiency", "climb_speed_mps", "descent_speed_mps",
                     "land_speed_mps", "land_final_speed_mps"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"FlightModel.{name} = {v!r}: must be a positive number")

    @classmethod
    def for_scenario(cls, scenario, wind=None) -> FlightModel:
        """The scenario's pack and forecast wind (``wind``, a ``protocol.scenario.Wind``, overrides)."""
        w = scenario.wind if wind is None else wind
        return cls(empty_mass_kg=scenario.empty_mass_kg, pack=scenario.battery,
                   wind_mps=tuple(float(v) for v in w.velocity_mps))

    # -- time -------------------------------------------------------------------

    def path_segment_time_s(self, a_m, b_m, cruise_speed_mps: float) -> float:
        """A straight segment followed at cruise speed, vertical speed within the limits."""
        d = np.asarray(b_m, float) - np.asarray(a_m, float)
        dz = float(d[2])
        return max(float(np.linalg.norm(d)) / max(cruise_speed_mps, 0.1), dz / self.climb_speed_mps,
                   -dz / self.descent_speed_mps)

    def takeoff_time_s(self, height_m: float) -> float:
        return abs(height_m) / self.climb_speed_mps

    def landing_time_s(self, height_m: float) -> float:
        """Vertical descent of ``height_m``: the last ``land_slow_height_m`` at the final speed."""
        h = max(0.0, abs(height_m))
        slow = min(h, self.land_slow_height_m)
        return (h - slow) / self.land_speed_mps + slow / self.land_final_speed_mps

    def _pieces(self, a_m, b_m, kind: str, cruise_speed_mps: float) -> list[tuple[float, np.ndarray]]:
        """(duration s, ground velocity) of the steady pieces one segment is flown in."""
        d = np.asarray(b_m, float) - np.asarray(a_m, float)
        if kind == "takeoff":
            return [(self.takeoff_time_s(float(d[2])),
                     np.array([0.0, 0.0, math.copysign(self.climb_speed_mps, float(d[2]))]))]
        if kind == "land":
            h = abs(float(d[2]))
            slow = min(h, self.land_slow_height_m)
            return [((h - slow) / self.land_speed_mps, np.array([0.0, 0.0, -self.land_speed_mps])),
                    (slow / self.land_final_speed_mps, np.array([0.0, 0.0, -self.land_final_speed_mps]))]
        if kind == "path":
            t = self.path_segment_time_s(a_m, b_m, cruise_speed_mps)
            return [(t, d / t if t > 0 else np.zeros(3))]
        raise ValueError(f"segment kind {kind!r}: expected one of {', '.join(SEGMENT_KINDS)}")

    def segment_time_s(self, a_m, b_m, kind: str, cruise_speed_mps: float) -> float:
        """Time of one straight segment; ``kind`` is one of :data:`SEGMENT_KINDS`."""
        return sum(t for t, _ in self._pieces(a_m, b_m, kind, cruise_speed_mps))

    def path_time_s(self, points_m: Sequence[Sequence[float]], cruise_speed_mps: float) -> float:
        """A polyline followed at cruise speed (every segment a "path" segment)."""
        pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
        return sum(self.path_segment_time_s(a, b, cruise_speed_mps) for a, b in zip(pts[:-1], pts[1:],
                                                                                      strict=True))

    # -- energy -----------------------------------------------------------------

    def power_w(self, mass_kg: float, velocity_mps=(0.0, 0.0, 0.0)) -> float:
        """Power drawn from the cells in steady flight at ground velocity ``velocity_mps``."""
        air = np.asarray(velocity_mps, float) - np.asarray(self.wind_mps, float)
        thrust = np.array([0.0, 0.0, mass_kg * GRAVITY_MPS2]) + self.drag_n_per_mps * air
        shaft = max(0.0, rotor_shaft_power_w(float(np.linalg.norm(thrust)), HUMMINGBIRD)
                    + float(thrust @ air))
        load = shaft / self.drive_efficiency + self.avionics_power_w
        i = pack_current_a(load, self.pack.nominal_voltage_v, self.pack.internal_resistance_ohm)
        return load + i * i * self.pack.internal_resistance_ohm

    def hover_power_w(self, mass_kg: float | None = None) -> float:
        """Power drawn hovering (in the forecast wind) at ``mass_kg`` (default: no parcel)."""
        return self.power_w(self.empty_mass_kg if mass_kg is None else mass_kg)

    def corner_time_s(self, a_m, b_m, c_m, speed_mps: float) -> float:
        """What slowing for the fillet at ``b_m`` (A -> B -> C) costs over flying straight through."""
        a, b, c = (np.asarray(p, float) for p in (a_m, b_m, c_m))
        u1, u2 = b - a, c - b
        l1, l2 = float(np.linalg.norm(u1)), float(np.linalg.norm(u2))
        if l1 < 1e-6 or l2 < 1e-6 or speed_mps <= 0:
            return 0.0
        turn = math.acos(max(-1.0, min(1.0, float(u1 @ u2) / (l1 * l2))))
        if turn < 1e-3:
            return 0.0
        half = 0.5 * min(turn, math.pi - 1e-6)
        r = min(self.corner_tolerance_m / (1.0 - math.cos(half)), 0.5 * min(l1, l2) / math.tan(half))
        v_c = min(speed_mps, math.sqrt(self.lateral_accel_mps2 * r))
        return (speed_mps - v_c) ** 2 / (self.accel_mps2 * speed_mps)

    def predict(self, polyline_m: np.ndarray, kinds: Sequence[str], cruise_speed_mps: float,
                hold_s: float = 0.0, payload_kg: float = 0.0) -> tuple[float, float]:
        """(time_s, energy_wh) to fly a polyline (segment kinds as above) carrying ``payload_kg``
        and hold at its end (speed-profile costs as in the module docstring, at hover power)."""
        m = self.empty_mass_kg + payload_kg
        hover_w = self.power_w(m)
        t = hold_s
        e_j = hover_w * hold_s
        pts = np.asarray(polyline_m, float)
        kinds = list(kinds)
        for i, (a, b, kind) in enumerate(zip(pts[:-1], pts[1:], kinds, strict=True)):
            for dt, v in self._pieces(a, b, kind, cruise_speed_mps):
                t += dt
                e_j += self.power_w(m, v) * dt
            if kind != "path":
                continue
            speed = float(np.linalg.norm(b - a)) / max(self.path_segment_time_s(a, b, cruise_speed_mps), 1e-9)
            extra = 0.0
            if i > 0 and kinds[i - 1] == "takeoff":
                extra += speed / (2.0 * self.accel_mps2)
            if i + 1 < len(kinds) and kinds[i + 1] == "path":
                c = pts[i + 2]
                nxt = float(np.linalg.norm(c - b)) / max(self.path_segment_time_s(b, c, cruise_speed_mps),
                                                          1e-9)
                extra += self.corner_time_s(a, b, c, min(speed, nxt))
            elif i + 1 < len(kinds) and kinds[i + 1] == "land":
                extra += 0.5 * self.stop_overhead_s
            t += extra
            e_j += hover_w * extra
        return t, e_j / 3600.0


__all__ = ["FlightModel", "SEGMENT_KINDS"]
