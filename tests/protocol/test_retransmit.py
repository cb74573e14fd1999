"""The adaptive retransmission timer and the vehicle's re-request timing on it (pure, simulated time)."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_server import MissionServer, MissionServerParams
from protocol.retransmit import RetransmitTimer, RtoParams
from tests.protocol.sim import GCS_IDS, Wire, make_items


def test_before_any_sample_the_timer_waits_the_initial_time():
    assert RetransmitTimer(RtoParams(initial_s=0.25)).rto_s == 0.25


@pytest.mark.parametrize("rtt_s, rto_s", [(0.0005, 0.005), (0.004, 0.012), (0.05, 0.15), (0.8, 1.0)])
def test_the_timeout_follows_the_round_trip_within_its_bounds(rtt_s, rto_s):
    t = RetransmitTimer()
    for _ in range(20):
        t.sample(rtt_s)
    assert t.rto_s == pytest.approx(rto_s)


def test_a_third_of_long_samples_does_not_inflate_the_timeout():
    # On a lossy link the far end's recoveries look like long round trips.
    t = RetransmitTimer()
    for k in range(60):
        t.sample(0.2 if k % 3 == 0 else 0.002)
    assert t.rto_s == pytest.approx(0.006)


def test_a_link_that_slows_down_is_followed_within_half_a_window():
    t = RetransmitTimer(RtoParams(window=16))
    for _ in range(16):
        t.sample(0.002)
    for _ in range(9):
        t.sample(0.1)
    assert t.rto_s == pytest.approx(0.3)


def test_timeouts_back_off_up_to_the_maximum_and_an_answer_ends_the_backoff():
    t = RetransmitTimer(RtoParams(backoff=1.5, max_s=1.0))
    for _ in range(10):
        t.sample(0.01)
    seen = []
    for _ in range(12):
        t.timed_out()
        seen.append(t.rto_s)
    assert seen[0] == pytest.approx(0.045) and seen == sorted(seen) and seen[-1] == 1.0
    t.progressed()
    assert t.rto_s == pytest.approx(0.03)


def _vehicle_rerequest_times(answer_s: float, n_answered: int = 12) -> list[float]:
    """The vehicle's re-request times after a GCS that answered each request in ``answer_s`` vanished."""
    server = MissionServer(MissionServerParams())
    wire = Wire(GCS_IDS)
    items = make_items(40)
    t = 0.0
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 40)), t)
    for seq in range(n_answered):
        t += answer_s
        server.handle(wire.carry(items[seq].to_msg(1, 1)), t)
    gone, times = t, []
    while server.upload_in_progress:
        t += 0.001
        times += [round(t - gone, 3) for m in server.poll(t) if m.get_type() == "MISSION_REQUEST_INT"]
    return times


def test_the_vehicle_re_requests_soon_on_a_fast_link_and_later_on_a_slow_one():
    fast = _vehicle_rerequest_times(0.003)
    slow = _vehicle_rerequest_times(0.2)
    assert fast[0] == pytest.approx(0.009, abs=0.0015)  # 3 x the 3 ms round trip
    assert slow[0] == pytest.approx(0.6, abs=0.0015)  # never before a 0.2 s answer could be back
    # both back off to ArduPilot's 1 s between re-requests and cancel 8 s after the last item
    for times in (fast, slow):
        gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
        assert max(gaps) <= 1.0 + 0.0015 and gaps[-1] == pytest.approx(1.0, abs=0.0015)
        assert times[-1] < 8.0


def test_a_late_duplicate_item_brings_an_early_re_request_at_most_once_per_half_timeout():
    server = MissionServer()
    wire = Wire(GCS_IDS)
    items = make_items(5)
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 5)), 0.0)
    for seq, t in ((0, 0.01), (1, 0.02), (2, 0.03)):
        server.handle(wire.carry(items[seq].to_msg(1, 1)), t)
    # The GCS re-sends item 2: it has not seen our request for 3.
    assert server.handle(wire.carry(items[2].to_msg(1, 1)), 0.0301) == []  # just asked: in flight
    out = server.handle(wire.carry(items[2].to_msg(1, 1)), 0.05)
    assert [(m.get_type(), m.seq) for m in out] == [("MISSION_REQUEST_INT", 3)]
    assert server.handle(wire.carry(items[2].to_msg(1, 1)), 0.051) == []
