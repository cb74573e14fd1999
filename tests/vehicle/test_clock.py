"""Pacing: absolute deadlines (no drift), real time and N x real time on a real process."""

from __future__ import annotations

import math
import signal
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import CommandTimeoutError, send_command
from protocol.link import GCS_HEARTBEAT, MavLink, SigningConfig, signing_key_from_passphrase
from sitl.clock import PacedClock, parse_speedup

from .conftest import SitlProc

M = mavlink


class FakeWall:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def sleep(self, s):
        self.t += s


def test_paced_clock_uses_absolute_deadlines_so_late_steps_do_not_drift():
    w = FakeWall()
    c = PacedClock(2.0, wall=w, sleep=w.sleep)
    c.start(0.0)
    dt = 0.002
    for k in range(1, 5001):
        w.t += 0.05 if k % 500 == 250 else 0.0004  # a slow step now and then (49 ms late)
        c.pace(k * dt)
    # 10 s of simulated time at 2x: 5 s of wall time, whatever the hiccups.
    assert w.t == pytest.approx(5.0, abs=0.002)
    assert c.stats.max_lag_s > 0.04


def test_lockstep_max_never_sleeps_and_speedup_parsing():
    w = FakeWall()
    c = PacedClock(math.inf, wall=w, sleep=w.sleep)
    c.start()
    for k in range(100):
        c.pace(k * 0.002)
    assert w.t == 0.0 and c.stats.sleeps == 0
    assert parse_speedup("max") == math.inf and parse_speedup("20") == 20.0
    for bad in ("0", "-1", "fast", "nan", "inf"):
        with pytest.raises(ValueError):
            parse_speedup(bad)


def _sim_vs_wall(port: int, seconds: float) -> float:
    """Slope of simulated time (ATTITUDE.time_boot_ms) against wall time."""
    with MavLink.connect("127.0.0.1", port, heartbeat=GCS_HEARTBEAT) as link:
        first = last = None
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            m = link.recv(0.1)
            if m is not None and m.get_type() == "ATTITUDE":
                sample = (time.monotonic(), m.time_boot_ms / 1000.0)
                first = first or sample
                last = sample
        return (last[1] - first[1]) / (last[0] - first[0])


@pytest.mark.slow
@pytest.mark.timeout(60)
@pytest.mark.parametrize("speedup", [1, 5])
def test_process_runs_at_real_time_and_at_n_times_real_time(city_file, speedup):
    with SitlProc(city_file(), "--quiet", speedup=str(speedup)) as s:
        assert _sim_vs_wall(s.port, 3.0) == pytest.approx(speedup, rel=0.05)


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_sigint_stops_the_process_cleanly(city_file):
    with SitlProc(city_file(), "--quiet") as s:
        time.sleep(1.0)
        s.proc.send_signal(signal.SIGINT)
        assert s.proc.wait(10) == 0


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_signing_key_from_the_command_line_rejects_unsigned_commands(city_file, tmp_path, monkeypatch):
    monkeypatch.setenv("SITL_TEST_KEY", "correct horse battery staple")
    key = signing_key_from_passphrase("correct horse battery staple")
    with SitlProc(city_file(), "--quiet", "--signing-key", "env:SITL_TEST_KEY") as s:
        with MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT) as plain:
            hb = plain.recv(3.0)
            while hb is not None and hb.get_type() != "HEARTBEAT":
                hb = plain.recv(3.0)
            assert hb is not None  # the vehicle's signed heartbeat is still readable
            with pytest.raises(CommandTimeoutError):
                send_command(plain, 1, 1, M.MAV_CMD_GET_HOME_POSITION, timeout_s=0.5, retries=1)
        with MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT,
                             signing=SigningConfig(key)) as signed:
            assert send_command(signed, 1, 1, M.MAV_CMD_GET_HOME_POSITION) == M.MAV_RESULT_ACCEPTED
