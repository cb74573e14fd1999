"""AscTec Hummingbird rigid-body and motor model, integrated with fixed-step RK4.

The study's equations (1)-(6), after Michael, Mellinger et al., "The GRASP
Multiple Micro UAV Testbed" (IEEE RAM 2010):

* (1)-(2) rotor force and moment ``F_i = kF * w_i**2``, ``M_i = kM * w_i**2``
  with ``w_i`` in rpm;
* (3) first-order motor lag ``dw_i/dt = (w_cmd_i - w_i) / motor_tau_s``;
* (4) Newton: ``m dv/dt = R @ [0, 0, sum F_i] - drag_n_per_mps * (v - v_wind) - m g e_z``
  (linear aerodynamic drag on the air-relative velocity, in the world frame);
* (5) Euler: ``I dOmega/dt = M - Omega x (I Omega)`` with
  ``M = [L (F2 - F4), L (F3 - F1), M1 - M2 + M3 - M4]``;
* (6) the plus-configuration mixing that relates the four ``w_i**2`` to
  ``[sum F, Mx, My, Mz]`` (inverted in :mod:`autopilot.control`).

Frames (docs/ARCHITECTURE.md): world ENU, body FLU, quaternion ``[w, x, y, z]``
body -> world. Rotor order (plus configuration, seen from above):

======  ==========  ================  ===================================
rotor   position    spin (from above)  reaction moment on the body (z)
======  ==========  ================  ===================================
1       +x (front)  clockwise          ``+kM w1**2``
2       +y (left)   counter-clockwise  ``-kM w2**2``
3       -x (back)   clockwise          ``+kM w3**2``
4       -y (right)  counter-clockwise  ``-kM w4**2``
======  ==========  ================  ===================================

Rotor speed limits: a running motor is held within 1200..7800 rpm (the
Hummingbird's speed controller range: idle well below hover at ~4480 rpm,
maximum thrust 3.0 x weight). A command of 0 rpm or less means "motors off"
(disarmed); the rotor then spins down through the same lag.

Motor lag: ``motor_tau_s = 0.02`` s. Michael et al. identify the Hummingbird
motor as first order with gain ``k_m = 20 s^-1`` (50 ms); the project brief
asks for ~20 ms. The value is a parameter; the controller is tested to fly
with both (tests/sim/test_control.py).

Mass and wind are inputs of the kernel, not constants: ``P[P_MASS]`` is the
flying mass now (airframe + pack + parcels on board, ``protocol.airframe``)
and ``P[P_WIND:P_WIND + 3]`` the air's velocity at the vehicle (ENU, m/s,
steady wind plus turbulence, ``sitl.wind``); the simulation writes both as
parcels drop and the air moves.

Rotor shaft power (``IX_MECH_ENERGY``) is ``sum kM w_i**2 * Omega_i`` (the
static rotor's induced and profile power, Table I) plus the thrust's work on
the air-relative motion ``T . (v - v_wind)``: the first-order momentum-theory
terms for climbing (``m g v_z``) and for pushing the body through the air
(parasite power ``drag * airspeed**2``); descending gives some back. The
constants are calibrated against AscTec's published hover endurance
(docs/PHYSICS.md).

Not modelled: rotor gyroscopic torque, blade flapping, ground effect,
translational lift, the parcel's own drag and inertia.

The hot path is :func:`rk4_step`, a numba kernel on a flat float64 state
(layout in ``IX_*``); :class:`HummingbirdParams` is the typed boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from protocol.airframe import DRAG_N_PER_MPS, Airframe

RPM_TO_RADPS = 2.0 * math.pi / 60.0

# Flat state layout (float64[STATE_SIZE]).
IX_POS = 0  # 0:3 position ENU, m
IX_VEL = 3  # 3:6 velocity ENU, m/s
IX_QUAT = 6  # 6:10 quaternion [w, x, y, z] body -> world
IX_RATE = 10  # 10:13 body rates FLU, rad/s
IX_ROTOR = 13  # 13:17 rotor speeds, rpm
IX_MECH_ENERGY = 17  # cumulative rotor shaft energy sum(M_i * Omega_i) dt, J
# The same blocks as slices, for Python code outside the kernels.
POS = slice(IX_POS, IX_POS + 3)
VEL = slice(IX_VEL, IX_VEL + 3)
QUAT = slice(IX_QUAT, IX_QUAT + 4)
RATE = slice(IX_RATE, IX_RATE + 3)
ROTOR = slice(IX_ROTOR, IX_ROTOR + 4)
STATE_SIZE = 18
RK4_WORK_ROWS = 6
"""Rows of :func:`rk4_step`'s scratch array (four stages, the trial state, the clamped command)."""

