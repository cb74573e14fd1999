"""``gcs bench web``: the live map's page load, its lag behind the ground station, and its cost to a flight.

Measured in the headless Chromium of the browser tests (:mod:`gcs.web.headless`,
SwiftShader: WebGL on the CPU, so a desktop GPU is faster):

- page load to the first frame with the city drawn (``performance.now()`` at that
  frame, after the GPU finished it), for the reference city and for a synthetic
  city of 500 mesh buildings (seeded U-, L- and T-shaped podiums, a courtyard or a
  notch each, with a tower on top: about 19 000 triangles; no real mesh city of that
  size ships with the project);
- the vehicle state's lag on the page: the page's clock when it draws a state minus
  the ground station's clock when it published it (``VehicleState.wall_s``; same
  machine, same clock), during ``gcs demo --web``;
- the demo's wall time with no tab and with three tabs open (the browser on the same
  machine: its drawing takes CPU the flight would have), and the CPU time of the demo
  process and its sitl (the ground station's own work, which the tabs must not grow).
"""

from __future__ import annotations

import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REFERENCE_SCENARIO = Path(__file__).resolve().parents[2] / "missions" / "manhattan.toml"


@dataclass(frozen=True)
class WebBenchOptions:
    runs: int = 3
    """Page loads and demos per case."""
    buildings: int = 500
    """Mesh buildings of the synthetic city."""
    targets: int = 2
    """Balconies each demo delivers to."""
    speedup: str = "max"
    skip_demo: bool = False
    json: bool = False


