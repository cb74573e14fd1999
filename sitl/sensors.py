"""Simulated sensors: what the autopilot would read from real hardware.

Turns the true ``sitl.state.VehicleState`` into the typed samples of
``autopilot.messages`` with seeded noise, bias and latency:

==============  =======  ==========================================================
sensor          rate     model
==============  =======  ==========================================================
IMU accel       500 Hz   true specific force (body FLU) + white noise + turn-on bias
                         + slow random-walk bias
IMU gyro        500 Hz   true body rates + white noise + turn-on bias + random walk
GPS pos/vel     10 Hz    ENU position + white noise + slow Gauss-Markov wander;
                         velocity + white noise. Each fix describes the state at
                         its ``t_s`` and is delivered ``gps_latency_s`` later
                         (like a real receiver's pipeline delay)
barometer       50 Hz    altitude above home + white noise + turn-on offset +
                         random-walk drift; pressure from the standard atmosphere
magnetometer    50 Hz    Earth field for New York (declination -13 deg,
                         inclination 66 deg, 0.5 gauss) rotated into body + noise
==============  =======  ==========================================================

Randomness comes only from ``numpy.random.Generator``s spawned from one seed
(one stream per sensor, so a GPS outage does not shift the IMU noise): the
same seed and the same calls give the same samples. White noise is drawn in
blocks, because one ``standard_normal(6)`` call per 2 ms step would cost more
than the arithmetic.

Fault injection (tests, failsafes): ``gps_outage(start_s, end_s)`` and
``set_gps_enabled(False)`` make the receiver report fix_type 1/0 with NaN
position and velocity (check ``fix_type >= 3`` before using a position);
``set_noise_scale(k)`` multiplies every white noise.

City shading (``sky``, a :class:`sitl.gnss.CitySky`; on for a scenario's
``[gps] city_shading``): each fix asks the sky at the true position which
satellites clear the buildings; with too few the fix is lost (fix_type 1),
otherwise the white noise is UERE x DOP, a multipath error grows with the
hidden sky, and ``satellites``, ``eph_m``, ``epv_m`` say so (GPS_RAW_INT
carries them). Scripted outages still apply on top.

The IMU, barometer and magnetometer are sampled by numba functions
(:func:`sample_imu`, :func:`sample_baro`, :func:`sample_mag`) that a compiled
loop (``sitl.fast_loop``) calls at every step; :meth:`SensorSuite.sample_slow`
gives the samples of the Python-side slow events (GPS, and baro and mag unless
the compiled loop takes them), and :meth:`SensorSuite.sample` all of them for a
loop stepped one step at a time. Both paths run the same functions on the same
noise, so they give the same samples.
The Earth field follows the World Magnetic Model's component convention (X
north, Y east, Z down) and is rotated into the body with the transposed
direction-cosine matrix (:func:`_world_to_body`): written independently of
the autopilot's estimator, so a frame error in either shows up as an
estimation error instead of cancelling out. This is the simulated world, so
it may read the truth; ``autopilot`` never imports this module.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from autopilot.messages import GPS_UERE_M, BaroSample, GpsSample, ImuSample, MagSample
from sitl.gnss import MULTIPATH_M_AT_HIDDEN_SKY, MULTIPATH_TIME_CONSTANT_S, CitySky, SkyView

NYC_DECLINATION_DEG = -13.0
"""Magnetic declination at Times Square (west of true north), approx. WMM 2025."""
NYC_INCLINATION_DEG = 66.0
"""Magnetic inclination (dip, field points down) at Times Square."""
NYC_FIELD_GAUSS = 0.5
"""Total field strength at Times Square."""

_NOISE_BLOCK = 2048
_TIME_EPS_S = 1e-9


def earth_field_enu_gauss(declination_deg: float, inclination_deg: float, field_gauss: float) -> np.ndarray:
    """The Earth's field in local ENU (gauss): WMM's X (north), Y (east), Z (down) components, re-ordered."""
    d, i = math.radians(declination_deg), math.radians(inclination_deg)
    north = field_gauss * math.cos(i) * math.cos(d)
    east = field_gauss * math.cos(i) * math.sin(d)
    down = field_gauss * math.sin(i)
    return np.array([east, north, -down])


def pressure_hpa(altitude_amsl_m: float) -> float:
    """International standard atmosphere (troposphere) pressure at an altitude."""
    return 1013.25 * (1.0 - 2.25577e-5 * altitude_amsl_m) ** 5.25588


@dataclass(frozen=True)
class SensorParams:
    """Sensor rates, noise (1 sigma) and delays. Defaults: a small drone's MEMS IMU, a
    dual-frequency GNSS receiver, a MS5611-class barometer and a compass."""

    imu_rate_hz: float = 500.0
    accel_noise_mps2: float = 0.05
    """White noise per sample."""
    accel_bias_mps2: float = 0.05
    """Turn-on bias, drawn once per axis."""
    accel_bias_walk_mps2_per_sqrt_s: float = 5e-4
    gyro_noise_radps: float = 0.005
    gyro_bias_radps: float = 0.005
    """Turn-on bias (0.3 deg/s), drawn once per axis."""
    gyro_bias_walk_radps_per_sqrt_s: float = 2e-4
    """The slow drift of the gyro bias."""

    gps_rate_hz: float = 10.0
    gps_latency_s: float = 0.15
    """A fix describes the state this long before it is delivered."""
    gps_horizontal_noise_m: float = 0.2
    gps_vertical_noise_m: float = 0.35
    gps_velocity_noise_mps: float = 0.05
    gps_wander_m: float = 0.1
    """Stationary 1 sigma of the slow (Gauss-Markov) position error, per axis; starts at 0."""
    gps_wander_time_constant_s: float = 100.0
    gps_satellites: int = 14

    baro_rate_hz: float = 50.0
    baro_noise_m: float = 0.1
    baro_offset_m: float = 0.5
    """Turn-on altitude offset (weather), drawn once."""
    baro_drift_m_per_sqrt_s: float = 0.005

    mag_rate_hz: float = 50.0
    mag_noise_gauss: float = 0.005
    mag_declination_deg: float = NYC_DECLINATION_DEG
    mag_inclination_deg: float = NYC_INCLINATION_DEG
    mag_field_gauss: float = NYC_FIELD_GAUSS

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"SensorParams.{f.name} = {v!r}: must be a finite number")
            if f.name.endswith("_hz") and v <= 0.0:
                raise ValueError(f"SensorParams.{f.name} = {v}: a rate must be > 0")
            if f.name not in ("mag_declination_deg", "mag_inclination_deg") and v < 0.0:
                raise ValueError(f"SensorParams.{f.name} = {v}: must be >= 0")
        if self.gps_wander_time_constant_s <= 0.0:
            raise ValueError("SensorParams.gps_wander_time_constant_s must be > 0")


class _Schedule:
    """Sample instants t0 + k / rate, counted in integers so 500 Hz never drifts against the step clock."""

    def __init__(self, rate_hz: float, t0_s: float):
        self.period_s = 1.0 / rate_hz
        self.t0_s = t0_s
        self.next_s = t0_s - _TIME_EPS_S
        """Due when the clock reaches this (the instant minus a rounding allowance)."""

    def advance(self, t_s: float) -> None:
        # Skip instants already passed (caller stepping slower than the rate).
        k = int((t_s + _TIME_EPS_S - self.t0_s) / self.period_s) + 1
        self.next_s = self.t0_s + k * self.period_s - _TIME_EPS_S


@njit(cache=True)
def _world_to_body(q, v, out):
    """``R(q)^T v`` for the true attitude ``q = [w, x, y, z]`` (body -> world), as the rows of R.

    The simulator's own rotation, written as the transposed direction-cosine
    matrix (the dynamics' form), apart from the estimator's: a frame error in
    either shows up as an estimation error instead of cancelling out. Compiled
    because the magnetometer samples at 50 Hz and ``Rotation`` costs ~20 us a call.
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y + w * z) * v[1] + 2 * (x * z - w * y) * v[2]
    out[1] = 2 * (x * y - w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z + w * x) * v[2]
    out[2] = 2 * (x * z + w * y) * v[0] + 2 * (y * z - w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2]


