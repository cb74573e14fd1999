"""Cascaded PID flight controller: position -> velocity -> tilt/thrust -> body rates -> rotor speeds.

Structure (the study's cascade, PX4's multicopter layout):

1. position P (xy and z gains) -> velocity correction, limited; added to the
   setpoint's velocity feed-forward;
2. velocity PID (+ acceleration feed-forward, + drag compensation) -> desired
   acceleration, horizontal acceleration limited; thrust vector
   ``f = m (a + g e_z)`` with vertical priority, tilt limited to
   ``ATC_TILT_MAX`` and total thrust to what the rotors can give;
3. attitude P on quaternions (PX4's reduced attitude: roll/pitch first, yaw
   weighted by ``ATC_ANG_YAW_P / ATC_ANG_RP_P``) -> body-rate setpoint, limited;
4. rate PID -> angular acceleration -> moments ``M = I alpha + w x I w``;
5. the study's equation (6) plus-configuration mixing, inverted exactly in
   ``w**2`` space, with saturation priority roll/pitch > collective > yaw.

Anti-windup: the velocity integrator stops integrating while the thrust
vector is limited (tilt, thrust or horizontal acceleration) and is clamped
to ``PSC_VEL_IMAX``; the rate integrator stops while the mixer saturates and
is clamped to ``ATC_RAT_IMAX``.

Gains. The study's Table II values are not available to this project (its
text is not in the repository), and the gains printed in Michael et al. 2010
belong to their rpm-domain linearised controller, not to this structure. The
starting point was therefore the loop bandwidths of the GRASP Hummingbird
controller (attitude ~8 rad/s, position ~1 rad/s, over a 20-50 ms motor lag)
written as gains of this cascade: position P 1.0, velocity PID 2.5/1.0/0.05,
attitude P 8, rate PID 30/10/0.3. Changes needed to fly well, each measured
in closed loop (tests/sim):

* velocity P 2.5 -> 3.0, I 1.0 -> 0.6 and position P 1.0 -> 1.3: with the
  first set a 10 m step undershot and crept in (the velocity integrator
  charged while braking: still 0.16 m short 5 s after the step); now it
  arrives with ~0.02 m overshoot and is within 0.1 m after ~4 s;
* conditional-integration anti-windup on both integrators (above) so the
  tilt limit during a step does not wind the velocity integrator;
* ``PSC_VELXY_MAX`` 3 m/s caps the position loop's correction: guidance
  gives the path speed as velocity feed-forward, the P term only fixes
  errors, so a large position error cannot command a dash;
* a drag feed-forward ``PSC_DRAG_COMP`` = drag / mass (0.1 /s): cruise at
  10 m/s holds 10.00 m/s instead of 9.94 m/s while the integrator catches up;
* a held setpoint (guidance at 50 Hz, control at 500 Hz) is moved along its
  velocity by its age, so the position setpoint does not lag at 10 m/s.

The rate loop was also flown with P 60 and 90 and with a 50 ms motor lag
(Michael et al.'s identified value) without oscillation; 30 is kept for
margin against estimator noise.

Mass: the thrust ``f = m (a + g e_z)`` uses :attr:`Controller.mass_kg`, the
airframe with its pack plus the payload the mission declares (each
``DO_GRIPPER`` release gives its parcel's mass in param3, see
``gcs/mission/builder.py``); the velocity integrator absorbs what the
declaration gets wrong, up to ``PSC_VEL_IMAX``.

The controller flies on the estimate (:class:`autopilot.messages.Estimate`),
never on the simulator's truth. Rotor order as in ``sitl.dynamics``:
1 front (+x), 2 left (+y), 3 back (-x), 4 right (-y); rotors 1 and 3 make
a positive yaw reaction moment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from numba import njit

from autopilot.messages import Estimate, MotorCommand, Setpoint
from protocol.airframe import Airframe


@dataclass(frozen=True)
class AirframeParams(Airframe):
    """What the autopilot knows of its airframe: the shared Hummingbird constants."""

    def as_array(self) -> np.ndarray:
        return np.array([
            self.mass_kg, self.arm_length_m, self.k_force_n_per_rpm2, self.k_moment_nm_per_rpm2,
            self.inertia_xx_kgm2, self.inertia_yy_kgm2, self.inertia_zz_kgm2,
            self.rotor_min_rpm, self.rotor_max_rpm, self.gravity_mps2,
        ])


A_MASS, A_ARM, A_KF, A_KM, A_IXX, A_IYY, A_IZZ, A_RPM_MIN, A_RPM_MAX, A_G = range(10)


@dataclass(frozen=True)
class ControlGains:
    """Cascaded PID gains and limits; ``PARAM_NAMES`` gives each its MAVLink parameter name."""

    pos_xy_p: float = 1.3
    """1/s: velocity correction per metre of horizontal position error."""
    pos_z_p: float = 1.5
    vel_xy_p: float = 3.0
    """1/s: acceleration per m/s of velocity error."""
    vel_xy_i: float = 0.6
    """1/s^2."""
    vel_xy_d: float = 0.05
    """s (dimensionless on acceleration): damping on measured acceleration."""
    vel_z_p: float = 4.0
    vel_z_i: float = 2.0
    vel_z_d: float = 0.0
    att_rp_p: float = 8.0
    """1/s: body-rate setpoint per radian of roll/pitch error."""
    att_yaw_p: float = 3.0
    rate_rp_p: float = 30.0
    """1/s: angular acceleration per rad/s of rate error."""
    rate_rp_i: float = 10.0
    rate_rp_d: float = 0.3
    rate_yaw_p: float = 10.0
    rate_yaw_i: float = 2.0
    tilt_max_deg: float = 35.0
    vel_xy_max_mps: float = 3.0
    """Limit of the position loop's horizontal velocity correction."""
    vel_up_max_mps: float = 3.0
    vel_down_max_mps: float = 1.5
    acc_xy_max_mps2: float = 7.0
    rate_rp_max_dps: float = 220.0
    rate_yaw_max_dps: float = 90.0
    vel_i_max_mps2: float = 3.0
    rate_i_max_radps2: float = 20.0
    drag_comp_1ps: float = 0.1
    """Acceleration feed-forward per m/s of desired velocity (drag / mass)."""

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"ControlGains.{f.name} ({PARAM_NAMES[f.name]}) = {v!r}: "
                                 "must be finite and >= 0")
        if not 0 < self.tilt_max_deg < 80:
            raise ValueError(f"ControlGains.tilt_max_deg (ATC_TILT_MAX) = {self.tilt_max_deg}: "
                             "must be in (0, 80)")

    def as_array(self) -> np.ndarray:
        v = [float(getattr(self, f.name)) for f in fields(self)]
        v[G_TILT_MAX] = math.radians(self.tilt_max_deg)
        v[G_RATE_RP_MAX] = math.radians(self.rate_rp_max_dps)
        v[G_RATE_YAW_MAX] = math.radians(self.rate_yaw_max_dps)
        return np.array(v)

    def params(self) -> dict[str, float]:
        """MAVLink parameter name -> value."""
        return {PARAM_NAMES[f.name]: float(getattr(self, f.name)) for f in fields(self)}

    def with_param(self, name: str, value: float) -> ControlGains:
        """A copy with the MAVLink parameter ``name`` set (ValueError if unknown or invalid)."""
        field_name = _FIELD_OF_PARAM.get(name)
        if field_name is None:
            raise ValueError(f"unknown control parameter {name!r}")
        return replace(self, **{field_name: float(value)})