# Flat parameter layout (float64[PARAM_SIZE]), see HummingbirdParams.as_array.
P_MASS, P_ARM, P_KF, P_KM, P_IXX, P_IYY, P_IZZ = 0, 1, 2, 3, 4, 5, 6
P_RPM_MIN, P_RPM_MAX, P_TAU, P_DRAG, P_G = 7, 8, 9, 10, 11
P_WIND = 12  # 12:15 air velocity at the vehicle, ENU m/s (an input that changes every step)
PARAM_SIZE = 15


@dataclass(frozen=True)
class HummingbirdParams(Airframe):
    """True airframe of the simulated AscTec Hummingbird: the shared Table I constants
    (``protocol.airframe``) plus what only the simulation knows."""

    motor_tau_s: float = 0.02
    drag_n_per_mps: float = DRAG_N_PER_MPS
    """Linear aerodynamic drag on the air-relative velocity (``protocol.airframe``)."""

    def __post_init__(self):
        super().__post_init__()
        if not (math.isfinite(self.motor_tau_s) and self.motor_tau_s > 0):
            raise ValueError(
                f"HummingbirdParams.motor_tau_s = {self.motor_tau_s!r}: must be positive and finite")
        if not (math.isfinite(self.drag_n_per_mps) and self.drag_n_per_mps >= 0):
            raise ValueError(f"HummingbirdParams.drag_n_per_mps = {self.drag_n_per_mps}: must be >= 0")

    def as_array(self) -> np.ndarray:
        return np.array([
            self.mass_kg, self.arm_length_m, self.k_force_n_per_rpm2, self.k_moment_nm_per_rpm2,
            self.inertia_xx_kgm2, self.inertia_yy_kgm2, self.inertia_zz_kgm2,
            self.rotor_min_rpm, self.rotor_max_rpm, self.motor_tau_s, self.drag_n_per_mps,
            self.gravity_mps2, 0.0, 0.0, 0.0,
        ])


def initial_state(position_m=(0.0, 0.0, 0.0), yaw_rad: float = 0.0,
                  velocity_mps=(0.0, 0.0, 0.0), rotor_rpm: float = 0.0) -> np.ndarray:
    """A flat state vector: level attitude with the given yaw, rotors at ``rotor_rpm``."""
    x = np.zeros(STATE_SIZE)
    x[IX_POS:IX_POS + 3] = position_m
    x[IX_VEL:IX_VEL + 3] = velocity_mps
    x[IX_QUAT] = math.cos(yaw_rad / 2)
    x[IX_QUAT + 3] = math.sin(yaw_rad / 2)
    x[IX_ROTOR:IX_ROTOR + 4] = rotor_rpm
    return x


@njit(cache=True)
def clamp_command(w_cmd, P, out):
    """Motor-controller limits: <= 0 is off, otherwise within [rotor_min, rotor_max] rpm."""
    for i in range(4):
        c = w_cmd[i]
        if not c > 0.0:  # also catches NaN
            out[i] = 0.0
        elif c < P[P_RPM_MIN]:
            out[i] = P[P_RPM_MIN]
        elif c > P[P_RPM_MAX]:
            out[i] = P[P_RPM_MAX]
        else:
            out[i] = c


