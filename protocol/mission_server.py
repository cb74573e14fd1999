"""Vehicle side of the MAVLink mission protocol, as a pure state machine.

No sockets or clocks inside: feed every received message with
``handle(msg, now_s)`` and call ``poll(now_s)`` regularly (wall-clock seconds,
e.g. every 50-100 ms); both return the pymavlink messages to send, already
addressed to the asker.

API::

    server = MissionServer(MissionServerParams(capacity=1000),
                           validator=my_validator,            # item -> MAV_MISSION_RESULT
                           on_mission_changed=lambda items: ...,
                           on_set_current=lambda seq: ...)
    out = server.handle(msg, now_s)    # any message; non-mission ones -> []
    out += server.poll(now_s)          # re-requests, give-up
    server.items                       # tuple[MissionItem, ...], the stored mission
    server.version                     # +1 on every committed change (upload, clear)
    server.current_seq, server.mission_state   # reported in MISSION_CURRENT
    server.set_current(seq) -> [MISSION_CURRENT] | []   # also for MAV_CMD_DO_SET_MISSION_CURRENT
    server.mission_current_msg()       # MISSION_CURRENT for the 1 Hz telemetry

Behaviour (MAVLink mission protocol; what the clients need: docs/MAVLINK.md):

* Upload: MISSION_COUNT -> MISSION_REQUEST_INT(0) -> each MISSION_ITEM_INT or
  float MISSION_ITEM with the expected seq is checked (frame, finite values,
  then the pluggable ``validator``) and stored, the next one requested ->
  MISSION_ACK ACCEPTED after the last.  The missing seq is re-requested every
  ``retry_period_s`` up to ``max_retries`` times, then MISSION_ACK
  OPERATION_CANCELLED.  A repeated MISSION_COUNT from the same peer restarts;
  a duplicate of the last item after completion is re-ACKed; stale duplicates
  are ignored; an item ahead of the expected seq gets INVALID_SEQUENCE (the
  transfer stays open).  count > capacity -> NO_SPACE.  The stored mission is
  replaced only when the whole upload succeeded.  Items are stored as
  ``item_from_msg`` reads them: always in _INT frames (a MISSION_ITEM_INT in
  frame 3, as MAVProxy sends a file's items, is stored as frame 6), x/y of
  commands without a location unscaled.
* Partial write: MISSION_WRITE_PARTIAL_LIST(start, end) requests and checks
  that range exactly as an upload does and replaces it in place only when all
  of it arrived valid (``on_mission_edited(items, start, end)``; progress is
  the owner's to keep); a bad range gets MAV_MISSION_ERROR.
* count 0 or MISSION_CLEAR_ALL: clear, MISSION_ACK ACCEPTED.
* Download: MISSION_REQUEST_LIST -> MISSION_COUNT; MISSION_REQUEST_INT ->
  MISSION_ITEM_INT; a legacy MISSION_REQUEST is answered with MISSION_ITEM_INT
  too (ArduPilot's behaviour; ``legacy_request_reply_int=False`` answers with a
  float MISSION_ITEM instead).  Stateless: pipelined and repeated requests are
  fine and no final ACK is needed.
* MISSION_SET_CURRENT(seq) -> MISSION_CURRENT(seq) and ``on_set_current(seq)``.
* Fence and rally types are not supported: their uploads get UNSUPPORTED,
  their downloads a count of 0.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import MissionItem, has_location

__all__ = [
    "MissionServer",
    "MissionServerParams",
    "SUPPORTED_FRAMES",
    "accept_all",
    "has_location",
    "item_from_msg",
    "item_to_float_msg",
    "mission_result_name",
]

log = logging.getLogger(__name__)

ItemValidator = Callable[[MissionItem], int]

SUPPORTED_FRAMES: frozenset[int] = frozenset(
    {
        mavlink.MAV_FRAME_MISSION,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    }
)

_MISSION = mavlink.MAV_MISSION_TYPE_MISSION
_OTHER_TYPES = (mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY)
_INT32 = 2**31


def mission_result_name(result: int) -> str:
    """``MAV_MISSION_RESULT`` number -> its MAVLink name (for error messages)."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT({result})"


