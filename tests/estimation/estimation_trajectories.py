"""Analytic truth trajectories (no dynamics model needed) and a lockstep sensor->estimator harness.

A multirotor is differentially flat: from position, its acceleration and a yaw
angle follow the attitude (thrust along body z), the specific force and the
body rates. So a smooth position function gives an exact ``VehicleState``
for every instant, and the estimator can be judged against it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from autopilot.estimator import Estimator, EstimatorParams, estimation_error
from autopilot.messages import BaroSample, GpsSample, ImuSample, MagSample
from protocol.airframe import GRAVITY_MPS2
from protocol.geometry import matrix_to_quaternion
from sitl.sensors import SensorParams, SensorSuite
from sitl.state import VehicleState

TRUCK_PAD_M = np.array([277.5, -550.0, 52.5])
DT_S = 0.002


def _smoothstep(u: float) -> tuple[float, float, float]:
    """s(u) = 3u^2 - 2u^3 on [0, 1], its derivative and integral."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.5 + (u - 1.0)
    return 3 * u * u - 2 * u**3, 6 * u - 6 * u * u, u**3 - 0.5 * u**4


def _attitude(acc_w: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Body->world rotation with body z along the thrust (acc + g) and body x toward yaw."""
    z = acc_w + np.array([0.0, 0.0, GRAVITY_MPS2])
    z = z / np.linalg.norm(z)
    xc = np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0])
    y = np.cross(z, xc)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


@dataclass(frozen=True)
class FlatTrajectory:
    """``kinematics(t) -> (position, velocity, acceleration, yaw)``; ``state(t)`` is the exact truth."""

    kinematics: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, float]]

    def _rot(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        p, v, a, yaw = self.kinematics(t)
        return p, v, a, _attitude(a, yaw)

    def state(self, t: float) -> VehicleState:
        p, v, a, R = self._rot(t)
        h = 1e-4
        dR = (self._rot(t + h)[3] - self._rot(t - h)[3]) / (2 * h)
        W = R.T @ dR  # skew(body rates)
        w = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) * 0.5
        f_b = R.T @ (a + np.array([0.0, 0.0, GRAVITY_MPS2]))
        return VehicleState(
            t_s=t,
            position_m=p,
            velocity_mps=v,
            quaternion=matrix_to_quaternion(R),
            angular_velocity_radps=w,
            rotor_speed_rpm=np.zeros(4),
            specific_force_body_mps2=f_b,
            landed=False,
        )


def hover(position_m=TRUCK_PAD_M, yaw_rad: float = math.radians(30.0)) -> FlatTrajectory:
    p0 = np.asarray(position_m, float)
    z = np.zeros(3)
    return FlatTrajectory(lambda t: (p0.copy(), z.copy(), z.copy(), yaw_rad))


def line(
    velocity_mps=(6.0, 8.0, 1.0), rest_s: float = 3.0, ramp_s: float = 3.0, start_m=TRUCK_PAD_M
) -> FlatTrajectory:
    """Rest, ramp smoothly to a constant velocity, then fly straight; yaw along the track."""
    v_end = np.asarray(velocity_mps, float)
    p0 = np.asarray(start_m, float)
    yaw = math.atan2(v_end[1], v_end[0])

    def kin(t: float):
        u = (t - rest_s) / ramp_s
        s, ds, integ = _smoothstep(u)
        return p0 + v_end * ramp_s * integ, v_end * s, v_end * ds / ramp_s, yaw

    return FlatTrajectory(kin)


def circle(
    radius_m: float = 30.0,
    speed_mps: float = 8.0,
    rest_s: float = 3.0,
    ramp_s: float = 4.0,
    centre_m=(277.5, -520.0, 60.0),
) -> FlatTrajectory:
    """A level turn (counter-clockwise), entered from rest on its edge; yaw along the path."""
    c = np.asarray(centre_m, float)
    omega = speed_mps / radius_m

    def kin(t: float):
        u = (t - rest_s) / ramp_s
        s, ds, integ = _smoothstep(u)
        th = -math.pi / 2 + omega * ramp_s * integ
        thd = omega * s
        thdd = omega * ds / ramp_s
        cs, sn = math.cos(th), math.sin(th)
        p = c + radius_m * np.array([cs, sn, 0.0])
        v = radius_m * thd * np.array([-sn, cs, 0.0])
        a = radius_m * thdd * np.array([-sn, cs, 0.0]) - radius_m * thd * thd * np.array([cs, sn, 0.0])
        return p, v, a, th + math.pi / 2

    return FlatTrajectory(kin)


@dataclass
class Run:
    """Per-step records of one harness run (every ``record_every`` steps)."""

    t_s: list = field(default_factory=list)
    position_err_m: list = field(default_factory=list)
    velocity_err_mps: list = field(default_factory=list)
    attitude_err_rad: list = field(default_factory=list)
    yaw_err_rad: list = field(default_factory=list)
    position_std_m: list = field(default_factory=list)
    converged: list = field(default_factory=list)
    healthy: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.__dict__.items()}

    def window(self, t0: float, t1: float) -> dict[str, np.ndarray]:
        a = self.arrays()
        m = (a["t_s"] >= t0) & (a["t_s"] < t1)
        return {k: v[m] for k, v in a.items()}


def run(
    trajectory: FlatTrajectory,
    duration_s: float,
    seed: int = 1,
    sensor_params: SensorParams | None = None,
    estimator_params: EstimatorParams | None = None,
    gps_outage: tuple[float, float] | None = None,
    record_every: int = 10,
    noise_scale: float = 1.0,
) -> tuple[Run, Estimator, SensorSuite]:
    """Fly ``trajectory`` in lockstep at 2 ms through SensorSuite -> Estimator; record truth-vs-estimate."""
    suite = SensorSuite(sensor_params, seed=seed)
    suite.set_noise_scale(noise_scale)
    if gps_outage is not None:
        suite.gps_outage(*gps_outage)
    est = Estimator(estimator_params)
    rec = Run()
    handlers = {
        ImuSample: est.update_imu,
        GpsSample: est.update_gps,
        BaroSample: est.update_baro,
        MagSample: est.update_mag,
    }
    n = int(round(duration_s / DT_S))
    for k in range(n + 1):
        t = k * DT_S
        truth = trajectory.state(t)
        for smp in suite.sample(truth, t):
            handlers[type(smp)](smp)
        if k % record_every == 0:
            e = est.estimate()
            err = estimation_error(truth, e)
            rec.t_s.append(t)
            rec.position_err_m.append(err.position_m)
            rec.velocity_err_mps.append(err.velocity_mps)
            rec.attitude_err_rad.append(err.attitude_rad)
            rec.yaw_err_rad.append(err.yaw_rad)
            rec.position_std_m.append(e.position_std_m)
            rec.converged.append(e.converged)
            rec.healthy.append(e.healthy)
    return rec, est, suite


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x * x)))
