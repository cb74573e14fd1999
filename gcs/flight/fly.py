"""Flying a delivery mission over MAVLink: connect, upload + verify, arm, AUTO, monitor, RTL.

Everything here talks to the vehicle only through ``protocol.link.MavLink``
(the vehicle is another process). Every wait is bounded in wall time and
ends with a :class:`VehicleError` that says what did not answer. The tlog
writer is the link's packet hook, so every packet in both directions is
logged from the first heartbeat on.

MAVLink 2 signing (``LinkConfig.signing``): a signing vehicle drops unsigned
commands, and a signing GCS drops the vehicle's unsigned or foreign-key
packets (HEARTBEAT excepted), so a mismatch would look like silence. The
vehicle's first HEARTBEAT shows which side signs; on a mismatch requests are
retried once only and the error says what to fix (``--signing-key``).
"""

from __future__ import annotations

import contextlib
import functools
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.events import Event, UploadProgress, VehicleState
from gcs.flight.monitor import STATE_EVERY_S, STATUS_EVERY_S, format_state, vehicle_state
from gcs.logs.report import COPTER_MODE_NAMES, SCENARIO_TEXT_PREFIX, FlightRecorder
from gcs.logs.tlog import TlogWriter
from gcs.mission.builder import FRAME, Mission
from gcs.mission.readback import ReadbackResult, compare_readback
from protocol.command import CommandTimeoutError, mav_result_name, send_command
from protocol.link import GCS_HEARTBEAT, MavLink, SigningConfig
from protocol.mission_client import MissionTransferError, TransferParams, download_mission, upload_mission
from protocol.mission_items import MissionItem
from protocol.retransmit import RetransmitTimer
from protocol.timesync import TimeSync

_ACM = {name: number for number, name in mavutil.mode_mapping_acm.items()}
"""ArduCopter mode name -> custom_mode number, pymavlink's table (MAVProxy's)."""
MODE_AUTO, MODE_GUIDED, MODE_LOITER, MODE_RTL = _ACM["AUTO"], _ACM["GUIDED"], _ACM["LOITER"], _ACM["RTL"]
ARM_MODE = MODE_GUIDED
"""The mode gcs arms in: one that needs a position (``Mode::requires_GPS``), as MAVProxy's users
do. ArduCopter arms in STABILIZE without one (``AP_Arming_Copter::gps_checks`` skips the GPS
checks there), and then refuses AUTO ("requires position", ``Copter::set_mode``,
ArduCopter/mode.cpp): an armed vehicle left on the pad."""
POSITION_QUIET_S = 1.0
"""A wait for the position shorter than this (the HOME_POSITION asked for) is not announced."""
HOME_REQUEST_S = 2.0
"""While waiting for a position, ask for HOME_POSITION this often (MAV_CMD_REQUEST_MESSAGE)."""
BATTERY_WAIT_S = 2.0
"""Before arming, wait this long (wall) at most for a first BATTERY_STATUS, asked for with
MAV_CMD_REQUEST_MESSAGE each ``HOME_REQUEST_S``: the report's energy counts from the last one
before take-off. A fast sitl thins its 1 Hz battery stream to one in many simulated seconds
(autopilot/node/streams.py), so a sortie's fresh connection can reach take-off without one."""

# What the GCS asks for (an ArduCopter streams nothing until asked; MAVProxy and QGC ask too),
# at the rates this project's vehicle sends by default, so reports read the same either way.
STREAM_RATES_HZ: dict[int, int] = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: 2,  # SYS_STATUS (pre-arm), GPS_RAW_INT, MISSION_CURRENT
    mavlink.MAV_DATA_STREAM_POSITION: 10,  # GLOBAL_POSITION_INT: the flown track
    mavlink.MAV_DATA_STREAM_EXTRA1: 10,  # ATTITUDE
    mavlink.MAV_DATA_STREAM_EXTRA2: 4,  # VFR_HUD
    mavlink.MAV_DATA_STREAM_EXTRA3: 1,  # BATTERY_STATUS: energy used
}
MESSAGE_RATES_HZ: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,  # landed state; in no ArduCopter stream group
}
STREAM_REFRESH_S = 3.0
"""No position for this long while monitoring: ask for the streams again (the request may be lost)."""
TIMESYNC_PERIOD_S = 5.0


class VehicleError(RuntimeError):
    """The vehicle did not answer, refused, or the flight could not go on; the message says which."""


class StopRequested(Exception):
    """A stop came (Ctrl-C, a caller's ``stop`` event) before the vehicle took off: nothing flew.

    The vehicle is left disarmed on the ground (disarmed again when it had just armed);
    the message says at which step the flight stopped.
    """


