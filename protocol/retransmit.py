"""A retransmission timer that adapts to the measured round trip, in the spirit of TCP's (RFC 6298).

Both ends of the mission protocol wait for an answer before re-sending: the
vehicle for the item it requested, the ground station for the next request.
A fixed wait is either slow on a fast link (every lost datagram costs the
whole wait) or too eager on a slow one (re-sends pile up behind answers
still on their way).  This timer measures the round trip and waits

    RTO = factor * median(last ``window`` round trips)    (clamped to [min_s, max_s])

so it is fast on a fast link and does not fire before a normal answer is back.
After a timeout the wait grows by ``backoff`` (bounded by ``max_s``) until
the next answer.

Why a median and not TCP's SRTT + 4 RTTVAR: in a stop-and-wait exchange
each end also measures the *other* end's recovery from a loss (the far end's
re-send is invisible here), so on a lossy link a third of the samples are a
whole timeout long.  TCP's mean and deviation take those in and the timeout
feeds on itself (measured: 300-item uploads through 30 % loss took 9-37 s);
the median ignores them and still follows a link that really slows down
within ``window / 2`` exchanges.  Karn's rule holds as in TCP: a round trip
that included our own re-send is ambiguous and the caller does not sample it.

Pure: no clock; times are whatever seconds the caller uses.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass

__all__ = ["RetransmitTimer", "RtoParams"]


@dataclass(frozen=True)
class RtoParams:
    initial_s: float = 0.25
    """Before the first measurement; a MAVLink vehicle answers a request in milliseconds."""
    min_s: float = 0.005
    """Never re-send sooner: about two scheduler ticks of the sitl (2 ms) and the GCS."""
    max_s: float = 1.0
    """Never wait longer between re-sends (ArduPilot re-requests a mission item every 1 s)."""
    factor: float = 3.0
    """RTO = factor * the median round trip: covers the spread of a normal answer."""
    window: int = 16
    """Round trips the median is taken over."""
    backoff: float = 1.5
    """RTO growth per timeout.  Gentler than TCP's doubling: a radio loses datagrams at random,
    it does not congest, and at 50 % loss doubling would make the expected wait diverge."""

    def __post_init__(self) -> None:
        if not (0 < self.min_s <= self.initial_s <= self.max_s and math.isfinite(self.max_s)):
            raise ValueError(f"RtoParams: need 0 < min_s <= initial_s <= max_s, got {self}")
        if self.backoff < 1.0 or self.factor < 1.0 or self.window < 1:
            raise ValueError(f"RtoParams: need backoff >= 1, factor >= 1, window >= 1, got {self}")


class RetransmitTimer:
    """Recent round trips and the resulting retransmission timeout."""

    def __init__(self, params: RtoParams | None = None) -> None:
        self.params = params or RtoParams()
        self._rtts: deque[float] = deque(maxlen=self.params.window)
        self.samples = 0
        self.timeouts = 0
        self._backoff = 1.0

    @property
    def rtt_s(self) -> float | None:
        """The median recent round trip (None before the first)."""
        return statistics.median(self._rtts) if self._rtts else None

    @property
    def rto_s(self) -> float:
        p = self.params
        rtt = self.rtt_s
        base = p.initial_s if rtt is None else max(p.min_s, p.factor * rtt)
        return min(p.max_s, base * self._backoff)

    def sample(self, rtt_s: float) -> None:
        """A clean round trip (no re-send of ours involved); also ends any backoff."""
        if not (math.isfinite(rtt_s) and rtt_s >= 0):
            return
        self._rtts.append(rtt_s)
        self.samples += 1
        self._backoff = 1.0

    def timed_out(self) -> None:
        """The timer fired: wait longer next time (until an answer comes)."""
        self.timeouts += 1
        self._backoff = min(self._backoff * self.params.backoff, self.params.max_s / self.params.min_s)

    def progressed(self) -> None:
        """An answer arrived (even an ambiguous one): the link works, stop backing off."""
        self._backoff = 1.0
