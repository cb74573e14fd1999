"""The mission protocol state machines, pure: simulated time, real pymavlink encoding."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_client import (
    MissionClearer,
    MissionDownloader,
    MissionSetCurrent,
    MissionUploader,
    TransferParams,
)
from protocol.mission_items import MissionItem
from protocol.mission_server import MissionServer, MissionServerParams
from tests.protocol.sim import (
    GCS_IDS,
    VEHICLE_IDS,
    Net,
    Wire,
    cut_after,
    drop_each_distinct_once,
    make_items,
)

pytestmark = pytest.mark.timeout(60)

PARAMS = TransferParams()


def upload(server: MissionServer, items, **net_kwargs) -> tuple[MissionUploader, Net]:
    op = MissionUploader(items, *VEHICLE_IDS, PARAMS)
    net = Net(server, op, **net_kwargs)
    net.run(max_time_s=5000)
    return op, net


def download(server: MissionServer, **net_kwargs) -> tuple[MissionDownloader, Net]:
    op = MissionDownloader(*VEHICLE_IDS, PARAMS)
    net = Net(server, op, **net_kwargs)
    net.run(max_time_s=5000)
    return op, net


def to_vehicle(msg):
    """``msg`` as the vehicle receives it from the GCS (really packed and parsed)."""
    return Wire(GCS_IDS).carry(msg)


@pytest.mark.parametrize("n", [0, 1, 700])
def test_upload_then_download_round_trips(n):
    items = make_items(n, seed=n)
    server = MissionServer()
    op, _ = upload(server, items)
    assert op.ok, op.error
    assert server.items == tuple(items)
    assert op.progress == (n, n)
    down, _ = download(server)
    assert down.ok, down.error
    assert down.items == items


@pytest.mark.parametrize("n", [0, 1, 700])
def test_upload_and_download_survive_every_message_lost_once(n):
    items = make_items(n, seed=7)
    server = MissionServer()
    op, net = upload(server, items, drop=drop_each_distinct_once())
    assert op.ok, op.error
    assert server.items == tuple(items)
    assert any("LOST" in what for _, what, _ in net.log)
    down, _ = download(server, drop=drop_each_distinct_once())
    assert down.ok, down.error
    assert down.items == items


def test_clear_survives_its_messages_lost_once():
    server = MissionServer(items=make_items(5))
    op = MissionClearer(*VEHICLE_IDS, PARAMS)
    Net(server, op, drop=drop_each_distinct_once()).run()
    assert op.ok and server.items == ()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_duplicated_and_reordered_messages_still_transfer_exactly(seed):
    items = make_items(120, seed=seed)
    server = MissionServer()
    op, net = upload(server, items, duplicate=True, max_delay_ticks=3, seed=seed)
    assert op.ok, op.error
    assert server.items == tuple(items)
    assert server.version == 1
    # Duplicates must not snowball: about two copies per message each way.
    assert net.sent["down"] < 3 * len(items)
    down, _ = download(server, duplicate=True, max_delay_ticks=3, seed=seed)
    assert down.ok and down.items == items


def test_upload_progress_reports_items_sent_of_total():
    seen = []
    op = MissionUploader(make_items(4), *VEHICLE_IDS, PARAMS, on_progress=lambda a, b: seen.append((a, b)))
    Net(MissionServer(), op).run()
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_vehicle_vanishing_mid_upload_fails_in_bounded_time_with_a_clear_error():
    op = MissionUploader(make_items(50), *VEHICLE_IDS, PARAMS)
    t_s = Net(MissionServer(), op, drop=cut_after("up", 10)).run()
    assert op.done and not op.ok
    assert "no answer from vehicle for 8.0 s" in op.error
    assert "MISSION_REQUEST_INT" in op.error and "re-sends" in op.error
    assert t_s <= PARAMS.stall_timeout_s + 2.0  # 1 s of transfer before the cut


def test_vehicle_vanishing_mid_download_fails_in_bounded_time():
    op = MissionDownloader(*VEHICLE_IDS, PARAMS)
    t_s = Net(MissionServer(items=make_items(50)), op, drop=cut_after("up", 10)).run()
    assert not op.ok and "no answer from vehicle" in op.error and "MISSION_ITEM_INT" in op.error
    assert t_s <= PARAMS.stall_timeout_s + 2.0


def test_gcs_vanishing_mid_upload_cancels_and_keeps_the_previous_mission():
    old = make_items(5, seed=1)
    changes = []
    params = MissionServerParams()
    server = MissionServer(params, items=old, on_mission_changed=changes.append)
    wire = Wire(GCS_IDS)
    new = make_items(20, seed=2)
    out = server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 20)), 0.0)
    for seq in range(3):
        assert out[-1].get_type() == "MISSION_REQUEST_INT" and out[-1].seq == seq
        out = server.handle(wire.carry(new[seq].to_msg(1, 1)), 0.1 * (seq + 1))
    # The GCS is gone. The vehicle re-requests seq 3, ever less often, then cancels after 8 s.
    sent, t = [], 0.3
    while server.upload_in_progress:
        t += 0.01
        sent += server.poll(t)
        assert t < 20
    requests = [(m.seq, round(t, 2)) for m in sent if m.get_type() == "MISSION_REQUEST_INT"]
    assert {seq for seq, _ in requests} == {3}
    assert sent[-1].get_type() == "MISSION_ACK"
    assert sent[-1].type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert (sent[-1].target_system, sent[-1].target_component) == GCS_IDS
    assert 8.0 <= t - 0.3 <= 8.0 + 0.02  # ArduPilot's 8 s without progress
    # The round trip measured was 0.1 s: the first re-request comes soon, later ones back off
    # to at most 1 s apart (rto.max_s), so about a dozen in 8 s.
    assert 8 <= len(requests) <= 20
    assert max(b[1] - a[1] for a, b in zip(requests, requests[1:], strict=False)) <= 1.0 + 0.02
    assert server.items == tuple(old) and server.version == 0 and changes == []


def test_too_many_items_is_no_space_and_keeps_the_mission():
    old = make_items(3)
    server = MissionServer(MissionServerParams(capacity=10), items=old)
    op, _ = upload(server, make_items(11))
    assert not op.ok and op.result == mavlink.MAV_MISSION_NO_SPACE
    assert op.error == "vehicle rejected mission: MAV_MISSION_NO_SPACE"
    assert server.items == tuple(old)


def test_unsupported_frame_is_rejected_by_the_vehicle():
    items = make_items(5)
    items[3] = MissionItem(seq=3, command=16, frame=mavlink.MAV_FRAME_LOCAL_NED)
    server = MissionServer(items=make_items(2))
    op, _ = upload(server, items)
    assert op.result == mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    assert "MAV_MISSION_UNSUPPORTED_FRAME" in op.error
    assert server.items == tuple(make_items(2))


@pytest.mark.parametrize(
    "verdict",
    [mavlink.MAV_MISSION_UNSUPPORTED, mavlink.MAV_MISSION_INVALID_PARAM1,
     mavlink.MAV_MISSION_UNSUPPORTED_FRAME],
)
def test_the_validator_decides_per_item(verdict):
    seen = []

    def validator(item: MissionItem) -> int:
        seen.append(item.seq)
        return verdict if item.command == mavlink.MAV_CMD_NAV_LOITER_TURNS else mavlink.MAV_MISSION_ACCEPTED

    items = make_items(6)
    items[4] = MissionItem(seq=4, command=mavlink.MAV_CMD_NAV_LOITER_TURNS, x=407580000, y=-739855000)
    server = MissionServer(validator=validator)
    op, _ = upload(server, items)
    assert op.result == verdict and mavlink.enums["MAV_MISSION_RESULT"][verdict].name in op.error
    assert seen == [0, 1, 2, 3, 4] and server.items == ()


def test_item_ahead_of_sequence_gets_invalid_sequence_and_transfer_stays_open():
    server = MissionServer()
    items = make_items(3)
    server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    out = server.handle(to_vehicle(items[2].to_msg(1, 1)), 0.1)
    assert [m.get_type() for m in out] == ["MISSION_ACK"]
    assert out[0].type == mavlink.MAV_MISSION_INVALID_SEQUENCE
    assert server.upload_in_progress
    out = server.handle(to_vehicle(items[0].to_msg(1, 1)), 0.2)
    assert out[0].get_type() == "MISSION_REQUEST_INT" and out[0].seq == 1


def test_uploader_takes_invalid_sequence_mid_transfer_as_a_nack_of_a_stray_item():
    # ArduPilot answers every late duplicate item with INVALID_SEQUENCE and keeps the
    # transfer open; before any request it can only mean the upload is refused.
    down = Wire(VEHICLE_IDS)
    nack = mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_INVALID_SEQUENCE)
    op = MissionUploader(make_items(3), *VEHICLE_IDS, PARAMS)
    op.start(0.0)
    op.handle(down.carry(mavlink.MAVLink_mission_request_int_message(255, 190, 0)), 0.05)
    assert op.handle(down.carry(nack), 0.1) == [] and not op.done
    out = op.handle(down.carry(mavlink.MAVLink_mission_request_int_message(255, 190, 1)), 0.15)
    assert out[0].seq == 1 and not op.done
    early = MissionUploader(make_items(3), *VEHICLE_IDS, PARAMS)
    early.start(0.0)
    early.handle(down.carry(nack), 0.1)
    assert early.done and early.error == "vehicle rejected mission: MAV_MISSION_INVALID_SEQUENCE"


def test_repeated_count_restarts_the_upload():
    server = MissionServer()
    a, b = make_items(3, seed=1), make_items(2, seed=2)
    server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    server.handle(to_vehicle(a[0].to_msg(1, 1)), 0.1)
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 2)), 0.2)
    assert out[0].get_type() == "MISSION_REQUEST_INT" and out[0].seq == 0
    server.handle(to_vehicle(b[0].to_msg(1, 1)), 0.3)
    out = server.handle(to_vehicle(b[1].to_msg(1, 1)), 0.4)
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == mavlink.MAV_MISSION_ACCEPTED
    assert server.items == tuple(b)


def test_duplicate_last_item_is_re_acked():
    server = MissionServer()
    items = make_items(2)
    wire = Wire(GCS_IDS)
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 2)), 0.0)
    server.handle(wire.carry(items[0].to_msg(1, 1)), 0.1)
    first = server.handle(wire.carry(items[1].to_msg(1, 1)), 0.2)
    again = server.handle(wire.carry(items[1].to_msg(1, 1)), 1.7)
    assert first[0].type == again[0].type == mavlink.MAV_MISSION_ACCEPTED
    assert server.version == 1


def test_count_zero_and_clear_all_clear_and_ack():
    changes = []
    server = MissionServer(items=make_items(4), on_mission_changed=changes.append)
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 0)), 0.0)
    assert out[0].type == mavlink.MAV_MISSION_ACCEPTED and server.items == () and changes == [()]
    server = MissionServer(items=make_items(4))
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_clear_all_message(1, 1, 0)), 0.0)
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == mavlink.MAV_MISSION_ACCEPTED
    assert server.items == () and server.version == 1


def test_legacy_mission_request_is_answered_with_mission_item_int():
    items = make_items(3)
    server = MissionServer(items=items)
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_request_message(1, 1, 2)), 0.0)
    assert out[0].get_type() == "MISSION_ITEM_INT"
    assert MissionItem.from_msg(Wire(VEHICLE_IDS).carry(out[0])) == items[2]


def test_legacy_mission_request_can_be_answered_with_float_mission_item():
    items = make_items(3)
    server = MissionServer(MissionServerParams(legacy_request_reply_int=False), items=items)
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_request_message(1, 1, 1)), 0.0)
    msg = Wire(VEHICLE_IDS).carry(out[0])
    assert msg.get_type() == "MISSION_ITEM"
    assert msg.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert msg.x == pytest.approx(items[1].x * 1e-7, abs=1e-6)


def test_uploader_answers_a_legacy_mission_request():
    items = make_items(2)
    op = MissionUploader(items, *VEHICLE_IDS, PARAMS)
    op.start(0.0)
    out = op.handle(Wire(VEHICLE_IDS).carry(mavlink.MAVLink_mission_request_message(255, 190, 1)), 0.1)
    assert out[0].get_type() == "MISSION_ITEM_INT" and out[0].seq == 1


def test_float_mission_items_are_stored_as_int_items():
    server = MissionServer()
    wire = Wire(GCS_IDS)
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 1)), 0.0)
    item = mavlink.MAVLink_mission_item_message(
        1, 1, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 1, 1, 0, 0, 0, 0, 40.758, -73.9855, 30.0)
    out = server.handle(wire.carry(item), 0.1)
    assert out[0].type == mavlink.MAV_MISSION_ACCEPTED
    stored = server.items[0]
    assert stored.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    # float32 degrees carry ~0.5 m; the 1e-7 integers keep exactly what arrived
    assert stored.x == round(float(np.float32(40.758)) * 1e7)
    assert stored.y == round(float(np.float32(-73.9855)) * 1e7)


def test_pipelined_download_requests_are_all_answered():
    items = make_items(6)
    server = MissionServer(items=items)
    wire = Wire(GCS_IDS)
    out = []
    for seq in (0, 1, 2, 3, 4, 2):  # MAVProxy pipelines and repeats
        out += server.handle(wire.carry(mavlink.MAVLink_mission_request_int_message(1, 1, seq)), 0.0)
    assert [m.seq for m in out] == [0, 1, 2, 3, 4, 2]
    out = server.handle(wire.carry(mavlink.MAVLink_mission_request_int_message(1, 1, 6)), 0.0)
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_set_current_answers_mission_current_and_tells_the_executor():
    told = []
    server = MissionServer(items=make_items(5), on_set_current=told.append)
    op = MissionSetCurrent(3, *VEHICLE_IDS, PARAMS)
    Net(server, op, drop=drop_each_distinct_once()).run()
    assert op.ok and told[-1] == 3 and server.current_seq == 3
    msg = server.mission_current_msg()
    assert (msg.seq, msg.total) == (3, 4)
    assert server.handle(to_vehicle(mavlink.MAVLink_mission_set_current_message(1, 1, 9)), 0.0) == []


def test_messages_for_other_systems_are_ignored():
    server = MissionServer(items=make_items(2))
    assert server.handle(to_vehicle(mavlink.MAVLink_mission_request_list_message(7, 1, 0)), 0.0) == []
    assert server.handle(to_vehicle(mavlink.MAVLink_mission_clear_all_message(1, 5, 0)), 0.0) == []
    assert len(server.items) == 2
    # and the GCS ignores requests addressed to another ground station
    op = MissionUploader(make_items(2), *VEHICLE_IDS, PARAMS)
    op.start(0.0)
    other = Wire(VEHICLE_IDS).carry(mavlink.MAVLink_mission_request_int_message(245, 190, 0))
    assert op.handle(other, 0.1) == []


def test_second_gcs_is_denied_while_an_upload_runs():
    server = MissionServer()
    server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    other = Wire((245, 190)).carry(mavlink.MAVLink_mission_count_message(1, 1, 2))
    out = server.handle(other, 0.1)
    assert out[0].type == mavlink.MAV_MISSION_DENIED and out[0].target_system == 245


def test_fence_and_rally_are_unsupported_for_upload_and_empty_for_download():
    server = MissionServer(items=make_items(2))
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3, 1)), 0.0)
    assert out[0].type == mavlink.MAV_MISSION_UNSUPPORTED and out[0].mission_type == 1
    out = server.handle(to_vehicle(mavlink.MAVLink_mission_request_list_message(1, 1, 2)), 0.0)
    assert out[0].get_type() == "MISSION_COUNT" and out[0].count == 0 and out[0].mission_type == 2


def test_gcs_cancel_ack_ends_the_upload_without_changing_the_mission():
    old = make_items(2)
    server = MissionServer(items=old)
    server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    server.handle(to_vehicle(mavlink.MAVLink_mission_ack_message(1, 1, 15)), 0.1)
    assert not server.upload_in_progress and server.items == tuple(old)
    assert server.poll(5.0) == []


def test_a_late_accepted_ack_of_the_last_download_does_not_cancel_a_new_upload():
    # The GCS ends each download with MISSION_ACK ACCEPTED; a reordering link can deliver it
    # after the MISSION_COUNT of the upload that follows.
    server = MissionServer(items=make_items(2))
    new = make_items(3, seed=4)
    server.handle(to_vehicle(mavlink.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    server.handle(to_vehicle(mavlink.MAVLink_mission_ack_message(1, 1, mavlink.MAV_MISSION_ACCEPTED)), 0.01)
    assert server.upload_in_progress
    for seq, t in ((0, 0.02), (1, 0.03), (2, 0.04)):
        out = server.handle(to_vehicle(new[seq].to_msg(1, 1)), t)
    assert out[0].type == mavlink.MAV_MISSION_ACCEPTED and server.items == tuple(new)


def test_a_crashing_validator_rejects_the_mission_instead_of_crashing_the_vehicle():
    def validator(item):
        raise KeyError(item.command)

    server = MissionServer(validator=validator, items=make_items(2))
    op, _ = upload(server, make_items(3))
    assert op.result == mavlink.MAV_MISSION_ERROR and server.items == tuple(make_items(2))


def test_int_item_in_a_float_frame_is_stored_in_the_int_frame():
    # MAVProxy's `wp load` sends a file's frame 3 inside MISSION_ITEM_INT.
    server = MissionServer()
    wire = Wire(GCS_IDS)
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 1)), 0.0)
    item = mavlink.MAVLink_mission_item_int_message(
        1, 1, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 1, 1, 0, 0, 0, 0, 407580000, -739855000, 30.0)
    assert server.handle(wire.carry(item), 0.1)[0].type == mavlink.MAV_MISSION_ACCEPTED
    assert server.items[0].frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    assert (server.items[0].x, server.items[0].y) == (407580000, -739855000)


def test_float_items_without_a_location_keep_param5_unscaled():
    server = MissionServer()
    wire = Wire(GCS_IDS)
    server.handle(wire.carry(mavlink.MAVLink_mission_count_message(1, 1, 1)), 0.0)
    jump = mavlink.MAVLink_mission_item_message(
        1, 1, 0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_GRIPPER, 0, 1, 1, 0, 0, 0, 5, 6, 0)
    assert server.handle(wire.carry(jump), 0.1)[0].type == mavlink.MAV_MISSION_ACCEPTED
    assert (server.items[0].x, server.items[0].y) == (5, 6)
    legacy = MissionServer(MissionServerParams(legacy_request_reply_int=False), items=server.items)
    out = legacy.handle(to_vehicle(mavlink.MAVLink_mission_request_message(1, 1, 0)), 0.0)
    assert out[0].get_type() == "MISSION_ITEM" and (out[0].x, out[0].y) == (5.0, 6.0)
