"""What the ground station tells its subscribers: typed events and the bus that carries them.

The use cases (plan a delivery, fly a sortie, fly a delivery, replay) publish these;
the terminal status line, the report and tlog writers, campaign flights, the web page
and a fleet dispatcher subscribe. Every event names its vehicle by MAVLink system id
(``vehicle_id``; 0 for events about no vehicle, such as a finished plan), so one
stream carries a whole fleet.

Frames and units: positions are local ENU metres about the scenario's origin (the
project's planning frame); times are the vehicle's clock in seconds since its boot
(``t_s``, simulated time in a sitl) and the ground station's wall clock
(``wall_s``, ``time.monotonic()``), because a fast simulation makes the two differ.

Subscribers are called synchronously in the publisher's thread and must return at
once: anything slow (a browser, a file on a network share) subscribes through a
:class:`LatestQueue`, which keeps the newest state per vehicle and a bounded list of
the other events, so a slow reader loses old positions, never the flight's pace.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Event:
    vehicle_id: int
    """MAVLink system id of the vehicle the event is about (0: none)."""
    wall_s: float = field(default_factory=time.monotonic, kw_only=True)
    """Ground-station wall clock when the event was made (``time.monotonic()``)."""

    @property
    def kind(self) -> str:
        """The event's name on the wire of a subscriber (``vehicle_state``, ``parcel_released``...)."""
        return _snake(type(self).__name__)


def _snake(name: str) -> str:
    return "".join("_" + c.lower() if c.isupper() and i else c.lower() for i, c in enumerate(name))


@dataclass(frozen=True)
class VehicleState(Event):
    """The vehicle as last heard (published at most at the monitor's status rate)."""

    t_s: float
    position_m: tuple[float, float, float] | None
    """ENU metres about the scenario origin (None until a position with a fix arrives)."""
    velocity_mps: tuple[float, float, float] | None
    heading_deg: float | None
    """Compass heading, degrees clockwise from north."""
    mode: str
    """ArduCopter mode name (``AUTO``, ``RTL`` ...), or the number as text when unknown."""
    armed: bool
    battery_pct: int | None
    leg_index: int
    """0-based index into the sortie's legs."""
    leg_name: str
    to_go_m: float | None
    """Metres left along the planned legs of the current leg."""
    sortie: int = 1
    legs: int = 0
    """How many legs the sortie has (``leg_index`` counts into them)."""
    speed_mps: float | None = None
    """Ground speed of the last position."""


@dataclass(frozen=True)
class PlanReady(Event):
    """A delivery was planned: its sorties (each with its mission) and the scenario they fly in."""

    scenario: object
    """``protocol.scenario.Scenario``."""
    sorties: Sequence[object]
    """``gcs.mission.sorties.Sortie`` each."""


@dataclass(frozen=True)
class SortieStarted(Event):
    sortie: int
    targets: tuple[str, ...]
    payload_kg: float


@dataclass(frozen=True)
class LegProgress(Event):
    """The vehicle started a new leg of its mission (from MISSION_CURRENT)."""

    t_s: float
    sortie: int
    leg_index: int
    leg_name: str
    seq: int


@dataclass(frozen=True)
class ParcelReleased(Event):
    """The vehicle reported a parcel released (where and when it says it happened)."""

    t_s: float
    target: str
    """The balcony's name (``G1`` ...)."""
    position_m: tuple[float, float, float] | None
    """Where the vehicle says it released, ENU metres."""
    offset_m: float | None
    """Distance from the balcony's planned release point."""
    delivered: bool
    """Within the scenario's delivery tolerance."""


@dataclass(frozen=True)
class SortieDone(Event):
    sortie: int
    success: bool
    parcels_delivered: int
    report_path: str | None = None
    message: str | None = None


@dataclass(frozen=True)
class Failsafe(Event):
    """The vehicle reported a failsafe (its reason as the vehicle gave it)."""

    t_s: float
    reason: str


@dataclass(frozen=True)
class Alert(Event):
    """Something an operator should read: a vehicle STATUSTEXT of warning or worse, or the GCS's own."""

    text: str
    severity: int = 4
    """MAV_SEVERITY (0 emergency .. 7 debug)."""


@dataclass(frozen=True)
class Notice(Event):
    """What the ground station is doing, for a person (uploading, armed, pack swapped ...)."""

    text: str


@dataclass(frozen=True)
class UploadProgress(Event):
    """Mission items the vehicle has taken of a sortie's upload."""

    sortie: int
    sent: int
    total: int


@dataclass(frozen=True)
class Hold(Event):
    """The ground station held a vehicle (separation, a busy truck column ...)."""

    reason: str
    other_vehicle_id: int | None = None
    distance_m: float | None = None


@dataclass(frozen=True)
class Resume(Event):
    reason: str


@dataclass(frozen=True)
class LinkLost(Event):
    silent_s: float


@dataclass(frozen=True)
class LinkBack(Event):
    lost_for_s: float


Subscriber = Callable[[Event], None]


class EventBus:
    """Fan-out of events to subscribers; thread-safe; a subscriber that raises is reported, not fatal."""

    def __init__(self) -> None:
        self._subs: list[Subscriber] = []
        self._lock = threading.Lock()
        self.errors: list[tuple[Subscriber, BaseException]] = []
        """Exceptions subscribers raised (the flight goes on; the caller may show them)."""

    def subscribe(self, fn: Subscriber) -> Callable[[], None]:
        """Add ``fn``; returns the function that removes it again."""
        with self._lock:
            self._subs.append(fn)

        def unsubscribe() -> None:
            with self._lock:
                if fn in self._subs:
                    self._subs.remove(fn)

        return unsubscribe

    def publish(self, event: Event) -> None:
        with self._lock:
            subs = tuple(self._subs)
        for fn in subs:
            try:
                fn(event)
            except Exception as e:  # noqa: BLE001 - a broken subscriber must not stop a flight
                self.errors.append((fn, e))


class LatestQueue:
    """A subscriber for slow readers: the newest :class:`VehicleState` per vehicle, the rest bounded.

    ``bus.subscribe(q)``; a reader thread calls :meth:`take` (waits up to ``timeout_s``
    for something new) and gets the states that changed since its last call and the
    other events in order. When more than ``max_events`` other events wait, the oldest
    are dropped and counted in ``dropped``.
    """

    def __init__(self, max_events: int = 1000) -> None:
        self._states: dict[int, VehicleState] = {}
        self._events: collections.deque[Event] = collections.deque()
        self._max = max_events
        self._cond = threading.Condition()
        self.dropped = 0

    def __call__(self, event: Event) -> None:
        with self._cond:
            if isinstance(event, VehicleState):
                self._states[event.vehicle_id] = event
            else:
                if len(self._events) >= self._max:
                    self._events.popleft()
                    self.dropped += 1
                self._events.append(event)
            self._cond.notify_all()

    def take(self, timeout_s: float = 0.1) -> tuple[list[VehicleState], list[Event]]:
        with self._cond:
            if not self._states and not self._events:
                self._cond.wait(timeout_s)
            states = list(self._states.values())
            events = list(self._events)
            self._states.clear()
            self._events.clear()
        return states, events
