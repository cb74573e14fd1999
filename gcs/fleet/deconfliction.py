"""Strategic deconfliction: a sortie's planned 4-D volume and whether it meets another's.

The way UTM operational intents work: before take-off each sortie files a
volume in space and time, and it is released only when its volume meets no
volume already filed for the time it flies. Here a volume is the sortie's
planned track (:mod:`gcs.fleet.track`, flight-model timing) at its release
time, widened

* in time by the timing uncertainty, ``timing_uncertainty_s`` at release growing
  by ``timing_growth`` per second flown: at planned time ``t`` the drone may be
  anywhere its track passes between ``t - u(t)`` and ``t + u(t)``;
* in space by the minimum separation, both drones' position uncertainty and half
  a sampling step (:attr:`SeparationRules.strategic_distance_m`).

Two volumes meet when some point of one and some point of the other are
closer than that distance at planned times whose uncertainty windows overlap.
Pairs of points where both drones are *anchored* are left to the truck's geometry
and the column's booking (:mod:`gcs.fleet.column`): a drone is anchored in the
column itself (one drone at a time there) or at its own holding point (holding
points are 15 m apart and at least 15 m outside the column). A drone moving
through the column's protection zone (to or from its holding point) is checked
like any other point: that is where two drones' paths near the truck cross.

A conflicting sortie is resolved by the cheapest of: waiting (a later
release), another altitude (cruise points raised) or another route (a
replanned path), each with its cost in seconds of delivery and watt-hours
(:func:`resolve`); the plan keeps which it took.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from gcs.fleet.rules import SeparationRules
from gcs.fleet.track import Track


@dataclass(frozen=True)
class Volume:
    """A filed 4-D volume: a drone's planned track at absolute times, sampled."""

    vehicle: int
    label: str
    release_s: float
    times_s: np.ndarray
    points_m: np.ndarray
    uncertainty_s: np.ndarray
    """Timing uncertainty at each sample."""
    in_column: np.ndarray
    """Sample anchored: in the truck's column or at the drone's holding point (module docstring)."""
    booked: np.ndarray | None = None
    """Sample in one of the drone's column bookings (its takeoff until out of the protection zone, its
    landing from leaving the holding point): two such samples of drones sharing one column (``group``)
    are never flown at once, whatever the timing, because the ground station gives the column to one
    drone at a time (module docstring). None: no sample is."""
    group: int | None = None
    """The column group of the drone's pad (:func:`gcs.fleet.column.column_groups`)."""

    @property
    def start_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.times_s[-1])


def volume(vehicle: int, label: str, track: Track, release_s: float, rules: SeparationRules,
           in_column: Callable[[np.ndarray], bool] | None = None,
           bookings: Sequence[tuple[float, float]] = (), group: int | None = None) -> Volume:
    """The volume of ``track`` (times from its release) released at ``release_s``; ``bookings``:
    its column bookings, (start, end) in absolute seconds, in column ``group`` (see
    :attr:`Volume.booked`)."""
    t, p = track.shifted(release_s).sampled(rules.sample_dt_s)
    u = rules.timing_uncertainty_s + rules.timing_growth * (t - release_s)
    col = (np.array([bool(in_column(q)) for q in p]) if in_column is not None
           else np.zeros(len(t), dtype=bool))
    booked = None
    if bookings:
        booked = np.zeros(len(t), dtype=bool)
        for b0, b1 in bookings:
            booked |= (t >= b0 - 1e-9) & (t <= b1 + 1e-9)
    return Volume(vehicle, label, release_s, t, p, u, col, booked, group)


@dataclass(frozen=True)
class Conflict:
    vehicle: int
    """The other drone."""
    other_label: str
    t_s: float
    """Planned time (of the new volume's point) where the volumes meet."""
    distance_m: float
    position_m: tuple[float, float, float]


