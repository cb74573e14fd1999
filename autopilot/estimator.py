"""Navigation estimator: an error-state EKF on filterpy fusing IMU, GPS, barometer and compass.

Design (PX4 EKF2's shape, sized for a >= 50x-real-time Python SITL):

=====================  ========  ==============================================================
stage                  rate      what
=====================  ========  ==============================================================
strapdown (numba)      500 Hz    every ``ImuSample`` moves the nominal position, velocity and
                                 attitude quaternion with the bias-corrected gyro/accel, and
                                 stores position/velocity in a 1 s ring buffer (for delayed
                                 GPS fusion); ~1.5 us per sample
filter cycle           25 Hz     ``filter_rate_hz``: covariance prediction over the accumulated
                                 delta-velocity, then one stacked update of every measurement
                                 that arrived since; filterpy ``KalmanFilter`` (16 error states)
GPS pos + vel          10 Hz     delayed-state fusion, see below
barometer              50 Hz     averaged per cycle; altitude + baro-bias state
magnetometer           50 Hz     averaged per cycle; fused as a heading
=====================  ========  ==============================================================

* **Error-state EKF.** filterpy holds the 16-state error covariance: position,
  velocity, attitude error (world frame, 3), accelerometer bias, gyro bias, baro
  bias. F is the strapdown linearised over the cycle; filterpy does
  ``P = F P F' + Q`` and the Kalman update; the error estimate is then injected
  into the nominal state and reset to zero (multiplicative quaternion update).
  Measurements become residuals when they arrive and are fused at the next cycle.
* **GPS latency**: a fix describes the state at its ``t_s`` (~150 ms ago). The
  residual is taken against the ring-buffered estimate of that instant, shifted
  by every correction made since, with ``d p(then) = d p(now) - d v * lag`` in H.
  ``gps_latency_compensation=False`` fuses against the current state instead
  (for comparison: 1.5 m lag at 10 m/s, against 0.05 m compensated).
* **Compass as heading**: the body field is levelled with the estimated attitude
  and its horizontal angle compared with the Earth field's (New York:
  declination -13 deg, inclination 66 deg). Exact for any yaw error (so a
  wrong start-up heading is pulled in), and a compass disturbance cannot tilt
  the attitude. At rest an accelerometer bias is indistinguishable from tilt,
  and levelling with that tilt through the 66 deg dip leaves a heading error of
  ~0.5-1 deg until the vehicle manoeuvres.
* **Start-up** from the first samples at rest (on the truck pad, z = 52.5 m in
  the reference city, never assumed 0): tilt from the averaged accelerometer,
  heading from the compass (TRIAD), position/velocity from the first 3D fix,
  baro bias from baro minus GPS altitude.
* **GPS loss**: no position/velocity fusion; the state runs on IMU + baro, the
  covariance grows (position 1-sigma 0.11 -> ~0.7 m over 5 s), ``healthy`` is
  False after ``gps_timeout_s``; fixes that return re-converge it within a cycle
  or two (the inflated covariance takes them at full weight).
* ``converged`` (arming check): every 1-sigma below its threshold (position,
  velocity, tilt, yaw), with 2x hysteresis before it drops again; ``healthy``:
  converged and a GPS fix fused within ``gps_timeout_s`` (by its measurement
  time). An arming check should want both.

Frames as everywhere: ENU world, FLU body, quaternion ``[w, x, y, z]`` body ->
world. Pure logic: no clocks, time comes from the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Protocol

import numpy as np
from filterpy.kalman import KalmanFilter
from numba import njit

from autopilot.messages import BaroSample, Estimate, GpsSample, ImuSample, MagSample
from protocol.airframe import GRAVITY_MPS2
from protocol.geodesy import GeoOrigin, GeoPoint
from protocol.geometry import matrix_to_quaternion, quaternion_to_matrix, yaw_from_quaternion

# Nominal state vector layout (one float64 array so the numba kernels take few arguments).
_P, _V, _Q, _BA, _BG, _BB = 0, 3, 6, 10, 13, 16
_CP, _CV = 17, 20  # corrections injected so far (for delayed fusion against the ring buffer)
_DV, _DT = 23, 26  # world-frame delta velocity (specific force part) and time since last cycle
_W = 27  # last bias-corrected body rates
_T = 30  # time of the last IMU sample
_RING_I, _RING_N = 31, 32
# Baro and heading residuals summed for the next cycle (a compiled loop adds to them too).
_BARO_SUM, _BARO_N, _HEAD_SUM, _HEAD_N = 33, 34, 35, 36
_MAG_REF = 37  # heading of the Earth field's horizontal part (ENU), rad
_NS = 38
STATE_POS, STATE_VEL, STATE_QUAT, STATE_RATE = _P, _V, _Q, _W
"""Offsets of position, velocity, attitude and bias-corrected body rates in the nominal state."""

# Error state layout.
_EP, _EV, _ETH, _EBA, _EBG, _EBB = 0, 3, 6, 9, 12, 15
_NX = 16
# Stacked measurement rows of one filter cycle: GPS position and velocity, then baro and heading.
_ZP, _ZV = 0, 3
_NZ_GPS = 6
_NZ = _NZ_GPS + 2

_RING = 512  # IMU samples kept: ~1 s at 500 Hz, enough for any GPS latency we accept
# Ring row layout: IMU time, then position and velocity without the corrections injected so far.
_RING_TIME, _RING_POS, _RING_VEL = 0, 1, 4
_RING_COLS = 7


@njit(cache=True)
def _exp_half(hx, hy, hz):
    """Unit quaternion of the rotation vector 2 h (h is half the angle times the axis)."""
    ang = math.sqrt(hx * hx + hy * hy + hz * hz)
    if ang < 1e-12:
        return 1.0, hx, hy, hz
    k = math.sin(ang) / ang
    return math.cos(ang), hx * k, hy * k, hz * k


@njit(cache=True)
def _qmul_unit(aw, ax, ay, az, bw, bx, by, bz):
    """Normalised Hamilton product a (x) b."""
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return w * n, x * n, y * n, z * n


@njit(cache=True)
def _to_world(qw, qx, qy, qz, fx, fy, fz):
    """R(q) f for a unit quaternion, f in body axes."""
    return (
        (1 - 2 * (qy * qy + qz * qz)) * fx + 2 * (qx * qy - qw * qz) * fy + 2 * (qx * qz + qw * qy) * fz,
        2 * (qx * qy + qw * qz) * fx + (1 - 2 * (qx * qx + qz * qz)) * fy + 2 * (qy * qz - qw * qx) * fz,
        2 * (qx * qz - qw * qy) * fx + 2 * (qy * qz + qw * qx) * fy + (1 - 2 * (qx * qx + qy * qy)) * fz,
    )


@njit(cache=True)
def _propagate(s, ring, accel, gyro, t, dt, g):
    """One strapdown step with the bias-corrected IMU sample; returns the time accumulated this cycle."""
    wx = gyro[0] - s[_BG]
    wy = gyro[1] - s[_BG + 1]
    wz = gyro[2] - s[_BG + 2]
    fx = accel[0] - s[_BA]
    fy = accel[1] - s[_BA + 1]
    fz = accel[2] - s[_BA + 2]
    qw, qx, qy, qz = s[_Q], s[_Q + 1], s[_Q + 2], s[_Q + 3]
    # world specific force with the attitude before the step
    ax0, ay0, az0 = _to_world(qw, qx, qy, qz, fx, fy, fz)
    # q <- q (x) Exp(w dt): body rates act on the right
    dw, dx, dy, dz = _exp_half(0.5 * wx * dt, 0.5 * wy * dt, 0.5 * wz * dt)
    qw, qx, qy, qz = _qmul_unit(qw, qx, qy, qz, dw, dx, dy, dz)
    s[_Q], s[_Q + 1], s[_Q + 2], s[_Q + 3] = qw, qx, qy, qz
    ax1, ay1, az1 = _to_world(qw, qx, qy, qz, fx, fy, fz)
    fwx = 0.5 * (ax0 + ax1)
    fwy = 0.5 * (ay0 + ay1)
    fwz = 0.5 * (az0 + az1)
    ax, ay, az = fwx, fwy, fwz - g
    s[_P] += s[_V] * dt + 0.5 * ax * dt * dt
    s[_P + 1] += s[_V + 1] * dt + 0.5 * ay * dt * dt
    s[_P + 2] += s[_V + 2] * dt + 0.5 * az * dt * dt
    s[_V] += ax * dt
    s[_V + 1] += ay * dt
    s[_V + 2] += az * dt
    s[_DV] += fwx * dt
    s[_DV + 1] += fwy * dt
    s[_DV + 2] += fwz * dt
    s[_DT] += dt
    s[_W], s[_W + 1], s[_W + 2] = wx, wy, wz
    s[_T] = t
    i = int(s[_RING_I])
    ring[i, _RING_TIME] = t
    for j in range(3):
        ring[i, _RING_POS + j] = s[_P + j] - s[_CP + j]
        ring[i, _RING_VEL + j] = s[_V + j] - s[_CV + j]
    s[_RING_I] = (i + 1) % ring.shape[0]
    if s[_RING_N] < ring.shape[0]:
        s[_RING_N] += 1
    return s[_DT]


@njit(cache=True)
def propagate_imu(s, ring, accel, gyro, t_s, gravity_mps2, cycle_s):
    """The strapdown for one IMU sample at ``t_s`` on the arrays of :meth:`Estimator.strapdown_arrays`.

    For compiled loops that run the strapdown themselves between filter cycles;
    returns 1 when a filter cycle is due (call :meth:`Estimator.imu_integrated`
    with ``cycle_due=True`` before the estimate is used), 0 otherwise, and -1
    for a sample not after the previous one (ignored).
    """
    dt = t_s - s[_T]
    if not dt > 0.0:
        return -1
    if _propagate(s, ring, accel, gyro, t_s, dt, gravity_mps2) >= cycle_s:
        return 1
    return 0


@njit(cache=True)
def _fill_transition(s, F):
    """Error-state transition over the accumulated cycle (global attitude error); resets the accumulators."""
    dt = s[_DT]
    qw, qx, qy, qz = s[_Q], s[_Q + 1], s[_Q + 2], s[_Q + 3]
    R = np.empty((3, 3))
    R[0, 0] = 1 - 2 * (qy * qy + qz * qz)
    R[0, 1] = 2 * (qx * qy - qw * qz)
    R[0, 2] = 2 * (qx * qz + qw * qy)
    R[1, 0] = 2 * (qx * qy + qw * qz)
    R[1, 1] = 1 - 2 * (qx * qx + qz * qz)
    R[1, 2] = 2 * (qy * qz - qw * qx)
    R[2, 0] = 2 * (qx * qz - qw * qy)
    R[2, 1] = 2 * (qy * qz + qw * qx)
    R[2, 2] = 1 - 2 * (qx * qx + qy * qy)
    dvx, dvy, dvz = s[_DV], s[_DV + 1], s[_DV + 2]
    F[:, :] = 0.0
    for i in range(_NX):
        F[i, i] = 1.0
    # -[dv]x : d velocity / d attitude error
    S = np.array([[0.0, dvz, -dvy], [-dvz, 0.0, dvx], [dvy, -dvx, 0.0]])
    for i in range(3):
        F[_EP + i, _EV + i] = dt
        for j in range(3):
            F[_EV + i, _ETH + j] = S[i, j]
            F[_EP + i, _ETH + j] = 0.5 * dt * S[i, j]
            F[_EV + i, _EBA + j] = -R[i, j] * dt
            F[_EP + i, _EBA + j] = -0.5 * R[i, j] * dt * dt
            F[_ETH + i, _EBG + j] = -R[i, j] * dt
    s[_DV] = 0.0
    s[_DV + 1] = 0.0
    s[_DV + 2] = 0.0
    s[_DT] = 0.0
    return dt


@njit(cache=True)
def _inject(s, dx):
    """Fold the error estimate into the nominal state: q <- Exp(d theta) (x) q (world-frame error)."""
    for j in range(3):
        s[_P + j] += dx[_EP + j]
        s[_CP + j] += dx[_EP + j]
        s[_V + j] += dx[_EV + j]
        s[_CV + j] += dx[_EV + j]
        s[_BA + j] += dx[_EBA + j]
        s[_BG + j] += dx[_EBG + j]
    s[_BB] += dx[_EBB]
    ew, ex, ey, ez = _exp_half(0.5 * dx[_ETH], 0.5 * dx[_ETH + 1], 0.5 * dx[_ETH + 2])
    qw, qx, qy, qz = s[_Q], s[_Q + 1], s[_Q + 2], s[_Q + 3]
    s[_Q], s[_Q + 1], s[_Q + 2], s[_Q + 3] = _qmul_unit(ew, ex, ey, ez, qw, qx, qy, qz)


@njit(cache=True)
def rotate(q, v, inverse):
    """``R(q) v`` (body -> world), or ``R(q)' v`` with ``inverse`` (world -> body); q = [w, x, y, z]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    if inverse:
        x, y, z = -x, -y, -z
    # v + 2 u x (u x v + w v), u = (x, y, z)
    tx = y * v[2] - z * v[1] + w * v[0]
    ty = z * v[0] - x * v[2] + w * v[1]
    tz = x * v[1] - y * v[0] + w * v[2]
    out = np.empty(3)
    out[0] = v[0] + 2.0 * (y * tz - z * ty)
    out[1] = v[1] + 2.0 * (z * tx - x * tz)
    out[2] = v[2] + 2.0 * (x * ty - y * tx)
    return out


