"""Parameters and the MAVLink PARAM protocol (vehicle side). Pure logic.

A :class:`ParamStore` holds typed, range-checked values described by
:class:`ParamSpec`; :class:`ParamServer` answers PARAM_REQUEST_LIST,
PARAM_REQUEST_READ and PARAM_SET with PARAM_VALUE (index and count correct,
``MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT``: integers travel as float values with
their INT32 type, as ArduPilot sends them). A rejected PARAM_SET is answered
with the unchanged value (the protocol's way of saying no) and a STATUSTEXT
naming the reason.

Where ArduCopter has the parameter, it has ArduCopter's name and unit
(``WPNAV_SPEED`` in cm/s, ``LAND_ALT_LOW`` in cm, ``FS_GCS_TIMEOUT`` in s), so
a ground station's parameter documentation and a copied ArduCopter parameter
file mean the same here; :class:`ParamSpec.si_scale` converts to the SI
configuration the autopilot runs on. The project's own parameters (no
ArduCopter equivalent) carry their unit in the name where it is not obvious.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.airframe import STOCK_PACK
from protocol.statustext import StatusTextSender


class ParamError(ValueError):
    """A parameter name or value is unusable; the message says which and why."""


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: float
    min: float
    max: float
    integer: bool = False
    doc: str = ""
    si_scale: float = 1.0
    """SI value = parameter value x si_scale (0.01 for ArduCopter's cm and cm/s)."""

    def __post_init__(self):
        if not 0 < len(self.name) <= 16 or not self.name.isascii():
            raise ParamError(f"parameter name {self.name!r}: 1..16 ASCII characters")
        if not self.min <= self.default <= self.max:
            raise ParamError(f"{self.name}: default {self.default} outside [{self.min}, {self.max}]")

    @property
    def mav_type(self) -> int:
        return mavlink.MAV_PARAM_TYPE_INT32 if self.integer else mavlink.MAV_PARAM_TYPE_REAL32


class ParamStore:
    """Values by name in a fixed order (the PARAM_VALUE index); ``on_change`` sees every accepted set."""

    def __init__(self, specs: Iterable[ParamSpec]):
        self.specs: list[ParamSpec] = []
        self._index: dict[str, int] = {}
        for s in specs:
            if s.name in self._index:
                raise ParamError(f"parameter {s.name} defined twice")
            self._index[s.name] = len(self.specs)
            self.specs.append(s)
        self._values = {s.name: float(s.default) for s in self.specs}
        self.on_change: list[Callable[[str, float], None]] = []

    def __len__(self) -> int:
        return len(self.specs)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def index(self, name: str) -> int:
        if name not in self._index:
            raise ParamError(f"unknown parameter {name!r}")
        return self._index[name]

    def spec(self, name: str) -> ParamSpec:
        return self.specs[self.index(name)]

    def get(self, name: str) -> float:
        self.index(name)
        return self._values[name]

    def set(self, name: str, value: float) -> float:
        """Check and store; returns the stored value. Raises :class:`ParamError` naming the problem."""
        s = self.spec(name)
        v = float(value)
        if not math.isfinite(v):
            raise ParamError(f"{name} = {value}: must be finite")
        if s.integer:
            if v != round(v):
                raise ParamError(f"{name} = {value}: must be an integer")
            v = float(round(v))
        if not s.min <= v <= s.max:
            raise ParamError(f"{name} = {value:g}: outside [{s.min:g}, {s.max:g}]")
        old = self._values[name]
        self._values[name] = v
        try:
            for cb in self.on_change:
                cb(name, v)
        except ValueError as e:  # the owner of the value refused it: keep the old one
            self._values[name] = old
            for cb in self.on_change:
                cb(name, old)
            raise ParamError(f"{name} = {value:g}: {e}") from None
        return v

    def items(self) -> list[tuple[str, float]]:
        return [(s.name, self._values[s.name]) for s in self.specs]


def _name_of(raw) -> str:
    if isinstance(raw, bytes | bytearray):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0]


