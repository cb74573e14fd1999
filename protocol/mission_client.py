"""Ground-station side of the MAVLink mission protocol.

Pure state machines (no sockets, no clocks) plus thin blocking wrappers that
drive one over a ``protocol.link.MavLink``.

State machines -- ``start(now_s)``, ``handle(msg, now_s)`` and ``poll(now_s)``
each return the pymavlink messages to send; then read ``done``, ``ok``,
``error`` (a sentence), ``result`` (the vehicle's MAV_MISSION_RESULT, if it
sent one), ``progress`` (done, total), ``resends`` and ``waiting_for``::

    MissionUploader(items, target_system, target_component, params, on_progress=cb, timer=t)
    MissionDownloader(target_system, target_component, params)   # .items when ok
    MissionClearer(target_system, target_component, params)
    MissionSetCurrent(seq, target_system, target_component, params)

Timing (``TransferParams``): the last message is re-sent when the adaptive
timer of :mod:`protocol.retransmit` fires (the round trip is measured on each
clean exchange; pass one ``RetransmitTimer`` to several operations on the same
link and they share what it learned), and an operation fails only after
``stall_timeout_s`` (8 s, ArduPilot's figure) without any progress.  The
downloader keeps up to ``download_window`` requests in flight (MAVProxy's
``wp list`` pipelines too; every vehicle answers requests independently),
so a lost datagram costs one timeout, not one per item behind it.
A MISSION_ACK INVALID_SEQUENCE during an upload is a NACK of a stray item
(ArduPilot sends one for every duplicate that arrives late), not the end.
Our ``own_system``/``own_component`` make replies addressed to another
ground station on the same vehicle be ignored.  Uploaded items are numbered
by their position (``seq`` = index) and sent as MISSION_ITEM_INT; a legacy
MISSION_REQUEST is answered the same way.

Blocking wrappers (wall-clock time; they subscribe to the link, so another
thread reading ``link.recv`` is not disturbed)::

    upload_mission(link, items, target_system=1, target_component=1, params=None,
                   attempts=3, progress=None, notify=None, timer=None, not_ready_s=0.0)
    download_mission(link, ...) -> list[MissionItem]
    clear_mission(link, ...)
    set_current_mission_item(link, seq, ...)

``notify(text)`` gets a sentence whenever the vehicle has not answered for a
while (every ``quiet_notice_s``) and when an upload starts again: a transfer
on a bad link is slow, never silent.  An upload that the vehicle cancelled
(OPERATION_CANCELLED) or that stalled after the vehicle had answered is
started again from MISSION_COUNT, up to ``attempts`` times in all (the
vehicle keeps its previous mission until a whole upload has arrived).
``not_ready_s``: a vehicle that answers MAV_MISSION_NO_SPACE or nothing (an
ArduCopter in its first second after boot) is asked again for that long.
Failures raise ``MissionTransferError`` naming what failed, e.g. "mission
upload failed: vehicle rejected mission: MAV_MISSION_UNSUPPORTED_FRAME" or
"mission upload failed: no answer from vehicle for 8.0 s (waiting for
MISSION_REQUEST_INT 3; 12 re-sends)".
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import MissionItem
from protocol.mission_server import item_from_msg, mission_result_name
from protocol.retransmit import RetransmitTimer, RtoParams

__all__ = [
    "MissionClearer",
    "MissionDownloader",
    "MissionSetCurrent",
    "MissionTransferError",
    "MissionUploader",
    "TransferParams",
    "clear_mission",
    "download_mission",
    "run_operation",
    "set_current_mission_item",
    "upload_mission",
]

Progress = Callable[[int, int], None]
Notify = Callable[[str], None]
_MISSION = mavlink.MAV_MISSION_TYPE_MISSION


class MissionTransferError(RuntimeError):
    """A mission operation failed; ``result`` is the vehicle's MAV_MISSION_RESULT if any."""

    def __init__(self, message: str, result: int | None = None, answered: bool = False) -> None:
        super().__init__(message)
        self.result = result
        self.answered = answered
        """The vehicle answered at least once in the failed attempt (a bad link, not a dead one)."""