class _GoHome(Exception):
    """A stop came while the vehicle flew: bring it home (the monitor's way of saying so)."""


@dataclass(frozen=True)
class LinkConfig:
    connect: str
    """``udpout:HOST:PORT`` (the vehicle listens) or ``udpin:HOST:PORT``."""
    system_id: int = 255
    component_id: int = mavlink.MAV_COMP_ID_MISSIONPLANNER
    heartbeat_timeout_s: float = 10.0
    """How long to wait for the vehicle's first HEARTBEAT."""
    command_timeout_s: float = 1.5
    command_retries: int = 5
    """Re-sends of a command without COMMAND_ACK (6 tries: through 30 % loss each way 1.8 % fail)."""
    transfer_stall_s: float = 8.0
    """A mission transfer without progress for this long is given up (and started again)."""
    transfer_attempts: int = 3
    """Mission uploads/downloads started at most this many times (cancelled or stalled)."""
    boot_wait_s: float = 15.0
    """An upload refused with NO_SPACE or unanswered is tried again for this long (wall): an
    ArduCopter answers before its mission store is ready (protocol.mission_client.upload_mission)."""
    link_lost_s: float = 5.0
    """No message from the vehicle for this long (wall) during a flight: give up."""
    signing: SigningConfig | None = None
    """MAVLink 2 signing (a vehicle that signs drops our unsigned commands)."""
    expect_system_id: int | None = None
    """Fly only the vehicle with this system id: another vehicle's HEARTBEAT is not taken for it
    (a fleet's later sorties; None: the first vehicle that answers)."""


@dataclass(frozen=True)
class VehicleIdentity:
    """Who answered on the link: its MAVLink ids and how it signs (the vehicle itself is
    ``autopilot.vehicle``; this is what a ground station knows of it)."""

    system_id: int
    component_id: int
    signs: bool = False
    """Its HEARTBEAT came signed (MAVLink 2 signing is on at the vehicle)."""
    signature_ok: bool | None = None
    """With our own key: its HEARTBEAT carried a valid signature with that key (None: we do not sign)."""

    def signing_mismatch(self, we_sign: bool) -> bool:
        """Signing on one side only, or another key: every request will most likely go unanswered."""
        return (not we_sign and self.signs) or (we_sign and not self.signature_ok)


def vehicle_lines(v: VehicleIdentity, connect: str, we_sign: bool) -> list[str]:
    """What to tell a person when a vehicle answered: which one, and a signing mismatch."""
    lines = [f"vehicle {v.system_id}/{v.component_id} on {connect}"
             + (" (MAVLink 2 signing)" if v.signs else "")]
    if v.signs and not we_sign:
        lines.append("warning: the vehicle signs its messages; without --signing-key it drops our commands")
    return lines


