"""What a tab that opens mid-flight is sent (gcs.web.model), from real events."""

from __future__ import annotations

import json
import math

from gcs.events import (
    Alert,
    Failsafe,
    Hold,
    LegProgress,
    LinkBack,
    LinkLost,
    ParcelReleased,
    SortieDone,
    SortieStarted,
    UploadProgress,
    VehicleState,
)
from gcs.web.model import TRAIL_MAX_POINTS, LiveModel, event_json


def _state(x: float) -> VehicleState:
    return VehicleState(2, t_s=x, position_m=(x, 0.0, 50.0), velocity_mps=None, heading_deg=None, mode="RTL",
                        armed=True, battery_pct=None, leg_index=1, leg_name="G1->S", to_go_m=None)


def test_every_event_has_a_json_wire_form_without_nan():
    events = [Failsafe(1, t_s=3.0, reason="Battery failsafe"), Alert(1, text="EKF variance", severity=4),
              Hold(2, reason="separation", other_vehicle_id=1, distance_m=12.5),
              LinkLost(1, silent_s=math.nan),
              LinkBack(1, lost_for_s=2.0), SortieDone(1, sortie=2, success=False, parcels_delivered=0),
              SortieStarted(1, sortie=1, targets=("G1", "G2"), payload_kg=0.2),
              LegProgress(1, t_s=1.0, sortie=1, leg_index=0, leg_name="S->G1", seq=1), _state(1.0)]
    for e in events:
        j = json.loads(json.dumps(event_json(e), allow_nan=False))
        assert j["kind"] == e.kind and j["vehicle_id"] == e.vehicle_id
    assert event_json(events[3])["silent_s"] is None
    assert event_json(events[6])["targets"] == ["G1", "G2"]


def test_the_model_keeps_trails_balconies_and_events_for_a_new_tab():
    m = LiveModel({"balconies": [{"name": "G1"}, {"name": "G2"}]})
    m.balconies = {"G1": "pending", "G2": "pending"}
    for i in range(10):
        m.apply(_state(i * 0.04))  # 4 cm apart, 36 cm in all: under the trail's step, one point kept
    m.apply(_state(5.0))
    assert m.snapshot()["trails"]["2"] == [[0.0, 0.0, 50.0], [5.0, 0.0, 50.0]]
    m.apply(ParcelReleased(2, t_s=9.0, target="G2", position_m=None, offset_m=3.0, delivered=False))
    assert m.apply(UploadProgress(2, sortie=1, sent=3, total=9)) is None  # the terminal's business
    snap = m.snapshot()
    assert snap["balconies"] == {"G1": "pending", "G2": "refused"}
    assert [e["kind"] for e in snap["events"]] == ["parcel_released"]
    assert snap["vehicles"][0]["mode"] == "RTL"


def test_a_long_trail_keeps_its_whole_shape_within_its_bound():
    m = LiveModel()
    for i in range(TRAIL_MAX_POINTS + 10):
        m.apply(_state(float(i)))
    trail = m.trails[2]
    assert len(trail) <= TRAIL_MAX_POINTS
    assert trail[0][0] == 0.0 and trail[-1][0] == TRAIL_MAX_POINTS + 9