class ParamServer:
    """The PARAM protocol: message in -> messages out."""

    def __init__(self, store: ParamStore, say: Callable[[int, str], list] | None = None):
        self.store = store
        self._say = say or (lambda severity, text: StatusTextSender().messages(severity, text))

    def value_msg(self, name: str) -> mavlink.MAVLink_param_value_message:
        s = self.store.spec(name)
        return mavlink.MAVLink_param_value_message(
            name.encode("ascii"), self.store.get(name), s.mav_type, len(self.store), self.store.index(name)
        )

    def handle(self, msg) -> list:
        """PARAM_REQUEST_LIST / _READ / PARAM_SET -> PARAM_VALUE(s) (+ STATUSTEXT on refusal)."""
        t = msg.get_type()
        if t == "PARAM_REQUEST_LIST":
            return [self.value_msg(s.name) for s in self.store.specs]
        if t == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                if msg.param_index >= len(self.store):
                    return self._say(mavlink.MAV_SEVERITY_WARNING,
                                     f"PARAM_REQUEST_READ: no parameter index {msg.param_index}")
                return [self.value_msg(self.store.specs[msg.param_index].name)]
            name = _name_of(msg.param_id)
            if name not in self.store:
                return self._say(mavlink.MAV_SEVERITY_WARNING,
                                 f"PARAM_REQUEST_READ: unknown parameter {name}")
            return [self.value_msg(name)]
        if t == "PARAM_SET":
            name = _name_of(msg.param_id)
            if name not in self.store:
                return self._say(mavlink.MAV_SEVERITY_WARNING, f"PARAM_SET: unknown parameter {name}")
            try:
                self.store.set(name, msg.param_value)
            except ParamError as e:
                return [self.value_msg(name),
                        *self._say(mavlink.MAV_SEVERITY_WARNING, f"PARAM_SET refused: {e}")]
            return [self.value_msg(name)]
        return []


# --------------------------------------------------------------------------
# The vehicle's parameters (controller gains are added by autopilot.vehicle from the
# controller's dataclasses). ArduCopter's names and units first, then the project's own.

CM = 0.01
"""cm or cm/s -> m or m/s."""

VEHICLE_PARAMS: tuple[ParamSpec, ...] = (
    # ArduCopter's
    ParamSpec("FS_GCS_ENABLE", 1, 0, 1, integer=True, doc="GCS heartbeat-loss failsafe on/off"),
    ParamSpec("FS_GCS_TIMEOUT", 5.0, 0.5, 120.0, doc="s of wall time without GCS heartbeat"),
    ParamSpec("FENCE_ENABLE", 1, 0, 1, integer=True, doc="geofence (scenario bounds and ceiling)"),
    ParamSpec("WPNAV_SPEED", 1000.0, 50.0, 2000.0, doc="cruise speed, cm/s", si_scale=CM),
    ParamSpec("WPNAV_RADIUS", 200.0, 10.0, 5000.0, doc="acceptance radius when an item's param2 is 0, cm",
              si_scale=CM),
    ParamSpec("WPNAV_SPEED_UP", 250.0, 20.0, 600.0, doc="climb speed (takeoff, sloped segments), cm/s",
              si_scale=CM),
    ParamSpec("WPNAV_SPEED_DN", 150.0, 20.0, 300.0,
              doc="descent speed (sloped segments, landing above LAND_ALT_LOW), cm/s", si_scale=CM),
    ParamSpec("LAND_SPEED", 50.0, 10.0, 150.0, doc="final descent speed below LAND_ALT_LOW, cm/s",
              si_scale=CM),
    ParamSpec("LAND_ALT_LOW", 500.0, 50.0, 5000.0, doc="height above ground to slow the landing, cm",
              si_scale=CM),
    ParamSpec("BATT_CAPACITY", STOCK_PACK.capacity_mah, 100.0, 1e6,
              doc="battery capacity, mAh: remaining % is the charge drawn against it"),
    # The project's own (no ArduCopter equivalent)
    ParamSpec("FS_GCS_HOLD", 10.0, 0.0, 600.0, doc="s (wall) of BRAKE waiting for the link before returning"),
    ParamSpec("FS_BATT_RESERVE", 20.0, 0.0, 99.0, doc="% remaining that triggers return and land"),
    ParamSpec("FENCE_HOLD", 3.0, 0.0, 600.0, doc="s (flight) of BRAKE after a breach before returning"),
    ParamSpec("DLV_RADIUS_M", 0.3, 0.05, 2.0, doc="delivery arrival radius, m"),
    ParamSpec("DLV_SPEED_MPS", 0.1, 0.02, 1.0, doc="delivery arrival speed limit, m/s"),
)
