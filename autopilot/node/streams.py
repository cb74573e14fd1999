"""Telemetry stream scheduling: which messages are due at a tick, in simulated and in wall time.

Stream intervals are in simulated seconds (telemetry timestamps are simulated
time). A simulation faster than real time thins them in wall time, keeping
their ratios: the link carries what a vehicle flying at ``k`` times real time
would send, with ``k = max(1, telemetry_wall_cap_hz / fastest stream's rate)``,
and no stream goes above the cap. A ground station that asked for position at
10 Hz and the battery at 1 Hz of a sitl at 180x with a 100 Hz cap gets 100
position and 10 battery messages a wall second (not 100 of each), and
HEARTBEAT at 10 Hz: the link is not flooded with slow streams and a 1 Hz stream
stays at least 1 Hz of wall time.

One exception: GLOBAL_POSITION_INT never falls below ``position_floor_sim_hz`` (5 Hz) of
*simulated* time, above the cap, so the ground station's log holds the track every
0.2 s of flight at any speed-up (replays and checks from the log alone see it all).

:class:`StreamScheduler` owns every rate and the wall gate (the earliest wall
time any stream can be due, so a lockstep run that ticks thousands of times a
wall second looks at the table only when something can be due); every change
of a rate goes through :meth:`StreamScheduler.set_interval`, which reopens the
gate.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

M = mavlink

HEARTBEAT_INTERVAL_S = 1.0
"""The vehicle's HEARTBEAT period, in its own (simulated) time."""

# Streams sent unasked (MAVSDK never asks), in Hz of simulated time.
DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.2,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    M.MAVLINK_MSG_ID_WIND: 1.0,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}

# REQUEST_DATA_STREAM groups, as ArduPilot maps them.
DATA_STREAMS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_BATTERY_STATUS, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
                               M.MAVLINK_MSG_ID_SYSTEM_TIME, M.MAVLINK_MSG_ID_WIND),
}
POSITION_STREAMS = (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED)
"""Wait for the first converged estimate (ArduPilot sends no position before it)."""
DATA_STREAMS[M.MAV_DATA_STREAM_ALL] = tuple(i for v in DATA_STREAMS.values() for i in v)

# ArduCopter's groups (ArduCopter/GCS_Mavlink.cpp STREAM_*_msgs), of the messages this vehicle has:
# EXTENDED_SYS_STATE is in none of them (only SET_MESSAGE_INTERVAL turns it on).
ARDUCOPTER_DATA_STREAMS: dict[int, tuple[int, ...]] = {
    **DATA_STREAMS,
    M.MAV_DATA_STREAM_EXTRA3: tuple(i for i in DATA_STREAMS[M.MAV_DATA_STREAM_EXTRA3]
                                    if i != M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE),
}
ARDUCOPTER_DATA_STREAMS[M.MAV_DATA_STREAM_ALL] = tuple(
    i for k, v in ARDUCOPTER_DATA_STREAMS.items() if k != M.MAV_DATA_STREAM_ALL for i in v)


