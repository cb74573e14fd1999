"""Pacing the simulation against the wall clock: real time, N times real time, or as fast as possible.

The simulation is stepped in lockstep (each 2 ms physics step is computed
completely before the next); the clock only decides *when* the next step may
start. Deadlines are absolute (``start + t_sim / speedup``), so sleeping late
once never accumulates into drift: a late step is followed by steps without
sleep until the schedule is met again.

Wall time is ``time.monotonic``; it drives link-loss failsafes and protocol
timeouts (ground stations keep wall time: docs/MAVLINK.md), simulated time drives flight.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass


def parse_speedup(text: str) -> float:
    """``"max"`` -> inf, else a positive number (``"1"`` is real time)."""
    if text.strip().lower() == "max":
        return math.inf
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"--speedup {text!r}: a positive number or 'max'") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"--speedup {text!r}: a positive number or 'max'")
    return v


@dataclass
class ClockStats:
    sleeps: int = 0
    slept_s: float = 0.0
    max_lag_s: float = 0.0
    """Worst lateness behind the schedule seen (the loop could not keep up)."""


class PacedClock:
    """Sleeps so that simulated time ``t_s`` is reached at wall time ``start + t_s / speedup``."""

    def __init__(self, speedup: float = 1.0, *, min_sleep_s: float = 0.001,
                 wall: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep):
        if not speedup > 0:
            raise ValueError(f"speedup = {speedup}: must be > 0 (math.inf for as fast as possible)")
        self.speedup = speedup
        self.min_sleep_s = min_sleep_s
        self.wall = wall
        self._sleep = sleep
        self._t0_wall: float | None = None
        self._t0_sim = 0.0
        self.stats = ClockStats()

    @property
    def lockstep_max(self) -> bool:
        return math.isinf(self.speedup)

    def start(self, sim_t_s: float = 0.0) -> None:
        self._t0_wall = self.wall()
        self._t0_sim = sim_t_s

    def pace(self, sim_t_s: float) -> None:
        """Wait until the wall clock has caught up with simulated time ``sim_t_s``."""
        if self.lockstep_max:
            return
        if self._t0_wall is None:
            self.start(sim_t_s)
            return
        deadline = self._t0_wall + (sim_t_s - self._t0_sim) / self.speedup
        ahead = deadline - self.wall()
        if ahead >= self.min_sleep_s:
            self._sleep(ahead)
            self.stats.sleeps += 1
            self.stats.slept_s += ahead
        elif -ahead > self.stats.max_lag_s:
            self.stats.max_lag_s = -ahead