@dataclass(frozen=True)
class TransferParams:
    rto: RtoParams = RtoParams()  # when to re-send (adaptive, see protocol.retransmit)
    stall_timeout_s: float = 8.0  # no progress for this long: the operation fails
    download_window: int = 8  # MISSION_REQUEST_INTs in flight while downloading
    own_system: int = 255  # our ids: replies addressed to others are ignored
    own_component: int = mavlink.MAV_COMP_ID_MISSIONPLANNER

    def __post_init__(self) -> None:
        if not self.stall_timeout_s > 0 or self.download_window < 1:
            raise ValueError(f"TransferParams: bad values {self}")


class _Operation:
    """Shared timeout/retry/outcome logic of the client machines."""

    name = "mission operation"

    def __init__(self, target_system: int, target_component: int, params: TransferParams | None,
                 mission_type: int = _MISSION, on_progress: Progress | None = None,
                 timer: RetransmitTimer | None = None) -> None:
        self.target_system = target_system
        self.target_component = target_component
        self.params = params or TransferParams()
        self.timer = timer or RetransmitTimer(self.params.rto)
        self.mission_type = mission_type
        self.done = False
        self.ok = False
        self.error: str | None = None
        self.result: int | None = None
        self.progress: tuple[int, int] = (0, 0)
        self.resends = 0
        self.answered = False
        """Something from the vehicle for this operation arrived."""
        self.waiting_for = ""
        self.last_progress_s = 0.0
        self._on_progress = on_progress
        self._last: list[Any] = []
        self._last_send_s = 0.0
        self._first_send_s = 0.0
        self._resent = False
        self._started = False

    # -- driving ----------------------------------------------------------
    def start(self, now_s: float) -> list[Any]:
        if self._started:
            raise RuntimeError(f"{self.name}: already started")
        self._started = True
        self.last_progress_s = now_s
        return self._begin(now_s)

    def handle(self, msg: Any, now_s: float) -> list[Any]:
        if self.done or not self._started or not self._from_target(msg):
            return []
        mtype = getattr(msg, "mission_type", _MISSION)
        if msg.get_type() != "MISSION_CURRENT" and mtype != self.mission_type:
            return []
        return self._on_message(msg, now_s)

    def poll(self, now_s: float) -> list[Any]:
        if self.done or not self._started:
            return []
        if now_s - self.last_progress_s > self.params.stall_timeout_s:
            self._fail(f"no answer from vehicle for {self.params.stall_timeout_s:.1f} s "
                       f"(waiting for {self.waiting_for}; {self.resends} re-sends)")
            return []
        return self._on_timer(now_s)

    def next_timer_s(self) -> float:
        """When ``poll`` may next have something to do (drivers sleep until then)."""
        return min(self._last_send_s + self.timer.rto_s, self.last_progress_s + self.params.stall_timeout_s)

    # -- for subclasses ---------------------------------------------------
    def _begin(self, now_s: float) -> list[Any]:
        raise NotImplementedError

    def _on_message(self, msg: Any, now_s: float) -> list[Any]:
        raise NotImplementedError

    def _on_timer(self, now_s: float) -> list[Any]:
        """Re-send the last message when the retransmission timer fires."""
        if now_s - self._last_send_s < self.timer.rto_s:
            return []
        self.timer.timed_out()
        self.resends += 1
        self._resent = True
        self._last_send_s = now_s
        return list(self._last)

    def _send(self, msgs: list[Any], now_s: float, waiting_for: str, progressed: bool = True) -> list[Any]:
        """Send ``msgs`` as the new last message; ``progressed``: it answers new progress."""
        if progressed:
            self._progressed(now_s)
            self._first_send_s = now_s
            self._resent = False
        else:
            self._resent = True  # a repeat: the next answer's round trip is ambiguous
        self._last = msgs
        self.waiting_for = waiting_for
        self._last_send_s = now_s
        return list(msgs)

    def _progressed(self, now_s: float) -> None:
        """The vehicle answered the last message: sample the round trip if unambiguous."""
        if self._started and self._last:
            if self._resent:
                self.timer.progressed()
            else:
                self.timer.sample(now_s - self._first_send_s)
        self.last_progress_s = now_s

    def _set_progress(self, done: int, total: int) -> None:
        if (done, total) != self.progress:
            self.progress = (done, total)
            if self._on_progress is not None:
                self._on_progress(done, total)

    def _succeed(self) -> None:
        self.done = self.ok = True

    def _fail(self, error: str, result: int | None = None) -> None:
        self.done, self.ok = True, False
        self.error, self.result = error, result

    def fail(self, error: str) -> None:
        """End the operation from outside (a driver's deadline)."""
        if not self.done:
            self._fail(error)

    def _fail_ack(self, msg: Any) -> None:
        self._fail(f"vehicle rejected {self._what}: {mission_result_name(msg.type)}", msg.type)

    _what = "request"

    def _from_target(self, msg: Any) -> bool:
        if msg.get_srcSystem() != self.target_system:
            return False
        if self.target_component not in (0, msg.get_srcComponent()):
            return False
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.params.own_system) and tc in (0, self.params.own_component)


