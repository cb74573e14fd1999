"""The simulated sensors: rates, latency, noise and bias statistics, Earth field, seeding, faults."""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_trajectories import DT_S, TRUCK_PAD_M, hover, line

from autopilot.messages import BaroSample, GpsSample, ImuSample, MagSample
from protocol.airframe import GRAVITY_MPS2
from sitl.sensors import SensorParams, SensorSuite, pressure_hpa

QUIET = SensorParams(gps_wander_m=0.0)


def collect(suite: SensorSuite, trajectory, duration_s: float, t0_s: float = 0.0) -> list:
    out = []
    for k in range(int(round(duration_s / DT_S)) + 1):
        t = t0_s + k * DT_S
        for s in suite.sample(trajectory.state(t), t):
            out.append((t, s))
    return out


def of_type(samples, cls):
    return [(t, s) for t, s in samples if isinstance(s, cls)]


@pytest.mark.timeout(30)
def test_each_sensor_runs_at_its_rate():
    samples = collect(SensorSuite(seed=1), hover(), 2.0)
    assert len(of_type(samples, ImuSample)) == 1001  # 0 .. 2 s inclusive at 500 Hz
    assert len(of_type(samples, BaroSample)) == 101
    assert len(of_type(samples, MagSample)) == 101
    gps = of_type(samples, GpsSample)
    # fixes measured at 0.0 .. 1.8 s arrive 0.15 s late, the one at 1.9 s after the window
    assert [round(s.t_s, 3) for _, s in gps] == [round(0.1 * k, 3) for k in range(19)]


@pytest.mark.timeout(30)
def test_gps_fix_describes_the_past_and_arrives_late():
    suite = SensorSuite(QUIET, seed=2)
    suite.set_noise_scale(0.0)
    traj = line(velocity_mps=(10.0, 0.0, 0.0), rest_s=0.0, ramp_s=0.01)
    gps = of_type(collect(suite, traj, 3.0), GpsSample)
    assert len(gps) >= 25
    for t_arrival, fix in gps:
        assert t_arrival - fix.t_s == pytest.approx(0.15, abs=DT_S)
        truth_then = traj.state(fix.t_s)
        np.testing.assert_allclose(fix.position_m, truth_then.position_m, atol=1e-9)
        np.testing.assert_allclose(fix.velocity_mps, truth_then.velocity_mps, atol=1e-9)
        assert fix.fix_type == 3 and fix.satellites >= 6
    # ... and at 10 m/s that fix is 1.5 m behind the vehicle when it arrives
    t_arrival, fix = gps[-1]
    assert np.linalg.norm(traj.state(t_arrival).position_m - fix.position_m) == pytest.approx(1.5, abs=0.03)


@pytest.mark.timeout(30)
def test_imu_noise_and_bias_statistics_match_the_parameters():
    params = SensorParams()
    suite = SensorSuite(params, seed=3)
    imu = [s for _, s in of_type(collect(suite, hover(yaw_rad=0.0), 4.0), ImuSample)]
    acc = np.array([s.accel_mps2 for s in imu])
    gyr = np.array([s.gyro_radps for s in imu])
    # at rest level: +g up in body z, plus the bias; the white noise has the configured sigma
    np.testing.assert_allclose(acc.mean(axis=0), [0.0, 0.0, GRAVITY_MPS2] + suite.accel_bias_mps2, atol=0.01)
    np.testing.assert_allclose(acc.std(axis=0), params.accel_noise_mps2, rtol=0.1)
    np.testing.assert_allclose(gyr.std(axis=0), params.gyro_noise_radps, rtol=0.1)
    # the gyro bias is non-zero and drifts only slowly (random walk 2e-4 rad/s/sqrt(s))
    assert np.linalg.norm(suite.gyro_bias_radps) > 1e-4
    first, last = gyr[:500].mean(axis=0), gyr[-500:].mean(axis=0)
    assert np.all(np.abs(last - first) < 0.003)


@pytest.mark.timeout(30)
def test_magnetometer_sees_the_new_york_field_rotated_into_the_body():
    suite = SensorSuite(SensorParams(mag_noise_gauss=0.0), seed=4)
    yaw = math.radians(40.0)
    mags = [s for _, s in of_type(collect(suite, hover(yaw_rad=yaw), 0.2), MagSample)]
    b = mags[0].field_gauss
    assert np.linalg.norm(b) == pytest.approx(0.5)
    # level body: the dip is the inclination (field points down, body z up)
    assert math.degrees(math.atan2(-b[2], math.hypot(b[0], b[1]))) == pytest.approx(66.0)
    # rotate back into the world: magnetic north is 13 deg west of true north
    c, s = math.cos(yaw), math.sin(yaw)
    east, north = c * b[0] - s * b[1], s * b[0] + c * b[1]
    assert math.degrees(math.atan2(east, north)) == pytest.approx(-13.0)