@njit(cache=True)
def _inverse(a):
    """numpy's inverse, compiled: the same LAPACK routine without numpy's per-call checks
    (a third of the time for the 2x2..8x8 innovation matrices the 25 Hz cycle inverts)."""
    return np.linalg.inv(a)


def _finite3(v) -> bool:
    # three scalar checks: cheaper than numpy's isfinite + all on a 3-vector, at the sensor rates
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def accumulate_baro(s, altitude_m, z_then_m):
    """One barometer altitude against the estimated height then (``z_then_m``) plus the baro
    bias, summed for the next filter cycle (which fuses the mean)."""
    if not math.isfinite(altitude_m):
        return
    s[_BARO_SUM] += altitude_m - (z_then_m + s[_BB])
    s[_BARO_N] += 1.0


@njit(cache=True)
def accumulate_mag(s, field):
    """One magnetometer field (body axes): its heading residual, summed for the next cycle."""
    if not (math.isfinite(field[0]) and math.isfinite(field[1]) and math.isfinite(field[2])):
        return
    w = rotate(s[_Q:_Q + 4], field, False)
    if w[0] * w[0] + w[1] * w[1] < 1e-12:
        return
    s[_HEAD_SUM] += _wrap(s[_MAG_REF] - math.atan2(w[1], w[0]))
    s[_HEAD_N] += 1.0