# IMU clock and noise cursor (float64[IMU_CLOCK_SIZE]): the schedule of :class:`_Schedule`
# kept in an array so a compiled loop can sample the IMU itself.
IMU_T0, IMU_PERIOD, IMU_NEXT, IMU_ROW = 0, 1, 2, 3
IMU_CLOCK_SIZE = 4
# An IMU sample and the IMU biases (float64[IMU_SAMPLE_SIZE]): accelerometer, then gyro. A noise
# row and the sigmas (float64[IMU_NOISE_WIDTH]) add the two bias random walks.
IMU_ACCEL, IMU_GYRO = 0, 3
IMU_SAMPLE_SIZE = 6
IMU_ACCEL_WALK, IMU_GYRO_WALK = 6, 9
IMU_NOISE_WIDTH = 12

# Barometer and magnetometer state (float64[BM_SIZE]): their clocks (as the IMU's), noise
# cursors, the baro's drifting offset and the noise they scale by.
BM_BARO = 0  # BM_BARO + IMU_T0 .. IMU_ROW: the barometer's clock
BM_MAG = 4  # the magnetometer's clock, the same layout
BM_BARO_OFFSET = 8  # turn-on offset + drift so far, m
BM_BARO_NOISE = 9  # white noise, 1 sigma, m (noise scale applied)
BM_BARO_DRIFT = 10  # drift per sample, 1 sigma, m
BM_MAG_NOISE = 11  # white noise, 1 sigma, gauss (noise scale applied)
BM_SIZE = 12


