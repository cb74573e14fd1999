"""Closed loop with the real Hummingbird dynamics and controller: the estimate is good enough to fly on.

Lift-off from the truck pad (z = 52.5 m), hover, a 20 m move, and a 5 s GPS
outage in hover; the controller flies only on the estimate.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.control import Controller
from autopilot.estimator import Estimator, estimation_error
from autopilot.messages import Setpoint
from autopilot.vehicle import InnerLoop
from protocol.scenario import load_scenario
from sitl.simulation import Simulation

SCENARIO = Path(__file__).resolve().parents[2] / "missions" / "manhattan.toml"


def fly(seed: int, duration_s: float, setpoint_at, gps_outage=None):
    scenario = load_scenario(SCENARIO)
    sim = Simulation(scenario, seed=seed)
    if gps_outage is not None:
        sim.sensors.gps_outage(*gps_outage)
    est = Estimator(origin=scenario.home)
    ctrl = Controller()
    loop = InnerLoop(scenario.home, ctrl, est)
    cmd = np.zeros(4)
    rows = []
    for k in range(int(round(duration_s / sim.dt_s))):
        e = loop.sense(sim.samples)
        if e.converged:  # like an arming check: motors stay off until then
            cmd = ctrl.update(e, setpoint_at(sim.t_s), sim.dt_s).rotor_speed_rpm
        if k % 10 == 0 and est.initialized:
            truth = sim.state
            err = estimation_error(truth, e)
            rows.append(
                (sim.t_s, err.position_m, err.velocity_mps, err.attitude_rad, e.healthy, *truth.position_m)
            )
        sim.step(cmd)
    assert sim.crash is None
    return np.array(rows, dtype=float), np.asarray(scenario.truck.position_m, float)


def window(a, t0, t1):
    return a[(a[:, 0] >= t0) & (a[:, 0] < t1)]


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.timeout(90)
def test_estimate_flies_the_hummingbird_off_the_truck_pad():
    pad = np.asarray(load_scenario(SCENARIO).truck.position_m, float)
    hover = pad + [0.0, 0.0, 5.0]

    def setpoint_at(t):
        return Setpoint(position_m=hover if t < 8.0 else hover + [20.0, 0.0, 0.0])

    a, _ = fly(1, 20.0, setpoint_at)
    flying = window(a, 3.0, 20.0)
    assert rms(flying[:, 1]) < 0.15 and flying[:, 1].max() < 0.3
    assert rms(flying[:, 2]) < 0.1
    assert math.degrees(rms(flying[:, 3])) < 2.0
    assert flying[:, 4].all()
    np.testing.assert_allclose(a[-1, 5:8], hover + [20.0, 0.0, 0.0], atol=0.5)


@pytest.mark.timeout(90)
def test_hover_survives_a_5s_gps_outage_on_imu_and_baro():
    pad = np.asarray(load_scenario(SCENARIO).truck.position_m, float)
    hover = pad + [0.0, 0.0, 5.0]
    a, _ = fly(2, 20.0, lambda t: Setpoint(position_m=hover), gps_outage=(8.0, 13.0))
    lost = window(a, 8.7, 13.0)
    assert not lost[:, 4].any()
    assert lost[:, 1].max() < 1.5
    # the vehicle drifts only by the estimation error and stays near the hover point
    assert np.linalg.norm(lost[:, 5:8] - hover, axis=1).max() < 1.5
    after = window(a, 15.0, 20.0)
    assert after[:, 4].all() and after[:, 1].max() < 0.3
    assert np.linalg.norm(after[-1, 5:8] - hover) < 0.5
