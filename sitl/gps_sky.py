"""``sitl gps-sky SCENARIO``: the shaded GPS in a street canyon of a city against an open square.

Three places are chosen on a 5 m grid at 2 m above the ground: the *open
square* (the point farthest from every building); among the street points
(3-6 m from the nearest wall, i.e. streets about 6-12 m wide) ranked by the
mean roof height of the buildings within 30 m, the *typical street* (the
median) and the *street canyon* (the tallest). At each the
receiver of :class:`sitl.sensors.SensorSuite` with the city's sky
(:mod:`sitl.gnss`) stands still for ``--duration`` simulated seconds at
10 Hz; printed: satellites above the mask and in view, HDOP (mean), fix
availability, and the horizontal error of the fixes (RMS, 95 %), with
``uptime`` (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys

import numpy as np

from protocol.obstacle_types import BuildingMesh
from protocol.scenario import ScenarioError, load_scenario
from sitl.gnss import CitySky
from sitl.sensors import SensorSuite
from sitl.state import VehicleState


def _still(position_m) -> VehicleState:
    """A receiver standing still at ``position_m`` (level, at rest)."""
    return VehicleState(0.0, np.asarray(position_m, dtype=float), np.zeros(3), np.array([1.0, 0, 0, 0]),
                        np.zeros(3), np.zeros(4), np.array([0.0, 0.0, 9.80665]))


def pick_places(scenario, grid_m: float = 5.0, height_m: float = 2.0) -> dict[str, tuple]:
    """(x, y, z) of the open square and of the street canyon (module docstring)."""
    oset = scenario.obstacle_set(include_truck_pad=False)
    buildings = [o for o in scenario.obstacles if isinstance(o, BuildingMesh)]
    if not buildings:
        raise ScenarioError(f"{scenario.source}: no [city] buildings to shade the sky")
    centres = np.array([b.vertices_m.mean(axis=0)[:2] for b in buildings])
    tops = np.array([b.vertices_m[:, 2].max() for b in buildings])
    lo = centres.min(axis=0)
    hi = centres.max(axis=0)
    best_open = (-1.0, None)
    streets: list[tuple[float, tuple]] = []
    for x in np.arange(lo[0], hi[0], grid_m):
        for y in np.arange(lo[1], hi[1], grid_m):
            p = (float(x), float(y), height_m)
            if oset.building_containing(p) >= 0:
                continue
            _, c = oset.nearest(p)
            if c > best_open[0]:
                best_open = (c, p)
            if 3.0 <= c <= 6.0:
                near = np.hypot(*(centres - [x, y]).T) <= 30.0
                if near.any():
                    streets.append((float(tops[near].mean()), p))
    if not streets:
        raise ScenarioError(f"{scenario.source}: no street 6-12 m wide found")
    streets.sort()
    return {"open square": best_open[1], "typical street": streets[len(streets) // 2][1],
            "street canyon": streets[-1][1]}


def measure(scenario, position_m, duration_s: float, seed: int = 1) -> dict:
    """Stand a shaded receiver at ``position_m`` for ``duration_s``; fix statistics."""
    home = scenario.home
    sky = CitySky(scenario.obstacle_set(include_truck_pad=False), home.lat_deg, home.lon_deg)
    sensors = SensorSuite(seed=seed, sky=sky)
    state = _still(position_m)
    err, hdops, in_view, above, fixes, n = [], [], [], [], 0, 0
    t = 0.0
    while t <= duration_s:
        for s in sensors.sample(state, t):
            if not hasattr(s, "fix_type"):
                continue
            n += 1
            v = sensors.sky_view
            in_view.append(v.in_view)
            above.append(v.above_mask)
            if s.fix_type >= 3:
                fixes += 1
                hdops.append(v.hdop)
                err.append(float(np.hypot(*(s.position_m[:2] - state.position_m[:2]))))
        t += 0.1
    e = np.array(err)
    return {"position_m": list(position_m), "fixes": n, "fix_availability": fixes / max(n, 1),
            "satellites_above_mask": float(np.mean(above)), "satellites_in_view": float(np.mean(in_view)),
            "hdop_mean": float(np.mean(hdops)) if hdops else math.inf,
            "horizontal_error_rms_m": float(np.sqrt(np.mean(e**2))) if len(e) else math.nan,
            "horizontal_error_95_m": float(np.percentile(e, 95)) if len(e) else math.nan,
            "sky_computations": sky.computations}


def _num(v: float, width: int) -> str:
    """A figure, or '-' where there was no fix to measure it on."""
    return f"{v:>{width}.2f}" if math.isfinite(v) else f"{'-':>{width}}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sitl gps-sky", description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="a scenario with [city] buildings (gcs city import)")
    ap.add_argument("--duration", type=float, default=600.0, help="simulated seconds per place (default 600)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        sc = load_scenario(args.scenario)
        places = pick_places(sc)
    except ScenarioError as e:
        print(f"sitl gps-sky: {e}", file=sys.stderr)
        return 2
    rows = {name: measure(sc, p, args.duration) for name, p in places.items()}
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    if args.json:
        print(json.dumps({"rows": rows, "uptime": uptime}, indent=2))
        return 0
    print(f"{sc.name}: a still receiver 2 m above the ground, {args.duration:g} s at 10 Hz")
    print(f"{'place':<15} {'position m':<20} {'above':>5} {'in view':>7} {'HDOP':>5} {'fix %':>6} "
          f"{'err rms m':>9} {'err 95% m':>9}")
    for name, r in rows.items():
        pos = "(" + ", ".join(f"{v:.0f}" for v in r["position_m"]) + ")"
        print(f"{name:<15} {pos:<20} {r['satellites_above_mask']:>5.1f} {r['satellites_in_view']:>7.1f} "
              f"{_num(r['hdop_mean'], 5)} {100 * r['fix_availability']:>6.1f} "
              f"{_num(r['horizontal_error_rms_m'], 9)} {_num(r['horizontal_error_95_m'], 9)}")
    print(f"uptime: {uptime}")
    return 0