@njit(cache=True)
def _due(clock, base, t_s):
    """-1 when no sample of the clock at ``clock[base:]`` is due at ``t_s``, else its noise row."""
    if t_s < clock[base + IMU_NEXT]:
        return -1
    return int(clock[base + IMU_ROW])


@njit(cache=True)
def _advance(clock, base, t_s):
    """Sampled at ``t_s``: the next noise row and the next instant t0 + k * period."""
    clock[base + IMU_ROW] += 1.0
    k = math.floor((t_s + _TIME_EPS_S - clock[base + IMU_T0]) / clock[base + IMU_PERIOD]) + 1
    clock[base + IMU_NEXT] = clock[base + IMU_T0] + k * clock[base + IMU_PERIOD] - _TIME_EPS_S


@njit(cache=True)
def sample_baro(z_m, t_s, bm, noise):
    """The barometer's altitude above home due at ``t_s`` (true height ``z_m``): NaN when none is
    due, +inf when its noise block is used up (refill with :meth:`SensorSuite.refill_baro_noise`)."""
    i = _due(bm, BM_BARO, t_s)
    if i < 0:
        return math.nan
    if i >= noise.shape[0]:
        return math.inf
    bm[BM_BARO_OFFSET] += noise[i, 1] * bm[BM_BARO_DRIFT]
    _advance(bm, BM_BARO, t_s)
    return z_m + bm[BM_BARO_OFFSET] + noise[i, 0] * bm[BM_BARO_NOISE]


@njit(cache=True)
def sample_mag(q, t_s, bm, noise, field, out):
    """The magnetometer's body-frame field due at ``t_s`` into ``out`` (true attitude ``q``):
    1 sampled, 0 none due, -1 noise block used up (:meth:`SensorSuite.refill_mag_noise`)."""
    i = _due(bm, BM_MAG, t_s)
    if i < 0:
        return 0
    if i >= noise.shape[0]:
        return -1
    _world_to_body(q, field, out)
    for j in range(3):
        out[j] += noise[i, j] * bm[BM_MAG_NOISE]
    _advance(bm, BM_MAG, t_s)
    return 1