class GroundStation:
    """One link to one vehicle, logging every packet to a tlog."""

    def __init__(self, config: LinkConfig, tlog_path: str | Path | None = None):
        self.config = config
        self.tlog = TlogWriter(tlog_path) if tlog_path is not None else None
        try:
            self.link = MavLink(config.connect, source_system=config.system_id,
                                source_component=config.component_id, heartbeat=GCS_HEARTBEAT,
                                signing=config.signing,
                                on_packet=self.tlog.on_packet if self.tlog else None)
        except (ValueError, OSError) as e:
            if self.tlog:
                self.tlog.close()
            raise VehicleError(f"--connect {config.connect}: {e}") from None
        self.sub = self.link.since_open
        """Every message since the link opened: the recorder sees what the tlog holds (a replay
        rebuilds the same report; a vehicle already streaming is heard from its first packet)."""
        self.rtt = RetransmitTimer()
        """The link's round trip as the mission transfers measure it (shared by all of them)."""
        self.vehicle: VehicleIdentity | None = None
        self.notify: Callable[[str], None] | None = None
        """Where re-sends of commands are told (stderr in the CLI): a slow link is never silent."""
        self.timesync = TimeSync()
        """Answers the vehicle's TIMESYNC requests; ours give the link's round trip and clock offset."""
        self.landed_state_available: bool | None = None
        """The vehicle accepted to send EXTENDED_SYS_STATE (None: not asked yet)."""
        self._pending: list = []
        self.stray_messages = 0
        """Messages from another vehicle (another system id) heard on this link, not recorded: a
        vehicle still answering an address this link's port had before (a fleet's earlier sortie)."""
        self._last_position_wall = 0.0
        self._last_streams_wall = 0.0
        self._last_timesync_wall = 0.0
        self.last_rx_wall = time.monotonic()

    def finish(self, rec: FlightRecorder) -> None:
        """Close the link, then give the recorder every message still queued.

        The tlog gets each received packet as the subscription does, so after
        this the recorder has seen exactly what the log holds (a replay of the
        log rebuilds the same report).
        """
        self.link.close()
        self.pump(rec, 0.0)

    def close(self) -> None:
        self.sub.close()
        self.link.close()
        if self.tlog:
            self.tlog.close()

    def __enter__(self) -> GroundStation:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    # -- connection -------------------------------------------------------
    def wait_vehicle(self) -> VehicleIdentity:
        """Wait (bounded) for a vehicle HEARTBEAT; our own heartbeat goes out first."""
        deadline = time.monotonic() + self.config.heartbeat_timeout_s
        while time.monotonic() < deadline:
            m = self.sub.recv(0.2)
            if m is None:
                continue
            self._pending.append(m)  # the recorder sees every message, these too
            if (m.get_type() == "HEARTBEAT" and m.autopilot != mavlink.MAV_AUTOPILOT_INVALID
                    and m.type != mavlink.MAV_TYPE_GCS
                    and self.config.expect_system_id in (None, m.get_srcSystem())):
                signed = bool(m.get_header().incompat_flags & mavlink.MAVLINK_IFLAG_SIGNED)
                ok = bool(getattr(m, "_signed", False)) if self.config.signing is not None else None
                self.vehicle = VehicleIdentity(m.get_srcSystem(), m.get_srcComponent(), signed, ok)
                self.last_rx_wall = time.monotonic()
                return self.vehicle
        raise VehicleError(f"no vehicle HEARTBEAT on {self.config.connect} within "
                           f"{self.config.heartbeat_timeout_s:g} s: is the vehicle running there?")

    def request_streams(self, log: Callable[[str], None] = lambda s: None, *,
                        ask_interval: bool = True) -> None:
        """REQUEST_DATA_STREAM for the groups a flight needs, SET_MESSAGE_INTERVAL for EXTENDED_SYS_STATE.

        REQUEST_DATA_STREAM has no answer (it is simply sent again when no
        position comes); SET_MESSAGE_INTERVAL is a command: a vehicle that
        refuses it still lands in the report, from disarm, altitude and speed.
        """
        v = self._need_vehicle()
        with self._link_errors():
            for stream, hz in STREAM_RATES_HZ.items():
                self.link.send(mavlink.MAVLink_request_data_stream_message(
                    v.system_id, v.component_id, stream, hz, 1))
        self._last_streams_wall = time.monotonic()
        if not ask_interval:
            return
        for mid, hz in MESSAGE_RATES_HZ.items():
            name = mavlink.mavlink_map[mid].msgname
            try:
                with self._link_errors():
                    result = send_command(self.link, v.system_id, v.component_id,
                                          mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, float(mid), 1e6 / hz,
                                          timeout_s=self.config.command_timeout_s,
                                          retries=self._retries(self.config.command_retries))
            except CommandTimeoutError:
                result = None
            ok = result == mavlink.MAV_RESULT_ACCEPTED
            if mid == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
                self.landed_state_available = ok
            if not ok:
                why = "no answer" if result is None else mav_result_name(result)
                log(f"the vehicle will not send {name} ({why}): landing is judged from disarm, altitude "
                    "and speed")

    def send_timesync(self) -> None:
        with self._link_errors():
            for m in self.timesync.request(time.monotonic_ns()):
                self.link.send(m)
        self._last_timesync_wall = time.monotonic()

    def keep_link(self) -> None:
        """Periodic link upkeep while monitoring: TIMESYNC, and the streams again if positions stopped."""
        now = time.monotonic()
        if now - self._last_timesync_wall >= TIMESYNC_PERIOD_S:
            self.send_timesync()
        if (self.vehicle is not None and now - self._last_position_wall > STREAM_REFRESH_S
                and now - self._last_streams_wall > STREAM_REFRESH_S):
            self.request_streams(ask_interval=False)

    def announce_scenario(self, scenario_path: str) -> None:
        """Name the scenario in the log (a STATUSTEXT to the vehicle) so a replay finds the city."""
        text = (SCENARIO_TEXT_PREFIX + scenario_path)[:50]
        with self._link_errors():
            self.link.send(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, text.encode()))

    @contextlib.contextmanager
    def _link_errors(self) -> Iterator[None]:
        """A socket error while talking to the vehicle is a link failure (VehicleError), not bad input."""
        try:
            yield
        except OSError as e:
            raise VehicleError(f"link {self.config.connect} failed: {e.strerror or e}") from None

    def _retries(self, configured: int) -> int:
        """Fewer retries when signing does not match (the HEARTBEAT told): requests will be dropped.

        (One retry still lets a vehicle that signs but accepts unsigned commands
        answer; ArduPilot does on USB links.)
        """
        v = self.vehicle
        if v is not None and v.signing_mismatch(self.config.signing is not None):
            return min(configured, 1)
        return configured

    def signing_hint(self) -> str:
        """Why the vehicle may not be answering when signing does not match; '' when it matches."""
        v = self.vehicle
        if self.config.signing is None and v is not None and v.signs:
            return ("; the vehicle signs its messages (MAVLink 2 signing) and drops unsigned "
                    "commands: give --signing-key with its key")
        rejected = self.link.stats.rx_rejected_signature
        if self.config.signing is not None and (rejected or (v is not None and not v.signature_ok)):
            how = "signed with another key" if v is not None and v.signs else "not signed"
            return (f"; {rejected} packets from the vehicle failed the signature check ({how}): "
                    "check --signing-key")
        return ""

    # -- mission ----------------------------------------------------------
    def upload_and_verify(self, items: Sequence[MissionItem],
                          progress: Callable[[int, int], None] | None = None,
                          notify: Callable[[str], None] | None = None) -> ReadbackResult:
        """Upload, read back, compare (accepting ArduCopter's ways of storing, see gcs.mission.readback).

        ``notify`` hears about silences and restarts; the result's ``notes``
        list what the vehicle stored differently but acceptably.
        """
        v = self._need_vehicle()
        c = self.config
        mismatch = v.signing_mismatch(c.signing is not None)
        # With signing not matching, silence is the likely answer: give up sooner.
        params = TransferParams(stall_timeout_s=min(c.transfer_stall_s, 3.0) if mismatch
                                else c.transfer_stall_s)
        attempts = self._retries(c.transfer_attempts)
        try:
            with self._link_errors():
                upload_mission(self.link, list(items), v.system_id, v.component_id, params=params,
                               attempts=attempts, progress=progress, notify=notify, timer=self.rtt,
                               not_ready_s=0.0 if mismatch else c.boot_wait_s)
                back = download_mission(self.link, v.system_id, v.component_id, params=params,
                                        attempts=attempts, notify=notify, timer=self.rtt)
        except MissionTransferError as e:
            hint = self.signing_hint() if e.result is None else ""  # no answer, not a refusal
            raise VehicleError(f"{e}{hint}") from None
        check = compare_readback(items, back)
        if not check.ok:
            raise VehicleError("mission verification failed: " + "; ".join(check.differences))
        return check

    # -- commands ---------------------------------------------------------
    def command(self, command: int, *params: float, what: str, use_int: bool = False) -> None:
        """COMMAND_LONG (``use_int``: COMMAND_INT, params 5 and 6 lat/lon in 1e-7 degrees, 7 the altitude
        in the missions' frame) with retries until its COMMAND_ACK; refused -> VehicleError naming the
        result."""
        v = self._need_vehicle()
        c = self.config
        try:
            with self._link_errors():
                result = send_command(self.link, v.system_id, v.component_id, command, *params,
                                      use_int=use_int, frame=FRAME, timeout_s=c.command_timeout_s,
                                      retries=self._retries(c.command_retries), notify=self.notify)
        except CommandTimeoutError as e:
            raise VehicleError(f"no answer to {what}: {e}{self.signing_hint()}") from None
        if result != mavlink.MAV_RESULT_ACCEPTED:
            why = self._recent_vehicle_text()
            raise VehicleError(f"vehicle refused {what}: {mav_result_name(result)}"
                               + (f" ({why})" if why else ""))
        self.last_rx_wall = time.monotonic()

    def arm(self) -> None:
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, what="arming")

    def set_mode(self, mode: int) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        self.command(mavlink.MAV_CMD_DO_SET_MODE, float(base), float(mode),
                     what=f"mode {COPTER_MODE_NAMES.get(mode, mode)}")

    def mission_start(self) -> None:
        self.command(mavlink.MAV_CMD_MISSION_START, 0.0, 0.0, what="MISSION_START")

    # -- monitoring -------------------------------------------------------
    def _need_vehicle(self) -> VehicleIdentity:
        if self.vehicle is None:
            self.wait_vehicle()
        assert self.vehicle is not None
        return self.vehicle

    def _saw(self, m) -> None:
        if self.vehicle is None or m.get_srcSystem() == self.vehicle.system_id:
            self.last_rx_wall = time.monotonic()
            self._on_link_message(m)

    def _recent_vehicle_text(self, wait_s: float = 0.3) -> str | None:
        """The vehicle's last STATUSTEXT (its reason for a refusal), keeping messages for pump()."""
        end = time.monotonic() + wait_s
        text = None
        while time.monotonic() < end:
            m = self.sub.recv(0.05)
            if m is None:
                if text is not None:
                    break
                continue
            self._pending.append(m)
            if m.get_type() == "STATUSTEXT" and self.vehicle and m.get_srcSystem() == self.vehicle.system_id:
                text = m.text if isinstance(m.text, str) else bytes(m.text).decode("utf-8", "replace")
        return text.rstrip("\x00") if text else None

    def pump(self, rec: FlightRecorder, timeout_s: float = 0.1) -> int:
        """Feed every waiting message to the recorder; returns how many."""
        n = 0
        pending, self._pending = self._pending, []
        for m in pending:
            if self._ours(m, rec):
                rec.add(m)
            n += 1
        m = self.sub.recv(0.0 if n else timeout_s)
        while m is not None:
            if self._ours(m, rec):
                self._saw(m)
                rec.add(m)
            n += 1
            m = self.sub.recv(0.0)
        return n

    def _ours(self, m, rec: FlightRecorder) -> bool:
        """From the vehicle we fly, or a ground station (us, another one on the link): what is
        recorded. Another vehicle's messages are counted in ``stray_messages`` and dropped, as a
        multi-vehicle ground station keeps each system id to itself."""
        v = self.vehicle
        src = m.get_srcSystem()
        if v is None or src == v.system_id or src == self.config.system_id or src in rec.gcs_sources:
            return True
        if m.get_type() == "HEARTBEAT" and (m.type == mavlink.MAV_TYPE_GCS
                                            or m.autopilot == mavlink.MAV_AUTOPILOT_INVALID):
            return True
        self.stray_messages += 1
        return False

    def _on_link_message(self, m) -> None:
        """TIMESYNC (answer the vehicle's requests, learn the round trip) and position freshness."""
        t = m.get_type()
        if t == "GLOBAL_POSITION_INT":
            self._last_position_wall = time.monotonic()
        elif t == "TIMESYNC":
            if self.link.closed:
                return  # finish(): the queue is being drained after the link closed
            had = self.timesync.samples
            with self._link_errors():
                for out in self.timesync.handle(m, time.monotonic_ns()):
                    self.link.send(out)
            if self.timesync.samples > had and self.timesync.rtt_s is not None:
                self.rtt.sample(self.timesync.rtt_s)  # a clean round trip: seeds the transfers' timer


