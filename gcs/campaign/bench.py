"""``gcs bench campaign``: campaign throughput against the number of Dask workers, and repeatability.

The same flights (same seeds, same faults) are flown once per worker count
on a LocalCluster. Printed per run: wall time, flights per wall hour, CPU
seconds per flight (the flights' sitl and gcs processes), CPU use as a share
of the workers' cores, the machine's load average at start and end (other
work on the machine slows the wall figures, not the CPU ones), and the
speed-up against the first run. Every run must reproduce the first run's
deterministic per-flight figures (``gcs.campaign.matrix.DETERMINISTIC_FIELDS``);
differences are listed.

Scaling beyond one machine: flights are independent, each needs one core
for its sitl and a little for its ``gcs fly``, and sends back a few kB, so a
cluster's throughput is about (flights per core-hour) x (cores); what limits
it is per-flight start-up (two Python processes, planning) and, on a shared
``--out``, the file system that takes the tlogs.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path


def run(flights, out: Path, worker_counts, *, log=None) -> list[dict]:
    """Fly ``flights`` once per worker count; one row per run (``differences``: not repeated figures)."""
    from gcs.campaign.dask_runner import run_flights
    from gcs.campaign.matrix import DETERMINISTIC_FIELDS, summarize

    runs, first = [], None
    for w in worker_counts:
        load0 = os.getloadavg()[0]
        t0 = time.monotonic()
        results, _ = run_flights(flights, str(out / f"workers-{w}"), workers=w, progress=False)
        wall = time.monotonic() - t0
        s = summarize(results, wall)
        cpu = s["cpu_time_s"]
        row = {"workers": w, "flights": len(results), "passed": s["passed"], "wall_s": round(wall, 1),
               "flights_per_wall_hour": s["flights_per_wall_hour"],
               "cpu_s_per_flight": round(cpu / len(results), 2),
               "cpu_share_of_workers": round(cpu / (wall * w), 3),
               "load_start": round(load0, 2), "load_end": round(os.getloadavg()[0], 2)}
        det = [{k: r.get(k) for k in DETERMINISTIC_FIELDS} for r in results]
        if first is None:
            first = (row, det)
        else:
            row["speedup"] = round(row["flights_per_wall_hour"] / first[0]["flights_per_wall_hour"], 2)
            row["differences"] = [f"flight {a['flight']}: {k} {a[k]!r} vs {b[k]!r}"
                                  for a, b in zip(first[1], det, strict=True) for k in a if a[k] != b[k]]
        runs.append(row)
        (out / f"workers-{w}.json").write_text(json.dumps(s, indent=2) + "\n", encoding="utf-8")
        if log is not None:
            log(f"{w} worker(s): {row['wall_s']:.0f} s wall, {row['cpu_s_per_flight']:.1f} CPU s per flight")
    return runs


def format_runs(runs: list[dict]) -> str:
    head = (f"{'workers':>7} {'flights':>7} {'passed':>6} {'wall s':>7} {'flights/h':>9} "
            f"{'CPU s/flt':>9} {'CPU/cores':>9} {'load':>11} {'speedup':>7}")
    lines = [head, "-" * len(head)]
    for r in runs:
        lines.append(f"{r['workers']:>7} {r['flights']:>7} {r['passed']:>6} {r['wall_s']:>7.1f} "
                     f"{r['flights_per_wall_hour']:>9.1f} {r['cpu_s_per_flight']:>9.2f} "
                     f"{r['cpu_share_of_workers']:>9.2f} {r['load_start']:>5.1f}-{r['load_end']:<5.1f} "
                     f"{r.get('speedup', 1.0):>7.2f}")
    for r in runs:
        for d in r.get("differences", []):
            lines.append(f"workers {r['workers']}: not repeated: {d}")
    return "\n".join(lines)