@njit(cache=True)
def sample_imu(sf, w, t_s, clock, noise, sigma, bias, out):
    """The IMU sample due at ``t_s``, if one is, from the true specific force and body rates.

    Writes accel and gyro into ``out`` (at ``IMU_ACCEL`` and ``IMU_GYRO``), advances the bias
    random walks, the noise cursor and the clock; returns 1 when it sampled,
    0 when no sample is due, -1 when the noise block is used up (refill it with
    :meth:`SensorSuite.refill_imu_noise`, then call again).
    """
    if t_s < clock[IMU_NEXT]:
        return 0
    i = int(clock[IMU_ROW])
    if i >= noise.shape[0]:
        return -1
    for j in range(3):
        bias[IMU_ACCEL + j] += noise[i, IMU_ACCEL_WALK + j] * sigma[IMU_ACCEL_WALK + j]
        bias[IMU_GYRO + j] += noise[i, IMU_GYRO_WALK + j] * sigma[IMU_GYRO_WALK + j]
        out[IMU_ACCEL + j] = sf[j] + bias[IMU_ACCEL + j] + noise[i, IMU_ACCEL + j] * sigma[IMU_ACCEL + j]
        out[IMU_GYRO + j] = w[j] + bias[IMU_GYRO + j] + noise[i, IMU_GYRO + j] * sigma[IMU_GYRO + j]
    clock[IMU_ROW] = i + 1
    # the next instant t0 + k * period (instants already passed are skipped), as _Schedule does
    k = math.floor((t_s + _TIME_EPS_S - clock[IMU_T0]) / clock[IMU_PERIOD]) + 1
    clock[IMU_NEXT] = clock[IMU_T0] + k * clock[IMU_PERIOD] - _TIME_EPS_S
    return 1


# One GPS fix's standard normals: position noise, velocity noise, the wander's step.
_GPS_N_POS, _GPS_N_VEL, _GPS_N_WANDER = slice(0, 3), slice(3, 6), slice(6, 9)
_GPS_NOISE_ROWS = 9


class _Normals:
    """Standard normal draws from one generator, handed out in blocks."""

    def __init__(self, rng: np.random.Generator, width: int):
        self._rng = rng
        self._width = width
        self._block = rng.standard_normal((_NOISE_BLOCK, width))
        self._i = 0

    def row(self) -> np.ndarray:
        if self._i == _NOISE_BLOCK:
            self._block = self._rng.standard_normal((_NOISE_BLOCK, self._width))
            self._i = 0
        r = self._block[self._i]
        self._i += 1
        return r


