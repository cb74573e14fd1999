"""The vehicle's own wind estimate, from the drag its thrust balances (what WIND reports).

A multirotor tilts its thrust against the drag of the air moving past it and
against its own acceleration: horizontally ``T_xy - c (v - w)_xy = m a_xy``
(linear drag ``c`` of ``protocol.airframe``), so ``w = v - (T_xy - m a_xy) / c``
with the thrust the controller commands along the estimated body z axis and
the acceleration from the estimated velocity's change. PX4 estimates wind
from the same balance (its multirotor drag fusion). What is left of gusts and
noise is averaged by a first-order low-pass (``tau_s``) that starts as a
running mean (gain 1/n until that is below the low-pass's), so a short flight
is not reported as calmer than it was while the filter fills. Only flight
counts. Pure logic.
"""

from __future__ import annotations

import math

import numpy as np

from protocol.airframe import DRAG_N_PER_MPS


class WindEstimator:
    def __init__(self, drag_n_per_mps: float = DRAG_N_PER_MPS, tau_s: float = 10.0):
        self.drag_n_per_mps = drag_n_per_mps
        self.tau_s = tau_s
        self._en: tuple[float, float] | None = None  # floats: updated at the 50 Hz navigation rate
        self._n = 0
        self._v_prev: tuple[float, float] | None = None
        self._a_dt: tuple[float, float] = (math.nan, 0.0)  # (dt_s, its filter gain)

    @property
    def wind_mps(self) -> np.ndarray | None:
        """Horizontal wind estimate (east, north), m/s; None before any flight."""
        return None if self._en is None else np.array(self._en)

    def update(self, dt_s: float, velocity_mps, quaternion, thrust_n: float, mass_kg: float) -> None:
        """One flying step: estimated velocity and attitude, the commanded total thrust, the mass."""
        w, x, y, z = float(quaternion[0]), float(quaternion[1]), float(quaternion[2]), float(quaternion[3])
        ve, vn = float(velocity_mps[0]), float(velocity_mps[1])
        prev, self._v_prev = self._v_prev, (ve, vn)
        if prev is None or not dt_s > 0:
            return  # the acceleration needs two velocities
        # horizontal force not spent on accelerating the vehicle: the drag's
        fe = thrust_n * 2.0 * (x * z + w * y) - mass_kg * (ve - prev[0]) / dt_s
        fn = thrust_n * 2.0 * (y * z - w * x) - mass_kg * (vn - prev[1]) / dt_s
        se = ve - fe / self.drag_n_per_mps
        sn = vn - fn / self.drag_n_per_mps
        self._n += 1
        if self._en is None:
            self._en = (se, sn)
            return
        if self._a_dt[0] != dt_s:
            self._a_dt = (dt_s, 1.0 - math.exp(-dt_s / self.tau_s))
        a = max(self._a_dt[1], 1.0 / self._n)
        we, wn = self._en
        self._en = (we + a * (se - we), wn + a * (sn - wn))

    def landed(self) -> None:
        """On the ground: the next flight's accelerations start from its own velocities."""
        self._v_prev = None

    def speed_and_from_deg(self) -> tuple[float, float] | None:
        """(speed m/s, direction it blows from, degrees clockwise from north) as WIND carries it."""
        if self._en is None:
            return None
        e, n = self._en
        return math.hypot(e, n), math.degrees(math.atan2(-e, -n)) % 360.0
