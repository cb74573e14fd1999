"""The compiled 500 Hz loop (sitl.fast_loop) flies exactly as the Python loop stepped one step at a time."""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.control import Controller
from autopilot.estimator import Estimator
from autopilot.inner_loop import MOTORS_FLY, MOTORS_OFF, InnerLoopArrays
from autopilot.messages import Setpoint
from autopilot.vehicle import InnerLoop
from sitl.dynamics import POS
from sitl.fast_loop import FastLoop
from sitl.simulation import Simulation, fly

ARM_S = 3.0
"""Motors off until then (the estimator has converged on the pad by ~2 s)."""


def _climb_then_east(truck: np.ndarray):
    """Setpoints: off until ARM_S, then 5 m above the pad, then 10 m east at 1 m/s."""

    def fn(t_s: float, _est) -> Setpoint | None:
        if t_s < ARM_S - 1e-9:
            return None
        up = truck + (0.0, 0.0, 5.0)
        if t_s < ARM_S + 6.0:
            return Setpoint(up)
        east = min(10.0, t_s - ARM_S - 6.0)
        v = (1.0, 0.0, 0.0) if east < 10.0 else (0.0, 0.0, 0.0)
        return Setpoint(up + (east, 0.0, 0.0), np.array(v))

    return fn


def _compiled_flight(scenario, seed: int, setpoint_fn, duration_s: float, chunk_steps: int):
    """The compiled loop with navigation (``setpoint_fn``) every 10 steps, chunks of at most
    ``chunk_steps`` between the slow events; the true position at every 10th step."""
    sim = Simulation(scenario, seed=seed)
    est = Estimator(origin=scenario.home)
    ctrl = Controller()
    sensed = InnerLoop(scenario.home, ctrl, est)  # hands each slow sample to the estimator
    inner = InnerLoopArrays(est, ctrl)
    loop = FastLoop(sim, inner)
    sensed.feed(sim.samples)  # the samples at t = 0
    n = round(duration_s / sim.dt_s)
    track = []
    while sim.steps < n:
        k = sim.steps
        sensed.feed(loop.sample_slow())
        if k % 10 == 0:
            sp = setpoint_fn(sim.t_s, est.estimate())
            inner.set_command(MOTORS_OFF if sp is None else MOTORS_FLY, sp)
            track.append(sim.x[POS].copy())
        nxt = min(n, k + chunk_steps, (k // 10 + 1) * 10, loop.next_slow_step())
        loop.run(nxt - k)
    return np.array(track), sim


@pytest.mark.timeout(60)
def test_compiled_loop_flies_the_same_as_the_python_step_loop(manhattan):
    truck = np.array(manhattan.truck.position_m)
    fn = _climb_then_east(truck)
    ref = fly(Simulation(manhattan, seed=3), fn, 20.0, setpoint_every=10, wait_converged=False,
              record_every=10)
    track, sim = _compiled_flight(manhattan, 3, fn, 20.0, chunk_steps=10)
    ref_track = np.array(ref.position_m)
    assert track.shape == ref_track.shape
    # It flew (climbed and moved east) ...
    assert track[-1][2] - truck[2] == pytest.approx(5.0, abs=0.3)
    assert track[-1][0] - truck[0] == pytest.approx(10.0, abs=0.5)
    assert not sim.crashed
    # ... along the very same path: the same samples, the same arithmetic, only compiled.
    assert np.max(np.abs(track - ref_track)) < 1e-9


@pytest.mark.timeout(60)
def test_where_the_chunks_end_changes_nothing(manhattan):
    fn = _climb_then_east(np.array(manhattan.truck.position_m))
    by_step, a = _compiled_flight(manhattan, 5, fn, 12.0, chunk_steps=1)
    chunked, b = _compiled_flight(manhattan, 5, fn, 12.0, chunk_steps=10)
    assert np.array_equal(by_step, chunked)
    assert np.array_equal(a.x, b.x)


@pytest.mark.timeout(60)
def test_touchdown_in_the_kernel_is_the_step_it_happens(manhattan):
    """A contact event ends the chunk at its step: touchdown lands on the same step either way."""
    truck = np.array(manhattan.truck.position_m)

    def hop(t_s, _est):
        if t_s < ARM_S - 1e-9:
            return None
        if t_s < ARM_S + 4.0:
            return Setpoint(truck + (0.0, 0.0, 2.0))
        return Setpoint(truck + (0.0, 0.0, -0.5), np.array([0.0, 0.0, -0.5]))

    ref_sim = Simulation(manhattan, seed=2)
    fly(ref_sim, hop, 12.0, setpoint_every=10, wait_converged=False)
    _, sim = _compiled_flight(manhattan, 2, hop, 12.0, chunk_steps=10)
    ref_events = [(type(e).__name__, round(e.t_s, 6)) for e in ref_sim.pop_events()]
    events = [(type(e).__name__, round(e.t_s, 6)) for e in sim.pop_events()]
    assert [n for n, _ in events].count("Touchdown") >= 1
    assert events == ref_events