# --------------------------------------------------------------------------
# Status line


def status_line(mission: Mission, rec: FlightRecorder) -> str:
    """The terminal's status line of the vehicle as the recorder last heard it."""
    return format_state(vehicle_state(mission, rec, rec.vehicle_sysid or 0))


class StatusPrinter:
    """Live status on stderr: one rewritten line on a terminal, a line every few seconds otherwise."""

    def __init__(self, stream=None, every_s: float = 2.0):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every_s = every_s if not self.tty else STATUS_EVERY_S
        self._last = 0.0
        self._armed: bool | None = None
        self._open = False

    def __call__(self, text: str, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last < self.every_s:
            return
        self._last = now
        if self.tty:
            self.stream.write("\r" + text[:160].ljust(160))
            self._open = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def on_event(self, event: Event) -> None:
        """A bus subscriber: the status line of each VehicleState, the upload's progress."""
        if isinstance(event, VehicleState):
            # forced when arming changes (the touchdown's line is always shown)
            changed = self._armed is not None and event.armed != self._armed
            self._armed = event.armed
            self(format_state(event), changed)
        elif isinstance(event, UploadProgress):
            self(f"upload {event.sent}/{event.total}", event.sent == event.total)

    def done(self) -> None:
        """End the rewritten line (once: a second call adds no empty line)."""
        if self.tty and self._open:
            self.stream.write("\n")
            self.stream.flush()
        self._open = False


# --------------------------------------------------------------------------
# The whole flight


@dataclass(frozen=True)
class FlightOutcome:
    recorder: FlightRecorder
    interrupted: bool
    """Ctrl-C: the vehicle was sent home (RTL)."""
    timed_out: bool
    message: str | None


Watch = Callable[[FlightRecorder, bool], None]
"""Called by the monitor after every batch of messages (``tick`` False) and at the status
rate, ``STATE_EVERY_S`` (``tick`` True): where the events of a flight are made."""


def fly_mission(gs: GroundStation, mission: Mission, rec: FlightRecorder, *,
                status: Callable[[str, bool], None] | None = None,
                log: Callable[[str], None] = lambda s: None,
                flight_timeout_s: float = 3600.0, landed_timeout_s: float = 600.0,
                armable_timeout_s: float = 120.0, watch: Watch | None = None,
                upload_progress: Callable[[int, int], None] | None = None,
                stop: threading.Event | None = None) -> FlightOutcome:
    """Upload + verify, wait for a position, GUIDED, arm, AUTO + MISSION_START, then monitor to
    touchdown (bounded).

    ``armable_timeout_s`` (wall) bounds the wait for a position and the pre-arm checks (an
    ArduCopter SITL at 1x has its EKF's absolute position ~40 s after boot). A step that fails
    after arming disarms the vehicle first and says so: never an armed vehicle left on the pad.
    ``stop`` (set by a Ctrl-C handler, a web page's stop button, a fleet dispatcher) is
    looked at before and between every step: set before take-off, the flight stops with
    :class:`StopRequested` and the vehicle stays (or is put back) disarmed; set once the
    mission started, RTL is sent and the monitor waits for the landing (the outcome is
    ``interrupted``). A ``KeyboardInterrupt`` in flight does the same (a caller that kept
    Python's default Ctrl-C). ``status`` gets the status line's text at the status rate;
    ``watch`` the recorder (see :data:`Watch`); ``upload_progress`` (items sent, total).
    """
    status = status or (lambda s, f=False: None)
    watch = watch or (lambda r, tick: None)
    stop = stop if stop is not None else threading.Event()

    def check(step: str) -> None:
        if stop.is_set():
            raise StopRequested(f"stopped {step}: the vehicle did not take off and is disarmed")

    def progress(i: int, n: int) -> None:
        check("during the upload")  # raised through the transfer: the vehicle keeps a partial mission
        status(f"upload {i}/{n}", i == n)
        if upload_progress is not None:
            upload_progress(i, n)
    if gs.notify is None:
        gs.notify = log
    check("before the upload")
    gs.send_timesync()
    gs.request_streams(log)
    log(f"uploading {len(mission.items)} mission items")
    check_result = gs.upload_and_verify(mission.items, progress=progress, notify=log)
    log("mission uploaded and verified" + (": the vehicle stores it as ArduCopter does"
                                           if check_result.notes else ""))
    for note in check_result.notes:
        log(f"  read-back: {note}")
    check("after the upload")
    _settle(gs, rec)
    ready_by = time.monotonic() + armable_timeout_s
    wait_position(gs, rec, ready_by, log, stop)
    wait_battery(gs, rec, log, stop)
    check("before arming")
    arm_with_position(gs, rec, ready_by, log, stop)
    interrupted = False
    deadline = time.monotonic() + flight_timeout_s
    try:  # from here on a Ctrl-C (KeyboardInterrupt) brings the vehicle home, and so does a stop in flight
        try:
            for step in (functools.partial(gs.set_mode, MODE_AUTO), gs.mission_start):
                if stop.is_set():  # armed on the truck, not started: disarm rather than fly anywhere
                    _disarm_on_ground(gs, rec)
                    check("after arming, before take-off")
                step()
        except VehicleError as e:
            raise VehicleError(f"{e}; {disarm_on_pad(gs, rec)}") from None
        log("AUTO, mission started")
        msg = _monitor(gs, mission, rec, status, deadline, watch, stop)
    except (KeyboardInterrupt, _GoHome):
        stop.set()
        interrupted = True
        status(status_line(mission, rec), True)
        log("interrupted: sending the vehicle home (RTL) and waiting for it to land")
        _send_rtl(gs)
        msg = _monitor(gs, mission, rec, status, time.monotonic() + landed_timeout_s, watch, None)
    timed_out = msg is not None and msg.startswith("timeout")
    return FlightOutcome(rec, interrupted, timed_out, msg)


def _disarm_on_ground(gs: GroundStation, rec: FlightRecorder, timeout_s: float = 5.0) -> None:
    """Disarm a vehicle that armed but has not started its mission; wait (bounded) to hear it."""
    gs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, what="disarming")
    end = time.monotonic() + timeout_s
    while rec.armed and time.monotonic() < end:
        gs.pump(rec, 0.1)


