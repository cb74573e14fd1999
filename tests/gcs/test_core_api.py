"""The ground-station core through its front door: plan, fly a delivery, and watch the event bus.

Real sitl processes (their own MAVLink system ids), real UDP; the library calls a fleet
flier or a web server make, no CLI in between.
"""

from __future__ import annotations

import io
import threading

import pytest

from gcs.events import (
    EventBus,
    Failsafe,
    LegProgress,
    Notice,
    ParcelReleased,
    PlanReady,
    SortieDone,
    SortieStarted,
    UploadProgress,
    VehicleState,
)
from gcs.flight.delivery import FlyOptions, fly_delivery, scenario_ref
from gcs.flight.fly import LinkConfig, StatusPrinter
from gcs.logs.replay import replay_log
from gcs.mission.delivery_plan import (
    CityOptions,
    DeliveryPlanError,
    PlanOptions,
    WindOptions,
    apply_wind,
    load_city,
    plan_delivery,
)

from .conftest import FIVE_BALCONIES, running_sitl

SITL_ARGS = ("--wait-gcs", "--telemetry-wall-hz", "100")


def _fly(scenario, sorties, port: int, bus: EventBus, out) -> object:
    link = LinkConfig(f"udpout:127.0.0.1:{port}", heartbeat_timeout_s=30.0)
    return fly_delivery(scenario, sorties, link, bus, FlyOptions(out, scenario_ref(FIVE_BALCONIES), 300.0))


