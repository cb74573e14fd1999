"""The vehicle's wind estimate (WIND) from the thrust-drag-acceleration balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.wind_estimator import WindEstimator
from protocol.airframe import DRAG_N_PER_MPS, GRAVITY_MPS2

MASS_KG = 0.6
DT_S = 0.02


def _balance(v_mps, a_mps2, wind_mps):
    """(thrust N, attitude quaternion) a vehicle needs for acceleration ``a`` at velocity ``v``
    in wind ``wind`` (ENU, 3-vectors): m a = T z_body - c (v - w) - m g."""
    f = MASS_KG * np.asarray(a_mps2) + DRAG_N_PER_MPS * (np.asarray(v_mps) - np.asarray(wind_mps))
    f = f + (0.0, 0.0, MASS_KG * GRAVITY_MPS2)
    thrust = float(np.linalg.norm(f))
    z = f / thrust
    # the rotation taking body z (0, 0, 1) onto z, about the axis (0,0,1) x z
    axis = np.cross((0.0, 0.0, 1.0), z)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(z[2]))
    if s < 1e-12:
        return thrust, np.array([1.0, 0.0, 0.0, 0.0])
    axis /= s
    return thrust, np.array([math.cos(angle / 2), *(math.sin(angle / 2) * axis)])


@pytest.mark.parametrize("wind", [(4.0, 0.0), (-2.0, 3.0)])
def test_an_accelerating_vehicle_still_reads_the_wind(wind):
    """Speeding up from rest at 1 m/s^2 for 8 s, then cruising: the estimate holds the wind."""
    est = WindEstimator()
    w3 = (*wind, 0.0)
    for k in range(int(12.0 / DT_S)):
        t = k * DT_S
        a = (1.0, 0.5, 0.0) if t < 8.0 else (0.0, 0.0, 0.0)
        v = (min(t, 8.0) * 1.0, min(t, 8.0) * 0.5, 0.0)
        thrust, q = _balance(v, a, w3)
        est.update(DT_S, v, q, thrust, MASS_KG)
        if t > 1.0:
            assert np.allclose(est.wind_mps, wind, atol=0.05), (t, est.wind_mps)


def test_a_short_flight_is_not_reported_calmer_than_it_was():
    """Liftoff (0.5 s held level on the pad: it reads still air), then 4.5 s of hover in a
    5 m/s wind: the estimate is the samples' mean (4.5 m/s), not a 10 s low-pass still
    filling from the pad's zero (~1.8 m/s)."""
    est = WindEstimator(tau_s=10.0)
    weight = MASS_KG * GRAVITY_MPS2
    for _ in range(int(0.5 / DT_S)):
        est.update(DT_S, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), weight, MASS_KG)
    thrust, q = _balance((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 5.0, 0.0))
    for _ in range(int(4.5 / DT_S)):
        est.update(DT_S, (0.0, 0.0, 0.0), q, thrust, MASS_KG)
    speed, from_deg = est.speed_and_from_deg()
    assert speed == pytest.approx(5.0 * 4.5 / 5.0, abs=0.05)
    assert from_deg == pytest.approx(180.0, abs=1e-3)  # blowing north: from the south
