"""The estimator's interface: start-up inputs, bad input, the error helper, no aliasing of its state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_trajectories import TRUCK_PAD_M, hover, run

from autopilot.estimator import Estimator, EstimatorParams, estimation_error
from autopilot.messages import Estimate, GpsSample, ImuSample
from protocol.airframe import GRAVITY_MPS2
from protocol.geodesy import GeoOrigin
from sitl.state import VehicleState


def _state(position, yaw_rad=0.0, velocity=(0.0, 0.0, 0.0)) -> VehicleState:
    q = np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])
    return VehicleState(
        0.0,
        np.asarray(position, float),
        np.asarray(velocity, float),
        q,
        np.zeros(3),
        np.zeros(4),
        np.array([0.0, 0.0, GRAVITY_MPS2]),
    )


def test_estimation_error_reports_known_offsets():
    truth = _state([1.0, 2.0, 3.0], yaw_rad=math.radians(170.0))
    est = _state([4.0, 6.0, 1.0], yaw_rad=math.radians(-170.0), velocity=(0.0, 0.5, 0.0))
    e = estimation_error(truth, est)
    assert e.position_m == pytest.approx(math.sqrt(9 + 16 + 4))
    assert e.horizontal_m == pytest.approx(5.0) and e.vertical_m == pytest.approx(2.0)
    assert e.velocity_mps == pytest.approx(0.5)
    # across +-180 deg: 20 deg, not 340
    assert math.degrees(e.attitude_rad) == pytest.approx(20.0)
    assert math.degrees(e.yaw_rad) == pytest.approx(20.0)


def test_before_start_up_the_estimate_is_flagged_and_inputs_are_checked():
    est = Estimator()
    e = est.estimate()
    assert not e.converged and not e.healthy and e.position_std_m >= 100.0
    est.update_imu(ImuSample(1.0, np.array([0.0, 0.0, GRAVITY_MPS2]), np.zeros(3)))
    est.update_imu(ImuSample(1.0, np.array([0.0, 0.0, GRAVITY_MPS2]), np.zeros(3)))  # a repeat is ignored
    with pytest.raises(ValueError, match="ImuSample.t_s"):
        est.update_imu(ImuSample(0.5, np.array([0.0, 0.0, GRAVITY_MPS2]), np.zeros(3)))
    # no fix / NaN positions never start or move the filter
    est.update_gps(GpsSample(1.0, np.full(3, np.nan), np.full(3, np.nan), fix_type=1))
    assert not est.initialized


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="filter_rate_hz"):
        EstimatorParams(filter_rate_hz=0.0)
    with pytest.raises(ValueError, match="gps_horizontal_noise_m"):
        EstimatorParams(gps_horizontal_noise_m=float("inf"))
    with pytest.raises(ValueError, match="origin"):
        Estimator().geodetic()


@pytest.mark.timeout(60)
def test_estimate_is_a_snapshot_and_converts_to_wgs84():
    origin = GeoOrigin(40.758, -73.9855, 0.0)
    rec, est, _ = run(hover(), 2.0, seed=6)
    est.origin = origin
    e = est.estimate()
    assert isinstance(e, Estimate) and e.converged
    keep = e.position_m.copy()
    e.position_m[:] = 0.0  # a consumer scribbling on its snapshot does not touch the filter
    g = est.geodetic()
    np.testing.assert_allclose(origin.to_enu(g.lat_deg, g.lon_deg, g.alt_m), keep, atol=1e-6)
    assert g.alt_m == pytest.approx(TRUCK_PAD_M[2], abs=0.3)
