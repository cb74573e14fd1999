"""The truck's column: takeoffs and landings one at a time where the pads are close.

Each pad has a column: a vertical cylinder of ``truck.column_radius_m`` about
its centre, from the pad up to ``takeoff_altitude_m``. Pads whose columns are
closer than the minimum separation share one column (the reference truck's
four pads, 3.5 m apart, are one); a shared column is used by one drone at a
time. A drone holds it from the start of its takeoff until it is out of the
column's **protection zone** (the column widened by the strategic separation
distance, :attr:`gcs.fleet.rules.SeparationRules.strategic_distance_m`, sideways
and on top: a drone out of it is clear of any drone in the column), and
from leaving its holding point until it has landed. Around that the pad is
busy for ``truck.pack_swap_s`` after each landing, which does not block the
column (the crew works on the bed).

**Who gets a free column**: a drone waiting to land before a drone waiting to take
off (a returning drone spends its pack waiting, one on its pad does not), drones
waiting to land in the order they asked, a drone returning on a failsafe (it cannot
be held) ahead of them. A drone in the column keeps it until it is out.

:class:`ColumnSchedule` books the column for a plan (simulated times) and refuses
a booking the live order would give otherwise (:meth:`ColumnSchedule.out_of_order`);
:class:`ColumnGate` grants it live to the drones of a flight by that order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from protocol.scenario import Truck


def column_groups(truck: Truck, min_separation_m: float) -> tuple[int, ...]:
    """Column group of each pad: pads whose columns are closer than ``min_separation_m`` share one."""
    n = len(truck.pads_m)
    group = list(range(n))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(n):
        for j in range(i):
            gap = math.dist(truck.pads_m[i], truck.pads_m[j]) - 2.0 * truck.column_radius_m
            if gap < min_separation_m:
                group[root(i)] = root(j)
    roots = sorted({root(i) for i in range(n)})
    return tuple(roots.index(root(i)) for i in range(n))


def in_protection_zone(truck: Truck, pads: tuple[int, ...], p_m, top_z_m: float,
                       min_separation_m: float) -> bool:
    """Is ``p_m`` within ``min_separation_m`` of the column of any of ``pads`` (column top ``top_z_m``)?"""
    p = np.asarray(p_m, float)
    if p[2] > top_z_m + min_separation_m:
        return False
    for i in pads:
        c = truck.pad_position_m(i)
        if math.hypot(p[0] - c[0], p[1] - c[1]) <= truck.column_radius_m + min_separation_m:
            return True
    return False


@dataclass(frozen=True)
class Booking:
    start_s: float
    end_s: float
    vehicle: int
    what: str
    """"takeoff" or "landing"."""
    requested_s: float | None = None
    """When the drone asked for the column (a landing: on reaching its holding point; None: at
    ``start_s``)."""

    @property
    def asked_s(self) -> float:
        return self.start_s if self.requested_s is None else self.requested_s


@dataclass
class ColumnSchedule:
    """Bookings of each shared column (planning, simulated seconds)."""

    groups: tuple[int, ...]
    """Column group per pad (:func:`column_groups`)."""
    bookings: dict[int, list[Booking]] = field(default_factory=dict)

    def earliest_s(self, pad: int, t_s: float, duration_s: float) -> float:
        """The earliest start at or after ``t_s`` of a free ``duration_s`` in pad ``pad``'s column."""
        start = t_s
        for b in sorted(self.bookings.get(self.groups[pad], []), key=lambda b: b.start_s):
            if b.end_s <= start:
                continue
            if b.start_s >= start + duration_s:
                break
            start = b.end_s
        return start

    def is_free(self, pad: int, start_s: float, duration_s: float) -> bool:
        return self.earliest_s(pad, start_s, duration_s) <= start_s

    def out_of_order(self, pad: int, what: str, requested_s: float, start_s: float) -> bool:
        """Would the live gate (module docstring) order a booking of ``what`` asked for at
        ``requested_s`` and starting at ``start_s`` otherwise than this schedule? Nothing may start
        while a landing waits that the gate serves first (a takeoff never goes before a waiting
        landing, a landing not before one that asked earlier), either way round."""
        eps = 1e-6
        for b in self.bookings.get(self.groups[pad], []):
            # it starts while b waits to land, and b would be served first
            if (b.what == "landing" and b.asked_s <= start_s + eps < b.start_s
                    and (what == "takeoff" or b.asked_s < requested_s - eps)):
                return True
            # b starts while it waits to land, and it would be served first
            if (what == "landing" and requested_s + eps < b.start_s < start_s - eps
                    and (b.what == "takeoff" or b.asked_s > requested_s + eps)):
                return True
        return False

    def book(self, pad: int, start_s: float, duration_s: float, vehicle: int, what: str,
             requested_s: float | None = None) -> Booking:
        if not self.is_free(pad, start_s, duration_s):
            raise ValueError(f"column of pad {pad} is booked within "
                             f"{start_s:.1f}..{start_s + duration_s:.1f} s")
        b = Booking(start_s, start_s + duration_s, vehicle, what, requested_s)
        self.bookings.setdefault(self.groups[pad], []).append(b)
        return b

    def all_bookings(self) -> list[Booking]:
        return sorted((b for bs in self.bookings.values() for b in bs), key=lambda b: b.start_s)