def wait_position(gs: GroundStation, rec: FlightRecorder, deadline: float,
                  log: Callable[[str], None], stop: threading.Event | None = None) -> None:
    """Wait (until ``deadline``, wall) until the vehicle can fly a mission: a position as it reports it.

    EKF_STATUS_REPORT with an absolute horizontal position and not in constant-position mode
    (``Copter::ekf_has_absolute_position``, ArduCopter/system.cpp), a 3D GPS fix, a
    HOME_POSITION (asked for with MAV_CMD_REQUEST_MESSAGE every ``HOME_REQUEST_S``) and a
    GLOBAL_POSITION_INT with a fix (see ``FlightRecorder.position_missing``).
    """
    v = gs._need_vehicle()
    said: list[str] | None = None
    next_home = 0.0
    quiet_until = time.monotonic() + POSITION_QUIET_S
    while stop is None or not stop.is_set():
        gs.pump(rec, 0.1)
        gs.keep_link()
        missing = rec.position_missing()
        if not missing:
            if said is not None:
                log("the vehicle has a position")
            return
        now = time.monotonic()
        if now >= deadline:
            raise VehicleError("the vehicle has no position to fly the mission with: " + ", ".join(missing)
                               + "; not armed")
        if missing != said and now >= quiet_until:
            log("waiting for the vehicle's position: " + ", ".join(missing))
            said = missing
        if not rec.home_seen and now >= next_home:
            next_home = now + HOME_REQUEST_S
            _request_message(gs, v, mavlink.MAVLINK_MSG_ID_HOME_POSITION)