def earth_field_enu_gauss(declination_deg: float, inclination_deg: float, field_gauss: float) -> np.ndarray:
    """Earth magnetic field in ENU (gauss) from declination (east +), inclination (down +), strength."""
    d = math.radians(declination_deg)
    i = math.radians(inclination_deg)
    h = field_gauss * math.cos(i)
    return np.array([h * math.sin(d), h * math.cos(d), -field_gauss * math.sin(i)])


@dataclass(frozen=True)
class EstimatorParams:
    """Filter rates, process/measurement noise (1 sigma) and health thresholds."""

    gravity_mps2: float = GRAVITY_MPS2
    filter_rate_hz: float = 25.0
    """Covariance prediction + fusion rate; the strapdown runs at every IMU sample."""

    accel_noise_mps2_per_sqrt_hz: float = 0.03
    gyro_noise_radps_per_sqrt_hz: float = 1e-3
    accel_bias_walk_mps2_per_sqrt_s: float = 1e-3
    gyro_bias_walk_radps_per_sqrt_s: float = 4e-4
    baro_bias_walk_m_per_sqrt_s: float = 0.01
    position_noise_m_per_sqrt_s: float = 0.01
    """Small position process noise (model mismatch)."""

    gps_horizontal_noise_m: float = 0.25
    gps_vertical_noise_m: float = 0.4
    gps_velocity_noise_mps: float = 0.08
    gps_correlated_error_m: float = 0.1
    """The GPS's slow error (1 sigma), which no filter can average away: added in quadrature
    to the reported ``position_std_m`` so it is an honest accuracy, not the filter's optimism."""
    gps_latency_compensation: bool = True
    gps_timeout_s: float = 0.5
    """No GPS fix (by its measurement time) fused for this long -> healthy = False."""
    baro_noise_m: float = 0.15
    mag_heading_noise_rad: float = 0.05
    mag_declination_deg: float = -13.0
    """Earth field direction of the reference city (New York): declination (east +), inclination (down +)."""
    mag_inclination_deg: float = 66.0

    init_imu_samples: int = 25
    """IMU samples averaged for the start-up tilt (50 ms at 500 Hz)."""
    initial_yaw_rad: float | None = None
    """None: heading from the compass at start-up; a number: start from that ENU yaw."""
    initial_tilt_std_deg: float = 3.0
    initial_yaw_std_deg: float = 10.0
    initial_accel_bias_std_mps2: float = 0.1
    initial_gyro_bias_std_radps: float = 0.01

    converged_position_std_m: float = 0.5
    converged_velocity_std_mps: float = 0.3
    converged_tilt_std_deg: float = 1.0
    converged_yaw_std_deg: float = 3.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or isinstance(v, bool):
                continue
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"EstimatorParams.{f.name} = {v!r}: must be a finite number")
            if f.name in ("mag_declination_deg", "mag_inclination_deg", "initial_yaw_rad"):
                continue
            if v <= 0.0:
                raise ValueError(f"EstimatorParams.{f.name} = {v}: must be > 0")