class MissionUploader(_Operation):
    """MISSION_COUNT, then answer each MISSION_REQUEST(_INT) until MISSION_ACK."""

    name = "mission upload"
    _what = "mission"

    def __init__(self, items: Sequence[MissionItem], target_system: int, target_component: int,
                 params: TransferParams | None = None, *, mission_type: int = _MISSION,
                 on_progress: Progress | None = None, timer: RetransmitTimer | None = None) -> None:
        super().__init__(target_system, target_component, params, mission_type, on_progress, timer)
        self._msgs = [
            item.with_seq(i).to_msg(target_system, target_component) for i, item in enumerate(items)
        ]
        for m in self._msgs:
            m.mission_type = mission_type
        self._highest_sent = -1
        self.progress = (0, len(self._msgs))

    def _begin(self, now_s: float) -> list[Any]:
        count = mavlink.MAVLink_mission_count_message(
            self.target_system, self.target_component, len(self._msgs), self.mission_type)
        return self._send([count], now_s, "MISSION_REQUEST_INT 0" if self._msgs else "MISSION_ACK")

    def _on_message(self, msg: Any, now_s: float) -> list[Any]:
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            seq = msg.seq
            if not 0 <= seq < len(self._msgs):
                return []
            self.answered = True
            new = seq > self._highest_sent
            self._highest_sent = max(self._highest_sent, seq)
            self._set_progress(self._highest_sent + 1, len(self._msgs))
            waiting = "MISSION_ACK" if seq == len(self._msgs) - 1 else f"MISSION_REQUEST_INT {seq + 1}"
            if not new:
                # A re-request: answer it at once; it does not move the transfer on.
                self.resends += 1
                return self._send([self._msgs[seq]], now_s, self.waiting_for or waiting, progressed=False)
            return self._send([self._msgs[seq]], now_s, waiting)
        if kind == "MISSION_ACK":
            self.answered = True
            if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE and self._highest_sent >= 0:
                return []  # a NACK of a late duplicate item: the transfer goes on
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                self._fail_ack(msg)
            elif self._highest_sent == len(self._msgs) - 1:
                self._progressed(now_s)
                self._succeed()  # (an early ACCEPTED would be stale: ignore it)
        return []


_STRAY_ITEM_ACKS = frozenset({mavlink.MAV_MISSION_ERROR, mavlink.MAV_MISSION_INVALID_SEQUENCE})
"""What ArduPilot answers a MISSION_ITEM_INT that arrives when no upload is open (a re-sent
last item of the upload just finished): MAV_MISSION_ERROR (``GCS_MAVLINK::handle_mission_item``,
libraries/GCS_MAVLink/GCS_Common.cpp, ``!prot->receiving``), or INVALID_SEQUENCE. During a
read-back right after an upload it is not the download's refusal (that is DENIED while an
upload is open); a download that really fails stalls and says so."""