def _request_message(gs: GroundStation, v, msg_id: int) -> None:
    """MAV_CMD_REQUEST_MESSAGE, fire and forget: its COMMAND_ACK and the message go to the recorder."""
    with gs._link_errors():
        gs.link.send(mavlink.MAVLink_command_long_message(
            v.system_id, v.component_id, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, float(msg_id),
            0, 0, 0, 0, 0, 0))


def wait_battery(gs: GroundStation, rec: FlightRecorder, log: Callable[[str], None],
                 stop: threading.Event | None = None, wait_s: float = BATTERY_WAIT_S) -> bool:
    """Hear one BATTERY_STATUS before arming (see ``BATTERY_WAIT_S``); False (said) when none came:
    the flight goes on, its report's energy unknown, as for a vehicle without a battery monitor."""
    v = gs._need_vehicle()
    end = time.monotonic() + wait_s
    next_ask = 0.0
    while not rec.battery:
        now = time.monotonic()
        if stop is not None and stop.is_set():
            return False
        if now >= end:
            log(f"no BATTERY_STATUS in {wait_s:.0f} s: the energy used will not be reported")
            return False
        if now >= next_ask:
            next_ask = now + HOME_REQUEST_S
            _request_message(gs, v, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS)
        gs.pump(rec, 0.05)
        gs.keep_link()
    return True