class _HasPose(Protocol):
    position_m: np.ndarray
    velocity_mps: np.ndarray
    quaternion: np.ndarray


@dataclass(frozen=True)
class EstimationError:
    """Estimate minus truth (for reports and the benchmark)."""

    position_m: float
    horizontal_m: float
    vertical_m: float
    velocity_mps: float
    attitude_rad: float
    """Angle of the rotation between true and estimated attitude."""
    yaw_rad: float
    """Signed heading error, estimate - truth, wrapped to [-pi, pi)."""


def estimation_error(truth: _HasPose, estimate: _HasPose) -> EstimationError:
    """Truth-vs-estimate errors; ``truth``: anything with position/velocity/quaternion (VehicleState)."""
    dp = np.asarray(estimate.position_m, float) - np.asarray(truth.position_m, float)
    dv = np.asarray(estimate.velocity_mps, float) - np.asarray(truth.velocity_mps, float)
    qt = np.asarray(truth.quaternion, float)
    qe = np.asarray(estimate.quaternion, float)
    dot = abs(float(qt @ qe)) / (np.linalg.norm(qt) * np.linalg.norm(qe))
    return EstimationError(
        position_m=float(np.linalg.norm(dp)),
        horizontal_m=float(math.hypot(dp[0], dp[1])),
        vertical_m=float(abs(dp[2])),
        velocity_mps=float(np.linalg.norm(dv)),
        attitude_rad=2.0 * math.acos(min(1.0, dot)),
        yaw_rad=_wrap(yaw_from_quaternion(qe) - yaw_from_quaternion(qt)),
    )


