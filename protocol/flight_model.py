"""How long a flight takes and what energy it costs: the one model both processes predict with.

The ground station predicts each leg before upload (``gcs.mission_builder``)
and the vehicle's commander predicts its way home when a return starts
(``autopilot.commander``); both fly the same guidance limits, so they share
this model instead of two copies that could drift apart.

Time: a straight path segment takes ``max(L / v_cruise, dz_up / v_climb,
dz_down / v_descent)`` (the guidance caps the vertical speed on sloped
segments), a takeoff climbs at ``climb_speed_mps``, a landing descends at
``land_speed_mps`` and its last ``land_slow_height_m`` at
``land_final_speed_mps``. Corner slow-downs are left out (the ground station
adds a measured overhead per stop).

Energy: hover power of the rotor model for the whole time, plus the potential
energy of every climb divided by the drive efficiency. Hover power per rotor:
thrust ``T = m g / 4``, rotor speed ``w^2 = T / k_F``, shaft power
``k_M w^2 * w``; electrical power = 4 * shaft / efficiency + avionics. Drag is
left out (at 10 m/s the body drag is small against hover).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from protocol.airframe import GRAVITY_MPS2, HUMMINGBIRD

SEGMENT_KINDS = ("takeoff", "land", "path")
"""How a segment is flown: vertical climb, vertical landing, or followed at cruise speed."""


@dataclass(frozen=True)
class FlightModel:
    """Flight-time and hover-energy model of the Hummingbird; speeds are the guidance's limits."""

    mass_kg: float = HUMMINGBIRD.mass_kg
    thrust_coeff_n_per_rpm2: float = HUMMINGBIRD.k_force_n_per_rpm2
    """k_F: rotor thrust = k_F * w^2, w in rpm."""
    moment_coeff_nm_per_rpm2: float = HUMMINGBIRD.k_moment_nm_per_rpm2
    """k_M: rotor drag torque = k_M * w^2."""
    drive_efficiency: float = 0.70
    """Shaft power / electrical power (motor and ESC); matches the simulator's battery model."""
    avionics_power_w: float = 5.0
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

    def __post_init__(self) -> None:
        for name in ("mass_kg", "thrust_coeff_n_per_rpm2", "moment_coeff_nm_per_rpm2", "drive_efficiency",
                     "climb_speed_mps", "descent_speed_mps", "land_speed_mps", "land_final_speed_mps"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"FlightModel.{name} = {v!r}: must be a positive number")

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

    def segment_time_s(self, a_m, b_m, kind: str, cruise_speed_mps: float) -> float:
        """Time of one straight segment; ``kind`` is one of :data:`SEGMENT_KINDS`."""
        if kind == "takeoff":
            return self.takeoff_time_s(float(b_m[2]) - float(a_m[2]))
        if kind == "land":
            return self.landing_time_s(float(b_m[2]) - float(a_m[2]))
        if kind == "path":
            return self.path_segment_time_s(a_m, b_m, cruise_speed_mps)
        raise ValueError(f"segment kind {kind!r}: expected one of {', '.join(SEGMENT_KINDS)}")

    def path_time_s(self, points_m: Sequence[Sequence[float]], cruise_speed_mps: float) -> float:
        """A polyline followed at cruise speed (every segment a "path" segment)."""
        pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
        return sum(self.path_segment_time_s(a, b, cruise_speed_mps) for a, b in zip(pts[:-1], pts[1:],
                                                                                      strict=True))

    # -- energy -----------------------------------------------------------------

    def hover_power_w(self) -> float:
        thrust_n = self.mass_kg * GRAVITY_MPS2 / 4.0
        w2_rpm2 = thrust_n / self.thrust_coeff_n_per_rpm2
        omega_radps = math.sqrt(w2_rpm2) * 2.0 * math.pi / 60.0
        shaft_w = self.moment_coeff_nm_per_rpm2 * w2_rpm2 * omega_radps
        return 4.0 * shaft_w / self.drive_efficiency + self.avionics_power_w

    def predict(self, polyline_m: np.ndarray, kinds: Sequence[str], cruise_speed_mps: float,
                hold_s: float = 0.0) -> tuple[float, float]:
        """(time_s, energy_wh) to fly a polyline (segment kinds as above) and hold at its end."""
        t = hold_s
        climb_j = 0.0
        for a, b, kind in zip(polyline_m[:-1], polyline_m[1:], kinds, strict=True):
            t += self.segment_time_s(a, b, kind, cruise_speed_mps)
            climb_j += self.mass_kg * GRAVITY_MPS2 * max(0.0, float(b[2] - a[2])) / self.drive_efficiency
        return t, (self.hover_power_w() * t + climb_j) / 3600.0


__all__ = ["FlightModel", "SEGMENT_KINDS"]