def test_plan_delivery_takes_typed_options_and_publishes_the_plan():
    bus, got = EventBus(), []
    bus.subscribe(got.append)
    scenario = load_city(CityOptions(str(FIVE_BALCONIES), targets=2))
    sorties = plan_delivery(scenario, PlanOptions(seed=3, candidates=1), bus=bus)
    assert [t.name for s in sorties for t in s.targets] == [t.name for t in scenario.targets]
    (plan,) = got
    assert isinstance(plan, PlanReady) and plan.vehicle_id == 0 and list(plan.sorties) == sorties
    with pytest.raises(DeliveryPlanError, match="only 5 balconies"):
        load_city(CityOptions(str(FIVE_BALCONIES), targets=6))
    with pytest.raises(DeliveryPlanError, match="--wind-speed"):
        apply_wind(scenario, WindOptions(speed_mps=-1.0))
    assert apply_wind(scenario, WindOptions(speed_mps=4.0)).wind.speed_mps == 4.0


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_flying_a_delivery_publishes_state_progress_and_a_release_per_balcony(tmp_path):
    scenario = load_city(CityOptions(str(FIVE_BALCONIES)))
    sorties = plan_delivery(scenario, PlanOptions(seed=1, candidates=1))
    bus, got = EventBus(), []
    bus.subscribe(got.append)
    terminal = io.StringIO()
    bus.subscribe(StatusPrinter(terminal, every_s=0.0).on_event)  # the status line is a subscriber
    with running_sitl(tmp_path / "sitl.log", "--sysid", "7", *SITL_ARGS, speedup="max") as sitl:
        result = _fly(scenario, sorties, sitl.port, bus, tmp_path)
    assert not bus.errors
    lines = terminal.getvalue().splitlines()
    assert any(ln.startswith("upload ") for ln in lines)
    legs_text = f"/{len(sorties[0].mission.legs)} "
    assert any(ln.startswith("leg ") and legs_text in ln and "ARMED" in ln for ln in lines), lines
    assert result.success and result.error is None, result.text
    assert {e.vehicle_id for e in got} == {7}  # every event names the vehicle by its sysid
    states = [e for e in got if isinstance(e, VehicleState)]
    assert len(states) >= 2 and any(s.armed and s.position_m is not None for s in states)
    # at the state rate (STATE_EVERY_S, 20 Hz wall: the live map's), plus the touchdown's and the
    # last one, not per message
    from gcs.flight.monitor import STATE_EVERY_S

    span_s = states[-1].wall_s - states[0].wall_s
    assert len(states) <= span_s / STATE_EVERY_S + 3 * len(sorties), (len(states), span_s)
    assert all(s.legs == len(sorties[0].mission.legs) for s in states if s.sortie == 1)
    assert [type(e) for e in got if isinstance(e, SortieStarted | SortieDone)] == \
        [SortieStarted, SortieDone] * len(sorties)
    assert any(isinstance(e, UploadProgress) and e.sent == e.total for e in got)
    assert any(isinstance(e, Notice) and e.text == "armed" for e in got)
    legs = [e.leg_index for e in got if isinstance(e, LegProgress) and e.sortie == 1]
    assert legs == sorted(legs) and len(legs) >= 2
    # one release per balcony, each where the report (built after the flight) says it was
    released = [e for e in got if isinstance(e, ParcelReleased)]
    delivered = {leg.name.split("->")[-1]: leg for r in result.reports for leg in r.legs if leg.delivered}
    assert sorted(e.target for e in released) == sorted(delivered) == sorted(t.name for t in scenario.targets)
    for e in released:
        assert e.delivered and e.offset_m == pytest.approx(delivered[e.target].release_error_m, abs=1e-3)
    done = [e for e in got if isinstance(e, SortieDone)]
    assert all(e.success for e in done) and sum(e.parcels_delivered for e in done) == 5
    assert all(e.report_path and (tmp_path / e.report_path).is_file() for e in done)
    # a replay of each sortie's tlog publishes the same releases again (a web page can show a log)
    again = EventBus()
    replayed: list = []
    again.subscribe(replayed.append)
    for s in result.sorties:
        replay_log(s.files["tlog"], bus=again)
    assert [(e.vehicle_id, e.target, e.offset_m) for e in replayed if isinstance(e, ParcelReleased)] == \
        [(e.vehicle_id, e.target, e.offset_m) for e in released]
    assert any(isinstance(e, VehicleState) and e.vehicle_id == 7 and e.armed for e in replayed)


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_two_vehicles_fly_at_once_on_one_bus_and_their_events_stay_apart(tmp_path):
    """What a fleet flier does: one GroundStation (fly_delivery) per vehicle, one bus for all."""
    scenario = load_city(CityOptions(str(FIVE_BALCONIES), targets=1))
    sorties = plan_delivery(scenario, PlanOptions(seed=1, candidates=1))
    bus, got = EventBus(), []
    bus.subscribe(got.append)
    results: dict[int, object] = {}
    with running_sitl(tmp_path / "a.log", "--sysid", "11", *SITL_ARGS, speedup="max") as a, \
            running_sitl(tmp_path / "b.log", "--sysid", "12", *SITL_ARGS, speedup="max") as b:
        def fly(vid: int, port: int) -> None:
            out = tmp_path / f"v{vid}"
            results[vid] = _fly(scenario, sorties, port, bus, out)

        threads = [threading.Thread(target=fly, args=(vid, s.port)) for vid, s in ((11, a), (12, b))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(200)
    assert set(results) == {11, 12} and all(r.success for r in results.values())
    for vid in (11, 12):
        mine = [e for e in got if e.vehicle_id == vid]
        assert any(isinstance(e, VehicleState) for e in mine)
        assert [e.target for e in mine if isinstance(e, ParcelReleased)] == ["G1"]
        assert sum(isinstance(e, SortieDone) and e.success for e in mine) == 1


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_battery_failsafe_is_published_and_ends_the_delivery(tmp_path):
    """A pack that boots just above the reserve: the vehicle's failsafe reaches the bus, the sortie fails."""
    scenario = load_city(CityOptions(str(FIVE_BALCONIES), targets=2))
    sorties = plan_delivery(scenario, PlanOptions(seed=1, candidates=1))
    bus, got = EventBus(), []
    bus.subscribe(got.append)
    pct = f"{scenario.limits.battery_reserve_pct + 0.5:g}"
    with running_sitl(tmp_path / "sitl.log", "--sysid", "5", "--battery-pct", pct, *SITL_ARGS,
                      speedup="max") as sitl:
        result = _fly(scenario, sorties, sitl.port, bus, tmp_path)
    failsafes = [e for e in got if isinstance(e, Failsafe)]
    assert failsafes and failsafes[0].vehicle_id == 5 and "battery" in failsafes[0].reason.lower()
    assert not result.success and len(result.sorties) == 1
    (done,) = [e for e in got if isinstance(e, SortieDone)]
    assert not done.success and done.parcels_delivered < len(sorties[0].targets)


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_later_sortie_publishes_its_own_release_live_and_in_replay(tmp_path):
    """Sortie 2's log opens with the vehicle still reporting sortie 1's finished mission (a higher
    MISSION_CURRENT seq, state complete) until the new upload is accepted: neither the live monitor
    nor a replay may take that for sortie 2's parcel released (where the vehicle stood, on the truck)."""
    heavy = tmp_path / "heavy.toml"  # 0.1 kg parcels to three balconies: 0.2 kg a flight -> two sorties
    heavy.write_text(FIVE_BALCONIES.read_text().replace("default_kg = 0.04", "default_kg = 0.1"))
    scenario = load_city(CityOptions(str(heavy), targets=3))
    sorties = plan_delivery(scenario, PlanOptions(seed=1, candidates=1))
    assert [len(s.targets) for s in sorties] == [2, 1]
    bus, got = EventBus(), []
    bus.subscribe(got.append)
    with running_sitl(tmp_path / "sitl.log", *SITL_ARGS, scenario=heavy, speedup="max") as sitl:
        link = LinkConfig(f"udpout:127.0.0.1:{sitl.port}", heartbeat_timeout_s=30.0)
        result = fly_delivery(scenario, sorties, link, bus, FlyOptions(tmp_path, scenario_ref(heavy), 300.0))
    assert result.success and len(result.sorties) == 2
    released = [(e.target, e.delivered, round(e.offset_m, 3)) for e in got if isinstance(e, ParcelReleased)]
    delivered = [(leg.name.split("->")[-1], True, round(leg.release_error_m, 3))
                 for r in result.reports for leg in r.legs if leg.delivered]
    assert released == delivered and [t for t, _, _ in released] == [t.name for t in scenario.targets]
    for s in result.sorties:  # each sortie's log replayed on its own: that sortie's releases, no others
        again, replayed = EventBus(), []
        again.subscribe(replayed.append)
        replay_log(s.files["tlog"], scenario_path=heavy, bus=again)
        mine = [(leg.name.split("->")[-1], True, round(leg.release_error_m, 3))
                for leg in s.report.legs if leg.delivered]
        assert [(e.target, e.delivered, round(e.offset_m, 3)) for e in replayed
                if isinstance(e, ParcelReleased)] == mine, s.sortie
