"""Benchmark: cost of sensors + estimator per 2 ms SITL step, and estimation error on analytic flights.

    .venv/bin/python tests/estimation/bench_estimation.py [--runs 7] [--seconds 20] [--json]

The truth states are computed before timing, so only ``SensorSuite.sample`` and
the estimator (``update_*`` + ``estimate()``) are measured. Budget: ~15 us per
step for both (the whole loop must run >= 50x real time on one core).
Figures are medians over ``--runs``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from estimation_trajectories import DT_S, circle, hover, line, rms, run  # noqa: E402

from autopilot.estimator import Estimator  # noqa: E402
from autopilot.messages import BaroSample, GpsSample, ImuSample, MagSample  # noqa: E402
from sitl.sensors import SensorSuite  # noqa: E402


def step_cost_us(trajectory, seconds: float, seed: int) -> dict[str, float]:
    """CPU time per step of the sensors alone, then of the estimator fed the same samples."""
    n = int(round(seconds / DT_S))
    states = [trajectory.state(k * DT_S) for k in range(n)]
    suite = SensorSuite(seed=seed)
    clock = time.process_time  # CPU time: other processes on the machine do not count
    t0 = clock()
    per_step = [suite.sample(states[k], k * DT_S) for k in range(n)]
    t_sensors = clock() - t0
    est = Estimator()
    handlers = {
        ImuSample: est.update_imu,
        GpsSample: est.update_gps,
        BaroSample: est.update_baro,
        MagSample: est.update_mag,
    }
    t0 = clock()
    for samples in per_step:
        for s in samples:
            handlers[type(s)](s)
        est.estimate()
    t_est = clock() - t0
    return {"sensors_us": t_sensors / n * 1e6, "estimator_us": t_est / n * 1e6}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    step_cost_us(circle(), 1.0, 0)  # warm-up: numba cache load, imports
    costs = [step_cost_us(circle(), args.seconds, seed) for seed in range(args.runs)]
    sensors = statistics.median(c["sensors_us"] for c in costs)
    estimator = statistics.median(c["estimator_us"] for c in costs)
    result = {
        "step_us": {
            "sensors_plus_estimator": round(sensors + estimator, 2),
            "sensors": round(sensors, 2),
            "estimator": round(estimator, 2),
            "budget": 15.0,
        },
        "accuracy": {},
    }
    for name, traj in (("hover", hover()), ("line_10mps", line()), ("circle_8mps", circle())):
        rec, _, _ = run(traj, args.seconds, seed=1)
        w = rec.window(2.0, args.seconds)
        result["accuracy"][name] = {
            "position_rms_m": round(rms(w["position_err_m"]), 3),
            "position_max_m": round(float(w["position_err_m"].max()), 3),
            "velocity_rms_mps": round(rms(w["velocity_err_mps"]), 3),
            "attitude_rms_deg": round(math.degrees(rms(w["attitude_err_rad"])), 2),
        }
    rec, _, _ = run(circle(), 20.0, seed=2, gps_outage=(10.0, 15.0))
    lost = rec.window(10.0, 15.0)
    result["gps_loss_5s"] = {
        "position_max_m": round(float(lost["position_err_m"].max()), 3),
        "position_std_end_m": round(float(lost["position_std_m"][-1]), 3),
        "healthy_again_s": round(
            float(rec.window(15.0, 20.0)["t_s"][rec.window(15.0, 20.0)["healthy"]][0]) - 15.0, 2
        ),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    s = result["step_us"]
    print(f"CPU time per 2 ms step (median of {args.runs} x {args.seconds:g} s of circle flight)")
    print(f"  sensors + estimator  {s['sensors_plus_estimator']:6.2f} us   (budget {s['budget']:.0f} us)")
    print(f"  sensors              {s['sensors']:6.2f} us")
    print(f"  estimator            {s['estimator']:6.2f} us")
    print(f"{'flight':14s} {'pos RMS m':>10s} {'pos max m':>10s} {'vel RMS m/s':>12s} {'att RMS deg':>12s}")
    for name, a in result["accuracy"].items():
        print(
            f"{name:14s} {a['position_rms_m']:10.3f} {a['position_max_m']:10.3f} "
            f"{a['velocity_rms_mps']:12.3f} {a['attitude_rms_deg']:12.2f}"
        )
    g = result["gps_loss_5s"]
    print(
        f"GPS loss 5 s (circle): max position error {g['position_max_m']:.3f} m, "
        f"sigma at end {g['position_std_end_m']:.3f} m, healthy {g['healthy_again_s']:.2f} s after return"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