class MissionDownloader(_Operation):
    """MISSION_REQUEST_LIST, then MISSION_REQUEST_INTs (a window in flight); ``items`` when ok."""

    name = "mission download"

    def __init__(self, target_system: int, target_component: int,
                 params: TransferParams | None = None, *, mission_type: int = _MISSION,
                 on_progress: Progress | None = None, timer: RetransmitTimer | None = None) -> None:
        super().__init__(target_system, target_component, params, mission_type, on_progress, timer)
        self._count: int | None = None
        self._got: dict[int, MissionItem] = {}
        self._next_seq = 0
        # seq -> (first request time, last request time, re-requested)
        self._asked: dict[int, tuple[float, float, bool]] = {}

    @property
    def items(self) -> list[MissionItem]:
        if self._count is None:
            return []
        return [self._got[i] for i in range(self._count) if i in self._got]

    def _begin(self, now_s: float) -> list[Any]:
        req = mavlink.MAVLink_mission_request_list_message(
            self.target_system, self.target_component, self.mission_type)
        return self._send([req], now_s, "MISSION_COUNT")

    def _request(self, seq: int, now_s: float) -> Any:
        first = self._asked.get(seq, (now_s, now_s, False))[0]
        self._asked[seq] = (first, now_s, seq in self._asked)
        return mavlink.MAVLink_mission_request_int_message(
            self.target_system, self.target_component, seq, self.mission_type)

    def _fill_window(self, now_s: float) -> list[Any]:
        out = []
        assert self._count is not None
        while len(self._asked) < self.params.download_window and self._next_seq < self._count:
            out.append(self._request(self._next_seq, now_s))
            self._next_seq += 1
        if self._asked:
            self.waiting_for = f"MISSION_ITEM_INT {min(self._asked)}"
        return out

    def _finish(self) -> list[Any]:
        self._succeed()
        # The final ACK is fire-and-forget: the vehicle does not answer it.
        return [mavlink.MAVLink_mission_ack_message(
            self.target_system, self.target_component, mavlink.MAV_MISSION_ACCEPTED, self.mission_type)]

    def _on_timer(self, now_s: float) -> list[Any]:
        if self._count is None:
            return super()._on_timer(now_s)
        rto = self.timer.rto_s
        out = [self._request(seq, now_s) for seq, (_, last, _) in sorted(self._asked.items())
               if now_s - last >= rto]
        if out:
            self.timer.timed_out()
            self.resends += len(out)
        return out

    def next_timer_s(self) -> float:
        if self._count is None or not self._asked:
            return super().next_timer_s()
        oldest = min(last for _, last, _ in self._asked.values())
        return min(oldest + self.timer.rto_s, self.last_progress_s + self.params.stall_timeout_s)

    def _on_message(self, msg: Any, now_s: float) -> list[Any]:
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            if self._count is not None:
                return []  # a duplicate answer to a re-sent REQUEST_LIST
            self.answered = True
            self._progressed(now_s)
            self._count = msg.count
            self._set_progress(0, msg.count)
            return self._finish() if msg.count == 0 else self._fill_window(now_s)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            asked = self._asked.pop(msg.seq, None) if self._count is not None else None
            if asked is None:
                return []  # duplicates and strays
            self.answered = True
            first, _, resent = asked
            if resent:
                self.timer.progressed()
            else:
                self.timer.sample(now_s - first)
            self.last_progress_s = now_s
            self._got[msg.seq] = item_from_msg(msg)
            assert self._count is not None
            self._set_progress(len(self._got), self._count)
            if len(self._got) == self._count:
                return self._finish()
            return self._fill_window(now_s)
        if kind == "MISSION_ACK" and msg.type in _STRAY_ITEM_ACKS:
            return []  # the answer to a late duplicate of the upload before (see _STRAY_ITEM_ACKS)
        if kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            self.answered = True
            self._fail_ack(msg)
        return []

    _what = "mission download"


class MissionClearer(_Operation):
    """MISSION_CLEAR_ALL until MISSION_ACK."""

    name = "mission clear"
    _what = "mission clear"

    def _begin(self, now_s: float) -> list[Any]:
        clear = mavlink.MAVLink_mission_clear_all_message(
            self.target_system, self.target_component, self.mission_type)
        return self._send([clear], now_s, "MISSION_ACK")

    def _on_message(self, msg: Any, now_s: float) -> list[Any]:
        if msg.get_type() == "MISSION_ACK":
            self.answered = True
            self._progressed(now_s)
            if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                self._succeed()
            else:
                self._fail_ack(msg)
        return []