class Estimator:
    """Error-state EKF (filterpy) over a numba strapdown; feed samples in time order, read ``estimate()``.

    ``estimate().position_std_m`` is the largest per-axis position 1-sigma, with the GPS's
    slow error added (1000 before start-up); ``std()`` (the filter's own 1-sigmas) and
    ``biases()`` expose the rest for logs and tests.
    """

    def __init__(self, params: EstimatorParams | None = None, origin: GeoOrigin | None = None):
        """``origin``: the home the local ENU frame is about, only for ``geodetic()``."""
        self.params = p = params if params is not None else EstimatorParams()
        self.origin = origin
        self._g = float(p.gravity_mps2)
        self._s = np.zeros(_NS)
        self._s[_Q] = 1.0
        self._ring = np.zeros((_RING, _RING_COLS))
        self._kf = KalmanFilter(dim_x=_NX, dim_z=1)
        self._kf.x = np.zeros(_NX)
        self._kf.inv = _inverse  # filterpy's hook for the innovation inverse
        self._F = np.eye(_NX)
        self._qc = np.diag(
            np.concatenate(
                [
                    np.full(3, p.position_noise_m_per_sqrt_s**2),
                    np.full(3, p.accel_noise_mps2_per_sqrt_hz**2),
                    np.full(3, p.gyro_noise_radps_per_sqrt_hz**2),
                    np.full(3, p.accel_bias_walk_mps2_per_sqrt_s**2),
                    np.full(3, p.gyro_bias_walk_radps_per_sqrt_s**2),
                    [p.baro_bias_walk_m_per_sqrt_s**2],
                ]
            )
        )
        self._cycle_s = 1.0 / p.filter_rate_hz - 1e-6
        self._converged_thresholds = (
            p.converged_position_std_m,
            p.converged_velocity_std_mps,
            math.radians(p.converged_tilt_std_deg),
            math.radians(p.converged_yaw_std_deg),
        )
        self._gps_timeout_s = p.gps_timeout_s
        self._gps_floor_m = p.gps_correlated_error_m
        m = earth_field_enu_gauss(p.mag_declination_deg, p.mag_inclination_deg, 1.0)
        self._mag_ref_heading = math.atan2(m[1], m[0])
        h2 = m[0] ** 2 + m[1] ** 2
        # d(heading residual)/d(attitude error): levelling with a tilted estimate leaks dip into heading
        self._h_heading = np.zeros(_NX)
        self._h_heading[_ETH : _ETH + 3] = [-m[0] * m[2] / h2, -m[1] * m[2] / h2, 1.0]
        self._h_gps = np.zeros((_NZ_GPS, _NX))
        for i in range(3):
            self._h_gps[_ZP + i, _EP + i] = 1.0
            self._h_gps[_ZP + i, _EV + i] = 1.0  # scaled by -lag at fusion
            self._h_gps[_ZV + i, _EV + i] = 1.0
        self._q_dt = np.zeros((_NX, _NX))
        self._rows_y = np.zeros(_NZ)
        self._rows_h = np.zeros((_NZ, _NX))
        self._rows_r = np.zeros(_NZ)
        self._h_baro = np.zeros(_NX)
        self._h_baro[_EP + 2] = 1.0
        self._h_baro[_EBB] = 1.0
        self._r_gps = (
            np.array(
                [p.gps_horizontal_noise_m, p.gps_horizontal_noise_m, p.gps_vertical_noise_m]
                + [p.gps_velocity_noise_mps] * 3
            )
            ** 2
        )
        # start-up accumulators
        self._initialized = False
        self._init_accel = np.zeros(3)
        self._init_n = 0
        self._last_gps: GpsSample | None = None
        self._last_baro: BaroSample | None = None
        self._last_mag: MagSample | None = None
        self._s[_MAG_REF] = self._mag_ref_heading
        self._gps_rows: tuple[np.ndarray, float, bool, np.ndarray] | None = None
        self._t_last_imu = -math.inf
        self._t_last_gps_fused = -math.inf
        self._converged = False
        self._std = np.full(_NX, 1e3)
        self._position_std_m = 1e3
        self._cached: Estimate | None = None
        self.gps_fused = 0
        self.gps_rejected = 0

    # ----- inputs ----------------------------------------------------------------------
    def update_imu(self, sample: ImuSample) -> None:
        t = sample.t_s
        dt = t - self._t_last_imu
        if dt <= 0.0:
            if dt == 0.0:
                return
            raise ValueError(f"ImuSample.t_s = {t} is before the previous sample ({self._t_last_imu})")
        self._t_last_imu = t
        self._cached = None
        if not self._initialized:
            if self._init_n >= 4 * self.params.init_imu_samples:
                # waiting long for a fix: keep the tilt average recent (halve the old weight)
                self._init_accel *= 0.5
                self._init_n //= 2
            self._init_accel += sample.accel_mps2
            self._init_n += 1
            self._try_initialize()
            return
        if (
            _propagate(self._s, self._ring, sample.accel_mps2, sample.gyro_radps, t, dt, self._g)
            >= self._cycle_s
        ):
            self._cycle()

    def update_gps(self, sample: GpsSample) -> None:
        if sample.fix_type < 3 or not (_finite3(sample.position_m) and _finite3(sample.velocity_mps)):
            return
        if not self._initialized:
            self._last_gps = sample
            self._try_initialize()
            return
        compensate = self.params.gps_latency_compensation
        if compensate:
            pv = self._state_at(float(sample.t_s))
            if pv is None:
                self.gps_rejected += 1
                return
            p_then, v_then = pv
        else:
            p_then, v_then = self._s[_P : _P + 3], self._s[_V : _V + 3]
        y = np.concatenate([sample.position_m - p_then, sample.velocity_mps - v_then])
        # As PX4 EKF2 does with the receiver's hAcc/vAcc: never trust a fix more than it says
        # (a street canyon's fix says it is worse; an open-sky one is floored at the parameters).
        r = self._r_gps
        h2, v2 = float(sample.eph_m) ** 2, float(sample.epv_m) ** 2
        if h2 > r[0] or v2 > r[2]:
            r = r.copy()
            r[0] = r[1] = max(r[0], h2)
            r[2] = max(r[2], v2)
        self._gps_rows = (y, float(sample.t_s), compensate, r)

    def update_baro(self, sample: BaroSample) -> None:
        if not math.isfinite(sample.altitude_m):
            return
        if not self._initialized:
            self._last_baro = sample
            return
        pv = self._state_at(float(sample.t_s))
        accumulate_baro(self._s, float(sample.altitude_m), pv[0][2] if pv is not None else self._s[_P + 2])

    def update_mag(self, sample: MagSample) -> None:
        m = sample.field_gauss
        if not _finite3(m):
            return
        if not self._initialized:
            self._last_mag = sample
            self._try_initialize()
            return
        accumulate_mag(self._s, m)

    # ----- the strapdown run elsewhere (a compiled loop) ---------------------------------
    def strapdown_arrays(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(nominal state, ring buffer, gravity m/s^2, filter cycle s) for :func:`propagate_imu`.

        Only valid once :attr:`initialized` (start-up needs the samples one by one,
        through :meth:`update_imu`). The arrays are live: :func:`propagate_imu`
        advances them in place.
        """
        if not self._initialized:
            raise RuntimeError("Estimator.strapdown_arrays(): not initialized yet (feed update_imu)")
        return self._s, self._ring, self._g, self._cycle_s

    def imu_integrated(self, cycle_due: bool) -> None:
        """:func:`propagate_imu` advanced the strapdown (up to the time in its state); run the
        filter cycle when it said one is due."""
        self._t_last_imu = float(self._s[_T])
        self._cached = None
        if cycle_due:
            self._cycle()

    # ----- outputs ---------------------------------------------------------------------
    @property
    def initialized(self) -> bool:
        return self._initialized

    def estimate(self) -> Estimate:
        """The current belief (cached until the next IMU sample)."""
        if self._cached is not None:
            return self._cached
        s = self._s
        if not self._initialized:
            e = Estimate(
                t_s=self._t_last_imu if math.isfinite(self._t_last_imu) else 0.0,
                position_m=np.zeros(3),
                velocity_mps=np.zeros(3),
                quaternion=np.array([1.0, 0.0, 0.0, 0.0]),
                angular_velocity_radps=np.zeros(3),
                position_std_m=1e3,
                converged=False,
                healthy=False,
            )
        else:
            c = s.copy()  # one copy; the Estimate's arrays are views of it, never of the live state
            e = Estimate(
                t_s=float(c[_T]),
                position_m=c[_P : _P + 3],
                velocity_mps=c[_V : _V + 3],
                quaternion=c[_Q : _Q + 4],
                angular_velocity_radps=c[_W : _W + 3],
                position_std_m=self._position_std_m,
                converged=self._converged,
                healthy=self._converged and self._t_last_imu - self._t_last_gps_fused <= self._gps_timeout_s,
            )
        self._cached = e
        return e

    def std(self) -> dict[str, np.ndarray]:
        """1-sigma of the error states (for logs and tests)."""
        d = self._std
        return {
            "position_m": d[_EP : _EP + 3].copy(),
            "velocity_mps": d[_EV : _EV + 3].copy(),
            "attitude_rad": d[_ETH : _ETH + 3].copy(),
            "accel_bias_mps2": d[_EBA : _EBA + 3].copy(),
            "gyro_bias_radps": d[_EBG : _EBG + 3].copy(),
            "baro_bias_m": d[_EBB : _EBB + 1].copy(),
        }

    def geodetic(self) -> GeoPoint:
        """The estimated position as WGS-84 (needs ``origin``)."""
        if self.origin is None:
            raise ValueError("Estimator.geodetic(): no origin given to Estimator(params, origin)")
        return self.origin.to_geodetic(self._s[_P : _P + 3])

    # ----- internals -------------------------------------------------------------------
    def _state_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Best current estimate of position/velocity at an earlier time, from the ring buffer."""
        s = self._s
        if t_s >= s[_T] - 1e-9:
            return s[_P : _P + 3], s[_V : _V + 3]
        n = int(s[_RING_N])
        if n == 0:
            return None
        times = self._ring[:n, _RING_TIME]
        i = int(np.argmin(np.abs(times - t_s)))
        if abs(times[i] - t_s) > 0.01:
            return None
        row = self._ring[i]
        return (row[_RING_POS : _RING_POS + 3] + s[_CP : _CP + 3],
                row[_RING_VEL : _RING_VEL + 3] + s[_CV : _CV + 3])

    def _try_initialize(self) -> None:
        p = self.params
        gps = self._last_gps
        if gps is None or self._init_n < p.init_imu_samples:
            return
        if p.initial_yaw_rad is None and self._last_mag is None:
            return
        up_b = self._init_accel / self._init_n
        if np.linalg.norm(up_b) < 0.5 * self._g:
            return  # not at rest (free fall?): wait for a usable gravity reference
        up_b = up_b / np.linalg.norm(up_b)
        if p.initial_yaw_rad is None:
            m = self._last_mag.field_gauss
            north_b = m - (m @ up_b) * up_b  # horizontal field, body axes
            ref = earth_field_enu_gauss(p.mag_declination_deg, p.mag_inclination_deg, 1.0)
            north_w = np.array([ref[0], ref[1], 0.0])
        else:
            # a body axis that is horizontal and points along the given yaw
            x_b = np.array([1.0, 0.0, 0.0]) if abs(up_b[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            north_b = x_b - (x_b @ up_b) * up_b
            north_w = np.array([math.cos(p.initial_yaw_rad), math.sin(p.initial_yaw_rad), 0.0])
        north_b /= np.linalg.norm(north_b)
        north_w /= np.linalg.norm(north_w)
        up_w = np.array([0.0, 0.0, 1.0])
        B = np.column_stack([north_b, np.cross(up_b, north_b), up_b])
        W = np.column_stack([north_w, np.cross(up_w, north_w), up_w])
        q = matrix_to_quaternion(W @ B.T)
        if p.initial_yaw_rad is not None and not np.allclose(north_b, [1.0, 0.0, 0.0]):
            # the horizontal axis we used was not body x: correct so yaw_from_quaternion(q) is the given yaw
            turn = _rot_z(_wrap(p.initial_yaw_rad - yaw_from_quaternion(q)))
            q = matrix_to_quaternion(turn @ quaternion_to_matrix(q))
        s = self._s
        s[:] = 0.0
        s[_MAG_REF] = self._mag_ref_heading
        s[_P : _P + 3] = gps.position_m + gps.velocity_mps * max(0.0, self._t_last_imu - gps.t_s)
        s[_V : _V + 3] = gps.velocity_mps
        s[_Q : _Q + 4] = q
        s[_T] = self._t_last_imu
        if self._last_baro is not None:
            s[_BB] = self._last_baro.altitude_m - s[_P + 2]
        yaw_std = math.radians(p.initial_yaw_std_deg) if p.initial_yaw_rad is None else math.pi / 2
        var = np.concatenate(
            [
                [p.gps_horizontal_noise_m**2] * 2 + [p.gps_vertical_noise_m**2],
                [p.gps_velocity_noise_mps**2] * 3,
                [math.radians(p.initial_tilt_std_deg) ** 2] * 2 + [yaw_std**2],
                [p.initial_accel_bias_std_mps2**2] * 3,
                [p.initial_gyro_bias_std_radps**2] * 3,
                [p.gps_vertical_noise_m**2 + p.baro_noise_m**2],
            ]
        )
        self._kf.P = np.diag(var)
        self._std = np.sqrt(var)
        self._position_std_m = math.hypot(float(self._std[_EP : _EP + 3].max()), self._gps_floor_m)
        self._initialized = True
        self._t_last_gps_fused = gps.t_s
        self._cached = None

    def _cycle(self) -> None:
        """Covariance prediction over the accumulated IMU interval, then one stacked update."""
        kf = self._kf
        dt = _fill_transition(self._s, self._F)
        np.multiply(self._qc, dt, out=self._q_dt)
        kf.predict(F=self._F, Q=self._q_dt)
        # The stacked measurement in preallocated rows (GPS 6, baro 1, heading 1): this runs
        # at 25 Hz, and building it from lists cost more than filterpy's own update.
        y, H, r = self._rows_y, self._rows_h, self._rows_r
        m = 0
        if self._gps_rows is not None:
            yg, t_fix, compensate, r_fix = self._gps_rows
            # d p(fix time) = d p(now) - d v * lag: the error is fused where it was measured
            lag = max(self._t_last_imu - t_fix, 0.0) if compensate else 0.0
            H[:_NZ_GPS] = self._h_gps
            for i in range(3):
                H[_ZP + i, _EV + i] = -lag
            y[:_NZ_GPS] = yg
            r[:_NZ_GPS] = r_fix
            m = _NZ_GPS
            self._gps_rows = None
            self._t_last_gps_fused = t_fix
            self.gps_fused += 1
        s = self._s
        n = s[_BARO_N]
        if n:
            y[m] = s[_BARO_SUM] / n
            H[m] = self._h_baro
            r[m] = self.params.baro_noise_m**2 / n
            m += 1
            s[_BARO_SUM] = s[_BARO_N] = 0.0
        n = s[_HEAD_N]
        if n:
            y[m] = s[_HEAD_SUM] / n
            H[m] = self._h_heading
            r[m] = self.params.mag_heading_noise_rad**2 / n
            m += 1
            s[_HEAD_SUM] = s[_HEAD_N] = 0.0
        if m:
            kf.update(y[:m], R=np.diag(r[:m]), H=H[:m])
            _inject(self._s, kf.x)
            kf.x[:] = 0.0
        self._std = np.sqrt(np.abs(kf.P.diagonal()))
        self._position_std_m = math.hypot(float(self._std[_EP : _EP + 3].max()), self._gps_floor_m)
        self._update_converged()

    def _update_converged(self) -> None:
        d = self._std.tolist()
        t = self._converged_thresholds
        worst = max(
            max(d[_EP], d[_EP + 1], d[_EP + 2]) / t[0],
            max(d[_EV], d[_EV + 1], d[_EV + 2]) / t[1],
            max(d[_ETH], d[_ETH + 1]) / t[2],  # tilt
            d[_ETH + 2] / t[3],  # yaw
        )
        # hysteresis: become converged below the thresholds, lose it only above twice them
        self._converged = worst < (2.0 if self._converged else 1.0)


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
