"""The event bus: fan-out, a broken subscriber does not stop the publisher, slow readers see the newest."""

from gcs.events import Alert, EventBus, LatestQueue, ParcelReleased, VehicleState


def _state(vid: int, t: float) -> VehicleState:
    return VehicleState(vid, t_s=t, position_m=(t, 0.0, 10.0), velocity_mps=None, heading_deg=None,
                        mode="AUTO", armed=True, battery_pct=90, leg_index=0, leg_name="S->G1", to_go_m=None)


def test_every_subscriber_gets_every_event_and_a_raising_one_is_recorded():
    bus, got = EventBus(), []

    def broken(e):
        raise ValueError("subscriber bug")

    bus.subscribe(broken)
    unsubscribe = bus.subscribe(got.append)
    bus.publish(Alert(1, text="hello"))
    unsubscribe()
    bus.publish(Alert(1, text="after"))
    assert [e.text for e in got] == ["hello"]
    assert len(bus.errors) == 2 and isinstance(bus.errors[0][1], ValueError)


def test_latest_queue_keeps_the_newest_state_per_vehicle_and_bounds_the_rest():
    q = LatestQueue(max_events=3)
    for t in range(100):
        q(_state(1, float(t)))
        q(_state(2, float(t) + 0.5))
    for i in range(5):
        q(ParcelReleased(1, t_s=float(i), target=f"G{i}", position_m=None, offset_m=None, delivered=True))
    states, events = q.take(0.0)
    assert sorted((s.vehicle_id, s.t_s) for s in states) == [(1, 99.0), (2, 99.5)]
    assert [e.target for e in events] == ["G2", "G3", "G4"] and q.dropped == 2
    assert q.take(0.0) == ([], [])
    assert events[0].kind == "parcel_released" and states[0].kind == "vehicle_state"