class SensorSuite:
    """All sensors of the vehicle. ``sample(state, t_s)`` each physics step returns the samples due."""

    def __init__(self, params: SensorParams | None = None, seed: int = 0, home_alt_amsl_m: float = 0.0,
                 sky: CitySky | None = None):
        self.params = p = params if params is not None else SensorParams()
        self.home_alt_amsl_m = float(home_alt_amsl_m)
        # The sixth stream (multipath) leaves the first five as they were without a city sky.
        imu_rng, gps_rng, baro_rng, mag_rng, bias_rng, multipath_rng = (
            np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)
        )
        self.sky = sky
        """The city's GPS sky (``[gps] city_shading``): satellites in view, DOP, multipath."""
        self.sky_view: SkyView | None = None
        """The sky of the latest fix (None without a city sky)."""
        self._multipath_rng = multipath_rng
        self.gps_multipath_m = np.zeros(3)
        # IMU noise rows: accel, gyro, accel bias walk, gyro bias walk (used by the numba kernel)
        self._imu_rng = imu_rng
        self._imu_block = imu_rng.standard_normal((_NOISE_BLOCK, IMU_NOISE_WIDTH))
        self._imu_clock = np.array([math.nan, 1.0 / p.imu_rate_hz, math.inf, 0.0])
        self._imu_out = np.zeros(IMU_SAMPLE_SIZE)
        self._gps_noise = _Normals(gps_rng, _GPS_NOISE_ROWS)
        self._baro_rng, self._mag_rng = baro_rng, mag_rng
        self._baro_block = baro_rng.standard_normal((_NOISE_BLOCK, 2))  # white noise, drift
        self._mag_block = mag_rng.standard_normal((_NOISE_BLOCK, 3))
        accel_bias = bias_rng.standard_normal(3) * p.accel_bias_mps2
        gyro_bias = bias_rng.standard_normal(3) * p.gyro_bias_radps
        bm = np.zeros(BM_SIZE)
        for base, rate in ((BM_BARO, p.baro_rate_hz), (BM_MAG, p.mag_rate_hz)):
            bm[base + IMU_T0], bm[base + IMU_PERIOD], bm[base + IMU_NEXT] = math.nan, 1.0 / rate, math.inf
        bm[BM_BARO_OFFSET] = float(bias_rng.standard_normal() * p.baro_offset_m)
        bm[BM_BARO_NOISE] = p.baro_noise_m
        bm[BM_BARO_DRIFT] = p.baro_drift_m_per_sqrt_s * math.sqrt(1.0 / p.baro_rate_hz)
        bm[BM_MAG_NOISE] = p.mag_noise_gauss
        self._bm = bm
        self._mag_out = np.zeros(3)
        self.gps_wander_m = np.zeros(3)
        self.earth_field_gauss = earth_field_enu_gauss(
            p.mag_declination_deg, p.mag_inclination_deg, p.mag_field_gauss
        )
        self._noise_scale = 1.0
        self._gps_enabled = True
        self._gps_outages: list[tuple[float, float, int]] = []
        self._gps_pending: deque[tuple[float, GpsSample]] = deque()
        self._started = False
        self._gps_sched = None
        self._imu_dt_s = 1.0 / p.imu_rate_hz
        self._imu_sigma = np.concatenate(
            [
                np.full(3, p.accel_noise_mps2),
                np.full(3, p.gyro_noise_radps),
                np.full(3, p.accel_bias_walk_mps2_per_sqrt_s * math.sqrt(self._imu_dt_s)),
                np.full(3, p.gyro_bias_walk_radps_per_sqrt_s * math.sqrt(self._imu_dt_s)),
            ]
        )
        self._imu_scale = self._imu_sigma.copy()
        self._bias6 = np.concatenate([accel_bias, gyro_bias])

    # ----- fault injection -------------------------------------------------------------
    def gps_outage(self, start_s: float, end_s: float, fix_type: int = 1) -> None:
        """GPS fixes measured in [start_s, end_s) report ``fix_type`` (0 no GPS, 1 no fix), no position."""
        if not end_s > start_s:
            raise ValueError(f"gps_outage: end_s = {end_s} must be after start_s = {start_s}")
        if fix_type not in (0, 1):
            raise ValueError(f"gps_outage: fix_type = {fix_type}: use 0 (no GPS) or 1 (no fix)")
        self._gps_outages.append((float(start_s), float(end_s), int(fix_type)))

    def set_gps_enabled(self, enabled: bool) -> None:
        """Switch the receiver's fix off/on from now (like ArduPilot's SIM_GPS_DISABLE)."""
        self._gps_enabled = bool(enabled)

    def set_noise_scale(self, scale: float) -> None:
        """Multiply every sensor's white noise by ``scale`` from now (biases are unchanged)."""
        if not (math.isfinite(scale) and scale >= 0.0):
            raise ValueError(f"set_noise_scale: scale = {scale!r} must be a finite number >= 0")
        self._noise_scale = float(scale)
        self._imu_scale[:] = self._imu_sigma
        self._imu_scale[:6] *= scale
        self._bm[BM_BARO_NOISE] = self.params.baro_noise_m * scale
        self._bm[BM_MAG_NOISE] = self.params.mag_noise_gauss * scale

    @property
    def baro_offset_m(self) -> float:
        """The barometer's current offset (turn-on + drift so far), m."""
        return float(self._bm[BM_BARO_OFFSET])

    @property
    def noise_scale(self) -> float:
        return self._noise_scale

    @property
    def accel_bias_mps2(self) -> np.ndarray:
        """The accelerometer's current bias (turn-on + drift so far), for tests and reports."""
        return self._bias6[IMU_ACCEL : IMU_ACCEL + 3].copy()

    @property
    def gyro_bias_radps(self) -> np.ndarray:
        """The gyroscope's current bias (turn-on + drift so far)."""
        return self._bias6[IMU_GYRO : IMU_GYRO + 3].copy()

    # ----- sampling --------------------------------------------------------------------
    def sample(self, state, t_s: float) -> list:
        """The samples due at ``t_s`` given the true state now (IMU first, then baro, mag, GPS).

        The first call starts every sensor's clock; call it every physics step.
        """
        self._start(t_s)
        out: list = []
        clock = self._imu_clock
        r = sample_imu(state.specific_force_body_mps2, state.angular_velocity_radps, t_s, clock,
                       self._imu_block, self._imu_scale, self._bias6, self._imu_out)
        if r < 0:
            self.refill_imu_noise()
            r = sample_imu(state.specific_force_body_mps2, state.angular_velocity_radps, t_s, clock,
                           self._imu_block, self._imu_scale, self._bias6, self._imu_out)
        if r > 0:
            o = self._imu_out
            out.append(ImuSample(t_s=t_s, accel_mps2=o[IMU_ACCEL : IMU_ACCEL + 3].copy(),
                                  gyro_radps=o[IMU_GYRO : IMU_GYRO + 3].copy()))
        out += self.sample_slow(state, t_s)
        return out

    def sample_slow(self, state, t_s: float, baro_mag: bool = True) -> list:
        """The samples due at ``t_s`` except the IMU's (baro, mag, GPS), for a loop that samples
        the IMU itself with :func:`sample_imu`; the first :meth:`sample` must have started the clocks.
        ``baro_mag=False``: not the barometer's and magnetometer's (the loop samples them too)."""
        out: list = []
        if baro_mag:
            out += self._baro_mag(state, t_s)
        if t_s >= self._gps_sched.next_s:
            self._gps_sched.advance(t_s)
            self._measure_gps(state, t_s)
        pending = self._gps_pending
        while pending and pending[0][0] <= t_s + _TIME_EPS_S:
            out.append(pending.popleft()[1])
        return out

    def next_slow_s(self, baro_mag: bool = True) -> float:
        """When :meth:`sample_slow` has something next (a baro, mag or GPS measurement, or a fix
        delivered after its latency); the instant minus a rounding allowance. ``baro_mag=False``:
        as :meth:`sample_slow` with it."""
        t = self._gps_sched.next_s
        if baro_mag:
            t = min(t, self._bm[BM_BARO + IMU_NEXT], self._bm[BM_MAG + IMU_NEXT])
        if self._gps_pending:
            t = min(t, self._gps_pending[0][0] - _TIME_EPS_S)
        return t

    def imu_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(clock, noise block, noise sigmas, biases) for :func:`sample_imu`; live, changed in place."""
        return self._imu_clock, self._imu_block, self._imu_scale, self._bias6

    def baro_mag_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(state, baro noise, mag noise, Earth field) for :func:`sample_baro` and :func:`sample_mag`;
        live (a refill writes the noise blocks in place)."""
        return self._bm, self._baro_block, self._mag_block, self.earth_field_gauss

    def refill_baro_noise(self) -> None:
        """The barometer's next noise block, in place."""
        self._baro_block[:] = self._baro_rng.standard_normal(self._baro_block.shape)
        self._bm[BM_BARO + IMU_ROW] = 0.0

    def refill_mag_noise(self) -> None:
        """The magnetometer's next noise block, in place."""
        self._mag_block[:] = self._mag_rng.standard_normal(self._mag_block.shape)
        self._bm[BM_MAG + IMU_ROW] = 0.0

    def refill_imu_noise(self) -> None:
        """The next block of IMU noise, in place (the same draws as one generator call each)."""
        self._imu_rng.standard_normal(out=self._imu_block)
        self._imu_clock[IMU_ROW] = 0.0

    def _start(self, t_s: float) -> None:
        if self._started:
            return
        p = self.params
        self._started = True
        self._imu_clock[IMU_T0] = t_s
        self._imu_clock[IMU_NEXT] = t_s - _TIME_EPS_S
        for base in (BM_BARO, BM_MAG):
            self._bm[base + IMU_T0] = t_s
            self._bm[base + IMU_NEXT] = t_s - _TIME_EPS_S
        self._gps_sched = _Schedule(p.gps_rate_hz, t_s)

    def _baro_mag(self, state, t_s: float) -> list:
        """The baro and mag samples due at ``t_s`` (refilling their noise as the compiled loop does)."""
        out: list = []
        alt = sample_baro(float(state.position_m[2]), t_s, self._bm, self._baro_block)
        if alt == math.inf:
            self.refill_baro_noise()
            alt = sample_baro(float(state.position_m[2]), t_s, self._bm, self._baro_block)
        if alt == alt:  # not NaN: sampled
            amsl = self.home_alt_amsl_m + alt
            out.append(BaroSample(t_s=t_s, altitude_m=alt, pressure_hpa=pressure_hpa(amsl),
                                  temperature_c=15.0 - 0.0065 * amsl))
        m = self._mag_out
        r = sample_mag(state.quaternion, t_s, self._bm, self._mag_block, self.earth_field_gauss, m)
        if r < 0:
            self.refill_mag_noise()
            r = sample_mag(state.quaternion, t_s, self._bm, self._mag_block, self.earth_field_gauss, m)
        if r > 0:
            out.append(MagSample(t_s=t_s, field_gauss=m.copy()))
        return out

    def _gps_fix_type(self, t_s: float) -> int:
        if not self._gps_enabled:
            return 0
        for start, end, fix in self._gps_outages:
            if start <= t_s < end:
                return fix
        return 3

    def _measure_gps(self, state, t_s: float) -> None:
        p = self.params
        n = self._gps_noise.row()
        # The slow error keeps wandering whether or not there is a fix.
        a = math.exp(-1.0 / (p.gps_rate_hz * p.gps_wander_time_constant_s))
        self.gps_wander_m = a * self.gps_wander_m + math.sqrt(1.0 - a * a) * p.gps_wander_m * n[_GPS_N_WANDER]
        fix = self._gps_fix_type(t_s)
        view = None
        if self.sky is not None:
            view = self.sky_view = self.sky.view(state.position_m, t_s)
            # Multipath wanders whether or not there is a fix; its size follows the hidden sky.
            a_mp = math.exp(-1.0 / (p.gps_rate_hz * MULTIPATH_TIME_CONSTANT_S))
            sig = MULTIPATH_M_AT_HIDDEN_SKY * view.hidden_fraction * np.array([1.0, 1.0, 0.5])
            step = math.sqrt(1.0 - a_mp * a_mp) * sig * self._multipath_rng.standard_normal(3)
            self.gps_multipath_m = a_mp * self.gps_multipath_m + step
            if fix == 3 and not view.has_fix:
                fix = 1  # too few satellites in view (or too poor a geometry) for a 3-D fix
        if fix < 3:
            nan3 = np.full(3, np.nan)
            sample = GpsSample(
                t_s=t_s,
                position_m=nan3,
                velocity_mps=nan3.copy(),
                fix_type=fix,
                satellites=0 if fix == 0 else (view.in_view if view is not None else 3),
                eph_m=99.99,
                epv_m=99.99,
            )
        elif view is not None:
            k = self._noise_scale
            h_axis = GPS_UERE_M * view.hdop / math.sqrt(2.0)  # DRMS = UERE x HDOP, per axis / sqrt 2
            sigma_p = np.array([h_axis, h_axis, GPS_UERE_M * view.vdop])
            mp_h = MULTIPATH_M_AT_HIDDEN_SKY * view.hidden_fraction
            sample = GpsSample(
                t_s=t_s,
                position_m=state.position_m + self.gps_wander_m + self.gps_multipath_m
                + n[_GPS_N_POS] * sigma_p * k,
                velocity_mps=state.velocity_mps + n[_GPS_N_VEL] * (p.gps_velocity_noise_mps * k
                                                                  * max(1.0, view.hdop)),
                fix_type=3,
                satellites=view.in_view,
                eph_m=math.sqrt((h_axis * k) ** 2 + p.gps_wander_m**2 + mp_h**2),
                epv_m=math.sqrt((sigma_p[2] * k) ** 2 + p.gps_wander_m**2 + (0.5 * mp_h) ** 2),
            )
        else:
            k = self._noise_scale
            sigma_p = np.array([p.gps_horizontal_noise_m, p.gps_horizontal_noise_m, p.gps_vertical_noise_m])
            sample = GpsSample(
                t_s=t_s,
                position_m=state.position_m + self.gps_wander_m + n[_GPS_N_POS] * sigma_p * k,
                velocity_mps=state.velocity_mps + n[_GPS_N_VEL] * (p.gps_velocity_noise_mps * k),
                fix_type=3,
                satellites=p.gps_satellites,
                eph_m=math.hypot(p.gps_horizontal_noise_m * k, p.gps_wander_m),
                epv_m=math.hypot(p.gps_vertical_noise_m * k, p.gps_wander_m),
            )
        self._gps_pending.append((t_s + p.gps_latency_s, sample))
