"""The 500 Hz inner loop as one numba kernel: physics, IMU, the autopilot's strapdown and PID.

Per 2 ms step the kernel runs, in this order::

    rotor command   <- autopilot PID + mixer on the estimate (autopilot.inner_loop.motor_command)
    physics step    <- RK4, motor lag, contact with ground / pad / buildings (sitl.simulation)
    IMU sample      <- truth + seeded noise and bias walk (sitl.sensors.sample_imu)
    strapdown       <- the estimator's nominal state (autopilot.estimator.propagate_imu)
    baro, compass   <- when due (sitl.sensors.sample_baro / sample_mag), their residuals summed
                       for the next filter cycle (autopilot.estimator.accumulate_baro / _mag)

and returns to Python at the first of: ``n_max`` steps done (the caller's next
slow event), a contact event (touchdown, liftoff, crash candidate), a filterpy
cycle due, a sensor's noise block used up, or an IMU sample before the estimator
has started up (start-up takes samples one by one; until then the barometer
and compass are Python's, as at the slow events). So everything that must
happen at a given step still happens at that step: the chunk boundaries are
the events.

The truth's functions (physics, IMU) and the estimate's (strapdown, PID) come
from their own packages; this module only composes them. The vehicle mass
and the air's velocity are inputs of every chunk.

:class:`FastLoop` drives the kernel for one simulation and one autopilot's
arrays; :class:`sitl.process.Vehicle` runs the slow events between its chunks.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys

import numpy as np
from numba import njit
from numba.core import caching

from autopilot.messages import ImuSample
from autopilot.vehicle import (
    EST_POS,
    InnerLoopArrays,
    accumulate_baro,
    accumulate_mag,
    motor_command,
    propagate_imu,
)
from sitl.dynamics import IX_POS, IX_QUAT, IX_RATE, P_MASS, P_WIND
from sitl.sensors import IMU_ACCEL, IMU_GYRO, SensorSuite, sample_baro, sample_imu, sample_mag
from sitl.simulation import EV_NONE, Simulation, physics_step


def _kernel_sources() -> tuple[str, ...]:
    """Every file whose compiled functions the kernel links in."""
    names = ("autopilot.inner_loop", "autopilot.control", "autopilot.estimator", "sitl.sensors",
             "sitl.simulation", "sitl.dynamics", "sitl.world")
    return tuple(os.path.abspath(sys.modules[n].__file__) for n in names)


class _KernelStamp:
    """numba's on-disk cache for this module's kernels, stamped with every file they link in.

    numba stamps a cached function with its own file only, so after an edit to
    the PID or the estimator a cached kernel would keep running the old code;
    with this stamp an edit to any of :func:`_kernel_sources` recompiles it.
    """

    def get_source_stamp(self):
        deps = []
        for path in _kernel_sources():
            with open(path, "rb") as f:
                deps.append(hashlib.sha256(f.read()).hexdigest())
        return super().get_source_stamp(), tuple(deps)

    @classmethod
    def from_function(cls, py_func, py_file):
        if os.path.abspath(py_file) != os.path.abspath(__file__):
            return None
        return super().from_function(py_func, py_file)


class _UserDirKernelLocator(_KernelStamp, caching.UserProvidedCacheLocator):
    """In ``NUMBA_CACHE_DIR`` when it is set."""


class _InTreeKernelLocator(_KernelStamp, caching.InTreeCacheLocator):
    """Next to this file otherwise."""


# numba < 0.68 names the class _CacheImpl
_CACHE_IMPL = getattr(caching, "CacheImpl", None) or caching._CacheImpl
if _InTreeKernelLocator not in _CACHE_IMPL._locator_classes:
    _CACHE_IMPL._locator_classes[:0] = [_UserDirKernelLocator, _InTreeKernelLocator]

# Why the kernel returned.
DONE = 0
"""``n_max`` steps done."""
EVENT = 1
"""A contact event in the last step; the IMU sample of the new time is still to take."""
CYCLE = 2
"""The strapdown says a filter cycle is due (run it before the estimate is used)."""
REFILL = 3
"""The IMU noise block is used up; the IMU sample of the new time is still to take."""
RAW_IMU = 4
"""An IMU sample (in ``imu_out``) for an estimator that has not started up."""
BARO_REFILL = 5
"""The barometer's noise block is used up; its sample (and the compass's) is still to take."""
MAG_REFILL = 6
"""The compass's noise block is used up; its sample is still to take."""