PARAM_NAMES: dict[str, str] = {
    "pos_xy_p": "PSC_POSXY_P", "pos_z_p": "PSC_POSZ_P",
    "vel_xy_p": "PSC_VELXY_P", "vel_xy_i": "PSC_VELXY_I", "vel_xy_d": "PSC_VELXY_D",
    "vel_z_p": "PSC_VELZ_P", "vel_z_i": "PSC_VELZ_I", "vel_z_d": "PSC_VELZ_D",
    "att_rp_p": "ATC_ANG_RP_P", "att_yaw_p": "ATC_ANG_YAW_P",
    "rate_rp_p": "ATC_RAT_RP_P", "rate_rp_i": "ATC_RAT_RP_I", "rate_rp_d": "ATC_RAT_RP_D",
    "rate_yaw_p": "ATC_RAT_YAW_P", "rate_yaw_i": "ATC_RAT_YAW_I",
    "tilt_max_deg": "ATC_TILT_MAX", "vel_xy_max_mps": "PSC_VELXY_MAX",
    "vel_up_max_mps": "PSC_VELUP_MAX", "vel_down_max_mps": "PSC_VELDN_MAX",
    "acc_xy_max_mps2": "PSC_ACCXY_MAX", "rate_rp_max_dps": "ATC_RATE_RP_MAX",
    "rate_yaw_max_dps": "ATC_RATE_Y_MAX", "vel_i_max_mps2": "PSC_VEL_IMAX",
    "rate_i_max_radps2": "ATC_RAT_IMAX", "drag_comp_1ps": "PSC_DRAG_COMP",
}
_FIELD_OF_PARAM = {v: k for k, v in PARAM_NAMES.items()}
_GAIN_INDEX = {f.name: i for i, f in enumerate(fields(ControlGains))}
(G_POS_XY_P, G_POS_Z_P, G_VEL_XY_P, G_VEL_XY_I, G_VEL_XY_D, G_VEL_Z_P, G_VEL_Z_I, G_VEL_Z_D,
 G_ATT_RP_P, G_ATT_YAW_P, G_RATE_RP_P, G_RATE_RP_I, G_RATE_RP_D, G_RATE_YAW_P, G_RATE_YAW_I,
 G_TILT_MAX, G_VEL_XY_MAX, G_VEL_UP_MAX, G_VEL_DN_MAX, G_ACC_XY_MAX, G_RATE_RP_MAX,
 G_RATE_YAW_MAX, G_VEL_IMAX, G_RATE_IMAX, G_DRAG_COMP) = range(25)
