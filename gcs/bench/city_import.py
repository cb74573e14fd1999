"""``gcs bench city-import``: import a real city, then plan a five-balcony delivery as it grows.

The real city (default: the OpenStreetMap extract of central Helsinki in
``tests/city/data``, 435 buildings, about 25 000 triangles) is imported with
``gcs city import`` (the truck and five balconies it proposes); larger
cities are built by **tiling the real one** (copies side by side, a 30 m
street between tiles, the same truck and balconies in the middle tile), cut
to the requested number of buildings nearest the centre. For each size
fresh ``gcs plan`` processes (``repeat`` of them, the median reported) plan
the delivery: wall time from process start to exit, CPU time and peak memory
(``wait4``'s ``ru_utime + ru_stime`` and ``ru_maxrss``: they include the
child that draws the map while the route is planned), with the route length
and sortie count so that speed is not bought with worse routes (every run of
a size must give the same length: the planner is seeded). Printed with the
load average before each size and ``uptime``: the machine is shared, compare
on a quiet one.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
import tomli_w

DEFAULT_CITY = Path(__file__).resolve().parents[2] / "tests" / "city" / "data" / "helsinki.osm.pbf"
DEFAULT_SIZES = ("real", "500", "2000", "5000")


def _tile(buildings, n: int, gap_m: float = 30.0):
    """``n`` buildings: the real ones, or tiled copies of them (nearest the centre first)."""
    from protocol.obstacle_types import BuildingMesh

    lo = np.min([b.vertices_m.min(axis=0) for b in buildings], axis=0)
    hi = np.max([b.vertices_m.max(axis=0) for b in buildings], axis=0)
    step = hi[:2] - lo[:2] + gap_m
    k = int(np.ceil(np.sqrt(n / len(buildings))))
    k += (k % 2 == 0)  # odd, so the real city stays in the middle
    out = []
    for i in range(-(k // 2), k // 2 + 1):
        for j in range(-(k // 2), k // 2 + 1):
            shift = np.array([i * step[0], j * step[1], 0.0])
            tag = "" if i == j == 0 else f"@{i},{j}"
            out += [BuildingMesh(b.source_id + tag, b.vertices_m + shift, b.triangles, b.closed)
                    for b in buildings]
    centre = (lo + hi) / 2
    out.sort(key=lambda b: float(np.linalg.norm(b.vertices_m.mean(axis=0)[:2] - centre[:2])))
    return out[:n]


def _plan(scenario: Path, out: Path) -> dict:
    cmd = [sys.executable, "-m", "gcs.cli", "plan", str(scenario), "--out", str(out)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=os.environ.copy())
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    stdout, stderr = proc.stdout.read().decode(), proc.stderr.read().decode()
    proc.stdout.close()
    proc.stderr.close()
    code = os.waitstatus_to_exitcode(status)
    length, sorties = None, 0
    for line in stdout.splitlines():
        if line.startswith("total"):
            length = (length or 0.0) + float(line.split()[1])
            sorties += 1
    return {"plan_wall_s": wall, "plan_cpu_s": usage.ru_utime + usage.ru_stime,
            "peak_rss_mb": usage.ru_maxrss / 1024.0, "exit": code, "route_length_m": length,
            "sorties": sorties, "error": stderr.strip().splitlines()[-1] if code else None}


def _plan_median(scenario: Path, out: Path, repeat: int) -> dict:
    """``repeat`` plans of one scenario: the median wall and CPU time, the largest peak memory."""
    runs = [_plan(scenario, out) for _ in range(repeat)]
    lengths = {None if r["route_length_m"] is None else round(r["route_length_m"], 3) for r in runs}
    if len(lengths) > 1:
        raise RuntimeError(f"{scenario}: route lengths differ between runs {sorted(lengths, key=str)}: "
                           "the seeded planner should repeat itself")
    med = runs[0] | {"plan_wall_s": float(np.median([r["plan_wall_s"] for r in runs])),
                     "plan_cpu_s": float(np.median([r["plan_cpu_s"] for r in runs])),
                     "peak_rss_mb": max(r["peak_rss_mb"] for r in runs),
                     "plan_wall_runs_s": [r["plan_wall_s"] for r in runs],
                     "exit": max(r["exit"] for r in runs)}
    return med


def run_bench(file: str | Path, sizes: list, say=print, repeat: int = 3) -> dict:
    """Import ``file`` once, then plan the delivery at each size (module docstring); the results."""
    from gcs.city.pipeline import import_to_directory
    from protocol.city_file import read_city, write_city

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-city-") as tmp:
        base = Path(tmp) / "real"
        t0 = time.perf_counter()
        from gcs.city.sources import read_city_model

        read_city_model(file)  # parse alone
        t_read = time.perf_counter() - t0
        imported = import_to_directory(file, base, say=say)
        t_import = imported.time_s
        real = list(read_city(base / "city.npz"))
        scenario = tomllib.loads((base / "scenario.toml").read_text())
        for n in sizes:
            d = Path(tmp) / f"n{n}"
            d.mkdir()
            buildings = real if n == "real" else _tile(real, n)
            meta = {"tiled_from": Path(file).name, "buildings": len(buildings)}
            write_city(d / "city.npz", buildings, meta)
            lo = np.min([b.vertices_m.min(axis=0) for b in buildings], axis=0)
            hi = np.max([b.vertices_m.max(axis=0) for b in buildings], axis=0)
            sc = dict(scenario, city={"bounds_min_m": [float(lo[0] - 30), float(lo[1] - 30), 0.0],
                                      "bounds_max_m": [float(hi[0] + 30), float(hi[1] + 30),
                                                       float(hi[2] + 60)],
                                      "buildings": "city.npz"})
            (d / "scenario.toml").write_text(tomli_w.dumps(sc))
            load = os.getloadavg()[0]
            r = _plan_median(d / "scenario.toml", d / "plan", repeat)
            tris = int(sum(len(b.triangles) for b in buildings))
            rows.append({"buildings": len(buildings), "triangles": tris, "tiled": n != "real",
                         "load_1min": load, **r})
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    return {"file": str(file), "real_buildings": len(real), "read_s": t_read, "import_s": t_import,
            "targets": [t["name"] for t in scenario["targets"]], "rows": rows, "repeat": repeat,
            "uptime": uptime}


def format_table(res: dict) -> str:
    lines = [f"{Path(res['file']).name}: {res['real_buildings']} real buildings; read {res['read_s']:.2f} s, "
             f"gcs city import (read, project, triangulate, truck, balconies, write) {res['import_s']:.2f} s",
             f"delivery: truck -> {' '.join(res['targets'])} -> truck (gcs plan, its own process; "
             f"median of {res['repeat']}, wall from process start to exit)",
             f"{'buildings':>9} {'triangles':>9} {'tiled':>5} {'plan s':>7} {'cpu s':>6} {'peak MB':>8} "
             f"{'route m':>8} {'sorties':>7} {'load':>5}"]
    for r in res["rows"]:
        route = f"{r['route_length_m']:.0f}" if r["route_length_m"] else "-"
        lines.append(f"{r['buildings']:>9} {r['triangles']:>9} {'yes' if r['tiled'] else 'no':>5} "
                     f"{r['plan_wall_s']:>7.2f} {r['plan_cpu_s']:>6.2f} {r['peak_rss_mb']:>8.0f} {route:>8} "
                     f"{r['sorties']:>7} {r['load_1min']:>5.2f}"
                     + (f"  error: {r['error']}" if r["error"] else ""))
    lines.append(f"uptime: {res['uptime']}")
    return "\n".join(lines)
