"""The air the simulated vehicle flies through: steady wind plus seeded turbulence.

Turbulence is the Dryden model's simplest documented form: each axis is a
first-order Gauss-Markov process (the Dryden longitudinal spectrum,
``Phi(Omega) = sigma**2 * 2 L / pi / (1 + (L Omega)**2)``) in space, frozen
and carried past the vehicle at its airspeed (Taylor's hypothesis), so its
correlation time is ``L / airspeed`` (a hovering vehicle in a 5 m/s wind sees
eddies of 200 m pass in 40 s). The lateral and vertical Dryden spectra are
second order; at these scales and sample rates the first-order form gives
the same variance and correlation length, which is what loads the vehicle.
Standard deviations: ``turbulence_mps`` on each horizontal axis and 0.7 of it
vertically (MIL-F-8785C low-altitude ratio around 100 m above ground).
The gusts are exact discrete updates, ``g <- a g + sigma sqrt(1 - a**2) n``
with ``a = exp(-airspeed dt / L)``, driven by their own seeded generator
(``Wind.seed``), so a flight's air is reproducible and independent of the
sensor noise seed.
"""

from __future__ import annotations

import math

import numpy as np

from protocol.scenario import Wind

VERTICAL_SIGMA_RATIO = 0.7
MIN_ADVECTION_MPS = 1.0
"""Eddies pass at least this fast (calm air still drifts)."""


class WindField:
    """Air velocity at the vehicle: ``update(dt_s, vehicle_velocity)`` returns ENU m/s."""

    def __init__(self, wind: Wind | None = None):
        self.wind = wind or Wind()
        self.mean_mps = self.wind.velocity_mps
        self._sigma = np.array([1.0, 1.0, VERTICAL_SIGMA_RATIO]) * self.wind.turbulence_mps
        self._rng = np.random.default_rng(self.wind.seed)
        # Start in the stationary distribution (the air was already moving).
        self._gust = self._sigma * self._rng.standard_normal(3)
        self.velocity_mps = self.mean_mps + self._gust

    @property
    def turbulent(self) -> bool:
        return self.wind.turbulence_mps > 0

    def update(self, dt_s: float, vehicle_velocity_mps) -> np.ndarray:
        """Advance the gusts by ``dt_s`` seen from a vehicle moving at ``vehicle_velocity_mps``."""
        if self.turbulent:
            v = vehicle_velocity_mps
            air = math.sqrt((v[0] - self.velocity_mps[0]) ** 2 + (v[1] - self.velocity_mps[1]) ** 2
                            + (v[2] - self.velocity_mps[2]) ** 2)
            a = math.exp(-max(air, MIN_ADVECTION_MPS) * dt_s / self.wind.turbulence_length_m)
            self._gust = a * self._gust + self._sigma * math.sqrt(1.0 - a * a) * self._rng.standard_normal(3)
            self.velocity_mps = self.mean_mps + self._gust
        return self.velocity_mps
