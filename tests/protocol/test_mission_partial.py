"""MISSION_WRITE_PARTIAL_LIST on the vehicle's mission server, pure, through real pymavlink encoding."""

from __future__ import annotations

import dataclasses

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_server import MissionServer, MissionServerParams
from tests.protocol.sim import GCS_IDS, Wire, make_items

M = mavlink
pytestmark = pytest.mark.timeout(30)


def _server(n=7, **kw):
    edits, changes = [], []
    params = MissionServerParams(retry_period_s=0.75, max_retries=5)
    server = MissionServer(params, items=make_items(n, seed=3),
                           on_mission_edited=lambda items, a, b: edits.append((items, a, b)),
                           on_mission_changed=changes.append, **kw)
    return server, edits, changes


def _partial(server, wire, start, end, replacements, t0=0.0):
    """Send the partial list and answer each request with ``replacements[seq]``; the last reply."""
    out = server.handle(wire.carry(M.MAVLink_mission_write_partial_list_message(1, 1, start, end)), t0)
    t = t0
    while out and out[-1].get_type() == "MISSION_REQUEST_INT":
        t += 0.1
        out = server.handle(wire.carry(replacements[out[-1].seq].to_msg(1, 1)), t)
    return out


def test_partial_write_replaces_the_range_in_place_and_keeps_the_rest():
    server, edits, changes = _server()
    old = server.items
    wire = Wire(GCS_IDS)
    new = {2: dataclasses.replace(old[2], z=42.0), 3: dataclasses.replace(old[3], x=old[3].x + 100)}
    out = _partial(server, wire, 2, 3, new)
    assert [(m.get_type(), m.type) for m in out] == [("MISSION_ACK", M.MAV_MISSION_ACCEPTED)]
    assert server.items[2].z == 42.0 and server.items[3].x == old[3].x + 100
    assert server.items[:2] == old[:2] and server.items[4:] == old[4:]
    assert [(a, b) for _, a, b in edits] == [(2, 3)] and changes == []  # an edit, not a new mission
    assert server.version == 1


def test_mavproxy_one_past_the_end_on_the_last_item_means_the_last_item():
    # MAVProxy's "wp changealt 6" on a 7-item mission asks for 6..7.
    server, edits, _ = _server()
    new = {6: dataclasses.replace(server.items[6], z=9.5)}
    out = _partial(server, Wire(GCS_IDS), 6, 7, new)
    assert out[-1].type == M.MAV_MISSION_ACCEPTED and server.items[6].z == 9.5
    assert [(a, b) for _, a, b in edits] == [(6, 6)]


@pytest.mark.parametrize("start, end", [(3, 2), (7, 7), (2, 9), (-1, 2)])
def test_a_bad_range_is_an_error_and_changes_nothing(start, end):
    server, edits, _ = _server()
    old = server.items
    msg = M.MAVLink_mission_write_partial_list_message(1, 1, start, end)
    out = server.handle(Wire(GCS_IDS).carry(msg), 0)
    assert [(m.get_type(), m.type) for m in out] == [("MISSION_ACK", M.MAV_MISSION_ERROR)]
    assert server.items == old and edits == [] and not server.upload_in_progress


def test_an_invalid_item_in_the_range_is_rejected_as_in_a_full_upload_and_nothing_changes():
    def no_high_waypoints(item):
        return M.MAV_MISSION_INVALID_PARAM7 if item.z > 100 else M.MAV_MISSION_ACCEPTED

    server, edits, _ = _server(validator=no_high_waypoints)
    old = server.items
    new = {2: dataclasses.replace(old[2], z=20.0), 3: dataclasses.replace(old[3], z=500.0)}
    out = _partial(server, Wire(GCS_IDS), 2, 3, new)
    assert out[-1].type == M.MAV_MISSION_INVALID_PARAM7
    assert server.items == old and edits == []  # item 2 arrived valid but the edit is all or nothing


def test_an_abandoned_partial_write_is_cancelled_and_changes_nothing():
    server, edits, _ = _server()
    old = server.items
    wire = Wire(GCS_IDS)
    out = server.handle(wire.carry(M.MAVLink_mission_write_partial_list_message(1, 1, 1, 4)), 0.0)
    out = server.handle(wire.carry(dataclasses.replace(old[1], z=3.0).to_msg(1, 1)), 0.1)
    assert out[-1].get_type() == "MISSION_REQUEST_INT" and out[-1].seq == 2
    sent, t = [], 0.1
    while server.upload_in_progress:
        t += 0.05
        sent += server.poll(t)
        assert t < 10
    assert [m.seq for m in sent if m.get_type() == "MISSION_REQUEST_INT"] == [2] * 5
    assert sent[-1].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert server.items == old and edits == []


def test_fence_partial_writes_are_unsupported():
    server, _, _ = _server()
    out = server.handle(Wire(GCS_IDS).carry(M.MAVLink_mission_write_partial_list_message(
        1, 1, 0, 0, M.MAV_MISSION_TYPE_FENCE)), 0)
    assert out[-1].type == M.MAV_MISSION_UNSUPPORTED
