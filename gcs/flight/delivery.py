"""Fly a delivery: every sortie in turn from the truck, with the pack swap between them.

The use case behind ``gcs fly`` and ``gcs demo`` (and, with one :class:`EventBus` shared
by several callers, each with its own vehicle, a fleet): :func:`fly_sortie` connects
to one vehicle, [swaps the pack], uploads, arms and flies one sortie to touchdown,
builds its report and writes its tlog/report/map; :func:`fly_delivery` flies the
sorties in order and writes the delivery's summary. Both publish on the bus:

* :class:`~gcs.events.Notice` - what the ground station does (vehicle found, uploading,
  armed, pack swapped ...), the lines ``gcs fly`` prints on stderr;
* :class:`~gcs.events.SortieStarted` once the vehicle answered, before the upload;
  :class:`~gcs.events.UploadProgress` during it;
* while flying (:class:`~gcs.flight.monitor.SortieWatcher`): ``VehicleState`` at the
  status rate (5 Hz wall), ``LegProgress``, ``ParcelReleased``, ``Failsafe``, ``Alert``,
  ``LinkLost`` / ``LinkBack``;
* :class:`~gcs.events.SortieDone` with the report's verdict and path.

Every event carries the vehicle's MAVLink system id (0 before it answered).

Between sorties the vehicle is on the truck, disarmed: the crew swaps the pack
(``MAV_CMD_BATTERY_RESET`` to 100 % tells the vehicle's battery monitor, as after
a swap on ArduPilot) and loads the next parcels, then the next mission is
uploaded and flown. One sortie writes ``flight.tlog``, ``report.*`` and
``map.png``; several write them per sortie (``sortieN_*``) plus a summary
``report.json`` / ``report.txt`` with a row per sortie.
"""

from __future__ import annotations

import concurrent.futures
import json
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.events import EventBus, Notice, SortieDone, SortieStarted, UploadProgress
from gcs.flight.fly import (
    FlightOutcome,
    GroundStation,
    LinkConfig,
    StopRequested,
    VehicleError,
    fly_mission,
    vehicle_lines,
    write_flight_outputs,
)
from gcs.flight.monitor import SortieWatcher
from gcs.logs.report import (
    SCENARIO_TEXT_PREFIX,
    DeliveryReport,
    FlightRecorder,
    build_report,
    format_report,
    format_sorties,
    sorties_summary,
)

DeferMap = Callable[[Callable[[], object]], None]


def scenario_ref(path: str | Path) -> str:
    """How the log names the scenario: the shortest of the given and the cwd-relative path."""
    p = Path(path)
    try:
        rel = str(p.resolve().relative_to(Path.cwd()))
    except ValueError:
        rel = str(p)
    room = 50 - len(SCENARIO_TEXT_PREFIX)  # STATUSTEXT carries 50 characters
    best = min((str(p), rel), key=len)
    return best if len(best) <= room else p.name


@dataclass(frozen=True)
class SortieResult:
    sortie: int
    report: DeliveryReport
    files: dict[str, Path]
    """tlog, report_json, report_txt, map."""
    vehicle_id: int
    outcome: FlightOutcome | None
    """None when the link failed mid-flight (``error`` says how)."""
    error: VehicleError | None = None
    recorder: FlightRecorder | None = None
    """Everything the ground station heard of the sortie (the tlog's content, decoded)."""

    @property
    def interrupted(self) -> bool:
        return self.outcome is not None and self.outcome.interrupted

    @property
    def ended(self) -> bool:
        """The delivery cannot go on after this sortie (failed, interrupted, link lost)."""
        return self.error is not None or self.interrupted or not self.report.success


