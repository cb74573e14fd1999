"""Small typed messages exchanged between autopilot modules (PX4's uORB in miniature).

Frames: world is local ENU metres about home (x east, y north, z up); body is
FLU (x forward, y left, z up). Quaternions are ``[w, x, y, z]`` and rotate
body vectors into the world frame. MAVLink's NED/FRD appears only in
``autopilot/node/`` and ``protocol/geodesy.py``.

The SITL produces the sensor samples; everything here is what the vehicle
would see on real hardware.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _vec(n: int = 3):
    return field(default_factory=lambda: np.zeros(n))


@dataclass(frozen=True)
class ImuSample:
    """Accelerometer specific force (m/s², body, includes -g: +g up at rest) and gyro (rad/s, body)."""

    t_s: float
    accel_mps2: np.ndarray
    gyro_radps: np.ndarray


GPS_UERE_M = 0.4
"""User-equivalent range error (1 sigma, m) of the simulated receiver: the one assumption
behind GPS_RAW_INT's HDOP/VDOP. A receiver's 1-sigma error is DOP x UERE (horizontal: the
radial DRMS), so HDOP = DRMS / UERE. The simulated receiver's 0.2 m per-axis noise is that
of a dual-frequency, corrected receiver (UERE ~0.4 m), which makes the HDOP ~0.8 that 14
satellites in open sky give; a single-frequency receiver (UERE 1-2 m) would be ~5x noisier."""


@dataclass(frozen=True)
class GpsSample:
    """A GPS fix already in local ENU metres (the receiver's lat/lon through geodesy)."""

    t_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray
    fix_type: int = 3
    """MAVLink GPS_FIX_TYPE: 0 no GPS, 1 no fix, 3 3D fix."""
    satellites: int = 12
    eph_m: float = 1.0
    """The receiver's 1-sigma position accuracy per horizontal axis, m."""
    epv_m: float = 1.5
    """... and vertically, m."""


@dataclass(frozen=True)
class BaroSample:
    """Barometric altitude above home (m) and pressure (hPa)."""

    t_s: float
    altitude_m: float
    pressure_hpa: float
    temperature_c: float = 20.0


@dataclass(frozen=True)
class MagSample:
    """Magnetic field in body axes (gauss)."""

    t_s: float
    field_gauss: np.ndarray


@dataclass(frozen=True)
class BatterySample:
    """The battery monitor: pack voltage, current and what it has counted since boot."""

    t_s: float
    voltage_v: float
    current_a: float
    remaining_pct: float
    consumed_mah: float
    energy_used_j: float


@dataclass(frozen=True)
class CrashReport:
    """A crash detector's report (impact, tumbling): the vehicle cuts its motors."""

    t_s: float
    reason: str


@dataclass(frozen=True)
class Estimate:
    """The estimator's belief; the controller flies on this, never on truth."""

    t_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray
    quaternion: np.ndarray
    angular_velocity_radps: np.ndarray
    position_std_m: float = 0.0
    converged: bool = False
    healthy: bool = True
    """False while the estimate is degraded (e.g. GPS lost)."""


@dataclass(frozen=True)
class Setpoint:
    """What the position controller should track (ENU)."""

    position_m: np.ndarray
    velocity_mps: np.ndarray = _vec()
    acceleration_mps2: np.ndarray = _vec()
    yaw_rad: float = 0.0
    """ENU yaw: 0 = facing east, counter-clockwise positive."""


@dataclass(frozen=True)
class GuidedTarget:
    """Where GUIDED should go (SET_POSITION_TARGET_*, DO_REPOSITION, a current = 2 mission item), in ENU.

    A position (hold there on arrival), a velocity (flown for ``timeout_s``,
    then hold, as ArduCopter's GUID_TIMEOUT), or both (the velocity is the
    feed-forward towards the position). ``yaw_rad`` None keeps the heading.
    """

    position_m: np.ndarray | None = None
    velocity_mps: np.ndarray | None = None
    yaw_rad: float | None = None
    speed_mps: float | None = None
    """Horizontal speed to a position (None: the cruise speed)."""
    timeout_s: float = 3.0


@dataclass(frozen=True)
class MotorCommand:
    """Commanded rotor speeds (rpm), rotor order as in ``sitl.dynamics``."""

    rotor_speed_rpm: np.ndarray
