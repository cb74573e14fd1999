"""The autopilot's side of protocol.vehicle_texts: what the flying vehicle sends is what the contract reads.

Rewording a release in the autopilot (or sending it without where it happened, or without the
GLOBAL_POSITION_INT of that instant) fails here, not in a report."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.node.node import RELEASE_REPEATS
from protocol.scenario import scenario_from_dict
from protocol.statustext import StatusTextReceiver
from protocol.vehicle_texts import ArmingText, ParcelReleasedText, parcel_released_text, parse

from .conftest import HOME, TRUCK, arm_in_auto, short_delivery, small_city

M = mavlink


def parcel_text(r: ParcelReleasedText) -> str:
    return parcel_released_text(r.count, r.seq, r.lat_deg, r.lon_deg, r.alt_m)


def _wire(msgs):
    mav = M.MAVLink(None, srcSystem=1, srcComponent=1)
    return [mav.parse_buffer(m.pack(mav))[0] for m in msgs]


@pytest.mark.timeout(120)
def test_a_release_is_said_in_the_contracts_words_with_the_vehicles_own_position():
    from sitl.process import Vehicle

    v = Vehicle(scenario_from_dict(small_city()))
    notices = []
    drop = v.autopilot.on_parcel_released
    v.autopilot.on_parcel_released = lambda n: (notices.append(n), drop(n))
    v.autopilot.load_mission(short_delivery())
    arm_in_auto(v)
    sent = []
    while v.autopilot.armed and v.sim.t_s < 200 and not v.sim.crashed:
        v.step(0.0)
        sent += _wire(v.take_outbox())
    assert len(notices) == 1
    rx = StatusTextReceiver()
    said = []
    for i, m in enumerate(sent):
        if m.get_type() == "STATUSTEXT" and (whole := rx.add(m)) is not None:
            said.append((i, parse(whole[1])))
    assert any(isinstance(p, ArmingText) for _, p in said)
    releases = [(i, p) for i, p in said if isinstance(p, ParcelReleasedText)]
    # said once, then again RELEASE_REPEATS times (STATUSTEXT is never acknowledged), the same words
    assert len(releases) == 1 + RELEASE_REPEATS and len({p for _, p in releases}) == 1
    assert [text for _, text in v.autopilot.statustext_log].count(parcel_text(releases[0][1])) == 1
    i, r = releases[0]
    assert (r.count, r.seq) == (1, 4)
    where = HOME.to_enu(r.lat_deg, r.lon_deg, r.alt_m)
    assert np.linalg.norm(where - np.array(notices[0].position_m)) < 0.06  # the vehicle's own record
    assert np.linalg.norm(where - np.array([35.0, 0.0, 10.0 + TRUCK[2]])) < 0.5  # at the balcony (above home)
    # the position of that instant went just before the text
    gpi = [m for m in sent[:i] if m.get_type() == "GLOBAL_POSITION_INT"][-1]
    at = HOME.from_int(gpi.lat, gpi.lon, gpi.relative_alt / 1000.0)
    assert np.linalg.norm(at - where) < 0.06
    assert [m.get_type() for m in sent[i - 3:i]].count("GLOBAL_POSITION_INT") >= 1
