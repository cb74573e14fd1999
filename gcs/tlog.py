"""Telemetry logs (.tlog) as MAVProxy writes them, and a reader that survives damage.

A record is the 8-byte big-endian Unix time in microseconds followed by the
raw MAVLink packet exactly as it went over the wire (signature included), for
every packet sent and received. pymavlink's ``mavutil.mavlink_connection``,
``mavlogdump.py``, MAVProxy and QGroundControl read this format.

Reading uses pymavlink's tlog reader (``mavutil.mavlogfile``). A log cut off
mid-record, or with a damaged record (bad CRC, garbage where a packet should
start, a message id the dialect does not have, a timestamp that jumps by days), is
read up to the damage; :class:`TlogReadResult` says at which byte offset and after
how many messages it stopped.
"""

from __future__ import annotations

import struct
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from pymavlink import mavutil


class TlogError(OSError):
    """A tlog cannot be opened or written; the message names the file."""


class TlogWriter:
    """Append-only .tlog writer; ``on_packet(direction, raw, t)`` fits the link's packet hook.

    Every record is flushed so a crash or Ctrl-C leaves a readable log.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(self.path, "wb")  # noqa: SIM115 - lives as long as the writer
        except OSError as e:
            raise TlogError(f"{self.path}: cannot write tlog: {e.strerror or e}") from None
        self._lock = threading.Lock()
        self.count = 0

    def write(self, raw: bytes, t_s: float | None = None) -> None:
        """One record: ``t_s`` Unix seconds (now when None) and the raw packet."""
        t_us = int((time.time() if t_s is None else t_s) * 1e6)
        with self._lock:
            if self._f.closed:
                return
            self._f.write(struct.pack(">Q", t_us) + bytes(raw))
            self._f.flush()
            self.count += 1

    def on_packet(self, direction: str, raw: bytes, t_s: float | None = None) -> None:
        """Link hook: log a transmitted or received packet (direction is informational)."""
        self.write(raw, t_s)

    def close(self) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.close()

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class TlogReadResult:
    messages: list
    """pymavlink messages in log order; each carries ``_timestamp`` (Unix s) and ``_offset``."""
    size_bytes: int
    stopped_at_byte: int
    """Offset just past the last good record (== size_bytes when the log is whole)."""
    damage: str | None
    """What stopped the reader early, None for an undamaged log."""

    @property
    def complete(self) -> bool:
        return self.damage is None

    @property
    def count(self) -> int:
        return len(self.messages)

    def summary(self) -> str:
        if self.damage is None:
            return f"{self.count} messages, {self.size_bytes} bytes, complete"
        return (f"log damaged: read {self.count} messages, stopped at byte "
                f"{self.stopped_at_byte} of {self.size_bytes}: {self.damage}")


def read_tlog(path: str | Path) -> TlogReadResult:
    """Read every message up to the end or the first damage (see module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise TlogError(f"{path}: no such tlog file")
    size = path.stat().st_size
    try:
        # pymavlink's tlog reader; not mavlink_connection(), which returns the mmap
        # index reader (mavmmaplog) that raises AttributeError on a truncated log.
        conn = mavutil.mavlogfile(str(path), robust_parsing=True)
    except OSError as e:
        raise TlogError(f"{path}: cannot read tlog: {e.strerror or e}") from None
    messages: list = []
    good_end = 0
    damage: str | None = None
    prev_t: float | None = None
    try:
        while True:
            try:
                m = conn.recv_msg()
            except (struct.error, ValueError, IndexError) as e:
                damage = f"unreadable record ({e})"
                break
            end = conn.f.tell()
            if m is None:
                if end < size or good_end < size:
                    rest = size - good_end
                    damage = f"truncated: {rest} bytes of a partial record at the end"
                break
            if m.get_type() == "BAD_DATA":
                reason = getattr(m, "reason", "bad data")
                damage = f"damaged record ({reason})"
                break
            if m.get_type().startswith("UNKNOWN_"):
                # No message of the dialect: pymavlink cannot check its CRC (no CRC extra), so
                # these are bytes that happen to frame, e.g. a cut packet's header and what follows.
                damage = f"damaged record (message id {m.get_msgId()} is not in the MAVLink dialect)"
                break
            t = getattr(m, "_timestamp", None)
            if prev_t is not None and t is not None and abs(t - prev_t) > 3 * 24 * 3600:
                damage = "damaged record (timestamp jumps by more than 3 days)"
                break
            prev_t = t
            m._offset = good_end
            messages.append(m)
            good_end = end
    finally:
        conn.close()
    return TlogReadResult(messages, size, good_end, damage)


def tlog_records(path: str | Path) -> list[tuple[float, bytes]]:
    """(Unix time s, raw packet) for every good record, for re-streaming a log."""
    res = read_tlog(path)
    return [(m._timestamp, bytes(m.get_msgbuf())) for m in res.messages]