@dataclass(frozen=True)
class DeliveryResult:
    sorties: tuple[SortieResult, ...]
    planned: int
    """Sorties planned (``len(sorties)`` is fewer when one ended the delivery)."""
    summary: dict
    """The report as JSON data (one sortie's report, or the per-sortie summary)."""
    text: str
    """The report as text."""
    wall_s: float
    stopped: str | None = None
    """A stop request (Ctrl-C) ended the delivery where no vehicle was in the air (before a
    sortie took off, between sorties, while the maps were drawn): where, in words."""

    @property
    def reports(self) -> list[DeliveryReport]:
        return [s.report for s in self.sorties]

    @property
    def success(self) -> bool:
        return (len(self.sorties) == self.planned and self.error is None
                and all(s.report.success for s in self.sorties))

    @property
    def interrupted(self) -> bool:
        """A stop request ended the delivery early (a vehicle in the air was brought home)."""
        return self.stopped is not None or any(s.interrupted for s in self.sorties)

    @property
    def brought_home(self) -> bool:
        """A stop came in flight: the vehicle was sent home (RTL) and landed."""
        return any(s.interrupted for s in self.sorties)

    @property
    def error(self) -> VehicleError | None:
        return next((s.error for s in self.sorties if s.error is not None), None)

    @property
    def message(self) -> str | None:
        last = self.sorties[-1].outcome if self.sorties else None
        return last.message if last is not None else None


@dataclass(frozen=True)
class FlyOptions:
    out_dir: Path
    scenario_ref: str
    """The scenario as the tlog names it (:func:`scenario_ref` of its path)."""
    flight_timeout_s: float = 3600.0
    """Wall seconds the whole delivery may take."""


def fly_sortie(scenario, sortie, link: LinkConfig, bus: EventBus, *, out_dir: Path, scenario_ref: str,
               sorties_planned: int = 1, deadline: float | None = None,
               defer_map: DeferMap | None = None, stop: threading.Event | None = None,
               on_vehicle: Callable[[object], None] | None = None, pack_swap: bool | None = None,
               control: Callable[[GroundStation, FlightRecorder], None] | None = None) -> SortieResult:
    """Connect, [pack swap], upload, arm, fly ``sortie`` to touchdown; report and write its files.

    A vehicle that does not answer or refuses before anything flew raises
    :class:`VehicleError`; a link lost in flight is the result's ``error`` beside
    the report of what was seen. ``deadline`` is ``time.monotonic()`` by which the
    flight must end (default one hour from now). ``stop`` set before take-off raises
    :class:`~gcs.flight.fly.StopRequested` (the vehicle disarmed); in flight it brings the
    vehicle home (see :func:`~gcs.flight.fly.fly_mission`).
    """
    from protocol.flight_model import FlightModel
    from protocol.obstacles import ObstacleSet

    deadline = deadline if deadline is not None else time.monotonic() + 3600.0
    many = sorties_planned > 1
    prefix = f"sortie{sortie.index}_" if many else ""
    tlog = out_dir / f"{prefix}flight.tlog"
    rec = FlightRecorder(origin=scenario.home)
    lost: VehicleError | None = None
    outcome = None
    vid = 0

    def say(text: str) -> None:
        bus.publish(Notice(vid, text=text))

    with GroundStation(link, tlog) as gs:
        v = gs.wait_vehicle()
        vid = v.system_id
        if on_vehicle is not None:
            on_vehicle(v)
        if sortie.index == 1:
            for line in vehicle_lines(v, link.connect, link.signing is not None):
                say(line)
        gs.announce_scenario(scenario_ref)
        names = tuple(t.name for t in sortie.targets)
        bus.publish(SortieStarted(vid, sortie=sortie.index, targets=names, payload_kg=sortie.payload_kg))
        watcher = SortieWatcher(bus, sortie.mission, vid, sortie.index, last_rx_wall=lambda: gs.last_rx_wall)
        watch = watcher if control is None else _with_control(watcher, gs, control)
        try:
            if stop is not None and stop.is_set():
                raise StopRequested(f"stopped before sortie {sortie.index}: the vehicle is on the truck, "
                                    "disarmed")
            if (sortie.index > 1) if pack_swap is None else pack_swap:
                say(f"sortie {sortie.index}: pack swapped on the truck, parcels "
                    f"{' '.join(names)} loaded ({sortie.payload_kg:.2f} kg)")
                gs.command(mavlink.MAV_CMD_BATTERY_RESET, 1.0, 100.0, what="battery reset after the swap")
            elif many:
                say(f"sortie {sortie.index}: parcels {' '.join(names)} loaded ({sortie.payload_kg:.2f} kg)")
            outcome = fly_mission(
                gs, sortie.mission, rec, log=say, watch=watch,
                upload_progress=lambda i, n: bus.publish(UploadProgress(vid, sortie=sortie.index, sent=i,
                                                                        total=n)),
                flight_timeout_s=max(1.0, deadline - time.monotonic()), stop=stop)
        except VehicleError as e:
            if not rec.armed_changes:
                raise  # nothing flew: no report to give
            lost = e  # report what was seen, then the error
        finally:
            gs.finish(rec)
            watcher.finish(rec)
    report = build_report(rec, sortie.mission, ObstacleSet(scenario.obstacles), scenario.limits,
                          energy=FlightModel.for_scenario(scenario), scenario=scenario.name, log=str(tlog),
                          sortie=sortie.index if many else None, wind_forecast=scenario.wind.describe())
    files = write_flight_outputs(out_dir, report, sortie.mission, scenario, rec, prefix=prefix,
                                 defer_map=defer_map)
    files["tlog"] = tlog
    bus.publish(SortieDone(vid, sortie=sortie.index, success=report.success and lost is None,
                           parcels_delivered=report.parcels_delivered, report_path=str(files["report_txt"]),
                           message=str(lost) if lost is not None else (outcome.message if outcome else None)))
    return SortieResult(sortie.index, report, files, vid, outcome, lost, rec)


