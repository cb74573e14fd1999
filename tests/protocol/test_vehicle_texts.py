"""The contract of the vehicle's words (protocol.vehicle_texts): what is written is read back, through
real pymavlink packing and MAVLink 2 chunking; anything else is not mistaken for it."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.statustext import StatusTextReceiver, StatusTextSender
from protocol.vehicle_texts import (
    ArmingText,
    CrashText,
    FailsafeText,
    ParcelReleasedText,
    arming_text,
    battery_failsafe_text,
    console_line,
    crash_text,
    failsafes_in,
    fence_breach_text,
    fence_failsafe_return_text,
    gcs_failsafe_hold_text,
    gcs_failsafe_return_text,
    parcel_released_text,
    parse,
    parse_console_line,
)

M = mavlink


def _wire(msgs, src=(1, 1)):
    mav = M.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    return [mav.parse_buffer(m.pack(mav))[0] for m in msgs]


@pytest.mark.parametrize(("count", "seq", "lat", "lon", "alt"), [
    (2, 10, 40.7582123, -73.9851234, 12.3), (1, None, -33.8688197, 151.2092955, 0.0),
    (12, 250, 0.0000001, -179.9999999, -3.4)])
def test_a_release_is_read_back_with_where_it_happened(count, seq, lat, lon, alt):
    said = parse(parcel_released_text(count, seq, lat, lon, alt))
    assert said == ParcelReleasedText(count, seq, pytest.approx(lat, abs=1e-9), pytest.approx(lon, abs=1e-9),
                                      pytest.approx(alt, abs=0.05))


def test_a_long_release_text_survives_chunking_and_is_lost_with_a_chunk():
    text = parcel_released_text(3, 14, 40.7582123, -73.9851234, 112.3)
    msgs = _wire(StatusTextSender().messages(M.MAV_SEVERITY_INFO, text))
    assert len(msgs) == 2  # longer than one STATUSTEXT's 50 bytes
    rx = StatusTextReceiver()
    got = [rx.add(m) for m in msgs]
    assert got == [None, (M.MAV_SEVERITY_INFO, text)]
    assert isinstance(parse(got[1][1]), ParcelReleasedText)
    # the first chunk lost: the second alone is no text (never a truncated, misread one)
    assert StatusTextReceiver().add(msgs[1]) is None
    # two senders' chunks with the same id never mix
    other = _wire(StatusTextSender().messages(M.MAV_SEVERITY_INFO, "x" * 60), src=(2, 1))
    rx = StatusTextReceiver()
    assert [rx.add(m) for m in (msgs[0], other[0], msgs[1], other[1])] == [
        None, None, (M.MAV_SEVERITY_INFO, text), (M.MAV_SEVERITY_INFO, "x" * 60)]


def test_crash_arming_and_failsafes_are_read_back():
    assert parse(crash_text("hit building #3")) == CrashText("hit building #3")
    assert parse(crash_text("")) == CrashText("collision")
    assert parse(arming_text()) == ArmingText()
    assert parse(battery_failsafe_text(19.94, 20.0)) == FailsafeText("battery", True)
    assert parse(gcs_failsafe_hold_text()) == FailsafeText("gcs", False)
    assert parse(gcs_failsafe_return_text()) == FailsafeText("gcs", True)
    assert parse(fence_breach_text((101.2, -3.0, 55.0))) == FailsafeText("fence", False)
    assert parse(fence_failsafe_return_text()) == FailsafeText("fence", True)
    texts = [gcs_failsafe_hold_text(), "PreArm: estimator not converged", battery_failsafe_text(10, 20)]
    assert failsafes_in(texts) == ["battery", "gcs"]


@pytest.mark.parametrize("text", [
    "Reached command #3", "Disarmed: crash", "Parcel 2 released (cmd #10)",  # the old words: no position
    "parcel 2 released (cmd #10) at 1.0,2.0,3.0", "Mission complete", "GCS link regained",
    "PreArm: battery 15% at or below reserve", ""])
def test_other_texts_mean_nothing_to_the_contract(text):
    assert parse(text) is None


def test_the_sitl_console_line_is_read_back():
    line = console_line(12.345, M.MAV_SEVERITY_CRITICAL, gcs_failsafe_hold_text())
    assert line == "[t=    12.35s] CRITICAL: GCS failsafe: link lost, holding"
    assert parse_console_line(line + "\n") == (12.35, M.MAV_SEVERITY_CRITICAL, gcs_failsafe_hold_text())
    assert parse_console_line("[t=     0.00s] SIM: air: calm") is None
    assert parse_console_line("listening on udpin:127.0.0.1:14550") is None