class MissionSetCurrent(_Operation):
    """MISSION_SET_CURRENT until a MISSION_CURRENT reports that seq."""

    name = "mission set-current"

    def __init__(self, seq: int, target_system: int, target_component: int,
                 params: TransferParams | None = None, timer: RetransmitTimer | None = None) -> None:
        super().__init__(target_system, target_component, params, timer=timer)
        self.seq = seq

    def _begin(self, now_s: float) -> list[Any]:
        msg = mavlink.MAVLink_mission_set_current_message(
            self.target_system, self.target_component, self.seq)
        return self._send([msg], now_s, f"MISSION_CURRENT {self.seq}")

    def _on_message(self, msg: Any, now_s: float) -> list[Any]:
        if msg.get_type() == "MISSION_CURRENT" and msg.seq == self.seq:
            self.answered = True
            self._succeed()
        return []


# -- blocking wrappers over a MavLink ----------------------------------------

def run_operation(link: Any, op: _Operation, *, deadline_s: float | None = None,
                  notify: Notify | None = None, quiet_notice_s: float = 2.0) -> _Operation:
    """Drive ``op`` over ``link`` (wall clock) until it finishes; raise on failure.

    ``notify`` hears, every ``quiet_notice_s``, how long the vehicle has been
    quiet and what is awaited; ``deadline_s`` bounds the whole operation.
    """
    with link.subscribe() as sub:
        t0 = time.monotonic()
        for m in op.start(t0):
            link.send(m)
        next_notice = t0 + quiet_notice_s
        while not op.done:
            now = time.monotonic()
            wait = min(0.02, max(0.0005, op.next_timer_s() - now))
            msg = sub.recv(wait)
            now = time.monotonic()
            out = op.handle(msg, now) if msg is not None else []
            while (msg := sub.recv(0.0)) is not None and not op.done:
                out += op.handle(msg, now)
            out += op.poll(now)
            for m in out:
                link.send(m)
            if op.done:
                break
            if deadline_s is not None and now - t0 > deadline_s:
                op.fail(f"not finished after {deadline_s:.1f} s (waiting for {op.waiting_for})")
            quiet = now - op.last_progress_s
            if notify is not None and quiet >= quiet_notice_s and now >= next_notice:
                next_notice = now + quiet_notice_s
                done, total = op.progress
                notify(f"{op.name}: {done}/{total}, no answer for {quiet:.1f} s, waiting for "
                       f"{op.waiting_for} ({op.resends} re-sends so far)")
    if not op.ok:
        raise MissionTransferError(f"{op.name} failed: {op.error}", op.result, op.answered)
    return op


def _params(link: Any, params: TransferParams | None) -> TransferParams:
    from dataclasses import replace

    return replace(params or TransferParams(), own_system=link.source_system,
                   own_component=link.source_component)


NOT_READY_RETRY_S = 0.25
"""Wall time between MISSION_COUNTs to a vehicle whose mission store is not ready yet."""


def _not_ready(e: MissionTransferError) -> bool:
    """NO_SPACE, or no answer at all: what a vehicle that has not finished booting says.

    ArduCopter answers MAVLink before ``Copter::init_ardupilot`` (ArduCopter/system.cpp)
    has run ``mission.init()``: until then ``AP_Mission::num_commands_max()`` is 0 and
    ``MissionItemProtocol::handle_mission_count`` (libraries/GCS_MAVLink/
    MissionItemProtocol.cpp) answers every MISSION_COUNT with MAV_MISSION_NO_SPACE
    ("Only 0 items are supported"), for about 1.2 s after boot.
    """
    return e.result == mavlink.MAV_MISSION_NO_SPACE or (e.result is None and not e.answered)