def _retry_until(deadline: float, step: Callable[[], None], gs: GroundStation, rec: FlightRecorder,
                 log: Callable[[str], None], stop: threading.Event | None = None) -> None:
    """``step`` again every second while the vehicle refuses it (its reason told once), until
    ``deadline`` (or ``stop``)."""
    told = None
    while stop is None or not stop.is_set():
        try:
            step()
            return
        except VehicleError as e:
            if "refused" not in str(e) or time.monotonic() + 1.0 >= deadline:
                raise
            if str(e) != told:
                log(f"{e}: asking again")
                told = str(e)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            gs.pump(rec, 0.1)
            gs.keep_link()


def arm_with_position(gs: GroundStation, rec: FlightRecorder, deadline: float,
                      log: Callable[[str], None], stop: threading.Event | None = None) -> None:
    """GUIDED (a mode that needs a position; also the way out of the RTL or LAND a failsafe left
    the vehicle in), then the pre-arm checks, then arm; refusals are asked again until ``deadline``."""
    if rec.mode != ARM_MODE:
        _retry_until(deadline, lambda: gs.set_mode(ARM_MODE), gs, rec, log, stop)
        log(f"{COPTER_MODE_NAMES[ARM_MODE]} (a mode that needs a position)")
    stop = stop if stop is not None else threading.Event()
    _wait_armable(gs, rec, max(0.0, deadline - time.monotonic()), log, stop)
    if stop.is_set():
        return
    log("arming")
    _retry_until(deadline, gs.arm, gs, rec, log, stop)
    if stop.is_set() and not rec.armed:
        return
    log("armed")


def disarm_on_pad(gs: GroundStation, rec: FlightRecorder) -> str:
    """Disarm a vehicle that armed but cannot go on (still on the pad); the sentence says what happened."""
    try:
        gs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, what="disarming")
    except VehicleError as e:
        return f"and disarming it failed too ({e}): the vehicle may still be ARMED on the pad"
    return "the vehicle was disarmed on the pad"


