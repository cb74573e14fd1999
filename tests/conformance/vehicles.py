"""The two vehicles the conformance suite runs against: the fidelity sitl and a real ArduCopter SITL.

Both are real processes, each started in its own scratch directory on its own ports and
killed at the end (:meth:`Vehicle.stop`, also on errors). The real one is ArduCopter 4.5.5's
SITL binary (``../shared/arducopter/arducopter`` beside the repository, or ``$ARDUCOPTER``),
run as its README says: ``--model +``, home at the scenario's truck pad, copter.parm plus a
gripper, its own ``-I`` instance (ports 5760 + 10 x I and 5501 + 10 x I free), and either
``--serial0 udpclient:`` to a port the ground station listens on, or its TCP server.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
from dataclasses import dataclass
from pathlib import Path

from gcs.flight.sitl_launcher import SitlLauncher
from protocol.scenario import load_scenario
from sitl.arducopter_rtf import free_instance

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"
SCENARIO = DATA / "pad_delivery.toml"
GRIPPER_PARM = DATA / "gripper.parm"

ARDUCOPTER_SPEEDUP = 20
"""ArduCopter's --speedup in the suite (it ran at up to ~100x idle here, 50x flying beside a GCS)."""
FIDELITY_SPEEDUP = "20"


def _git(*args: str) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else None


def _repository_roots() -> list[Path]:
    """This checkout, the main one when this is a git worktree, and the local repository this one
    was cloned from (a clean clone in a scratch folder): the team's ../shared is beside those."""
    roots = [ROOT]
    common = _git("rev-parse", "--path-format=absolute", "--git-common-dir")
    if common is not None:
        roots.append(Path(common).parent)
    origin = _git("config", "--get", "remote.origin.url")
    if origin is not None and "://" not in origin and Path(origin).is_dir():
        roots.append(Path(origin).resolve())
    return list(dict.fromkeys(roots))


def _default_binaries() -> list[Path]:
    return [r.parent / "shared" / "arducopter" / "arducopter" for r in _repository_roots()]


def arducopter_binary() -> Path | None:
    """``$ARDUCOPTER``, else ``../shared/arducopter/arducopter`` beside the repository; None: absent."""
    env = os.environ.get("ARDUCOPTER")
    for path in [Path(env)] if env else _default_binaries():
        if path.is_file() and os.access(path, os.X_OK):
            return path
    return None


def arducopter_skip_reason() -> str:
    where = os.environ.get("ARDUCOPTER") or " or ".join(str(p) for p in _default_binaries())
    return (f"no ArduCopter SITL binary at {where} (set ARDUCOPTER=/path/to/arducopter, with copter.parm "
            "beside it, to run the suite against the real ArduCopter)")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Vehicle:
    """A running vehicle: ``connect`` is the address gcs uses (``tcp`` too where it serves TCP)."""

    kind: str
    connect: str
    process: subprocess.Popen | SitlLauncher
    scratch: Path
    tcp: str | None = None

    def stop(self) -> None:
        if isinstance(self.process, SitlLauncher):
            self.process.stop()
            return
        p = self.process
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGTERM)
            try:
                p.wait(5.0)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait(5.0)


def start_fidelity(scratch: Path, speedup: str = FIDELITY_SPEEDUP) -> Vehicle:
    """``sitl --ardupilot-fidelity`` on an OS-chosen port, its clock held until gcs speaks (--wait-gcs)."""
    scratch.mkdir(parents=True, exist_ok=True)
    sitl = SitlLauncher(SCENARIO, scratch / "sitl.log", speedup=speedup, seed=1,
                       extra_args=("--ardupilot-fidelity", "--wait-gcs"))
    port = sitl.start()
    return Vehicle("fidelity", f"udpout:127.0.0.1:{port}", sitl, scratch)


def start_arducopter(binary: Path, scratch: Path, *, tcp: bool = False,
                     speedup: int = ARDUCOPTER_SPEEDUP) -> Vehicle:
    """The real ArduCopter, home at the scenario's truck pad; gcs listens (udpin) or connects (tcp)."""
    scratch.mkdir(parents=True, exist_ok=True)
    pad = load_scenario(SCENARIO).home.home  # the truck pad: where relative altitudes start
    home = f"{pad.lat_deg:.7f},{pad.lon_deg:.7f},{pad.alt_m:.3f},0"
    instance = free_instance()
    parms = f"{binary.parent / 'copter.parm'},{GRIPPER_PARM}"
    cmd = [str(binary), "--model", "+", "--speedup", str(speedup), "-w", f"-I{instance}",
           "--home", home, "--defaults", parms]
    tcp_addr = f"tcp:127.0.0.1:{5760 + 10 * instance}"
    if tcp:
        connect = tcp_addr
    else:
        port = free_udp_port()
        cmd += ["--serial0", f"udpclient:127.0.0.1:{port}"]
        connect = f"udpin:127.0.0.1:{port}"
        tcp_addr = f"tcp:127.0.0.1:{5762 + 10 * instance}"  # SERIAL1 serves TCP then
    log = open(scratch / "arducopter.log", "w", encoding="utf-8")  # noqa: SIM115 - the child holds it
    proc = subprocess.Popen(cmd, cwd=scratch, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    log.close()
    return Vehicle("arducopter", connect, proc, scratch, tcp=tcp_addr)
