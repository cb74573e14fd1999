"""MAVLink TIMESYNC, pure: answer the peer's requests, measure round trip and clock offset from ours.

The protocol (common.xml TIMESYNC): a request carries ``tc1 = 0`` and
``ts1`` = the sender's time in ns; the answer carries ``tc1`` = the
answerer's time and ``ts1`` copied back.  From an answer to one of our
requests, sent at ``ts1`` and received at ``now``::

    round trip = now - ts1
    offset     = tc1 - (ts1 + now) / 2      (peer clock minus ours)

ArduPilot answers requests from any GCS and sends its own; a ground
station that answers them lets the vehicle estimate the link delay too.

API::

    ts = TimeSync()
    out = ts.request(now_ns)              # [TIMESYNC request] (broadcast)
    out = ts.handle(msg, now_ns)          # [answer] for a request, [] otherwise
    ts.rtt_s, ts.offset_ns, ts.samples    # from answers to our requests (median of recent ones)
"""

from __future__ import annotations

import statistics
from collections import deque
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = ["TimeSync"]


class TimeSync:
    def __init__(self, window: int = 8, max_outstanding: int = 16) -> None:
        self._sent: deque[int] = deque(maxlen=max_outstanding)
        self._rtts: deque[float] = deque(maxlen=window)
        self._offsets: deque[float] = deque(maxlen=window)
        self.samples = 0
        self.answered_requests = 0

    @property
    def rtt_s(self) -> float | None:
        return statistics.median(self._rtts) if self._rtts else None

    @property
    def offset_ns(self) -> float | None:
        """The peer's clock minus ours, ns (median of recent answers)."""
        return statistics.median(self._offsets) if self._offsets else None

    def request(self, now_ns: int) -> list[Any]:
        self._sent.append(now_ns)
        return [mavlink.MAVLink_timesync_message(0, now_ns)]

    def handle(self, msg: Any, now_ns: int) -> list[Any]:
        """A received TIMESYNC: answer a request, learn from an answer to ours; others -> []."""
        if msg.get_type() != "TIMESYNC":
            return []
        if msg.tc1 == 0:
            self.answered_requests += 1
            return [mavlink.MAVLink_timesync_message(now_ns, msg.ts1)]
        if msg.ts1 in self._sent:
            self._sent.remove(msg.ts1)
            rtt_ns = now_ns - msg.ts1
            if rtt_ns >= 0:
                self._rtts.append(rtt_ns * 1e-9)
                self._offsets.append(msg.tc1 - (msg.ts1 + now_ns) / 2)
                self.samples += 1
        return []