class StreamScheduler:
    """Every stream's interval and last send; ``due`` says what goes out at a tick."""

    def __init__(self, wall_cap_hz: float, ardupilot_fidelity: bool = False,
                 position_floor_sim_hz: float = 5.0):
        self.wall_cap_hz = wall_cap_hz
        self._floor_iv = 1.0 / position_floor_sim_hz if position_floor_sim_hz > 0 else math.inf
        """GLOBAL_POSITION_INT at least this often in simulated time, whatever the wall cap (inf: off)."""
        self._floor_due_t_s = math.inf
        """Simulated time the floor next lets GLOBAL_POSITION_INT through the wall gate."""
        self.ardupilot_fidelity = ardupilot_fidelity
        self.data_streams = ARDUCOPTER_DATA_STREAMS if ardupilot_fidelity else DATA_STREAMS
        self._intervals_s: dict[int, float] = {
            k: math.inf if ardupilot_fidelity else 1.0 / v for k, v in DEFAULT_RATES_HZ.items()}
        self._last_sent: dict[int, tuple[float, float]] = {}
        self._wall_gate = -math.inf
        """No stream is due before this wall time (all wall-capped); -inf: look at every tick."""
        self._heartbeat_at: tuple[float, float] = (-math.inf, -math.inf)
        """(simulated, wall) time of the last scheduled HEARTBEAT."""
        self._position_known = False

    # -- rates ---------------------------------------------------------------

    def _reopen(self) -> None:
        """The one place the wall gate is reset: the next tick looks at every stream again."""
        self._wall_gate = -math.inf

    def set_interval(self, mid: int, interval_s: float) -> None:
        """The one place a rate changes (inf: off)."""
        self._intervals_s[mid] = interval_s
        self._reopen()

    def interval_s(self, mid: int) -> float | None:
        """A stream's interval (inf: off; None: not a stream of this vehicle)."""
        return self._intervals_s.get(mid)

    def request_data_stream(self, stream_id: int, rate_hz: float, start: bool) -> None:
        """REQUEST_DATA_STREAM: a group of streams at one rate (or off)."""
        for mid in self.data_streams.get(stream_id, ()):
            self.set_interval(mid, 1.0 / rate_hz if start and rate_hz > 0 else math.inf)

    def set_message_interval(self, mid: int, interval_us: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL: < 0 off, 0 the default (ArduCopter's is off), else us."""
        if mid not in DEFAULT_RATES_HZ:
            return False
        if interval_us < 0:
            self.set_interval(mid, math.inf)
        elif interval_us == 0:
            default_hz = 0.0 if self.ardupilot_fidelity else DEFAULT_RATES_HZ[mid]
            self.set_interval(mid, 1.0 / default_hz if default_hz else math.inf)
        else:
            self.set_interval(mid, interval_us * 1e-6)
        return True

    def position_known(self) -> None:
        """The estimate converged: the position streams may start."""
        if not self._position_known:
            self._position_known = True
            self._reopen()

    def sent(self, mid: int, t_s: float, wall_s: float) -> None:
        """A stream's message went out of schedule (a change sent at once): its interval counts from here."""
        self._last_sent[mid] = (t_s, wall_s)

    # -- the tick ----------------------------------------------------------------

    def _speedup(self) -> float:
        """k: the wall speed-up of the link (module docstring).

        A stream asked for above the cap is only capped: it does not set k (100 Hz
        ATTITUDE would otherwise slow every other stream to its real-time rate)."""
        min_wall = 1.0 / self.wall_cap_hz
        fastest = min((iv for iv in self._intervals_s.values() if iv >= min_wall), default=math.inf)
        return max(1.0, self.wall_cap_hz * fastest) if math.isfinite(fastest) else 1.0

    def heartbeat_due(self, t_s: float, wall_s: float, state_changed: bool) -> bool:
        """HEARTBEAT at 1 Hz of the vehicle's own clock, as ArduPilot's SITL sends it (faster in wall
        time when the simulation runs faster; thinned like the streams), and at once on a change of
        arming, mode, state or landed state (a short flight's take-off and touchdown must show)."""
        min_wall = 1.0 / self.wall_cap_hz
        if state_changed or (t_s - self._heartbeat_at[0] >= HEARTBEAT_INTERVAL_S - 1e-9
                             and wall_s - self._heartbeat_at[1]
                             >= max(min_wall, HEARTBEAT_INTERVAL_S / self._speedup())):
            self._heartbeat_at = (t_s, wall_s)
            return True
        return False

    def due(self, t_s: float, wall_s: float) -> list[int]:
        """The streams due now (message ids), each marked sent."""
        if wall_s < self._wall_gate and t_s < self._floor_due_t_s:
            return []  # every stream waits for its wall cap (a fast lockstep run ticks thousands a second)
        min_wall = 1.0 / self.wall_cap_hz
        k = self._speedup()
        gate = math.inf
        out = []
        for mid, iv in self._intervals_s.items():
            if math.isinf(iv):
                if mid == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
                    self._floor_due_t_s = math.inf  # not streamed: no floor
                continue
            if mid in POSITION_STREAMS and not self._position_known:
                continue
            last = self._last_sent.get(mid)
            wall_iv = max(min_wall, iv / k)
            floored = mid == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT and math.isfinite(self._floor_iv)
            if last is not None and (t_s - last[0] < iv - 1e-9 or (
                    wall_s - last[1] < wall_iv and not (floored and t_s - last[0] >= self._floor_iv - 1e-9))):
                gate = min(gate, last[1] + wall_iv)
                continue
            # The stream's own schedule (the instant it was due), not when the tick happened to
            # come: a 10 Hz stream ticked at 25 Hz then averages 10 Hz, not 1 / 120 ms.
            nominal = t_s
            if last is not None and t_s - (last[0] + iv) < iv:
                nominal = last[0] + iv
            self._last_sent[mid] = (nominal, wall_s)
            gate = min(gate, wall_s + wall_iv)
            if floored:
                self._floor_due_t_s = nominal + max(iv, self._floor_iv)
            out.append(mid)
        self._wall_gate = gate
        return out


__all__ = ["ARDUCOPTER_DATA_STREAMS", "DATA_STREAMS", "DEFAULT_RATES_HZ", "HEARTBEAT_INTERVAL_S",
           "POSITION_STREAMS", "StreamScheduler"]