@njit(cache=True)
def derivative(x, w_cmd, P, dx):
    """Time derivative of the flat state (equations (1)-(5)); w_cmd already clamped."""
    kf = P[P_KF]
    km = P[P_KM]
    L = P[P_ARM]
    m = P[P_MASS]
    w1 = x[IX_ROTOR]
    w2 = x[IX_ROTOR + 1]
    w3 = x[IX_ROTOR + 2]
    w4 = x[IX_ROTOR + 3]
    s1 = w1 * w1
    s2 = w2 * w2
    s3 = w3 * w3
    s4 = w4 * w4
    thrust = kf * (s1 + s2 + s3 + s4)
    mx = L * kf * (s2 - s4)
    my = L * kf * (s3 - s1)
    mz = km * (s1 - s2 + s3 - s4)
    qw = x[IX_QUAT]
    qx = x[IX_QUAT + 1]
    qy = x[IX_QUAT + 2]
    qz = x[IX_QUAT + 3]
    # Body z axis in the world: third column of R(q).
    bzx = 2.0 * (qx * qz + qw * qy)
    bzy = 2.0 * (qy * qz - qw * qx)
    bzz = 1.0 - 2.0 * (qx * qx + qy * qy)
    drag = P[P_DRAG]
    ax = x[IX_VEL] - P[P_WIND]
    ay = x[IX_VEL + 1] - P[P_WIND + 1]
    az = x[IX_VEL + 2] - P[P_WIND + 2]
    dx[IX_POS] = x[IX_VEL]
    dx[IX_POS + 1] = x[IX_VEL + 1]
    dx[IX_POS + 2] = x[IX_VEL + 2]
    dx[IX_VEL] = (thrust * bzx - drag * ax) / m
    dx[IX_VEL + 1] = (thrust * bzy - drag * ay) / m
    dx[IX_VEL + 2] = (thrust * bzz - drag * az) / m - P[P_G]
    p = x[IX_RATE]
    q = x[IX_RATE + 1]
    r = x[IX_RATE + 2]
    # q_dot = 0.5 * q (x) [0, omega]
    dx[IX_QUAT] = 0.5 * (-qx * p - qy * q - qz * r)
    dx[IX_QUAT + 1] = 0.5 * (qw * p + qy * r - qz * q)
    dx[IX_QUAT + 2] = 0.5 * (qw * q + qz * p - qx * r)
    dx[IX_QUAT + 3] = 0.5 * (qw * r + qx * q - qy * p)
    ixx = P[P_IXX]
    iyy = P[P_IYY]
    izz = P[P_IZZ]
    dx[IX_RATE] = (mx - (q * izz * r - r * iyy * q)) / ixx
    dx[IX_RATE + 1] = (my - (r * ixx * p - p * izz * r)) / iyy
    dx[IX_RATE + 2] = (mz - (p * iyy * q - q * ixx * p)) / izz
    inv_tau = 1.0 / P[P_TAU]
    for i in range(4):
        dx[IX_ROTOR + i] = (w_cmd[i] - x[IX_ROTOR + i]) * inv_tau
    # Shaft power M_i * Omega_i = kM w^2 * w * 2pi/60 (rotor speeds are >= 0), plus the
    # thrust's work on the air-relative motion (climb and parasite power).
    static = km * (s1 * abs(w1) + s2 * abs(w2) + s3 * abs(w3) + s4 * abs(w4)) * (2.0 * np.pi / 60.0)
    dx[IX_MECH_ENERGY] = max(0.0, static + thrust * (bzx * ax + bzy * ay + bzz * az))


@njit(cache=True)
def rk4_step(x, w_cmd, P, dt, work):
    """Advance ``x`` in place by one RK4 step of ``dt`` s.

    ``work`` is float64[RK4_WORK_ROWS or more, STATE_SIZE] (rows past those are the caller's).

    The motor command is clamped to the rotor limits first and held over the
    step (zero-order hold, as a motor controller sees it).
    """
    n = x.shape[0]
    wc = work[5, :4]
    clamp_command(w_cmd, P, wc)
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    xt = work[4]
    derivative(x, wc, P, k1)
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k1[i]
    derivative(xt, wc, P, k2)
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k2[i]
    derivative(xt, wc, P, k3)
    for i in range(n):
        xt[i] = x[i] + dt * k3[i]
    derivative(xt, wc, P, k4)
    for i in range(n):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    qw = x[IX_QUAT]
    qx = x[IX_QUAT + 1]
    qy = x[IX_QUAT + 2]
    qz = x[IX_QUAT + 3]
    qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    for i in range(IX_QUAT, IX_QUAT + 4):
        x[i] /= qn
    for i in range(IX_ROTOR, IX_ROTOR + 4):
        if x[i] < 0.0:
            x[i] = 0.0


