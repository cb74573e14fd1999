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

:class:`ColumnSchedule` books the column for a plan (simulated times);
:class:`ColumnGate` grants it live to the drones of a flight.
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

    def book(self, pad: int, start_s: float, duration_s: float, vehicle: int, what: str) -> Booking:
        if not self.is_free(pad, start_s, duration_s):
            raise ValueError(f"column of pad {pad} is booked within "
                             f"{start_s:.1f}..{start_s + duration_s:.1f} s")
        b = Booking(start_s, start_s + duration_s, vehicle, what)
        self.bookings.setdefault(self.groups[pad], []).append(b)
        return b

    def all_bookings(self) -> list[Booking]:
        return sorted((b for bs in self.bookings.values() for b in bs), key=lambda b: b.start_s)


@dataclass
class ColumnGate:
    """Live: which drone holds each shared column. First come, first served; a landing is
    asked for at the holding point, a takeoff on the pad."""

    groups: tuple[int, ...]
    holder: dict[int, tuple[int, str]] = field(default_factory=dict)
    """Column group -> (vehicle, "takeoff" | "landing")."""

    def request(self, vehicle: int, pad: int, what: str) -> bool:
        """Take pad ``pad``'s column for ``vehicle`` if it is free (or already its own)."""
        g = self.groups[pad]
        cur = self.holder.get(g)
        if cur is None or cur[0] == vehicle:
            self.holder[g] = (vehicle, what)
            return True
        return False

    def release(self, vehicle: int) -> None:
        for g, (v, _) in list(self.holder.items()):
            if v == vehicle:
                del self.holder[g]

    def held_by(self, pad: int) -> tuple[int, str] | None:
        return self.holder.get(self.groups[pad])


__all__ = ["Booking", "ColumnGate", "ColumnSchedule", "column_groups", "in_protection_zone"]