@dataclass
class ColumnGate:
    """Live: which drone holds each shared column, and who waits to land (module docstring: a
    landing before a takeoff, landings in the order asked, an urgent one first)."""

    groups: tuple[int, ...]
    holder: dict[int, tuple[int, str]] = field(default_factory=dict)
    """Column group -> (vehicle, "takeoff" | "landing")."""
    waiting: dict[int, list[int]] = field(default_factory=dict)
    """Column group -> vehicles waiting to land, first served first."""
    urgent: set = field(default_factory=set)
    """Vehicles in a line as failsafe returns (ahead of the others)."""

    def request(self, vehicle: int, pad: int, what: str, urgent: bool = False, queue: bool = True) -> bool:
        """Take pad ``pad``'s column for ``vehicle`` if it is its turn (or already its own). A refused
        landing waits in line if ``queue`` (a drone standing at its holding point; one still braking
        towards it does not yet keep a takeoff out), ``urgent`` ones (a failsafe return cannot be
        held) ahead of the others in the order they came."""
        g = self.groups[pad]
        cur = self.holder.get(g)
        if cur is not None and cur[0] == vehicle:
            self.holder[g] = (vehicle, what)
            return True
        line = self.waiting.setdefault(g, [])
        if what == "landing":
            if urgent and vehicle not in self.urgent:
                if vehicle in line:
                    line.remove(vehicle)
                line.insert(sum(1 for v in line if v in self.urgent), vehicle)
                self.urgent.add(vehicle)
            elif vehicle not in line and queue:
                line.append(vehicle)
            if cur is None and (not line or line[0] == vehicle):
                if line and line[0] == vehicle:
                    line.pop(0)
                self.urgent.discard(vehicle)
                self.holder[g] = (vehicle, what)
                return True
            return False
        if cur is None and not line:
            self.holder[g] = (vehicle, what)
            return True
        return False

    def release(self, vehicle: int) -> None:
        """``vehicle`` gives its column back and leaves any line it waits in."""
        for g, (v, _) in list(self.holder.items()):
            if v == vehicle:
                del self.holder[g]
        for line in self.waiting.values():
            if vehicle in line:
                line.remove(vehicle)
        self.urgent.discard(vehicle)

    def held_by(self, pad: int) -> tuple[int, str] | None:
        return self.holder.get(self.groups[pad])


__all__ = ["Booking", "ColumnGate", "ColumnSchedule", "column_groups", "in_protection_zone"]
