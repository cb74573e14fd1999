"""tlog writing/reading (whole, truncated, damaged) and the delivery report from a scripted flight."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.logs.report import FlightRecorder, build_report, format_report
from gcs.logs.tlog import TlogWriter, read_tlog
from gcs.mission.builder import build_mission
from protocol.obstacles import ObstacleSet
from protocol.statustext import StatusTextSender
from protocol.vehicle_texts import parcel_released_text

from .conftest import straight_route
from .synthetic import flight_packets

MAVLOGDUMP = Path(sys.executable).parent / "mavlogdump.py"


@pytest.fixture(scope="module")
def mission(manhattan):
    m, _ = build_mission(manhattan, straight_route(manhattan, n_mid=1), check_budget=False)
    return m


@pytest.fixture(scope="module")
def short_mission(manhattan):
    import dataclasses
    two = dataclasses.replace(manhattan, targets=manhattan.targets[:1])
    m, _ = build_mission(two, straight_route(two, n_mid=1))
    return m


def _write(path, packets):
    with TlogWriter(path) as w:
        for t, raw in packets:
            w.on_packet("rx", raw, t)
    return path


def test_tlog_round_trip_is_readable_by_mavlogdump(tmp_path, short_mission):
    pk = flight_packets(short_mission, dt_s=2.0)
    log = _write(tmp_path / "f.tlog", pk)
    assert log.stat().st_size == sum(8 + len(r) for _, r in pk)
    res = read_tlog(log)
    assert res.complete and res.count == len(pk)
    assert res.messages[0]._timestamp == pytest.approx(pk[0][0], abs=1e-6)
    out = subprocess.run([sys.executable, str(MAVLOGDUMP), "--types", "MISSION_ITEM_INT", str(log)],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    assert out.count("MISSION_ITEM_INT") == len(short_mission.items)


def test_truncated_tlog_is_read_up_to_the_cut(tmp_path, short_mission):
    pk = flight_packets(short_mission, dt_s=2.0)
    data = _write(tmp_path / "f.tlog", pk).read_bytes()
    cut = len(data) - 10
    (tmp_path / "cut.tlog").write_bytes(data[:cut])
    res = read_tlog(tmp_path / "cut.tlog")
    assert not res.complete and "truncated" in res.damage
    assert res.count == len(pk) - 1
    assert res.stopped_at_byte == len(data) - (8 + len(pk[-1][1]))
    assert f"stopped at byte {res.stopped_at_byte} of {cut}" in res.summary()


def test_damaged_tlog_stops_at_the_damage(tmp_path, short_mission):
    pk = flight_packets(short_mission, dt_s=2.0)
    data = bytearray(_write(tmp_path / "f.tlog", pk).read_bytes())
    # flip a payload byte of record 40: its CRC fails
    start = sum(8 + len(r) for _, r in pk[:40])
    data[start + 8 + 12] ^= 0xFF
    (tmp_path / "bad.tlog").write_bytes(bytes(data))
    res = read_tlog(tmp_path / "bad.tlog")
    assert res.count == 40 and res.stopped_at_byte == start
    assert "damaged record" in res.damage and "CRC" in res.damage


def _report(mission, manhattan, packets, tmp_path):
    res = read_tlog(_write(tmp_path / "r.tlog", packets))
    rec = FlightRecorder(origin=manhattan.home)
    for m in res.messages:
        rec.add(m)
    assert rec.scenario_path == "missions/manhattan.toml" and rec.gcs_sysid == 255
    got = rec.mission()
    assert got is not None and len(got.items) == len(mission.items)
    return build_report(rec, got, ObstacleSet(manhattan.obstacles), manhattan.limits,
                        scenario="manhattan")


def test_report_of_a_clean_flight(tmp_path, manhattan, mission):
    r = _report(mission, manhattan, flight_packets(mission, offset_m=(0.0, 0.0, 0.0)), tmp_path)
    assert r.parcels_planned == 5 and r.parcels_delivered == 5
    assert r.landed and all(leg.completed for leg in r.legs)
    for leg, ml in zip(r.legs, mission.legs, strict=True):
        assert leg.flown_length_m == pytest.approx(ml.length_m, rel=0.01)
        assert leg.max_cross_track_m < 0.05
        assert leg.energy_used_wh == pytest.approx(90.0 * leg.flown_time_s / 3600, abs=0.05)
    text = format_report(r)
    assert "parcels delivered: 5 of 5" in text
    # straight lines through Manhattan hit buildings: the report must say so
    assert r.collisions > 0 and not r.success and "DELIVERY FAILED" in text


@pytest.mark.slow
def test_energy_of_a_sortie_whose_pre_takeoff_report_still_shows_the_old_pack(tmp_path, manhattan, mission):
    """After a pack swap the counter restarts at zero; a battery report sent before the reset
    took effect is the last one before arming. The energy used is the new pack's, not negative."""
    clean = _report(mission, manhattan, flight_packets(mission), tmp_path)
    stale = _report(mission, manhattan, flight_packets(mission, stale_pack_wh=17.78), tmp_path)
    assert clean.energy_used_wh > 5.0
    assert stale.energy_used_wh == pytest.approx(clean.energy_used_wh, abs=0.01)
    assert stale.legs[0].energy_used_wh == pytest.approx(clean.legs[0].energy_used_wh, abs=0.01)


@pytest.mark.slow
def test_energy_ignores_late_battery_reports_and_a_second_battery(tmp_path, manhattan, mission):
    """A reordered older report is not a reset (its counter is just behind), and a second
    battery's counter is not the first one's."""
    clean = _report(mission, manhattan, flight_packets(mission), tmp_path)
    late = _report(mission, manhattan, flight_packets(mission, late_battery=True), tmp_path)
    assert late.energy_used_wh == pytest.approx(clean.energy_used_wh, abs=0.01)


