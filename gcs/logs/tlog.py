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

A record whose bytes frame a valid packet can still be damaged inside its 13-byte
signature block, which the CRC does not cover. Only the key can tell: given the
signing key, the reader checks every signed record with pymavlink's signature check
(replay protection off: a log legitimately holds reordered and re-sent packets). A
signature that does not verify in a stream (link id, system, component) whose earlier
records did is damage; one in a stream that never verified was signed with another
key (a vehicle and a ground station that disagree): those records are read and counted
(:attr:`TlogReadResult.unverified`).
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

    def __exit__(self, *_exc) -> None:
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
    unverified: int = 0
    """With a key: signed records of streams that never verified with it (another key)."""

    @property
    def complete(self) -> bool:
        return self.damage is None

    @property
    def count(self) -> int:
        return len(self.messages)

    def summary(self) -> str:
        other = (f"; {self.unverified} signed records do not verify with the given key (signed "
                 "with another key)" if self.unverified else "")
        if self.damage is None:
            return f"{self.count} messages, {self.size_bytes} bytes, complete{other}"
        return (f"log damaged: read {self.count} messages, stopped at byte "
                f"{self.stopped_at_byte} of {self.size_bytes}: {self.damage}{other}")


MAVLINK_IFLAG_SIGNED = 0x01
"""MAVLink 2 incompat flag: the packet carries a signature block."""


def _check_signatures(mav, key: bytes) -> None:
    """Make ``mav`` verify signed packets with ``key``, as a reader of a finished log."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = False
    # Unsigned packets are read as they are; a signed one's verdict is m._signed.
    mav.signing.allow_unsigned_callback = lambda _mav, _msgid: True


def _forget_streams(mav) -> None:
    """Replay protection off: every packet's timestamp is judged as a new stream's."""
    mav.signing.stream_timestamps.clear()
    mav.signing.timestamp = 0


def _signature(m) -> tuple[tuple[int, int, int], bool] | None:
    """(stream, verified) of a signed MAVLink 2 record, None for an unsigned one."""
    buf = m.get_msgbuf()
    if len(buf) < 13 or buf[0] != 0xFD or not buf[2] & MAVLINK_IFLAG_SIGNED:
        return None
    return (buf[-13], m.get_srcSystem(), m.get_srcComponent()), bool(getattr(m, "_signed", False))


def read_tlog(path: str | Path, signing_key: bytes | None = None) -> TlogReadResult:
    """Read every message up to the end or the first damage (see module docstring).

    ``signing_key`` (32 bytes, as ``protocol.link.load_signing_key`` gives) also
    checks the signature of every signed record.
    """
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
    if signing_key is not None:
        # pymavlink swaps in a fresh MAVLink 2 parser at the first 0xFD it reads; swap now,
        # so the parser that checks the signatures is the one that reads the log.
        conn.auto_mavlink_version(b"\xfd")
        _check_signatures(conn.mav, signing_key)
    messages: list = []
    good_end = 0
    damage: str | None = None
    verified: set[tuple[int, int, int]] = set()
    unverified = 0
    prev_t: float | None = None
    try:
        while True:
            if signing_key is not None:
                _forget_streams(conn.mav)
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
            sig = _signature(m) if signing_key is not None else None
            if sig is not None:
                stream, ok = sig
                if ok:
                    verified.add(stream)
                elif stream in verified:
                    damage = "damaged record (its signature does not verify with the signing key)"
                    break
                else:
                    unverified += 1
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
    return TlogReadResult(messages, size, good_end, damage, unverified)


def tlog_records(path: str | Path, signing_key: bytes | None = None) -> list[tuple[float, bytes]]:
    """(Unix time s, raw packet) for every good record, for re-streaming a log."""
    res = read_tlog(path, signing_key)
    return [(m._timestamp, bytes(m.get_msgbuf())) for m in res.messages]


