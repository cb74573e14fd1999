"""Tactical separation: predict every pair's closest approach from telemetry, hold and resume.

Pure logic, fed at the monitor's rate with each drone's latest position and
velocity (ENU, from GLOBAL_POSITION_INT) on the fleet's clock. For each pair
of airborne drones not both in the truck's column (the column's booking
separates those), the closest approach within ``lookahead_s`` is predicted
at constant velocities (relative position ``r``, relative velocity ``v``:
``t* = clamp(-r.v / |v|^2, 0, lookahead)``, ``d = |r + v t*|``). When it falls
under ``min_separation_m`` the **lower-priority** drone of the pair is held
(the flier sends ``MAV_CMD_DO_PAUSE_CONTINUE`` 0, as an operator pauses a
mission in MAVProxy or QGC: the vehicle brakes and hovers in AUTO); it is
resumed (``DO_PAUSE_CONTINUE`` 1) once held for ``min_hold_s`` when, for every
other drone, the distance and the predicted closest approach with the held
drone standing still are at least ``min_separation_m + resume_margin_m``; for
``rehold_after_s`` after a resume it is held again only if it is closer than that.

Priority is the caller's ranking, given each update (the fleet's supervisor
ranks a drone in the column first, then the drone released earlier, whose
volume was filed first); when stopping the lower-priority drone would not keep
the pair apart and stopping the other would (the lower one already stands,
e.g. held at its holding point for the column), the other one is held; a drone
that would refuse a pause (returning on a failsafe: RTL) is never the one held.
Every
hold, resume and loss of separation (actual distance under the minimum outside
the column) is an event with both vehicles, the
distance and the time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from gcs.fleet.rules import SeparationRules


@dataclass(frozen=True)
class Fix:
    """One drone as last heard."""

    vehicle: int
    t_s: float
    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    airborne: bool = True
    in_column: bool = False
    holdable: bool = True
    """A pause would be obeyed: flying its mission (AUTO). A drone returning on a failsafe (RTL,
    LAND) refuses it, as ArduCopter does; the other drone of a pair then yields."""


@dataclass(frozen=True)
class SeparationEvent:
    kind: str
    """"hold", "resume" or "loss" (a loss of separation, actual distance under the minimum)."""
    vehicle: int
    """The drone held / resumed (for a loss: the lower-priority one)."""
    other: int | None
    t_s: float
    distance_m: float
    """Distance between the two at ``t_s``."""
    predicted_m: float | None = None
    """The predicted closest approach that triggered it."""


def closest_approach_m(a: Fix, b: Fix, lookahead_s: float, a_still: bool = False) -> tuple[float, float]:
    """(least distance within ``lookahead_s`` at constant velocities, when in s from now)."""
    r = np.asarray(b.position_m, float) - np.asarray(a.position_m, float)
    va = np.zeros(3) if a_still else np.asarray(a.velocity_mps, float)
    v = np.asarray(b.velocity_mps, float) - va
    vv = float(v @ v)
    t = 0.0 if vv < 1e-9 else min(max(-float(r @ v) / vv, 0.0), lookahead_s)
    return float(np.linalg.norm(r + v * t)), t


@dataclass
class SeparationMonitor:
    rules: SeparationRules = field(default_factory=SeparationRules)
    min_hold_s: float = 2.0
    held: dict[int, tuple[float, int]] = field(default_factory=dict)
    """Held drone -> (since t_s, the drone it was held for)."""
    events: list[SeparationEvent] = field(default_factory=list)
    least_m: float = math.inf
    """Least actual distance seen between two airborne drones outside the column."""
    rehold_after_s: float = 4.0
    """A drone just resumed is not held again for this long while it is at least the minimum plus the
    margin away: its telemetry still shows the velocity from before it stopped (no hold/resume flapping)."""
    _in_loss: set = field(default_factory=set)
    _resumed: dict = field(default_factory=dict)

    def update(self, fixes: Mapping[int, Fix], rank: Mapping[int, float], t_s: float,
               lookahead_s: float | None = None) -> list[SeparationEvent]:
        """New holds and resumes (and losses) for the latest fixes; ``rank``: higher = priority.

        ``lookahead_s`` (default the rules'): how far ahead to predict this time; the supervisor
        lengthens it when its looks come further apart than planned (a loaded ground station)."""
        out: list[SeparationEvent] = []
        ids = sorted(v for v, f in fixes.items() if f.airborne)
        rules = self.rules
        horizon_s = max(rules.lookahead_s, lookahead_s or 0.0)
        for i, a_id in enumerate(ids):
            for b_id in ids[i + 1:]:
                a, b = fixes[a_id], fixes[b_id]
                if a.in_column and b.in_column:
                    continue
                d_now = math.dist(a.position_m, b.position_m)
                self.least_m = min(self.least_m, d_now)
                low, high = (a_id, b_id) if rank.get(a_id, 0.0) < rank.get(b_id, 0.0) else (b_id, a_id)
                pair = (min(a_id, b_id), max(a_id, b_id))
                if d_now < rules.min_separation_m:
                    if pair not in self._in_loss:
                        self._in_loss.add(pair)
                        out.append(SeparationEvent("loss", low, high, t_s, d_now))
                else:
                    self._in_loss.discard(pair)
                d_pred, _ = closest_approach_m(a, b, horizon_s)
                cooling = (t_s - self._resumed.get(low, -math.inf) < self.rehold_after_s
                           and d_now >= rules.min_separation_m + rules.resume_margin_m)
                if (d_pred < rules.min_separation_m and low not in self.held and high not in self.held
                        and not cooling):
                    # hold the lower-priority drone if its stopping keeps them apart; a drone already
                    # standing (held for the column, or hovering) gains nothing from a hold, so then
                    # the other one stops
                    fl, fh = fixes[low], fixes[high]
                    minimum = rules.min_separation_m
                    if not fl.holdable or (
                            fh.holdable
                            and closest_approach_m(fl, fh, horizon_s, a_still=True)[0] < minimum
                            and closest_approach_m(fh, fl, horizon_s, a_still=True)[0] >= minimum):
                        low, high = high, low
                    if not fixes[low].holdable:
                        continue  # neither can be paused (both on a failsafe): a loss, if any, is reported
                    self.held[low] = (t_s, high)
                    out.append(SeparationEvent("hold", low, high, t_s, d_now, d_pred))
        for v, (since, other) in list(self.held.items()):
            if v not in fixes or not fixes[v].airborne:
                del self.held[v]
                continue
            if t_s - since < self.min_hold_s:
                continue
            clear, worst, worst_id = True, math.inf, other
            for o_id, o in fixes.items():
                if o_id == v or not o.airborne:
                    continue
                d_now = math.dist(fixes[v].position_m, o.position_m)
                d_pred, _ = closest_approach_m(fixes[v], o, horizon_s, a_still=True)
                if min(d_now, d_pred) < worst:
                    worst, worst_id = min(d_now, d_pred), o_id
                if min(d_now, d_pred) < rules.min_separation_m + rules.resume_margin_m:
                    clear = False
            if clear:
                del self.held[v]
                self._resumed[v] = t_s
                d = math.dist(fixes[v].position_m, fixes[other].position_m) if other in fixes else worst
                out.append(SeparationEvent("resume", v, worst_id if other not in fixes else other, t_s, d))
        self.events.extend(out)
        return out

    @property
    def holds(self) -> int:
        return sum(1 for e in self.events if e.kind == "hold")

    @property
    def losses(self) -> int:
        return sum(1 for e in self.events if e.kind == "loss")


__all__ = ["Fix", "SeparationEvent", "SeparationMonitor", "closest_approach_m"]