def _settle(gs: GroundStation, rec: FlightRecorder, wait_s: float = 0.3) -> None:
    """Take in the telemetry that queued during the upload: what is waiting, or (none yet) the
    first message within ``wait_s``. No fixed wait: a fast simulation flies on meanwhile."""
    gs.pump(rec, wait_s)


def _wait_armable(gs: GroundStation, rec: FlightRecorder, timeout_s: float, log,
                  stop: threading.Event) -> None:
    """Wait (bounded) for the vehicle's pre-arm check bit, as MAVSDK's "armable" does.

    A vehicle that never sends SYS_STATUS, or stays unready, is asked to arm
    anyway after the wait: its refusal then says why.
    """
    end = time.monotonic() + timeout_s
    said = False
    while rec.prearm_ok is not True and time.monotonic() < end and not stop.is_set():
        gs.pump(rec, 0.1)
        gs.keep_link()
        if rec.prearm_ok is False and not said:
            log("waiting for the vehicle's pre-arm checks")
            said = True


def _send_rtl(gs: GroundStation) -> None:
    for attempt in range(3):
        try:
            gs.set_mode(MODE_RTL)
            return
        except VehicleError:
            if attempt == 2:
                raise


def _monitor(gs: GroundStation, mission: Mission, rec: FlightRecorder, status, deadline: float,
             watch: Watch, stop: threading.Event | None) -> str | None:
    """Until touchdown after flight and disarmed (or mission complete on the ground).

    ``stop`` set: raises :class:`_GoHome` (looked at on every pass, about 10 times a second)."""
    cfg = gs.config
    look_at = 0.0
    while True:
        if stop is not None and stop.is_set():
            raise _GoHome
        gs.pump(rec, 0.1)
        gs.keep_link()
        watch(rec, False)
        now = time.monotonic()
        if rec.landed_after_flight and not rec.armed:
            status(status_line(mission, rec), True)
            watch(rec, True)
            # a crash ends in a disarm too, which a vehicle without EXTENDED_SYS_STATE reports
            # only as the touchdown
            return "vehicle reported a crash" if rec.crash_texts() else None
        if now >= look_at:
            # The vehicle's state and the crash check at 20 Hz, not once per burst of telemetry
            # (about 100 a second from a fast sitl); the terminal's status line shows 5 a second.
            look_at = now + STATE_EVERY_S
            status(status_line(mission, rec), False)
            watch(rec, True)
            if rec.crash_texts() and not rec.armed:
                return "vehicle reported a crash"
        if now - gs.last_rx_wall > cfg.link_lost_s:
            raise VehicleError(f"vehicle stopped answering: nothing heard for {cfg.link_lost_s:g} s")
        if now > deadline:
            return "timeout: the flight did not end within the time limit"


# --------------------------------------------------------------------------
# Outputs of a flight (shared by fly, demo and replay)


def write_flight_outputs(out_dir: Path, report, mission: Mission, scenario, rec: FlightRecorder,
                         prefix: str = "", defer_map: Callable[[Callable[[], object]], None] | None = None
                         ) -> dict[str, Path]:
    """report.json, report.txt and map.png in ``out_dir``; returns their paths.

    ``defer_map`` takes the job that draws the map instead of drawing it now (a caller with
    another sortie to fly draws it meanwhile, and waits for it before it is done)."""
    from gcs.logs.mapplot import plot_map
    from gcs.logs.report import format_report

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"report_json": out_dir / f"{prefix}report.json", "report_txt": out_dir / f"{prefix}report.txt",
             "map": out_dir / f"{prefix}map.png"}
    paths["report_json"].write_text(report.to_json() + "\n", encoding="utf-8")
    paths["report_txt"].write_text(format_report(report) + "\n", encoding="utf-8")
    flown = np.array([s.position_m for s in rec.track]) if rec.track else None
    targets = [(leg.name.split("->")[-1], leg.target_m) for leg in mission.delivery_legs]
    draw = functools.partial(
        plot_map, paths["map"], scenario.obstacles if scenario is not None else (),
        truck_m=mission.truck_m, targets=targets, planned_m=mission.polyline_m, flown_m=flown,
        title=f"{report.scenario or ''}: {report.parcels_delivered}/{report.parcels_planned} "
              f"parcels, {report.collisions} collisions",
        bounds=scenario.bounds if scenario is not None else None)
    if defer_map is None:
        draw()
    else:
        defer_map(draw)
    return paths