@njit(cache=True)
def specific_force_body(x, P, out):
    """What an ideal accelerometer reads in flight: (thrust + drag) / m in body axes."""
    kf = P[P_KF]
    w1 = x[IX_ROTOR]
    w2 = x[IX_ROTOR + 1]
    w3 = x[IX_ROTOR + 2]
    w4 = x[IX_ROTOR + 3]
    thrust = kf * (w1 * w1 + w2 * w2 + w3 * w3 + w4 * w4)
    m = P[P_MASS]
    d = P[P_DRAG]
    qw = x[IX_QUAT]
    qx = x[IX_QUAT + 1]
    qy = x[IX_QUAT + 2]
    qz = x[IX_QUAT + 3]
    # Drag on the air-relative velocity in the world frame, rotated into the body by R^T.
    fx = -d * (x[IX_VEL] - P[P_WIND])
    fy = -d * (x[IX_VEL + 1] - P[P_WIND + 1])
    fz = -d * (x[IX_VEL + 2] - P[P_WIND + 2])
    out[0] = ((1 - 2 * (qy * qy + qz * qz)) * fx + 2 * (qx * qy + qw * qz) * fy
              + 2 * (qx * qz - qw * qy) * fz) / m
    out[1] = (2 * (qx * qy - qw * qz) * fx + (1 - 2 * (qx * qx + qz * qz)) * fy
              + 2 * (qy * qz + qw * qx) * fz) / m
    out[2] = (2 * (qx * qz + qw * qy) * fx + 2 * (qy * qz - qw * qx) * fy
              + (1 - 2 * (qx * qx + qy * qy)) * fz + thrust) / m


@njit(cache=True)
def gravity_reaction_body(x, g, out):
    """Accelerometer reading at rest on a surface: R^T [0, 0, g]."""
    qw = x[IX_QUAT]
    qx = x[IX_QUAT + 1]
    qy = x[IX_QUAT + 2]
    qz = x[IX_QUAT + 3]
    out[0] = 2 * (qx * qz - qw * qy) * g
    out[1] = 2 * (qy * qz + qw * qx) * g
    out[2] = (1 - 2 * (qx * qx + qy * qy)) * g


def rotation_matrix(q) -> np.ndarray:
    """Body -> world rotation matrix of a quaternion ``[w, x, y, z]`` (not for the hot path)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


class Dynamics:
    """The rigid body + motors as an object: owns a flat state and steps it with RK4."""

    def __init__(self, params: HummingbirdParams | None = None, dt_s: float = 0.002,
                 state: np.ndarray | None = None):
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"Dynamics dt_s = {dt_s!r}: must be positive")
        self.params = params or HummingbirdParams()
        self.p = self.params.as_array()
        self.dt_s = float(dt_s)
        self.x = initial_state() if state is None else np.array(state, dtype=float)
        if self.x.shape != (STATE_SIZE,):
            raise ValueError(f"Dynamics state shape {self.x.shape}: expected ({STATE_SIZE},)")
        self.work = np.zeros((RK4_WORK_ROWS, STATE_SIZE))

    def step(self, rotor_cmd_rpm: np.ndarray) -> None:
        rk4_step(self.x, rotor_cmd_rpm, self.p, self.dt_s, self.work)

    @property
    def mass_kg(self) -> float:
        return float(self.p[P_MASS])

    @mass_kg.setter
    def mass_kg(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"Dynamics mass_kg = {value!r}: must be positive")
        self.p[P_MASS] = value

    @property
    def wind_mps(self) -> np.ndarray:
        return self.p[P_WIND:P_WIND + 3].copy()

    @wind_mps.setter
    def wind_mps(self, value) -> None:
        self.p[P_WIND:P_WIND + 3] = value

    def total_energy_j(self) -> float:
        """Kinetic (translation + rotation) plus potential energy; rotors excluded."""
        x, pr = self.x, self.params
        m = self.mass_kg
        v2 = float(x[IX_VEL] ** 2 + x[IX_VEL + 1] ** 2 + x[IX_VEL + 2] ** 2)
        w = x[IX_RATE:IX_RATE + 3]
        rot = 0.5 * (pr.inertia_xx_kgm2 * w[0] ** 2 + pr.inertia_yy_kgm2 * w[1] ** 2
                     + pr.inertia_zz_kgm2 * w[2] ** 2)
        return 0.5 * m * v2 + rot + m * pr.gravity_mps2 * float(x[IX_POS + 2])