assert len(_GAIN_INDEX) == 25 and set(PARAM_NAMES) == set(_GAIN_INDEX)

# Controller memory layout (float64[M_SIZE]).
M_VEL_I = 0  # 0:3 velocity integrator, m/s^2
M_RATE_I = 3  # 3:6 rate integrator, rad/s^2
M_PREV_VEL = 6  # 6:9
M_PREV_RATE = 9  # 9:12
M_INIT = 12
M_ACC_F = 13  # 13:16 filtered measured acceleration (velocity D term)
M_DRATE_F = 16  # 16:19 filtered rate derivative (rate D term)
M_SIZE = 19

# Diagnostics layout (float64[INFO_SIZE]).
I_THRUST_N = 0
I_TILT_CMD_RAD = 1
I_SAT_VEL = 2
I_SAT_MIX = 3
I_RATE_SP = 4  # 4:7
I_QD = 7  # 7:11 desired attitude
INFO_SIZE = 11

D_FILTER_TAU_S = 0.02
"""Low-pass time constant of both D terms (differentiated estimates are noisy)."""


@njit(cache=True)
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


@njit(cache=True)
def _dcm_to_quat(r00, r01, r02, r10, r11, r12, r20, r21, r22):
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    if r00 > r11 and r00 > r22:
        s = math.sqrt(1.0 + r00 - r11 - r22) * 2.0
        return (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    if r11 > r22:
        s = math.sqrt(1.0 + r11 - r00 - r22) * 2.0
        return (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    s = math.sqrt(1.0 + r22 - r00 - r11) * 2.0
    return (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s


@njit(cache=True)
def mix(thrust_n, mx, my, mz, A, out_rpm):
    """Equation (6) inverted: [T, Mx, My, Mz] -> rotor rpm; returns True if it saturated.

    Priority when the rotors cannot give everything: roll/pitch moments, then
    collective thrust, then yaw moment.
    """
    kf = A[A_KF]
    S = thrust_n / kf
    X = mx / (kf * A[A_ARM])
    Y = my / (kf * A[A_ARM])
    Z = mz / A[A_KM]
    lo = A[A_RPM_MIN] * A[A_RPM_MIN]
    hi = A[A_RPM_MAX] * A[A_RPM_MAX]
    sat = False
    span = max(abs(X), abs(Y))
    if span > hi - lo:
        k = (hi - lo) / span
        X *= k
        Y *= k
        sat = True
    c1 = -0.5 * Y
    c2 = 0.5 * X
    c3 = 0.5 * Y
    c4 = -0.5 * X
    cmax = max(max(c1, c2), max(c3, c4))
    cmin = min(min(c1, c2), min(c3, c4))
    b = 0.25 * S
    if b + cmax > hi:
        b = hi - cmax
        sat = True
    if b + cmin < lo:
        b = lo - cmin
        sat = True
    u1 = b + c1
    u2 = b + c2
    u3 = b + c3
    u4 = b + c4
    y = 0.25 * Z
    k = 1.0
    if y > 0.0:
        k = min(k, (hi - u1) / y, (hi - u3) / y, (u2 - lo) / y, (u4 - lo) / y)
    elif y < 0.0:
        k = min(k, (u1 - lo) / -y, (u3 - lo) / -y, (hi - u2) / -y, (hi - u4) / -y)
    if k < 1.0:
        sat = True
        k = max(k, 0.0)
    y *= k
    out_rpm[0] = math.sqrt(min(hi, max(lo, u1 + y)))
    out_rpm[1] = math.sqrt(min(hi, max(lo, u2 - y)))
    out_rpm[2] = math.sqrt(min(hi, max(lo, u3 + y)))
    out_rpm[3] = math.sqrt(min(hi, max(lo, u4 - y)))
    return sat


@njit(cache=True)
def control_step(pos, vel, quat, rate, sp_pos, sp_vel, sp_acc, sp_yaw, sp_age, G, A, M, dt, out_rpm,
                 info):
    """One cascaded-PID update on flat arrays (see the module docstring); writes out_rpm.

    ``sp_age`` (s): how long ago the setpoint was computed; its position is
    moved along its velocity by that much (guidance runs slower than control).
    """
    m = A[A_MASS]
    g = A[A_G]
    if M[M_INIT] == 0.0:
        for i in range(3):
            M[M_PREV_VEL + i] = vel[i]
            M[M_PREV_RATE + i] = rate[i]
        M[M_INIT] = 1.0
    alpha = dt / (dt + D_FILTER_TAU_S)

    # 1. Position P -> velocity setpoint.
    vcx = G[G_POS_XY_P] * (sp_pos[0] + sp_vel[0] * sp_age - pos[0])
    vcy = G[G_POS_XY_P] * (sp_pos[1] + sp_vel[1] * sp_age - pos[1])
    vcz = G[G_POS_Z_P] * (sp_pos[2] + sp_vel[2] * sp_age - pos[2])
    n = math.sqrt(vcx * vcx + vcy * vcy)
    if n > G[G_VEL_XY_MAX]:
        vcx *= G[G_VEL_XY_MAX] / n
        vcy *= G[G_VEL_XY_MAX] / n
    vcz = min(G[G_VEL_UP_MAX], max(-G[G_VEL_DN_MAX], vcz))
    vdx = sp_vel[0] + vcx
    vdy = sp_vel[1] + vcy
    vdz = sp_vel[2] + vcz
    evx = vdx - vel[0]
    evy = vdy - vel[1]
    evz = vdz - vel[2]

    # 2. Velocity PID -> acceleration -> thrust vector.
    for i in range(3):
        acc = (vel[i] - M[M_PREV_VEL + i]) / dt
        M[M_ACC_F + i] += alpha * (acc - M[M_ACC_F + i])
        M[M_PREV_VEL + i] = vel[i]
    dc = G[G_DRAG_COMP]
    ax = sp_acc[0] + G[G_VEL_XY_P] * evx + M[M_VEL_I] - G[G_VEL_XY_D] * M[M_ACC_F] + dc * vdx
    ay = sp_acc[1] + G[G_VEL_XY_P] * evy + M[M_VEL_I + 1] - G[G_VEL_XY_D] * M[M_ACC_F + 1] + dc * vdy
    az = sp_acc[2] + G[G_VEL_Z_P] * evz + M[M_VEL_I + 2] - G[G_VEL_Z_D] * M[M_ACC_F + 2] + dc * vdz
    sat_xy = False
    n = math.sqrt(ax * ax + ay * ay)
    if n > G[G_ACC_XY_MAX]:
        ax *= G[G_ACC_XY_MAX] / n
        ay *= G[G_ACC_XY_MAX] / n
        sat_xy = True
    t_max = 4.0 * A[A_KF] * A[A_RPM_MAX] * A[A_RPM_MAX]
    t_min = 4.0 * A[A_KF] * A[A_RPM_MIN] * A[A_RPM_MIN]
    fz = m * (az + g)
    sat_z = False
    if fz > 0.9 * t_max:
        fz = 0.9 * t_max
        sat_z = True
    elif fz < t_min:
        fz = t_min
        sat_z = True
    fx = m * ax
    fy = m * ay
    fxy_max = min(fz * math.tan(G[G_TILT_MAX]), math.sqrt(max(t_max * t_max - fz * fz, 0.0)))
    n = math.sqrt(fx * fx + fy * fy)
    if n > fxy_max:
        fx *= fxy_max / n
        fy *= fxy_max / n
        sat_xy = True
    imax = G[G_VEL_IMAX]
    if not sat_xy:
        M[M_VEL_I] = min(imax, max(-imax, M[M_VEL_I] + G[G_VEL_XY_I] * evx * dt))
        M[M_VEL_I + 1] = min(imax, max(-imax, M[M_VEL_I + 1] + G[G_VEL_XY_I] * evy * dt))
    if not (sat_z and (fz > t_min) == (evz > 0.0)):
        M[M_VEL_I + 2] = min(imax, max(-imax, M[M_VEL_I + 2] + G[G_VEL_Z_I] * evz * dt))

    # 3. Desired attitude: body z along f, heading sp_yaw.
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    zdx = fx / fn
    zdy = fy / fn
    zdz = fz / fn
    cy = math.cos(sp_yaw)
    sy = math.sin(sp_yaw)
    # y_d = z_d x x_c with x_c = (cy, sy, 0)
    ydx = -zdz * sy
    ydy = zdz * cy
    ydz = zdx * sy - zdy * cy
    n = math.sqrt(ydx * ydx + ydy * ydy + ydz * ydz)
    ydx /= n
    ydy /= n
    ydz /= n
    xdx = ydy * zdz - ydz * zdy
    xdy = ydz * zdx - ydx * zdz
    xdz = ydx * zdy - ydy * zdx
    d0, d1, d2, d3 = _dcm_to_quat(xdx, ydx, zdx, xdy, ydy, zdy, xdz, ydz, zdz)

    q0 = quat[0]
    q1 = quat[1]
    q2 = quat[2]
    q3 = quat[3]
    qn = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q0 /= qn
    q1 /= qn
    q2 /= qn
    q3 /= qn
    ezx = 2.0 * (q1 * q3 + q0 * q2)
    ezy = 2.0 * (q2 * q3 - q0 * q1)
    ezz = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    # Reduced attitude: shortest world rotation taking e_z onto z_d, applied to q.
    cw = 1.0 + ezx * zdx + ezy * zdy + ezz * zdz
    cx = ezy * zdz - ezz * zdy
    cyy = ezz * zdx - ezx * zdz
    cz = ezx * zdy - ezy * zdx
    if cw < 1e-6:  # thrust axis reversed: any perpendicular rotation axis will do
        cw, cx, cyy, cz = 0.0, 1.0, 0.0, 0.0
    n = math.sqrt(cw * cw + cx * cx + cyy * cyy + cz * cz)
    r0, r1, r2, r3 = _qmul(cw / n, cx / n, cyy / n, cz / n, q0, q1, q2, q3)
    # Mix in the yaw part of the full desired attitude, weighted.
    yaw_w = min(1.0, G[G_ATT_YAW_P] / max(G[G_ATT_RP_P], 1e-9))
    m0, m1, m2, m3 = _qmul(r0, -r1, -r2, -r3, d0, d1, d2, d3)
    if m0 < 0.0:
        m0, m3 = -m0, -m3
    m0 = min(1.0, max(-1.0, m0))
    m3 = min(1.0, max(-1.0, m3))
    f0, f1, f2, f3 = _qmul(r0, r1, r2, r3, math.cos(yaw_w * math.acos(m0)), 0.0, 0.0,
                           math.sin(yaw_w * math.asin(m3)))
    e0, e1, e2, e3 = _qmul(q0, -q1, -q2, -q3, f0, f1, f2, f3)
    sgn = 1.0 if e0 >= 0.0 else -1.0
    kp = G[G_ATT_RP_P]
    wsx = min(G[G_RATE_RP_MAX], max(-G[G_RATE_RP_MAX], 2.0 * sgn * e1 * kp))
    wsy = min(G[G_RATE_RP_MAX], max(-G[G_RATE_RP_MAX], 2.0 * sgn * e2 * kp))
    wsz = min(G[G_RATE_YAW_MAX], max(-G[G_RATE_YAW_MAX], 2.0 * sgn * e3 * kp))

    # 4. Rate PID -> moments.
    for i in range(3):
        dr = (rate[i] - M[M_PREV_RATE + i]) / dt
        M[M_DRATE_F + i] += alpha * (dr - M[M_DRATE_F + i])
        M[M_PREV_RATE + i] = rate[i]
    ex = wsx - rate[0]
    ey = wsy - rate[1]
    ez = wsz - rate[2]
    alx = G[G_RATE_RP_P] * ex + M[M_RATE_I] - G[G_RATE_RP_D] * M[M_DRATE_F]
    aly = G[G_RATE_RP_P] * ey + M[M_RATE_I + 1] - G[G_RATE_RP_D] * M[M_DRATE_F + 1]
    alz = G[G_RATE_YAW_P] * ez + M[M_RATE_I + 2]
    p = rate[0]
    q = rate[1]
    r = rate[2]
    ixx = A[A_IXX]
    iyy = A[A_IYY]
    izz = A[A_IZZ]
    mx = ixx * alx + (q * izz * r - r * iyy * q)
    my = iyy * aly + (r * ixx * p - p * izz * r)
    mz = izz * alz + (p * iyy * q - q * ixx * p)
    thrust = max(t_min, fx * ezx + fy * ezy + fz * ezz)

    # 5. Mixer (equation (6)).
    sat_mix = mix(thrust, mx, my, mz, A, out_rpm)
    if not sat_mix:
        rimax = G[G_RATE_IMAX]
        M[M_RATE_I] = min(rimax, max(-rimax, M[M_RATE_I] + G[G_RATE_RP_I] * ex * dt))
        M[M_RATE_I + 1] = min(rimax, max(-rimax, M[M_RATE_I + 1] + G[G_RATE_RP_I] * ey * dt))
        M[M_RATE_I + 2] = min(rimax, max(-rimax, M[M_RATE_I + 2] + G[G_RATE_YAW_I] * ez * dt))

    info[I_THRUST_N] = thrust
    info[I_TILT_CMD_RAD] = math.acos(min(1.0, zdz))
    info[I_SAT_VEL] = 1.0 if (sat_xy or sat_z) else 0.0
    info[I_SAT_MIX] = 1.0 if sat_mix else 0.0
    info[I_RATE_SP] = wsx
    info[I_RATE_SP + 1] = wsy
    info[I_RATE_SP + 2] = wsz
    info[I_QD] = d0
    info[I_QD + 1] = d1
    info[I_QD + 2] = d2
    info[I_QD + 3] = d3


def _f64(a) -> np.ndarray:
    if type(a) is np.ndarray and a.dtype == np.float64:
        return a
    return np.ascontiguousarray(a, dtype=np.float64)


class Controller:
    """The cascaded PID with its integrator memory; call :meth:`update` at the physics rate."""

    def __init__(self, gains: ControlGains | None = None, airframe: AirframeParams | None = None):
        self.airframe = airframe or AirframeParams()
        self._a = self.airframe.as_array()
        self.gains = gains or ControlGains()
        self._mem = np.zeros(M_SIZE)
        self._last_sp: Setpoint | None = None
        self._sp_age_s = 0.0
        self.info = np.zeros(INFO_SIZE)
        """Diagnostics of the last update (layout ``I_*``)."""

    @property
    def mass_kg(self) -> float:
        """The flying mass the thrust is computed for (airframe + pack + declared payload)."""
        return float(self._a[A_MASS])

    @mass_kg.setter
    def mass_kg(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"Controller.mass_kg = {value!r}: must be positive")
        self._a[A_MASS] = value

    @property
    def gains(self) -> ControlGains:
        return self._gains

    @gains.setter
    def gains(self, gains: ControlGains) -> None:
        if not isinstance(gains, ControlGains):
            raise TypeError(f"Controller.gains must be ControlGains, not {type(gains).__name__}")
        self._gains = gains
        self._g = gains.as_array()

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(gains, airframe, memory, diagnostics) as :func:`control_step` reads and writes them.

        For a compiled loop that runs the PID itself; take them again after a gain
        change (a new gains array)."""
        return self._g, self._a, self._mem, self.info

    def reset(self) -> None:
        """Clear integrators and derivative memory (call on arming and after landing)."""
        self._mem[:] = 0.0
        self._last_sp = None

    def update_arrays(self, pos, vel, quat, rate, sp_pos, sp_vel, sp_acc, sp_yaw_rad: float,
                      dt_s: float, out_rpm: np.ndarray, sp_age_s: float = 0.0) -> np.ndarray:
        """Array-level update for hot loops: writes and returns ``out_rpm`` (float64[4])."""
        control_step(pos, vel, quat, rate, sp_pos, sp_vel, sp_acc, float(sp_yaw_rad),
                     float(sp_age_s), self._g,
                     self._a, self._mem, float(dt_s), out_rpm, self.info)
        return out_rpm

    def update(self, estimate: Estimate, setpoint: Setpoint, dt_s: float) -> MotorCommand:
        """Rotor speed command for the estimated state and the setpoint.

        Passing the same Setpoint object again (guidance slower than control)
        moves its position along its velocity by the time since it was first given.
        """
        if not dt_s > 0:
            raise ValueError(f"Controller.update dt_s = {dt_s!r}: must be > 0")
        if setpoint is self._last_sp:
            self._sp_age_s += dt_s
        else:
            self._last_sp = setpoint
            self._sp_age_s = 0.0
        out = np.empty(4)
        control_step(_f64(estimate.position_m), _f64(estimate.velocity_mps),
                     _f64(estimate.quaternion), _f64(estimate.angular_velocity_radps),
                     _f64(setpoint.position_m), _f64(setpoint.velocity_mps),
                     _f64(setpoint.acceleration_mps2), float(setpoint.yaw_rad), self._sp_age_s, self._g,
                     self._a, self._mem, float(dt_s), out, self.info)
        return MotorCommand(out)
