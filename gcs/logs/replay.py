"""``gcs replay``: the delivery report and map from a tlog alone, and re-streaming it.

The log holds everything the report needs: the uploaded (and read-back)
MISSION_ITEM_INTs are in it because every sent packet is logged; the mission
is rebuilt from what the ground station sent (with the parcel masses in the
DO_GRIPPERs' param3, which ArduCopter does not keep), and the vehicle's
read-back is only checked against it (``Replay.readback``); the
telemetry is every received packet, and the GCS's first STATUSTEXT names the
scenario file (for the buildings). A damaged log is used up to the damage
and the report says where it stopped.

``--stream ADDR --rate X`` sends the vehicle's packets again, byte for byte,
paced by the log's timestamps divided by X, so another ground station
(MAVProxy ``--master udpin:ADDR``, QGC) can watch the flight again.
"""

from __future__ import annotations

import re
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from gcs.events import EventBus
from gcs.logs.report import DeliveryReport, FlightRecorder, build_report
from gcs.logs.tlog import TlogReadResult, read_tlog
from gcs.mission.readback import ReadbackResult, compare_readback
from missions import MISSIONS_DIR
from protocol.flight_model import FlightModel
from protocol.link import parse_address
from protocol.obstacles import ObstacleSet
from protocol.scenario import Scenario, ScenarioError, load_scenario


class ReplayError(ValueError):
    """The log cannot be replayed; the message says what is missing."""


@dataclass(frozen=True)
class Replay:
    log: TlogReadResult
    recorder: FlightRecorder
    mission: object
    scenario: Scenario | None
    report: DeliveryReport
    readback: ReadbackResult | None = None
    """The vehicle's read-back checked against the plan (None: no read-back in the log)."""


def replay_log(path: str | Path, scenario_path: str | Path | None = None,
               signing_key: bytes | None = None, bus: EventBus | None = None) -> Replay:
    """The report of a logged flight; ``signing_key`` also verifies every signed record.

    With ``bus``, the flight's events are published again as the monitor published them
    live (``LegProgress``, ``ParcelReleased``, ``Failsafe``, ``Alert``, and a ``VehicleState``
    every 0.2 s of the vehicle's clock), in the log's order, as fast as they are read."""
    path = Path(path)
    log = read_tlog(path, signing_key)
    if not log.messages:
        raise ReplayError(f"{path}: no MAVLink messages in the log ({log.summary()})")
    # First pass: the scenario named in the log (or given) for the geodetic origin.
    pre = FlightRecorder()
    for m in log.messages:
        pre.add(m)
        if pre.scenario_path is not None:
            break
    name = scenario_path or pre.scenario_path
    if name is None:
        raise ReplayError(f"{path}: the log does not name its scenario; give --scenario FILE")
    # As written (relative to the cwd of the flight), next to the log, relative to the
    # project (the flight ran there), or a reference scenario.
    missions_dir = MISSIONS_DIR
    candidates = [Path(name), path.parent / name, path.parent / Path(name).name,
                  missions_dir.parent / name, missions_dir / Path(name).name]
    scen_file = next((c for c in candidates if c.is_file()), None)
    if scen_file is None:
        raise ReplayError(f"{path}: scenario {name} named in the log not found; give --scenario FILE")
    try:
        scenario = load_scenario(scen_file)
    except ScenarioError as e:
        raise ReplayError(str(e)) from None
    rec = FlightRecorder(origin=scenario.home)
    for m in log.messages:
        rec.add(m)
    names = {tuple(float(v) for v in t.position_m): t.name for t in scenario.targets}
    mission = rec.mission(target_names=names)
    if mission is None:
        raise ReplayError(f"{path}: no complete mission upload in the log "
                          f"({log.summary()}); cannot rebuild the planned route")
    where = f"{path}: {log.summary()}"
    sortie = re.match(r"sortie(\d+)_", Path(path).name)  # gcs fly/demo name each sortie's log so
    if bus is not None:
        _publish_events(log, scenario, mission, rec.vehicle_sysid or 0, bus,
                        int(sortie.group(1)) if sortie else 1)
    report = build_report(rec, mission, ObstacleSet(scenario.obstacles), scenario.limits,
                          energy=FlightModel.for_scenario(scenario), scenario=scenario.name, log=where,
                          sortie=int(sortie.group(1)) if sortie else None,
                          wind_forecast=scenario.wind.describe())
    check = (compare_readback(rec.items, rec.readback_items)
             if rec.readback_items is not None and rec.items is not None else None)
    return Replay(log, rec, mission, scenario, report, check)


def _publish_events(log: TlogReadResult, scenario: Scenario, mission, vehicle_id: int, bus: EventBus,
                    sortie: int) -> None:
    """The live monitor's events from the log's messages (the link never goes quiet here)."""
    from gcs.flight.monitor import STATUS_EVERY_S, SortieWatcher

    rec = FlightRecorder(origin=scenario.home)
    watch = SortieWatcher(bus, mission, vehicle_id, sortie, last_rx_wall=time.monotonic)
    next_state_t = 0.0
    for m in log.messages:
        rec.add(m)
        tick = rec.t_s >= next_state_t
        if tick:
            next_state_t = rec.t_s + STATUS_EVERY_S
        watch(rec, tick)
    watch.finish(rec)


def stream_log(log: TlogReadResult, address: str, rate: float, vehicle_sysid: int | None = None,
               on_progress: Callable[[int, int], None] | None = None) -> int:
    """Re-send the vehicle's packets to ``udpout:HOST:PORT`` (or ``HOST:PORT``) at ``rate`` x."""
    host, port = parse_udp_address(address)
    msgs = [m for m in log.messages
            if vehicle_sysid is None or m.get_srcSystem() == vehicle_sysid]
    if not msgs:
        return 0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        t0_log = msgs[0]._timestamp
        t0 = time.monotonic()
        for i, m in enumerate(msgs):
            due = t0 + (m._timestamp - t0_log) / rate
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            sock.sendto(bytes(m.get_msgbuf()), (host, port))
            if on_progress is not None and (i % 200 == 0 or i == len(msgs) - 1):
                on_progress(i + 1, len(msgs))
    finally:
        sock.close()
    return len(msgs)


def parse_udp_address(address: str) -> tuple[str, int]:
    """``udpout:HOST:PORT`` -> (host, port) (protocol.link.parse_address; ValueError names it)."""
    a = parse_address(address, kinds=("udpout",), resolve=True)
    return a.host, a.port
