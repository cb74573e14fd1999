"""TIMESYNC, pure: requests are answered, answers to ours give round trip and offset."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.timesync import TimeSync
from tests.protocol.sim import GCS_IDS, VEHICLE_IDS, Wire


def test_a_peer_request_is_answered_with_our_time_and_its_stamp():
    ts = TimeSync()
    req = Wire(VEHICLE_IDS).carry(mavlink.MAVLink_timesync_message(0, 123_456))
    (ans,) = ts.handle(req, 9_000_000_000)
    assert (ans.tc1, ans.ts1) == (9_000_000_000, 123_456)
    assert ts.answered_requests == 1


def test_answers_to_our_requests_give_round_trip_and_offset():
    ts = TimeSync()
    down = Wire(VEHICLE_IDS)
    peer_ahead_ns = 5_000_000_000
    for k in range(5):
        t_sent = 1_000_000_000 * (k + 1)
        (req,) = ts.request(t_sent)
        assert req.tc1 == 0
        rtt = 4_000_000 if k != 2 else 400_000_000  # one slow answer does not move the median
        answer = mavlink.MAVLink_timesync_message(t_sent + rtt // 2 + peer_ahead_ns, req.ts1)
        assert ts.handle(down.carry(answer), t_sent + rtt) == []
    assert ts.samples == 5
    assert ts.rtt_s == 0.004
    assert ts.offset_ns == peer_ahead_ns


def test_an_answer_to_someone_else_is_ignored():
    ts = TimeSync()
    ts.request(1_000)
    other = Wire(GCS_IDS).carry(mavlink.MAVLink_timesync_message(50, 999))
    assert ts.handle(other, 2_000) == [] and ts.samples == 0 and ts.rtt_s is None