def upload_mission(link: Any, items: Sequence[MissionItem], target_system: int = 1,
                   target_component: int = 1, *, params: TransferParams | None = None, attempts: int = 3,
                   progress: Progress | None = None, notify: Notify | None = None,
                   deadline_s: float | None = None, timer: RetransmitTimer | None = None,
                   not_ready_s: float = 0.0) -> int:
    """Upload ``items`` (seq = position); returns the attempts it took once the vehicle ACCEPTED them.

    Started again from MISSION_COUNT when the vehicle cancelled the transfer
    or it stalled after the vehicle had answered, at most ``attempts`` in all.
    A vehicle that answers NO_SPACE or nothing (see :func:`_not_ready`) is asked
    again every ``NOT_READY_RETRY_S`` for up to ``not_ready_s`` wall seconds
    after the first MISSION_COUNT, with one ``notify`` saying why; those tries
    are not counted as attempts. The last refusal is then final.
    """
    p = _params(link, params)
    timer = timer or RetransmitTimer(p.rto)
    t_first = time.monotonic()
    waited = False
    attempt = 1
    while True:
        op = MissionUploader(items, target_system, target_component, p, on_progress=progress, timer=timer)
        try:
            run_operation(link, op, deadline_s=deadline_s, notify=notify)
            if waited and notify is not None:
                notify(f"mission upload: the vehicle took the mission {time.monotonic() - t_first:.1f} s "
                       "after the first try")
            return attempt
        except MissionTransferError as e:
            waited_s = time.monotonic() - t_first
            if _not_ready(e) and waited_s + NOT_READY_RETRY_S < not_ready_s:
                if not waited and notify is not None:
                    notify(f"{e}: the vehicle may still be booting (its mission store is not ready); "
                           f"asking again for up to {not_ready_s:g} s")
                waited = True
                time.sleep(NOT_READY_RETRY_S)
                continue
            if waited and _not_ready(e):
                why = f"still after {waited_s:.1f} s of retries: its mission store never became ready"
                raise MissionTransferError(f"{e} ({why})", e.result, e.answered) from None
            again = e.result == mavlink.MAV_MISSION_OPERATION_CANCELLED or (e.result is None and e.answered)
            if not again or attempt == attempts:
                if attempt > 1:
                    raise MissionTransferError(f"{e} (attempt {attempt} of {attempts})", e.result,
                                               e.answered) from None
                raise
            if notify is not None:
                done, total = op.progress
                notify(f"{e} at item {done}/{total}; starting the upload again "
                       f"(attempt {attempt + 1} of {attempts})")
            attempt += 1


def download_mission(link: Any, target_system: int = 1, target_component: int = 1, *,
                     params: TransferParams | None = None, attempts: int = 3,
                     progress: Progress | None = None, notify: Notify | None = None,
                     deadline_s: float | None = None,
                     timer: RetransmitTimer | None = None) -> list[MissionItem]:
    """The vehicle's stored mission (started again after a stall, like uploads)."""
    p = _params(link, params)
    timer = timer or RetransmitTimer(p.rto)
    for attempt in range(1, attempts + 1):
        op = MissionDownloader(target_system, target_component, p, on_progress=progress, timer=timer)
        try:
            run_operation(link, op, deadline_s=deadline_s, notify=notify)
            return op.items
        except MissionTransferError as e:
            if not (e.result is None and e.answered) or attempt == attempts:
                raise
            if notify is not None:
                notify(f"{e}; starting the download again (attempt {attempt + 1} of {attempts})")
    raise AssertionError("unreachable")


def clear_mission(link: Any, target_system: int = 1, target_component: int = 1, *,
                  params: TransferParams | None = None) -> None:
    """Clear the vehicle's mission (MISSION_CLEAR_ALL)."""
    run_operation(link, MissionClearer(target_system, target_component, _params(link, params)))


def set_current_mission_item(link: Any, seq: int, target_system: int = 1, target_component: int = 1, *,
                             params: TransferParams | None = None) -> None:
    """Make ``seq`` the vehicle's current mission item (MISSION_SET_CURRENT)."""
    run_operation(link, MissionSetCurrent(seq, target_system, target_component, _params(link, params)))