def test_report_measures_cross_track_and_missing_release(tmp_path, manhattan, mission):
    r = _report(mission, manhattan, flight_packets(mission, offset_m=(0.0, 1.0, 1.0), skip_release_of=2),
                tmp_path)
    assert r.legs[1].max_cross_track_m == pytest.approx(2**0.5, abs=0.02)
    assert r.legs[0].delivered and r.legs[1].delivered
    assert r.legs[0].release_error_m == pytest.approx(2**0.5, abs=0.02)
    assert not r.legs[2].delivered and not r.legs[2].completed
    assert r.parcels_delivered == 2 and not r.success
    assert np.isfinite(r.min_clearance_m)


def test_release_far_from_the_balcony_is_not_a_delivery(tmp_path, manhattan, mission):
    r = _report(mission, manhattan, flight_packets(mission, offset_m=(0.0, 3.0, 4.0)), tmp_path)
    assert r.legs[0].completed and not r.legs[0].delivered
    assert r.legs[0].release_error_m == pytest.approx(5.0, abs=0.02)
    assert r.parcels_delivered == 0


def test_landing_is_found_from_position_and_disarm_without_extended_sys_state(tmp_path, manhattan, mission):
    """An ArduCopter sends no EXTENDED_SYS_STATE unless asked: the report must not depend on it."""
    with_ess = _report(mission, manhattan, flight_packets(mission), tmp_path)
    without = _report(mission, manhattan, flight_packets(mission, extended_sys_state=False), tmp_path)
    assert without.landed and without.parcels_delivered == with_ess.parcels_delivered == 5
    assert without.flight_time_s == pytest.approx(with_ess.flight_time_s)
    times = [leg.flown_time_s for leg in with_ess.legs]
    assert [leg.flown_time_s for leg in without.legs] == pytest.approx(times)


def test_a_vehicle_still_in_the_air_has_not_landed_without_extended_sys_state(tmp_path, manhattan, mission):
    packets = flight_packets(mission, extended_sys_state=False)
    cut = len(packets) - 12  # before the last samples on the pad
    res = read_tlog(_write(tmp_path / "c.tlog", packets[:cut]))
    rec = FlightRecorder(origin=manhattan.home)
    for m in res.messages:
        rec.add(m)
    assert rec.airborne_seen and not rec.landed_after_flight


def test_a_release_is_dated_by_the_vehicle_clock_of_any_message_not_only_positions(manhattan):
    """Over a lossy link the positions just before a release can all be lost; the release text
    is then dated by the ATTITUDE that did arrive, not by the last position 7 s earlier."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    link = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    def heard(msg):
        return link.decode(bytearray(msg.pack(link)))

    rec = FlightRecorder(origin=manhattan.home)
    lat, lon, alt = (int(v) for v in manhattan.home.to_int(manhattan.truck.position_m))
    rec.add(heard(mavlink.MAVLink_global_position_int_message(242120, lat, lon, alt, 0, 0, 0, 0, 0)))
    rec.add(heard(mavlink.MAVLink_attitude_message(248160, 0, 0, 0, 0, 0, 0)))
    balcony = np.array(manhattan.targets[0].position_m, dtype=float)
    g = manhattan.home.to_geodetic(balcony)
    for m in StatusTextSender().messages(6, parcel_released_text(2, 10, g.lat_deg, g.lon_deg, g.alt_m)):
        rec.add(heard(m))  # the vehicle's words (protocol.vehicle_texts), in MAVLink 2 chunks
    rec.add(heard(mavlink.MAVLink_attitude_message(247000, 0, 0, 0, 0, 0, 0)))  # reordered: older news
    rec.add(heard(mavlink.MAVLink_statustext_message(6, b"Reached command #11")))
    (r,) = rec.releases
    assert (r.t_s, r.seq, r.count) == (248.16, 10, 2)
    assert np.linalg.norm(r.position_m - balcony) < 0.06  # 0.1 m altitude, 1e-7 degree quanta
    assert [t for t, *_ in rec.statustext] == [248.16, 248.16]


def test_what_arducopter_sends_gives_a_completed_delivery_report(short_mission):
    """Issue 18: lat/lon 0 before the fix ignored, land + disarm = completed, the planned mission
    (with its parcel mass) kept apart from the read-back ArduCopter gives."""
    from gcs.mission.readback import compare_readback

    rec = FlightRecorder(origin=short_mission.origin)
    for m in _messages(flight_packets(short_mission, dt_s=2.0, arducopter=True, extended_sys_state=False)):
        rec.add(m)
    assert rec.no_fix_positions == 2
    assert all(np.linalg.norm(s.position_m) < 5e3 for s in rec.track)
    assert rec.items == tuple(short_mission.items)  # what was sent, param3 = parcel kg included
    gripper = next(i for i in rec.readback_items if i.command == 211)
    assert gripper.param3 == 0.0 and compare_readback(rec.items, rec.readback_items).ok
    assert rec.mission().payload_kg == pytest.approx(short_mission.payload_kg)
    last = short_mission.legs[-1].last_seq
    assert last not in rec.reached  # never reported reached ...
    report = build_report(rec, short_mission, None)
    assert report.mission_completed and report.landed  # ... and still the mission's end
    assert report.parcels_delivered == 1


def _messages(packets):
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    out = []
    for _, raw in packets:
        out += parser.parse_buffer(raw) or []
    return out