def mesh_city(n: int, out_dir: Path, seed: int = 1) -> list:
    """``n`` seeded mesh buildings (OBJ files in ``out_dir``) on a grid of 60 m blocks."""
    import shapely
    import trimesh

    from protocol.scenario import MeshObstacle

    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    obstacles = []
    for i in range(n):
        x0, y0 = (i % side) * 60.0 - side * 30.0, (i // side) * 60.0 - side * 30.0
        w, d, t = rng.uniform(30, 45), rng.uniform(30, 45), rng.uniform(8, 12)
        outer = shapely.box(0, 0, w, d)
        kind = i % 3
        if kind == 0:  # U: a courtyard open to the north
            shape = outer.difference(shapely.box(t, t, w - t, d + 1))
        elif kind == 1:  # L
            shape = outer.difference(shapely.box(t, t, w + 1, d + 1))
        else:  # T
            shape = outer.difference(shapely.box(-1, -1, (w - t) / 2, d - t)).difference(
                shapely.box((w + t) / 2, -1, w + 1, d - t))
        podium_m = float(rng.uniform(12, 40))
        mesh = trimesh.creation.extrude_polygon(shape, podium_m)
        tower = trimesh.creation.extrude_polygon(shapely.box(0, 0, t, t), float(rng.uniform(20, 100)))
        tower.apply_translation((0.0, 0.0, podium_m))  # a tower on the south-west corner of the podium
        mesh = trimesh.util.concatenate([mesh, tower])
        mesh.apply_translation((x0, y0, 0.0))
        path = out_dir / f"b{i:04d}.obj"
        mesh.export(path)
        obstacles.append(MeshObstacle(path=path))
    return obstacles


def _page_load_ms(browser, url: str, runs: int) -> tuple[list[float], int]:
    times, tris = [], 0
    for k in range(runs):
        tab = 10 + k
        browser.open(url, tab=tab)
        times.append(float(browser.wait("window.__gcs && window.__gcs.firstCityFrameMs", 60.0, tab=tab)))
        tris = int(browser.eval("window.__gcs.cityTriangles", tab=tab))
        browser.close_tab(tab)
    return times, tris


def _scene_load(browser, scene: dict, runs: int) -> tuple[list[float], int]:
    from gcs.web.server import WebServer

    with WebServer(scene=scene) as server:
        return _page_load_ms(browser, server.url, runs)


def _demo(args, out: Path, tabs: int, browser) -> dict:
    """One ``gcs demo --web`` with ``tabs`` tabs open through the flight; its wall time and the lags."""
    cmd = [sys.executable, "-m", "gcs.cli", "demo", "--web", "127.0.0.1:0", "--out", str(out), "--json",
           "--speedup", str(args.speedup), "--targets", str(args.targets)]
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = None
    err_lines: list[str] = []

    def read_err():
        for line in proc.stderr:
            err_lines.append(line)

    # the URL comes first on stderr, then the flight's lines
    while url is None:
        line = proc.stderr.readline()
        if not line:
            break
        err_lines.append(line)
        m = re.search(r"web page: (http://\S+)", line)
        if m:
            url = m.group(1)
    threading.Thread(target=read_err, daemon=True).start()
    if url is None:
        proc.wait(60)
        raise RuntimeError("gcs demo --web printed no URL: " + "".join(err_lines)[-1500:])
    for k in range(tabs):
        browser.open(url, tab=k)
    stdout, _ = proc.communicate(timeout=900)
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the demo and its sitl (waited for by it)
    cpu_s = (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime)
    lags: list[float] = []
    for k in range(tabs):
        lags += browser.eval("window.__gcs.lagsMs", tab=k) or []
        browser.close_tab(k)
    if proc.returncode not in (0,):
        raise RuntimeError(f"gcs demo --web exit {proc.returncode}: " + "".join(err_lines)[-1500:])
    report = json.loads(stdout[:stdout.rindex("}") + 1])
    return {"wall_s": float(report["wall_time_s"]), "cpu_s": cpu_s, "lags_ms": lags}


def run(args: WebBenchOptions) -> int:
    from gcs.web.headless import BrowserError, HeadlessBrowser, install_web
    from gcs.web.scene import obstacles_dict, scene_dict
    from protocol.scenario import load_scenario

    why = install_web()
    if why is not None:
        print(f"gcs bench web: {why}", file=sys.stderr)
        return 2
    rows = []
    result: dict = {"uptime": os.getloadavg()}
    with HeadlessBrowser() as browser, tempfile.TemporaryDirectory(prefix="bench-web-") as tmp:
        tmp = Path(tmp)
        ref = scene_dict(load_scenario(REFERENCE_SCENARIO))
        t, tris = _scene_load(browser, ref, args.runs)
        result["reference_city"] = {"load_ms": t, "triangles": tris, "target_ms": 2000}
        rows.append(("page load to first city frame, reference city", f"{statistics.median(t):.0f} ms",
                     f"{tris} triangles, runs {', '.join(f'{x:.0f}' for x in t)}; target <= 2000 ms"))
        obst = mesh_city(args.buildings, tmp)
        big = dict(ref, name=f"{args.buildings} mesh buildings", obstacles=obstacles_dict(obst),
                   balconies=[], routes=[],
                   bounds={"min": [-2000.0, -2000.0, 0.0], "max": [2000.0, 2000.0, 400.0]})
        size_kb = len(json.dumps(big)) / 1024
        t, tris = _scene_load(browser, big, args.runs)
        result["mesh_city"] = {"load_ms": t, "triangles": tris, "buildings": args.buildings,
                               "scene_kb": round(size_kb), "target_ms": 5000}
        rows.append((f"page load to first city frame, {args.buildings} mesh buildings (synthetic)",
                     f"{statistics.median(t):.0f} ms",
                     f"{tris} triangles, {size_kb:.0f} kB scene; runs {', '.join(f'{x:.0f}' for x in t)}; "
                     "target <= 5000 ms"))
        if not args.skip_demo:
            walls: dict[int, list[float]] = {0: [], 3: []}
            cpus: dict[int, list[float]] = {0: [], 3: []}
            lags: list[float] = []
            try:
                for k in range(args.runs):
                    for tabs in (0, 3):  # interleaved: the machine's load drifts alike for both
                        d = _demo(args, tmp / f"demo{tabs}_{k}", tabs, browser)
                        walls[tabs].append(d["wall_s"])
                        cpus[tabs].append(d["cpu_s"])
                        lags += d["lags_ms"]
            except (RuntimeError, BrowserError, subprocess.TimeoutExpired) as e:
                print(f"gcs bench web: demo: {e}", file=sys.stderr)
                return 1
            if lags:
                a = np.asarray(lags)
                result["lag_ms"] = {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)),
                                    "max": float(a.max()), "samples": len(a), "target_ms": 200}
                rows.append(("vehicle state lag, page behind ground station", f"{np.median(a):.0f} ms median",
                             f"p95 {np.percentile(a, 95):.0f} ms, max {a.max():.0f} ms over {len(a)} states; "
                             "target <= 200 ms"))
            result["demo_wall_s"] = {str(k): v for k, v in walls.items()}
            result["demo_cpu_s"] = {str(k): v for k, v in cpus.items()}
            for tabs, w in walls.items():
                rows.append((f"demo wall time, {tabs} tabs "
                             f"(--targets {args.targets}, --speedup {args.speedup})",
                             f"{statistics.median(w):.2f} s median",
                             "runs " + ", ".join(f"{x:.2f}" for x in w)))
            for tabs, c in cpus.items():
                rows.append((f"demo CPU time (gcs + its sitl), {tabs} tabs",
                             f"{statistics.median(c):.2f} s median",
                             "runs " + ", ".join(f"{x:.2f}" for x in c)))
    result["load_after"] = os.getloadavg()
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        width = max(len(r[0]) for r in rows)
        for name, value, note in rows:
            print(f"{name:<{width}}  {value:>16}  {note}")
        print(f"load average before {result['uptime'][0]:.2f}, after {result['load_after'][0]:.2f} "
              f"(time {time.strftime('%H:%M:%S')})")
    return 0
