"""The sitl flags a campaign injects its faults with, on a real sitl process and a real link."""

from __future__ import annotations

import time

import pytest

from gcs.flight.sitl_launcher import SitlLauncher
from protocol.link import GCS_HEARTBEAT, MavLink

from ..gcs.conftest import FIVE_BALCONIES


def first(link: MavLink, kind: str, timeout_s: float = 20.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = link.recv(0.2)
        if m is not None and m.get_type() == kind:
            return m
    raise AssertionError(f"no {kind} within {timeout_s} s")


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_wait_gcs_holds_the_clock_and_battery_pct_sets_the_pack(tmp_path):
    # real time, so simulated time since boot is wall time since the clock started
    with SitlLauncher(FIVE_BALCONIES, tmp_path / "sitl.log", speedup="1", seed=2,
                     extra_args=("--wait-gcs", "--battery-pct", "37.5")) as sitl:
        time.sleep(3.0)
        with MavLink.connect("127.0.0.1", sitl.port, heartbeat=GCS_HEARTBEAT) as link:
            t0 = time.monotonic()
            att = first(link, "ATTITUDE")
            # the clock started with our first packet, not 3 s before it at the process start
            assert att.time_boot_ms / 1000.0 <= time.monotonic() - t0 + 0.5
            assert first(link, "BATTERY_STATUS").battery_remaining in (37, 38)


@pytest.mark.parametrize("flag", [("--gps-outage", "10"), ("--gps-outage", "-1:5"), ("--gps-outage", "3:0"),
                                  ("--battery-pct", "0"), ("--battery-pct", "101"), ("--battery-pct", "x")])
def test_bad_fault_flags_are_named(flag):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "sitl.cli", str(FIVE_BALCONIES), *flag], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and f"argument {flag[0]}" in r.stderr, r.stderr


def test_the_sitl_lists_its_fault_flags_for_a_campaign():
    """``sitl --list-faults`` (protocol.sitl_faults), on the real program: every fault flag it has."""
    import subprocess
    import sys

    from gcs.campaign.flight import sitl_flags
    from protocol.sitl_faults import FAULT_FLAGS, LIST_FAULTS_FLAG, parse_fault_list

    r = subprocess.run([sys.executable, "-m", "sitl.cli", LIST_FAULTS_FLAG], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    listed = parse_fault_list(r.stdout)
    assert listed == {f.flag: f.fault for f in FAULT_FLAGS}
    assert sitl_flags() == set(listed)
    with pytest.raises(ValueError, match="--list-faults: not a fault list"):
        parse_fault_list("usage: sitl [-h] ...")