@njit(cache=True)
def _imu(k, dt, x, sf, imu_clock, imu_noise, imu_sigma, imu_bias, imu_out, est, ring, g, cycle_s,
         strapdown_on):
    """Sample the IMU at step ``k`` and run the strapdown on it; DONE or why to stop."""
    t = k * dt
    r = sample_imu(sf, x[IX_RATE:IX_RATE + 3], t, imu_clock, imu_noise, imu_sigma, imu_bias, imu_out)
    if r < 0:
        return REFILL
    if r == 0:
        return DONE
    if not strapdown_on:
        return RAW_IMU
    accel = imu_out[IMU_ACCEL:IMU_ACCEL + 3]
    gyro = imu_out[IMU_GYRO:IMU_GYRO + 3]
    if propagate_imu(est, ring, accel, gyro, t, g, cycle_s) == 1:
        return CYCLE
    return DONE


@njit(cache=True)
def _baro_mag(k, dt, x, bm, baro_noise, mag_noise, field, mag_out, est):
    """Sample the barometer and compass at step ``k`` when due and add their residuals to the
    estimator's sums; DONE or the refill needed (a sample taken before it is not taken again)."""
    t = k * dt
    alt = sample_baro(x[IX_POS + 2], t, bm, baro_noise)
    if alt == math.inf:
        return BARO_REFILL
    if alt == alt:  # not NaN: sampled
        accumulate_baro(est, alt, est[EST_POS + 2])
    r = sample_mag(x[IX_QUAT:IX_QUAT + 4], t, bm, mag_noise, field, mag_out)
    if r < 0:
        return MAG_REFILL
    if r > 0:
        accumulate_mag(est, mag_out)
    return DONE


@njit(cache=True)
def run_steps(n_max, k0, imu_pending, baro_mag_pending, mode, mass_kg, wind_mps, dt,
              x, P, work, pad, aabbs, radius, hard_speed, sf,
              imu_clock, imu_noise, imu_sigma, imu_bias, imu_out,
              bm, baro_noise, mag_noise, field, mag_out,
              est, ring, g, cycle_s, strapdown_on, cmd, G, A, M, info, rotor_cmd):
    """Up to ``n_max`` steps from step ``k0``; returns (steps done, why, event, obstacle, speed).

    ``imu_pending``: the IMU sample of step ``k0`` has not been taken yet (the
    last call stopped at an event or a refill); it is taken first, and the
    kernel stops after it if that needs Python (a cycle, a refill, start-up).
    ``baro_mag_pending``: the IMU's is taken but the baro's and compass's are not
    (the last call stopped for a filter cycle or their refill). With the
    strapdown on, the kernel samples them after the IMU at every step.
    """
    P[P_MASS] = mass_kg
    for i in range(3):
        P[P_WIND + i] = wind_mps[i]
    if imu_pending:
        why = _imu(k0, dt, x, sf, imu_clock, imu_noise, imu_sigma, imu_bias, imu_out, est, ring, g,
                   cycle_s, strapdown_on)
        if why != DONE:
            return 0, why, EV_NONE, -1, 0.0
    if strapdown_on and (imu_pending or baro_mag_pending):
        why = _baro_mag(k0, dt, x, bm, baro_noise, mag_noise, field, mag_out, est)
        if why != DONE:
            return 0, why, EV_NONE, -1, 0.0
    n = 0
    while n < n_max:
        motor_command(est, cmd, G, A, M, info, dt, rotor_cmd)
        ev, idx, speed = physics_step(x, rotor_cmd, P, dt, work, mode, pad, aabbs, radius, hard_speed, sf)
        n += 1
        if ev != EV_NONE:
            return n, EVENT, ev, idx, speed
        why = _imu(k0 + n, dt, x, sf, imu_clock, imu_noise, imu_sigma, imu_bias, imu_out, est, ring, g,
                   cycle_s, strapdown_on)
        if why == DONE and strapdown_on:
            why = _baro_mag(k0 + n, dt, x, bm, baro_noise, mag_noise, field, mag_out, est)
        if why != DONE:
            return n, why, EV_NONE, -1, 0.0
    return n, DONE, EV_NONE, -1, 0.0


