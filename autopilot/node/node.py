"""The vehicle's MAVLink node: MAVLink in -> typed commander requests, vehicle state -> MAVLink out.

Pure where it can be: ``handle(msg, t_s, wall_s)`` and ``tick(snapshot, wall_s)``
return the pymavlink messages to send; the caller (``sitl.process``) owns the
socket. Identity, modes and message details follow docs/MAVLINK.md:
ArduPilot + QUADROTOR, component 1, ArduCopter mode numbers, a COMMAND_ACK for
every COMMAND_LONG/COMMAND_INT (UNSUPPORTED when unknown), ArduPilot-style
mission progress reporting.

The node is tables, as PX4's mavlink receiver: :attr:`VehicleNode.handlers`
maps a message type to its handler, :data:`autopilot.node.commands.COMMANDS` a
MAV_CMD to its; the streams' schedule is :mod:`autopilot.node.streams`, the
messages are built by :mod:`autopilot.node.builders`, GUIDED targets are read
by :mod:`autopilot.node.guided`. The node reaches the vehicle only through the
commander's requests and status (and the two owners it is handed: the link's
signing, the battery monitor's reset).

What the vehicle says that others rely on (a parcel released, with where; a
crash; a failsafe) is worded by :mod:`protocol.vehicle_texts`; a release also
sends GLOBAL_POSITION_INT of that instant, and the text is said again
(``protocol.vehicle_texts.RELEASE_REPEATS``), so a ground station behind a lossy radio still hears
where the vehicle released.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.ardupilot_storage import home_item, stored_as_arducopter
from autopilot.commander import Commander
from autopilot.messages import GuidedTarget
from autopilot.mission_validation import validate_item
from autopilot.node.builders import MessageBuilder, Snapshot
from autopilot.node.commands import COMMANDS, location, params
from autopilot.node.guided import global_enu, position_target
from autopilot.node.streams import StreamScheduler
from autopilot.notices import CurrentChanged, ItemReached, Notice, ParcelReleased, StatusText
from autopilot.params import ParamServer, ParamStore
from autopilot.requests import (
    EditMission,
    GcsHeartbeat,
    GuidedRequest,
    LoadMission,
    Mode,
    SetCurrent,
    SetModeRequest,
)
from protocol.command import command_ack
from protocol.geodesy import GeoOrigin
from protocol.link import HeartbeatFields
from protocol.mission_items import MissionItem
from protocol.mission_server import MissionServer, MissionServerParams
from protocol.retransmit import RtoParams
from protocol.statustext import StatusTextSender
from protocol.vehicle_texts import RELEASE_REPEAT_S, RELEASE_REPEATS, parcel_released_text

M = mavlink



@dataclass(frozen=True)
class NodeConfig:
    system_id: int = 1
    component_id: int = 1
    telemetry_wall_cap_hz: float = 25.0
    """Most messages per stream per wall second (the fastest stream's; see autopilot.node.streams)."""
    ardupilot_fidelity: bool = False
    """Behave as an ArduCopter does where a GCS can tell: no telemetry until asked (stream rates 0,
    ArduCopter's REQUEST_DATA_STREAM groups), missions stored and read back as AP_Mission does
    (autopilot/ardupilot_storage.py), legacy MISSION_REQUEST answered with a float MISSION_ITEM,
    re-requests every 1 s, INVALID_SEQUENCE for late duplicates."""
    unix_time_at_t0_s: float | None = None
    """Unix time at simulated t = 0: the GPS clock of SYSTEM_TIME (None: unknown, reported as 0)."""
    position_floor_sim_hz: float = 5.0
    """GLOBAL_POSITION_INT (when streamed) at least this often in *simulated* time, above the wall
    cap: a log of a fast simulation still holds the track densely enough to replay and to judge
    (0: off; never faster than the rate the ground station asked for; autopilot.node.streams)."""


class VehicleNode:
    """The vehicle's MAVLink face: commands, parameters, mission protocol, telemetry streams."""

    def __init__(self, commander: Commander, params: ParamStore, origin: GeoOrigin,
                 cfg: NodeConfig | None = None, capacity: int = 1000):
        self.cfg = cfg or NodeConfig()
        self.commander = commander
        self.params = params
        self._texts = StatusTextSender()
        self.param_server = ParamServer(params, say=self.text)
        self.messages = MessageBuilder(commander, origin, self.cfg.system_id, self.cfg.unix_time_at_t0_s)
        frames = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_MISSION,
                            M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
        ap = self.cfg.ardupilot_fidelity
        server_params = MissionServerParams(capacity=capacity, supported_frames=frames,
                                            system_id=self.cfg.system_id, component_id=self.cfg.component_id)
        if ap:
            # GCS_MAVLINK re-requests every 1 s (MissionItemProtocol::update) and NACKs strays.
            server_params = replace(server_params, rto=RtoParams(initial_s=1.0, min_s=1.0, max_s=1.0),
                                    legacy_request_reply_int=False, nack_stale_items=True)
        self.mission_server = MissionServer(
            server_params,
            validator=validate_item,
            on_mission_changed=self._mission_changed,
            on_set_current=self._set_current,
            store=stored_as_arducopter if ap else None,
            home_item=(lambda: home_item(origin)) if ap else None,
            on_mission_edited=self._mission_edited,
        )
        self.streams = StreamScheduler(self.cfg.telemetry_wall_cap_hz, ap, self.cfg.position_floor_sim_hz)
        self.snapshot: Snapshot | None = None
        """The latest tick's: what commands that need the vehicle's state read."""
        self._last_mission_key: tuple[int, int, int] | None = None
        self._last_state_key: tuple | None = None
        """(armed, mode, MAV_STATE, landed state) last sent: a change goes out at once."""
        self._repeats: list[tuple[float, str]] = []
        """(simulated time, text): release texts to say again (RELEASE_REPEATS)."""
        self.statustext_log: list[tuple[int, str]] = []
        """Every STATUSTEXT sent (severity, text), for the process's console and tests."""
        self.on_setup_signing: Callable[[bytes | None, int], None] | None = None
        """Installs (key, initial timestamp in 10 us units) or removes (None) the link's signing key."""
        self.on_battery_reset: Callable[[float], None] | None = None
        """MAV_CMD_BATTERY_RESET accepted on the ground: the battery monitor now counts from
        this percentage (the pack was swapped); the vehicle's battery owner resets it."""
        self.handlers: dict[str, Callable[[object, float, float], list]] = {
            "HEARTBEAT": self._heartbeat_in,
            "COMMAND_LONG": self._command,
            "COMMAND_INT": self._command,
            "SET_MODE": self._set_mode_msg,
            "TIMESYNC": self._timesync,
            "SET_POSITION_TARGET_GLOBAL_INT": self._position_target,
            "SET_POSITION_TARGET_LOCAL_NED": self._position_target,
            "REQUEST_DATA_STREAM": self._request_data_stream,
            "MISSION_SET_CURRENT": self._mission_set_current_msg,
            "SETUP_SIGNING": self._setup_signing,
            **{t: self._param for t in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")},
        }
        """Message type -> handler(msg, t_s, wall_s) -> messages to send (MISSION_*: the mission server)."""

    @property
    def origin(self) -> GeoOrigin:
        return self.messages.origin

    @origin.setter
    def origin(self, origin: GeoOrigin) -> None:
        self.messages.origin = origin

    # -- identity -------------------------------------------------------------

    def heartbeat(self) -> HeartbeatFields:
        st = self.commander.status
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (M.MAV_MODE_FLAG_SAFETY_ARMED if st.armed else 0)
        return HeartbeatFields(type=M.MAV_TYPE_QUADROTOR, autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                               base_mode=base, custom_mode=int(st.mode), system_status=st.system_status)

    # -- input ------------------------------------------------------------------

    def handle(self, msg, t_s: float, wall_s: float) -> list:
        """One received message -> the messages to send."""
        t = msg.get_type()
        handler = self.handlers.get(t)
        if handler is not None:
            return handler(msg, t_s, wall_s)
        if t in ("MISSION_ITEM", "MISSION_ITEM_INT") and msg.current == 2:
            return self._guided_item(msg) if self._for_us(msg) else []
        if t.startswith("MISSION_"):
            self._sync_server()
            return self.mission_server.handle(msg, wall_s)
        return []

    def _heartbeat_in(self, msg, t_s: float, wall_s: float) -> list:
        if msg.type == M.MAV_TYPE_GCS:
            self.commander.request(GcsHeartbeat(wall_s))
        return []

    def _param(self, msg, t_s: float, wall_s: float) -> list:
        return self.param_server.handle(msg) if self._for_us(msg) else []

    def _position_target(self, msg, t_s: float, wall_s: float) -> list:
        if msg.target_system in (0, self.cfg.system_id):
            est = self.snapshot.estimate if self.snapshot is not None else None
            target = position_target(msg, est, self.origin)
            if target is not None:
                # No answer in MAVLink; the commander says why it refused in a STATUSTEXT.
                self.commander.request(GuidedRequest(target))
        return []

    def _request_data_stream(self, msg, t_s: float, wall_s: float) -> list:
        if self._for_us(msg):
            self.streams.request_data_stream(msg.req_stream_id, msg.req_message_rate, msg.start_stop != 0)
        return []

    def _mission_set_current_msg(self, msg, t_s: float, wall_s: float) -> list:
        return self.mission_set_current(msg.seq) if self._for_us(msg) else []

    def _setup_signing(self, msg, t_s: float, wall_s: float) -> list:
        """SETUP_SIGNING (MAVProxy ``signing setup``/``signing remove``), as ArduPilot handles it.

        Refused while armed. An all-zero key with timestamp 0 turns signing off.
        The link only lets this message through when it passed the signing
        check (signed with the current key, or the vehicle does not sign yet).
        """
        if not self._for_us(msg):
            return []
        if self.commander.status.armed:
            return self.text(M.MAV_SEVERITY_WARNING, "Refusing signing setup while armed")
        if self.on_setup_signing is None:
            return self.text(M.MAV_SEVERITY_WARNING, "Signing setup not available on this link")
        key = bytes(msg.secret_key)
        if not any(key) and msg.initial_timestamp == 0:
            self.on_setup_signing(None, 0)
            return self.text(M.MAV_SEVERITY_INFO, "Signing disabled")
        self.on_setup_signing(key, int(msg.initial_timestamp))
        return self.text(M.MAV_SEVERITY_INFO, "Signing key installed")

    def _set_mode_msg(self, msg, t_s: float, wall_s: float) -> list:
        """SET_MODE, answered with a COMMAND_ACK whose command is SET_MODE's message id, as ArduPilot."""
        if msg.target_system not in (0, self.cfg.system_id):
            return []
        if not msg.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            result = M.MAV_RESULT_UNSUPPORTED
        else:
            ok = self.commander.request(SetModeRequest(msg.custom_mode)).ok
            result = M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_FAILED
        return [M.MAVLink_command_ack_message(M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0,
                                              msg.get_srcSystem(), msg.get_srcComponent())]

    def _timesync(self, msg, t_s: float, wall_s: float) -> list:
        """TIMESYNC request (tc1 = 0) -> the same ts1 with our clock in tc1 (ns of flight time since boot).

        The vehicle's clock is the one its telemetry timestamps use (simulated
        time), so a GCS that estimates the offset from TIMESYNC can line
        ``time_boot_ms`` up with its own clock."""
        if msg.tc1 != 0:
            return []  # an answer to someone else's request
        boot = self.messages.boot_t_s if self.messages.boot_t_s is not None else t_s
        return [M.MAVLink_timesync_message(int(round((t_s - boot) * 1e9)), msg.ts1)]

    def mission_set_current(self, seq: int) -> list:
        """MISSION_SET_CURRENT -> MISSION_CURRENT of the item that is current now (0 restarts at 1)."""
        if not self.commander.request(SetCurrent(seq)).ok:
            return []
        self._sync_server()
        return [self.messages.mission_current()]

    def here(self) -> np.ndarray | None:
        """Where the vehicle is (None before its estimate converged)."""
        snap = self.snapshot
        if snap is None or not snap.estimate.converged:
            return None
        return np.array(snap.estimate.position_m, dtype=float)

    def _guided_item(self, msg) -> list:
        """A MISSION_ITEM(_INT) with current = 2: QGC's and MAVProxy's "fly to here" in GUIDED.

        Answered with MISSION_ACK ACCEPTED, or ERROR when refused (ArduCopter's
        ``handle_guided_request``); it never touches the stored mission."""
        item = MissionItem.from_msg(msg)
        ok = False
        if item.command == M.MAV_CMD_NAV_WAYPOINT and item.mission_type == M.MAV_MISSION_TYPE_MISSION:
            pos = global_enu(self.origin, item.frame, item.x, item.y, item.z)
            ok = pos is not None and self.commander.request(GuidedRequest(GuidedTarget(position_m=pos))).ok
        result = M.MAV_MISSION_ACCEPTED if ok else M.MAV_MISSION_ERROR
        return [M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(), result,
                                              M.MAV_MISSION_TYPE_MISSION)]

    def poll(self, wall_s: float) -> list:
        """Wall-clock timers (mission upload re-requests)."""
        return self.mission_server.poll(wall_s)

    def _for_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.cfg.system_id)
                and getattr(msg, "target_component", 0) in (0, self.cfg.component_id))

    def _command(self, msg, t_s: float, wall_s: float) -> list:
        if msg.target_system not in (0, self.cfg.system_id) or msg.target_component not in (
            0, self.cfg.component_id
        ):
            return []
        handler = COMMANDS.get(msg.command)
        if handler is None:
            return [command_ack(msg, M.MAV_RESULT_UNSUPPORTED)]
        result, extra = handler(self, params(msg), location(msg))
        return [command_ack(msg, result), *extra]

    # -- mission storage --------------------------------------------------------

    def _mission_changed(self, items) -> None:
        self.commander.request(LoadMission(tuple(items)))

    def _mission_edited(self, items, first: int, last: int) -> None:
        """A partial write landed: the mission is edited in place, a flying mission goes on."""
        self.commander.request(EditMission(tuple(items), first, last))

    def _set_current(self, seq: int) -> None:
        self.commander.request(SetCurrent(seq))
        self.mission_server.mission_state = self.commander.status.mission.state

    def _sync_server(self) -> None:
        s = self.mission_server
        ms = self.commander.status.mission
        s.current_seq = max(ms.seq, 1 if ms.valid else 0)
        s.mission_state = ms.state

    # -- output -----------------------------------------------------------------

    def text(self, severity: int, text: str) -> list:
        """STATUSTEXT for ``text`` (chunked when over 50 bytes), logged for the console."""
        self.statustext_log.append((severity, text))
        return self._texts.messages(severity, text)

    def notices(self, notices: Iterable[Notice], snap: Snapshot | None = None) -> list:
        """Commander/executor notices -> STATUSTEXT, MISSION_ITEM_REACHED, MISSION_CURRENT.

        A parcel release is announced in the words of :mod:`protocol.vehicle_texts` with
        where it happened, after a GLOBAL_POSITION_INT of that instant (``snap``: the
        vehicle's state as the notices were raised; None: the latest tick's)."""
        out: list = []
        for n in notices:
            if isinstance(n, StatusText):
                out += self.text(n.severity, n.text)
            elif isinstance(n, ItemReached):
                out.append(M.MAVLink_mission_item_reached_message(n.seq))
            elif isinstance(n, CurrentChanged):
                out.append(self.messages.mission_current())
            elif isinstance(n, ParcelReleased):
                out += self._released(n, snap or self.snapshot)
            # LandedAndDisarm carries no message of its own (the commander's StatusText does).
        return out

    def _released(self, n: ParcelReleased, snap: Snapshot | None) -> list:
        g = self.origin.to_geodetic(n.position_m)
        text = parcel_released_text(n.count, n.seq, g.lat_deg, g.lon_deg, g.alt_m)
        out = []
        if snap is not None:
            out.append(self.messages.global_position_int(snap))
            t = snap.t_s
            self._repeats += [(t + k * RELEASE_REPEAT_S, text) for k in range(1, RELEASE_REPEATS + 1)]
        return out + self.text(M.MAV_SEVERITY_INFO, text)

    def _repeats_due(self, t_s: float) -> list:
        """The release texts said again now (not logged again: the console shows each release once)."""
        due = [text for at, text in self._repeats if at <= t_s]
        if not due:
            return []
        self._repeats = [(at, text) for at, text in self._repeats if at > t_s]
        return [m for text in due for m in self._texts.messages(M.MAV_SEVERITY_INFO, text)]

    def one_message(self, mid: int) -> list:
        """One message by id, now (REQUEST_MESSAGE, a change sent at once); [] for one we do not build."""
        if mid == M.MAVLINK_MSG_ID_HEARTBEAT:
            return [self.heartbeat().to_msg()]
        build = self.messages.by_id.get(mid)
        if build is None:
            return []
        snap = self.snapshot
        if snap is None and mid not in (M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, M.MAVLINK_MSG_ID_HOME_POSITION,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT):
            return []
        return [build(snap)]

    def tick(self, snap: Snapshot, wall_s: float) -> list:
        """Streams due now (simulated interval and wall cap), plus queued commander notices."""
        self.snapshot = snap
        self.messages.seen(snap)
        out = self.notices(self.commander.take_notices())
        if self._repeats:
            out += self._repeats_due(snap.t_s)
        st = self.commander.status
        ms = st.mission
        streams = self.streams
        key = (ms.seq, ms.state, int(st.mode == Mode.AUTO))
        if key != self._last_mission_key:
            self._last_mission_key = key
            out.append(self.messages.mission_current())
            streams.sent(M.MAVLINK_MSG_ID_MISSION_CURRENT, snap.t_s, wall_s)
        # A change of arming, mode, state or landed state is sent at once (HEARTBEAT, and
        # EXTENDED_SYS_STATE when streamed): thinned streams would otherwise skip a short
        # flight's take-off and touchdown, which a ground station reads from them.
        state = (st.armed, st.mode, st.system_status, st.landed_state)
        changed = state != self._last_state_key
        self._last_state_key = state
        if streams.heartbeat_due(snap.t_s, wall_s, changed):
            out.append(self.heartbeat().to_msg())
        ess = M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
        iv = streams.interval_s(ess)
        if changed and iv is not None and iv != float("inf"):
            streams.sent(ess, snap.t_s, wall_s)
            out += self.one_message(ess)
        if snap.estimate.converged:
            streams.position_known()
        for mid in streams.due(snap.t_s, wall_s):
            out += self.one_message(mid)
        return out


__all__ = ["NodeConfig", "Snapshot", "VehicleNode"]