def first_conflict(a: Volume, b: Volume, rules: SeparationRules) -> Conflict | None:
    """The earliest point where ``a`` meets ``b`` (module docstring), None when they never do."""
    lo = max(a.start_s - float(a.uncertainty_s.max()), b.start_s - float(b.uncertainty_s.max()))
    hi = min(a.end_s + float(a.uncertainty_s.max()), b.end_s + float(b.uncertainty_s.max()))
    if lo > hi:
        return None
    ia = np.flatnonzero((a.times_s + a.uncertainty_s >= b.start_s - b.uncertainty_s.max())
                        & (a.times_s - a.uncertainty_s <= b.end_s + b.uncertainty_s.max()))
    if not len(ia):
        return None
    reach = rules.strategic_distance_m
    for chunk in np.array_split(ia, max(1, len(ia) // 400)):
        ta, pa, ua, ca = a.times_s[chunk], a.points_m[chunk], a.uncertainty_s[chunk], a.in_column[chunk]
        dt = np.abs(ta[:, None] - b.times_s[None, :])
        overlap = dt <= ua[:, None] + b.uncertainty_s[None, :]
        if not overlap.any():
            continue
        d = np.linalg.norm(pa[:, None, :] - b.points_m[None, :, :], axis=2)
        waived = ca[:, None] & b.in_column[None, :]  # both anchored
        if a.booked is not None and b.booked is not None and a.group == b.group:
            waived = waived | (a.booked[chunk][:, None] & b.booked[None, :])  # both in column bookings
        hit = overlap & (d < reach) & ~waived
        if hit.any():
            rows = np.flatnonzero(hit.any(axis=1))
            i = rows[0]
            j = int(np.argmin(np.where(hit[i], d[i], np.inf)))
            return Conflict(b.vehicle, b.label, float(ta[i]), float(d[i, j]), tuple(float(v) for v in pa[i]))
    return None


def conflicts(v: Volume, filed: Iterable[Volume], rules: SeparationRules) -> list[Conflict]:
    """Every filed volume (of another drone) ``v`` meets, the earliest point of each."""
    out = []
    for other in filed:
        if other.vehicle == v.vehicle:
            continue
        c = first_conflict(v, other, rules)
        if c is not None:
            out.append(c)
    return out


@dataclass(frozen=True)
class Candidate:
    """One way to fly a sortie: the planned path, another altitude or another route."""

    strategy: str
    """"planned", "altitude +15 m", "replanned (seed 7)" ..."""
    extra_time_s: float
    """Flight time over the planned path's."""
    extra_energy_wh: float
    payload: object = None
    """Whatever the caller needs back (the mission)."""


@dataclass(frozen=True)
class Resolution:
    candidate: Candidate
    release_s: float
    delay_s: float
    """Later than the drone was ready."""
    volume: Volume
    avoided: tuple[Conflict, ...]
    """The conflicts the planned path at the first release would have had (empty: none)."""
    tried: int

    @property
    def strategy(self) -> str:
        """What resolved it: "none needed", "waited", "altitude +15 m", "replanned ...", or both."""
        if not self.avoided:
            return f"column busy, waited {self.delay_s:.0f} s" if self.delay_s > 0 else "none needed"
        parts = []
        if self.delay_s > 0:
            parts.append(f"waited {self.delay_s:.0f} s")
        if self.candidate.strategy != "planned":
            parts.append(self.candidate.strategy)
        return " + ".join(parts) or "none needed"

    @property
    def cost_s(self) -> float:
        return self.delay_s + self.candidate.extra_time_s


class DeconflictionError(RuntimeError):
    """No release within the allowed delay: the message names the sortie and what it met."""


def resolve(candidates: Sequence[Candidate], ready_s: float, filed: Sequence[Volume],
            file_volume: Callable[[Candidate, float], Volume | None], rules: SeparationRules,
            what: str = "sortie") -> Resolution:
    """The cheapest conflict-free (candidate, release) by delivery cost: delay + extra flight time.

    ``file_volume(candidate, release_s)`` gives the volume it would file (None: that
    release is impossible, e.g. the column is booked then).
    """
    if not candidates:
        raise ValueError("no candidate to release")
    steps = int(rules.max_release_delay_s // rules.release_step_s) + 1
    trials = sorted(((k * rules.release_step_s + c.extra_time_s, k, i) for k in range(steps)
                     for i, c in enumerate(candidates)))
    first: tuple[Conflict, ...] | None = None
    tried = 0
    last: list[Conflict] = []
    for _, k, i in trials:
        c = candidates[i]
        release = ready_s + k * rules.release_step_s
        v = file_volume(c, release)
        if v is None:
            continue
        tried += 1
        found = conflicts(v, filed, rules)
        if first is None and c is candidates[0]:
            first = tuple(found)
        if not found:
            return Resolution(c, v.release_s, v.release_s - ready_s, v, first or (), tried)
        last = found
    raise DeconflictionError(
        f"{what}: no release within {rules.max_release_delay_s:g} s of {ready_s:.0f} s; last tried met "
        + ", ".join(f"vehicle {c.vehicle} ({c.other_label}) at {c.t_s:.0f} s, {c.distance_m:.1f} m"
                    for c in last))


__all__ = ["Candidate", "Conflict", "DeconflictionError", "Resolution", "Volume", "conflicts",
           "first_conflict", "resolve", "volume"]
