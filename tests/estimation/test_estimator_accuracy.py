"""The estimator against analytic truth: bounded errors with noise, GPS loss and recovery,
convergence, latency compensation, compass heading correction.

Bounds are set from measurement (seed 1..3, default SensorParams) with ~3x margin:
measured position RMS ~0.05 m, velocity RMS ~0.03 m/s, attitude RMS 0.3-0.9 deg.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_trajectories import TRUCK_PAD_M, circle, hover, line, rms, run

from autopilot.estimator import EstimatorParams

TRAJECTORIES = {
    "hover_on_truck_pad": hover,
    "climbing_line_10mps": line,
    "circle_8mps_r30m": circle,
}


@pytest.mark.slow
@pytest.mark.timeout(60)
@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_errors_stay_bounded_with_sensor_noise(name):
    rec, est, _ = run(TRAJECTORIES[name](), 20.0, seed=1)
    w = rec.window(2.0, 20.0)
    assert rms(w["position_err_m"]) < 0.15
    assert w["position_err_m"].max() < 0.35
    assert rms(w["velocity_err_mps"]) < 0.1
    assert math.degrees(rms(w["attitude_err_rad"])) < 2.0
    assert math.degrees(w["attitude_err_rad"].max()) < 3.0
    # the filter's own position sigma is in the right range (not wildly over/under-confident)
    assert 0.02 < np.median(w["position_std_m"]) < 0.3
    assert w["converged"].all() and w["healthy"].all()


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_errors_stay_bounded_with_three_times_the_sensor_noise():
    rec, _, suite = run(circle(), 20.0, seed=2, noise_scale=3.0)
    w = rec.window(3.0, 20.0)
    assert rms(w["position_err_m"]) < 0.3
    assert math.degrees(rms(w["attitude_err_rad"])) < 3.0


@pytest.mark.slow
@pytest.mark.timeout(60)
@pytest.mark.parametrize("name", ["hover_on_truck_pad", "circle_8mps_r30m"])
def test_gps_loss_for_5s_degrades_then_recovers(name):
    t_loss, t_back = 10.0, 15.0
    rec, est, _ = run(TRAJECTORIES[name](), 20.0, seed=2, gps_outage=(t_loss, t_back))
    before = rec.window(3.0, t_loss)
    # fixes measured before t_loss still arrive (latency) and count for gps_timeout_s
    lost = rec.window(t_loss + 0.6, t_back)
    after = rec.window(t_back + 2.0, 20.0)
    assert before["healthy"].all() and rms(before["position_err_m"]) < 0.15
    # degraded: flagged unhealthy, the filter's sigma grows, the error grows but stays bounded
    assert not lost["healthy"].any()
    assert lost["position_std_m"][-1] > 4.0 * before["position_std_m"].max()
    assert lost["position_err_m"].max() > 1.5 * before["position_err_m"].max()
    assert lost["position_err_m"].max() < 2.0
    assert math.degrees(lost["attitude_err_rad"].max()) < 3.0
    # recovered within 2 s of the first returning fix
    assert after["healthy"].all() and after["converged"].all()
    assert after["position_err_m"].max() < 0.3
    assert after["position_std_m"].max() < 0.2
    first_healthy = rec.window(t_back, 20.0)
    assert first_healthy["t_s"][first_healthy["healthy"]][0] < t_back + 1.0


@pytest.mark.timeout(60)
def test_converged_only_after_start_up_and_at_the_truck_pad_height():
    rec, est, _ = run(hover(), 5.0, seed=3, record_every=1)
    a = rec.arrays()
    i = int(np.argmax(a["converged"]))
    assert a["converged"].any()
    assert not a["converged"][:i].any() and not a["healthy"][:i].any()
    # not at the first sample: start-up needs IMU averaging, a fix and a few filter cycles
    assert 0.1 < a["t_s"][i] < 3.0
    assert a["converged"][i:].all()
    assert est.estimate().position_m[2] == pytest.approx(TRUCK_PAD_M[2], abs=0.3)


@pytest.mark.timeout(60)
def test_never_converged_without_gps():
    rec, est, _ = run(hover(), 4.0, seed=3, gps_outage=(0.0, 100.0))
    assert not est.initialized
    assert not any(rec.converged) and not any(rec.healthy)
    assert est.estimate().position_std_m >= 100.0


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_gps_latency_compensation_removes_the_lag_error():
    traj = line(velocity_mps=(6.0, 8.0, 0.0))
    comp, _, _ = run(traj, 20.0, seed=3)
    lag, _, _ = run(traj, 20.0, seed=3, estimator_params=EstimatorParams(gps_latency_compensation=False))
    w_comp, w_lag = comp.window(8.0, 20.0), lag.window(8.0, 20.0)
    # 10 m/s x 0.15 s: fusing the late fix as if current leaves ~1.5 m of lag
    assert rms(w_lag["position_err_m"]) > 1.0
    assert rms(w_comp["position_err_m"]) < 0.15


@pytest.mark.timeout(60)
@pytest.mark.parametrize("wrong_by_deg", [90.0, -150.0])
def test_magnetometer_corrects_a_wrong_initial_yaw(wrong_by_deg):
    true_yaw = math.radians(30.0)
    params = EstimatorParams(initial_yaw_rad=true_yaw + math.radians(wrong_by_deg))
    rec, _, _ = run(hover(yaw_rad=true_yaw), 8.0, seed=4, estimator_params=params, record_every=5)
    a = rec.arrays()
    started = a["position_std_m"] < 100.0
    first = np.argmax(started)
    assert abs(math.degrees(a["yaw_err_rad"][first])) == pytest.approx(abs(wrong_by_deg), abs=3.0)
    assert not a["converged"][first]
    late = rec.window(3.0, 8.0)
    assert np.all(np.abs(np.degrees(late["yaw_err_rad"])) < 3.0)
    assert late["converged"].all()


@pytest.mark.timeout(60)
def test_same_seed_same_estimate():
    a, ea, _ = run(circle(), 4.0, seed=5)
    b, eb, _ = run(circle(), 4.0, seed=5)
    assert a.position_err_m == b.position_err_m
    np.testing.assert_array_equal(ea.estimate().quaternion, eb.estimate().quaternion)