def _with_control(watcher: SortieWatcher, gs: GroundStation, control) -> Callable:
    def watch(rec: FlightRecorder, tick: bool) -> None:
        watcher(rec, tick)
        control(gs, rec)

    return watch


def fly_delivery(scenario, sorties: Sequence, link: LinkConfig, bus: EventBus, options: FlyOptions,
                 *, stop: threading.Event | None = None) -> DeliveryResult:
    """Fly ``sorties`` in order (see the module docstring); stops after a sortie that ended badly.

    Each sortie's map is drawn while the next one flies; all are drawn before this returns.
    ``stop`` (a Ctrl-C handler sets it; a web page or a dispatcher may): in flight the vehicle
    is brought home and the delivery ends; before a take-off, between sorties or while the
    maps are drawn the delivery ends there (``DeliveryResult.stopped`` says where).
    """
    t0 = time.monotonic()
    deadline = t0 + options.flight_timeout_s
    out = options.out_dir
    out.mkdir(parents=True, exist_ok=True)
    many = len(sorties) > 1
    done: list[SortieResult] = []
    stopped: str | None = None
    with concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="map") as maps:
        jobs: list[concurrent.futures.Future] = []
        for s in sorties:
            try:
                r = fly_sortie(scenario, s, link, bus, out_dir=out, scenario_ref=options.scenario_ref,
                               sorties_planned=len(sorties), deadline=deadline,
                               defer_map=lambda job: jobs.append(maps.submit(job)), stop=stop)
            except StopRequested as e:
                stopped = str(e)
                bus.publish(Notice(done[-1].vehicle_id if done else 0, text=stopped))
                break
            done.append(r)
            if r.ended:
                break
        if jobs:
            bus.publish(Notice(done[-1].vehicle_id, text="drawing the map pictures"))
        for job in jobs:
            job.result()  # a failed map is an error here, not a silent gap
    if stop is not None and stop.is_set() and stopped is None and not any(r.interrupted for r in done):
        stopped = "stopped after the last landing (the vehicle is on the truck, disarmed)"
    reports = [r.report for r in done]
    if many or not reports:
        summary = sorties_summary(reports, len(sorties))
        text = format_sorties(reports, len(sorties)) if reports else f"no sortie flown: {stopped}"
        if reports:
            (out / "report.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            (out / "report.txt").write_text(text + "\n", encoding="utf-8")
    else:
        summary = json.loads(reports[0].to_json())
        text = format_report(reports[0])
    return DeliveryResult(tuple(done), len(sorties), summary, text, time.monotonic() - t0, stopped)