def test_the_simulated_field_and_the_estimators_field_model_are_separate_but_agree():
    """Truth and estimate each write the field down (a frame error in one is seen, not shared)."""
    from autopilot.estimator import earth_field_enu_gauss as estimator_field
    from sitl.sensors import earth_field_enu_gauss as world_field

    for decl, incl in ((-13.0, 66.0), (20.0, -40.0), (0.0, 0.0)):
        np.testing.assert_allclose(world_field(decl, incl, 0.5), estimator_field(decl, incl, 0.5), atol=1e-12)


@pytest.mark.timeout(30)
def test_barometer_reads_altitude_above_home_with_an_offset():
    suite = SensorSuite(seed=5, home_alt_amsl_m=10.0)
    baro = [s for _, s in of_type(collect(suite, hover(), 2.0), BaroSample)]
    alt = np.array([s.altitude_m for s in baro])
    assert alt.mean() == pytest.approx(TRUCK_PAD_M[2] + suite.baro_offset_m, abs=0.05)
    assert alt.std() == pytest.approx(0.1, rel=0.3)
    assert baro[0].pressure_hpa == pytest.approx(pressure_hpa(10.0 + baro[0].altitude_m))
    assert pressure_hpa(100.0) < pressure_hpa(0.0) == pytest.approx(1013.25)


def _flatten(samples) -> list:
    rows = []
    for t, s in samples:
        for v in s.__dict__.values():
            rows.extend(np.atleast_1d(np.asarray(v, float)).tolist())
        rows.append(t)
    return rows


@pytest.mark.timeout(30)
def test_same_seed_gives_the_same_samples_and_another_seed_does_not():
    a = _flatten(collect(SensorSuite(seed=7), line(), 1.0))
    b = _flatten(collect(SensorSuite(seed=7), line(), 1.0))
    c = _flatten(collect(SensorSuite(seed=8), line(), 1.0))
    assert a == b
    assert len(a) == len(c) and a != c


@pytest.mark.timeout(30)
def test_gps_outage_reports_no_fix_and_no_position_then_recovers():
    suite = SensorSuite(seed=9)
    suite.gps_outage(1.0, 2.0)
    gps = [s for _, s in of_type(collect(suite, hover(), 3.0), GpsSample)]
    for fix in gps:
        if 1.0 <= fix.t_s < 2.0:
            assert fix.fix_type == 1
            assert np.all(np.isnan(fix.position_m)) and np.all(np.isnan(fix.velocity_mps))
        else:
            assert fix.fix_type == 3 and np.all(np.isfinite(fix.position_m))
    assert sum(f.fix_type == 1 for f in gps) == 10
    # the outage does not shift the other sensors' noise streams
    quiet = SensorSuite(seed=9)
    imu_a = [s.accel_mps2 for _, s in of_type(collect(suite, hover(), 0.1, t0_s=3.002), ImuSample)]
    _ = collect(quiet, hover(), 3.0)
    imu_b = [s.accel_mps2 for _, s in of_type(collect(quiet, hover(), 0.1, t0_s=3.002), ImuSample)]
    np.testing.assert_array_equal(imu_a, imu_b)


@pytest.mark.timeout(30)
def test_gps_can_be_switched_off_and_on():
    suite = SensorSuite(seed=10)
    collect(suite, hover(), 0.5)
    suite.set_gps_enabled(False)
    off = [s for _, s in of_type(collect(suite, hover(), 0.5, t0_s=0.502), GpsSample)]
    assert off and all(s.fix_type == 0 and s.satellites == 0 for s in off if s.t_s > 0.55)
    suite.set_gps_enabled(True)
    on = [s for _, s in of_type(collect(suite, hover(), 0.5, t0_s=1.004), GpsSample)]
    assert any(s.fix_type == 3 for s in on)


@pytest.mark.timeout(30)
def test_noise_scale_multiplies_the_white_noise_only():
    params = SensorParams()
    loud = SensorSuite(params, seed=11)
    loud.set_noise_scale(3.0)
    imu = [s for _, s in of_type(collect(loud, hover(yaw_rad=0.0), 2.0), ImuSample)]
    acc = np.array([s.accel_mps2 for s in imu])
    np.testing.assert_allclose(acc.std(axis=0), 3.0 * params.accel_noise_mps2, rtol=0.1)
    silent = SensorSuite(params, seed=11)
    silent.set_noise_scale(0.0)
    _, first = of_type(collect(silent, hover(yaw_rad=0.0), 0.0), ImuSample)[0]
    np.testing.assert_allclose(first.accel_mps2, [0.0, 0.0, GRAVITY_MPS2] + silent.accel_bias_mps2, atol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        silent.set_noise_scale(-1.0)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="gps_latency_s"):
        SensorParams(gps_latency_s=-0.1)
    with pytest.raises(ValueError, match="imu_rate_hz"):
        SensorParams(imu_rate_hz=0.0)
    with pytest.raises(ValueError, match="baro_noise_m"):
        SensorParams(baro_noise_m=float("nan"))
    with pytest.raises(ValueError, match="end_s"):
        SensorSuite().gps_outage(5.0, 4.0)
