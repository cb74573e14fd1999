"""Compile the vehicle's numba kernels before the sitl says it listens.

The simulation, sensor and guidance kernels are numba functions compiled on first
use (``cache=True`` keeps them on disk beside their source). Compiled lazily, a
fresh install or a changed kernel compiles mid-flight - the guidance's at the
first waypoint after the takeoff - and the process stalls for seconds of wall
time while its ground station is already flying it: long enough for the ground
station to declare the link lost (nothing heard for 5 s) and for the vehicle's
own wall-clock GCS failsafe. Seen in fleet flights from a fresh checkout: the
first vehicle held in BRAKE 0.4 s of wall after its takeoff.

So a throwaway vehicle of the same scenario and configuration (same kernels, same
argument types) first flies a short hop above its pad - takeoff to 4 m, two
waypoints 3 m apart, land - at full speed, in-process, without a link. With the
kernels cached this costs about 0.2 s; cold, it is the compile the flight would
otherwise have paid in the air. The real vehicle is built separately and starts
from its own seed, untouched.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import MissionItem
from protocol.scenario import Scenario

HOP_HEIGHT_M = 4.0
"""Height of the warm-up hop above the pad."""
HOP_M = 3.0
"""Horizontal size of the warm-up hop (within the truck's 4 m column)."""
MAX_SIM_S = 40.0
"""Simulated seconds the warm-up may fly (it lands in about 15)."""


def _item(seq: int, command: int, scenario: Scenario, east_north_m=None, z_m: float = 0.0) -> MissionItem:
    lat = lon = 0
    if east_north_m is not None:
        pad = scenario.home.home_enu_m
        lat, lon, _ = scenario.home.to_int((pad[0] + east_north_m[0], pad[1] + east_north_m[1], pad[2]))
    return MissionItem(seq, command, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, current=int(seq == 0),
                       x=lat, y=lon, z=z_m)


def _command(vehicle, command_id: int, *params: float) -> None:
    p = [*map(float, params), *[0.0] * 7][:7]
    vehicle.autopilot.handle(mavlink.MAVLink_command_long_message(1, 1, command_id, 0, *p), time.monotonic())


def warm_up(scenario: Scenario, config) -> float:
    """Fly the warm-up hop on a throwaway ``sitl.process.Vehicle(scenario, config)``; wall seconds taken."""
    from sitl.process import Vehicle

    t0 = time.monotonic()
    v = Vehicle(scenario, config)
    W = mavlink.MAV_CMD_NAV_WAYPOINT
    v.autopilot.load_mission([
        _item(0, W, scenario, (0.0, 0.0)),
        _item(1, mavlink.MAV_CMD_NAV_TAKEOFF, scenario, None, HOP_HEIGHT_M),
        _item(2, W, scenario, (HOP_M, 0.0), HOP_HEIGHT_M),
        _item(3, W, scenario, (HOP_M, HOP_M), HOP_HEIGHT_M),
        _item(4, mavlink.MAV_CMD_NAV_LAND, scenario, (0.0, 0.0)),
    ])
    while not v.autopilot.estimate.converged and v.sim.t_s < MAX_SIM_S:
        v.step(time.monotonic())
    for _ in range(20):  # one telemetry tick: what ARM is answered from
        v.step(time.monotonic())
    _command(v, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    _command(v, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3)  # AUTO
    while v.autopilot.armed and v.sim.t_s < MAX_SIM_S and not v.sim.crashed:
        v.advance(time.monotonic())
        v.take_outbox()
    return time.monotonic() - t0


def main(argv: list[str] | None = None) -> int:
    """``python -m sitl.warmup [SCENARIO]``: compile the kernels once (``make test`` and ``make demo``
    do, so parallel test workers and fleets do not each compile them on a fresh checkout)."""
    import sys

    from protocol.scenario import ScenarioError, load_scenario
    from sitl.process import VehicleConfig

    args = sys.argv[1:] if argv is None else argv
    path = args[0] if args else "missions/manhattan.toml"
    try:
        scenario = load_scenario(path)
    except (ScenarioError, OSError) as e:
        print(f"sitl.warmup: {e}", file=sys.stderr)
        return 2
    print(f"sitl kernels ready in {warm_up(scenario, VehicleConfig()):.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["main", "warm_up"]
