"""The vehicle's own wind estimate, from the drag its thrust balances (what WIND reports).

A multirotor holding a steady velocity tilts its thrust against the drag of
the air moving past it: horizontally ``T_xy = c (v - w)_xy`` (linear drag
``c`` of ``protocol.airframe``), so ``w = v - T_xy / c`` with the thrust
the controller commands along the estimated body z axis. PX4 estimates wind
from the same balance (its multirotor drag fusion). Accelerations and gusts
are averaged out by a first-order low-pass (``tau_s``); only flight counts.
Pure logic.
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
        self._a_dt: tuple[float, float] = (math.nan, 0.0)  # (dt_s, its filter gain)

    @property
    def wind_mps(self) -> np.ndarray | None:
        """Horizontal wind estimate (east, north), m/s; None before any flight."""
        return None if self._en is None else np.array(self._en)

    def update(self, dt_s: float, velocity_mps, quaternion, thrust_n: float) -> None:
        """One flying step: estimated velocity and attitude, the commanded total thrust."""
        w, x, y, z = float(quaternion[0]), float(quaternion[1]), float(quaternion[2]), float(quaternion[3])
        bx = 2.0 * (x * z + w * y)
        by = 2.0 * (y * z - w * x)
        se = float(velocity_mps[0]) - thrust_n * bx / self.drag_n_per_mps
        sn = float(velocity_mps[1]) - thrust_n * by / self.drag_n_per_mps
        if self._en is None:
            self._en = (se, sn)
        else:
            if self._a_dt[0] != dt_s:
                self._a_dt = (dt_s, 1.0 - math.exp(-dt_s / self.tau_s))
            a = self._a_dt[1]
            we, wn = self._en
            self._en = (we + a * (se - we), wn + a * (sn - wn))

    def speed_and_from_deg(self) -> tuple[float, float] | None:
        """(speed m/s, direction it blows from, degrees clockwise from north) as WIND carries it."""
        if self._en is None:
            return None
        e, n = self._en
        return math.hypot(e, n), math.degrees(math.atan2(-e, -n)) % 360.0