class FastLoop:
    """Runs :func:`run_steps` for a simulation and an autopilot's inner-loop arrays.

    Handles what the kernel stops for (events, filter cycles, noise refills,
    start-up IMU samples) so the caller sees only "n steps done"; the caller
    runs its slow events between :meth:`run` calls.
    """

    def __init__(self, sim: Simulation, inner: InnerLoopArrays):
        if not isinstance(sim.sensors, SensorSuite):
            raise ValueError("FastLoop needs a Simulation with its SensorSuite (sensors=True)")
        self.sim = sim
        self.inner = inner
        self._imu_out = np.zeros(6)
        self._mag_out = np.zeros(3)
        self._imu_pending = False
        self._baro_mag_pending = False
        self._baro_mag_k = -1
        """The last step whose baro and compass samples the kernel took."""
        self._on = False
        self._no_ring = np.zeros((1, 7))
        self._no_state = np.zeros(64)
        self._statics: tuple = ()
        self._statics_key: tuple = ()
        self._wind = self._wind_view()
        # Compile (or load from the disk cache) now, before the process answers MAVLink:
        # a first compilation takes seconds a ground station would see as silence.
        run_steps(0, sim.steps, False, False, sim.mode, sim.mass_kg, self._wind_view(), *self._static_args())

    def _static_args(self) -> tuple:
        """The kernel's arguments that change only at start-up or a gain change (cached: the
        kernel is called ~80 times a simulated second and numba checks every argument)."""
        inner = self.inner
        on = inner.started
        key = (on, id(inner.gains))
        if key != self._statics_key:
            s, ring, g, cycle_s = inner.strapdown() if on else (self._no_state, self._no_ring, 0.0, 0.0)
            x, P, work, _mode, pad, aabbs, radius, hard, sf = self.sim.kernel_state()
            clock, noise, sigma, bias = self.sim.sensors.imu_arrays()
            bm, baro_noise, mag_noise, field = self.sim.sensors.baro_mag_arrays()
            self._statics = (self.sim.dt_s, x, P, work, pad, aabbs, radius, hard, sf,
                             clock, noise, sigma, bias, self._imu_out,
                             bm, baro_noise, mag_noise, field, self._mag_out,
                             s, ring, g, cycle_s, on, inner.cmd, inner.gains, inner.airframe, inner.memory,
                             inner.info, inner.rotor_cmd_rpm)
            self._statics_key = key
            self._on = on
        return self._statics

    def _wind_view(self) -> np.ndarray:
        """The air's velocity the simulation holds (a view: read at every chunk)."""
        return self.sim.kernel_state()[1][P_WIND:P_WIND + 3]

    def run(self, n_steps: int) -> None:
        """``n_steps`` steps, ending with the IMU sample of the last one taken (and its filter
        cycle, if due): the caller's slow events then see what the original per-step loop saw."""
        sim, inner = self.sim, self.inner
        done = 0
        while done < n_steps or self._imu_pending or self._baro_mag_pending:
            statics = self._static_args()
            on = self._on
            pending = self._imu_pending or self._baro_mag_pending
            n, why, ev, idx, speed = run_steps(n_steps - done, sim.steps, self._imu_pending,
                                               self._baro_mag_pending, sim.mode, sim.mass_kg, self._wind,
                                               *statics)
            done += n
            if n:
                sim.stepped(n, ev, idx, speed)
            self._imu_pending = why == EVENT or why == REFILL
            self._baro_mag_pending = on and (why == CYCLE or why == BARO_REFILL or why == MAG_REFILL)
            if on and why == DONE and (n or pending):
                self._baro_mag_k = sim.steps
            if why == REFILL:
                sim.sensors.refill_imu_noise()
            elif why == BARO_REFILL:
                sim.sensors.refill_baro_noise()
            elif why == MAG_REFILL:
                sim.sensors.refill_mag_noise()
            elif why == RAW_IMU:
                o = self._imu_out
                inner.start_up_imu(ImuSample(sim.t_s, o[IMU_ACCEL:IMU_ACCEL + 3].copy(),
                                                      o[IMU_GYRO:IMU_GYRO + 3].copy()))
            if on:
                inner.imu_integrated(why == CYCLE)

    def sample_slow(self) -> list:
        """The samples of the slow sensors due now that the kernel did not take (GPS always; the
        baro and compass before the estimator has started up), as the Python-side slow events get them."""
        sim = self.sim
        return sim.sensors.sample_slow(sim.live_state, sim.t_s, baro_mag=self._baro_mag_k != sim.steps)

    def next_slow_step(self) -> int:
        """The first step after now at which :meth:`sample_slow` has something (a chunk ends there)."""
        sim = self.sim
        t = sim.sensors.next_slow_s(baro_mag=not self.inner.started)
        return max(sim.steps + 1, math.floor(t / sim.dt_s + 1e-6))