def item_from_msg(msg: Any) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT or float MISSION_ITEM (see ``MissionItem.from_msg``)."""
    return MissionItem.from_msg(msg)


def item_to_float_msg(item: MissionItem, target_system: int, target_component: int) -> Any:
    """The float MISSION_ITEM twin of an item (degrees, float frame), for legacy clients."""
    return item.to_float_msg(target_system, target_component)


def accept_all(item: MissionItem) -> int:
    """The default validator: every command is acceptable."""
    return mavlink.MAV_MISSION_ACCEPTED


@dataclass(frozen=True)
class MissionServerParams:
    capacity: int = 1000  # most items one mission may hold (more -> NO_SPACE)
    retry_period_s: float = 0.75  # re-request a missing item after this much silence
    max_retries: int = 5  # re-requests before giving up with OPERATION_CANCELLED
    supported_frames: frozenset[int] = SUPPORTED_FRAMES
    legacy_request_reply_int: bool = True
    system_id: int = 1  # ours: messages targeted at other systems are ignored
    component_id: int = 1

    def __post_init__(self) -> None:
        if self.capacity < 0 or self.retry_period_s <= 0 or self.max_retries < 0:
            raise ValueError(f"MissionServerParams: bad values {self}")


@dataclass
class _Upload:
    peer: tuple[int, int]
    count: int
    items: list[MissionItem] = field(default_factory=list)
    last_send_s: float = 0.0
    retries: int = 0
    first: int = 0
    """Seq of the first item: 0 for a whole mission, start_index for a partial write."""
    partial: bool = False

    @property
    def expected(self) -> int:
        return self.first + len(self.items)


class MissionServer:
    """Stores the vehicle's mission and serves the mission protocol."""

    def __init__(
        self,
        params: MissionServerParams | None = None,
        *,
        validator: ItemValidator | None = None,
        items: Iterable[MissionItem] = (),
        on_mission_changed: Callable[[tuple[MissionItem, ...]], None] | None = None,
        on_set_current: Callable[[int], None] | None = None,
        on_mission_edited: Callable[[tuple[MissionItem, ...], int, int], None] | None = None,
    ) -> None:
        self.params = params or MissionServerParams()
        self._validator = validator or accept_all
        self._items: tuple[MissionItem, ...] = tuple(it.with_seq(i) for i, it in enumerate(items))
        self._on_mission_changed = on_mission_changed
        self._on_set_current = on_set_current
        self._on_mission_edited = on_mission_edited
        self.version = 0
        self.current_seq = 1 if len(self._items) > 1 else 0
        self.mission_state = (
            mavlink.MISSION_STATE_NOT_STARTED if self._items else mavlink.MISSION_STATE_NO_MISSION
        )
        self._upload: _Upload | None = None
        # (peer, last seq) of the last completed upload, to re-ACK its last item.
        self._completed: tuple[tuple[int, int], int] | None = None

    # -- state ------------------------------------------------------------
    @property
    def items(self) -> tuple[MissionItem, ...]:
        return self._items

    @property
    def upload_in_progress(self) -> bool:
        return self._upload is not None

    def mission_current_msg(self) -> mavlink.MAVLink_mission_current_message:
        """MISSION_CURRENT: total excludes item 0 (home) as ArduPilot reports it."""
        total = len(self._items) - 1 if self._items else 0xFFFF
        return mavlink.MAVLink_mission_current_message(self.current_seq, max(total, 0), self.mission_state)

    def set_current(self, seq: int) -> list[Any]:
        """Make ``seq`` current (MISSION_SET_CURRENT or DO_SET_MISSION_CURRENT)."""
        if not 0 <= seq < len(self._items):
            return []
        self.current_seq = seq
        if self._on_set_current is not None:
            self._on_set_current(seq)
        return [self.mission_current_msg()]

    # -- input ------------------------------------------------------------
    def handle(self, msg: Any, now_s: float) -> list[Any]:
        """React to one received message; returns the messages to send."""
        handler = self._HANDLERS.get(msg.get_type())
        if handler is None or not self._for_us(msg):
            return []
        return handler(self, msg, now_s)

    def poll(self, now_s: float) -> list[Any]:
        """Timers: re-request a missing item, or give the upload up."""
        up = self._upload
        if up is None or now_s - up.last_send_s < self.params.retry_period_s:
            return []
        if up.retries >= self.params.max_retries:
            self._upload = None
            return [self._ack(up.peer, mavlink.MAV_MISSION_OPERATION_CANCELLED)]
        up.retries += 1
        up.last_send_s = now_s
        return [self._request(up.peer, up.expected)]

    # -- handlers ---------------------------------------------------------
    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.params.system_id) and tc in (0, self.params.component_id)

    @staticmethod
    def _peer(msg: Any) -> tuple[int, int]:
        return (msg.get_srcSystem(), msg.get_srcComponent())

    def _on_count(self, msg: Any, now_s: float) -> list[Any]:
        peer = self._peer(msg)
        mtype = getattr(msg, "mission_type", _MISSION)
        if mtype != _MISSION:
            return [self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
        if self._upload is not None and self._upload.peer != peer:
            return [self._ack(peer, mavlink.MAV_MISSION_DENIED)]  # busy with another GCS
        self._upload = None
        if msg.count == 0:
            self._commit((), peer)
            return [self._ack(peer, mavlink.MAV_MISSION_ACCEPTED)]
        if msg.count > self.params.capacity:
            return [self._ack(peer, mavlink.MAV_MISSION_NO_SPACE)]
        self._completed = None
        self._upload = _Upload(peer=peer, count=msg.count, last_send_s=now_s)
        return [self._request(peer, 0)]

    def _on_item(self, msg: Any, now_s: float) -> list[Any]:
        peer = self._peer(msg)
        if getattr(msg, "mission_type", _MISSION) != _MISSION:
            return []
        up = self._upload
        if up is None or up.peer != peer:
            if self._completed == (peer, msg.seq):
                # Our ACCEPTED was lost and the GCS re-sent its last item.
                return [self._ack(peer, mavlink.MAV_MISSION_ACCEPTED)]
            return []
        if msg.seq < up.expected:
            return []  # stale duplicate; the retry timer covers a lost request
        if msg.seq > up.expected:
            return [self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        item, result = self._check_item(msg)
        if result != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None
            return [self._ack(peer, result)]
        up.items.append(item)
        up.retries = 0
        up.last_send_s = now_s
        if len(up.items) < up.count:
            return [self._request(peer, up.expected)]
        self._upload = None
        if up.partial:
            self._commit_edit(up.items, up.first)
        else:
            self._commit(tuple(up.items), peer)
        self._completed = (peer, up.expected - 1)
        return [self._ack(peer, mavlink.MAV_MISSION_ACCEPTED)]

    def _on_write_partial(self, msg: Any, now_s: float) -> list[Any]:
        """MISSION_WRITE_PARTIAL_LIST: replace items start..end in place (MAVProxy ``wp changealt``,
        ``wp move``, ``wp param``, ``wp sethome``).

        The range is requested and checked item by item exactly as a full
        upload, and the stored (maybe flying) mission changes only when every
        item of the range has arrived valid. MAVProxy asks for one item past
        the one it edits (``end = idx + 1``); an ``end_index`` equal to the
        count therefore means "to the last item" (ArduPilot would append that
        item, which MAVProxy never sends). Other ranges get MAV_MISSION_ERROR,
        as ArduPilot answers them.
        """
        peer = self._peer(msg)
        mtype = getattr(msg, "mission_type", _MISSION)
        if mtype != _MISSION:
            return [self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
        if self._upload is not None and self._upload.peer != peer:
            return [self._ack(peer, mavlink.MAV_MISSION_DENIED)]
        n = len(self._items)
        start, end = msg.start_index, msg.end_index
        if end == n and 0 <= start < n:
            end = n - 1
        if not 0 <= start <= end < n:
            log.info("partial write %d..%d of a %d-item mission refused", start, end, n)
            return [self._ack(peer, mavlink.MAV_MISSION_ERROR)]
        self._completed = None
        self._upload = _Upload(peer=peer, count=end - start + 1, last_send_s=now_s, first=start, partial=True)
        return [self._request(peer, start)]

    def _on_ack(self, msg: Any, now_s: float) -> list[Any]:
        # A GCS cancels its own upload by sending MISSION_ACK (any result).
        up = self._upload
        if up is not None and up.peer == self._peer(msg):
            if getattr(msg, "mission_type", _MISSION) == _MISSION:
                self._upload = None
        return []

    def _on_request_list(self, msg: Any, now_s: float) -> list[Any]:
        peer = self._peer(msg)
        mtype = getattr(msg, "mission_type", _MISSION)
        if mtype == _MISSION:
            return [mavlink.MAVLink_mission_count_message(peer[0], peer[1], len(self._items), _MISSION)]
        if mtype in _OTHER_TYPES:
            return [mavlink.MAVLink_mission_count_message(peer[0], peer[1], 0, mtype)]
        return [self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]

    def _on_request(self, msg: Any, now_s: float) -> list[Any]:
        peer = self._peer(msg)
        mtype = getattr(msg, "mission_type", _MISSION)
        if mtype != _MISSION:
            return [self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        if not 0 <= msg.seq < len(self._items):
            return [self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        item = self._items[msg.seq]
        if msg.get_type() == "MISSION_REQUEST" and not self.params.legacy_request_reply_int:
            return [item_to_float_msg(item, peer[0], peer[1])]
        return [item.to_msg(peer[0], peer[1])]

    def _on_clear_all(self, msg: Any, now_s: float) -> list[Any]:
        peer = self._peer(msg)
        mtype = getattr(msg, "mission_type", _MISSION)
        if mtype not in (_MISSION, mavlink.MAV_MISSION_TYPE_ALL, *_OTHER_TYPES):
            return [self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
        if mtype in (_MISSION, mavlink.MAV_MISSION_TYPE_ALL):
            if self._upload is not None and self._upload.peer == peer:
                self._upload = None
            self._commit((), peer)
        return [self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mtype)]

    def _on_set_current_msg(self, msg: Any, now_s: float) -> list[Any]:
        return self.set_current(msg.seq)

    _HANDLERS: dict[str, Callable[[MissionServer, Any, float], list[Any]]] = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_ACK": _on_ack,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_CLEAR_ALL": _on_clear_all,
        "MISSION_WRITE_PARTIAL_LIST": _on_write_partial,
        "MISSION_SET_CURRENT": _on_set_current_msg,
    }

    # -- helpers ----------------------------------------------------------
    def _check_item(self, msg: Any) -> tuple[MissionItem | None, int]:
        if msg.get_type() == "MISSION_ITEM":
            # Float items carry degrees (or raw param5/6); they must fit the int fields.
            scale = 1e7 if has_location(msg.command) else 1.0
            for value, bad in ((msg.x, mavlink.MAV_MISSION_INVALID_PARAM5_X),
                               (msg.y, mavlink.MAV_MISSION_INVALID_PARAM6_Y)):
                if not math.isfinite(value) or abs(value * scale) >= _INT32:
                    return None, bad
        item = item_from_msg(msg)
        if item.frame not in self.params.supported_frames:
            return None, mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not math.isfinite(item.z):
            return None, mavlink.MAV_MISSION_INVALID_PARAM7
        try:
            result = int(self._validator(item))
        except Exception:
            # A validator bug must not take the vehicle's message loop down.
            log.exception("mission item validator failed on %s", item)
            result = mavlink.MAV_MISSION_ERROR
        return item, result

    def _commit(self, items: tuple[MissionItem, ...], peer: tuple[int, int]) -> None:
        self._items = tuple(it.with_seq(i) for i, it in enumerate(items))
        self.version += 1
        self.current_seq = 1 if len(self._items) > 1 else 0
        self.mission_state = (
            mavlink.MISSION_STATE_NOT_STARTED if self._items else mavlink.MISSION_STATE_NO_MISSION
        )
        if self._on_mission_changed is not None:
            self._on_mission_changed(self._items)

    def _commit_edit(self, items: list[MissionItem], first: int) -> None:
        new = list(self._items)
        new[first:first + len(items)] = items
        self._items = tuple(it.with_seq(i) for i, it in enumerate(new))
        self.version += 1
        last = first + len(items) - 1
        if self._on_mission_edited is not None:
            self._on_mission_edited(self._items, first, last)
        elif self._on_mission_changed is not None:
            self._on_mission_changed(self._items)

    @staticmethod
    def _ack(peer: tuple[int, int], result: int, mission_type: int = _MISSION) -> Any:
        return mavlink.MAVLink_mission_ack_message(peer[0], peer[1], result, mission_type)

    @staticmethod
    def _request(peer: tuple[int, int], seq: int) -> Any:
        return mavlink.MAVLink_mission_request_int_message(peer[0], peer[1], seq, _MISSION)

