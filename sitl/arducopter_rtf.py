"""``sitl bench --arducopter BINARY``: a real ArduCopter SITL's real-time factor, beside ours.

ArduPilot's SITL runs its own physics (``--model +``) as fast as ``--speedup`` lets it; the
figure here is how many simulated seconds it runs per wall second, idle on the ground (no
flight: its scheduler, EKF and MAVLink alone), measured from the advance of its
``SYSTEM_TIME.time_boot_ms`` against the wall clock over ``seconds`` after a settling second.
The binary runs in a scratch directory (it writes eeprom.bin, logs/, terrain/ there) with
``--serial0 udpclient:`` to our own listening link, on instance ``-I 90`` or the first whose
ports are free; it is killed at the end.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.link import MavLink


@dataclass(frozen=True)
class ArduCopterRtf:
    speedup: int
    seconds_wall: float
    seconds_simulated: float
    seconds_cpu: float
    """CPU time the ArduCopter process used meanwhile (user + system)."""

    @property
    def rtf(self) -> float:
        return self.seconds_simulated / self.seconds_wall

    @property
    def simulated_per_cpu_s(self) -> float:
        """Simulated seconds per CPU second: what other processes on the core did not take away."""
        return self.seconds_simulated / self.seconds_cpu if self.seconds_cpu > 0 else float("nan")


def _cpu_s(pid: int) -> float:
    """utime + stime of a process (Linux /proc), seconds; 0 where unknown."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def _instance_free(i: int) -> bool:
    for kind, port in [(socket.SOCK_STREAM, 5760 + 10 * i + k) for k in range(4)] + [
            (socket.SOCK_DGRAM, 5501 + 10 * i)]:
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("0.0.0.0", port))
            except OSError:
                return False
    return True


def free_instance(first: int = 20, last: int = 400) -> int:
    """An ArduCopter SITL instance (``-I``) whose ports are free: TCP 5760..5763 + 10 I, UDP 5501 + 10 I."""
    for i in range(first, last):
        if _instance_free(i):
            return i
    raise RuntimeError(f"no free ArduCopter SITL instance between {first} and {last}")


def measure_arducopter_rtf(binary: str | Path, speedup: int = 1000, seconds: float = 15.0,
                           defaults: str | None = None) -> ArduCopterRtf:
    """Run ``binary`` idle at ``speedup`` and measure simulated seconds per wall second."""
    binary = Path(binary)
    if not binary.is_file():
        raise ValueError(f"--arducopter {binary}: no such file")
    parm = defaults or str(binary.parent / "copter.parm")
    instance = free_instance(90)
    with tempfile.TemporaryDirectory(prefix="arducopter-rtf-") as scratch, \
            MavLink("udpin:127.0.0.1:0") as link:
        cmd = [str(binary), "--model", "+", "--speedup", str(speedup), "-w", f"-I{instance}",
               "--home", "40.758,-73.9855,0,0", "--serial0", f"udpclient:127.0.0.1:{link.local_port}"]
        if Path(parm).is_file():
            cmd += ["--defaults", parm]
        proc = subprocess.Popen(cmd, cwd=scratch, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            return _measure(link, speedup, seconds, proc.pid)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10.0)


def _measure(link: MavLink, speedup: int, seconds: float, pid: int) -> ArduCopterRtf:
    first: tuple[float, float, float] | None = None
    last: tuple[float, float, float] | None = None
    asked = 0.0
    end = time.monotonic() + seconds + 30.0
    while time.monotonic() < end:
        m = link.recv(0.2)
        now = time.monotonic()
        if now - asked > 1.0 and link.peers:
            asked = now  # SYSTEM_TIME is in EXTRA3; ArduCopter streams nothing until asked
            link.send(mavlink.MAVLink_request_data_stream_message(1, 1, mavlink.MAV_DATA_STREAM_EXTRA3, 4, 1))
        if m is None or m.get_type() != "SYSTEM_TIME":
            continue
        sample = (now, m.time_boot_ms / 1000.0, _cpu_s(pid))
        if first is None:
            if m.time_boot_ms > 0:
                first = (now + 1.0, -1.0, 0.0)  # settle a wall second first
            continue
        if first[1] < 0:
            if now >= first[0]:
                first = sample
            continue
        last = sample
        if now - first[0] >= seconds:
            break
    if first is None or first[1] < 0 or last is None:
        raise RuntimeError("ArduCopter SITL sent no SYSTEM_TIME: did it start?")
    return ArduCopterRtf(speedup, last[0] - first[0], last[1] - first[1], last[2] - first[2])
