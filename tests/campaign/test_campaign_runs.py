"""Whole campaigns on real processes: a LocalCluster of 2 workers, and a Dask scheduler + 2 workers.

Each flight is a real ``sitl`` process and a real ``gcs fly`` against it (the
five-balcony test city, one balcony, one route candidate, to stay fast). The
distributed run loses one of its workers mid-flight (SIGKILL) and must still
give the local run's results: the flight is rescheduled on the other worker,
and the killed worker's simulator dies with it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs.campaign.matrix import DETERMINISTIC_FIELDS

from ..gcs.conftest import FIVE_BALCONIES, ROOT

pytestmark = pytest.mark.slow  # Dask campaigns of real flights

PY = sys.executable
DASK = Path(PY).parent / "dask"
CAMPAIGN = ["campaign", str(FIVE_BALCONIES), "--flights", "4", "--faults", "none,gps_outage,low_battery",
            "--targets", "1", "--candidates", "1", "--seed", "11", "--json"]


def campaign_json(stdout: str) -> dict:
    return json.loads(stdout[stdout.index("{"):stdout.rindex("}") + 1])


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_local")
    r = subprocess.run([PY, "-m", "gcs.cli", *CAMPAIGN, "--workers", "2", "--out", str(out)],
                       capture_output=True, text=True, timeout=400, cwd=ROOT)
    return out, r


@pytest.mark.timeout(420)
def test_local_cluster_campaign_delivers_and_reports(local_run):
    out, r = local_run
    assert r.returncode == 0, r.stderr[-3000:]
    s = campaign_json(r.stdout)
    assert s["engine"]["local"] and s["engine"]["workers"] == 2
    assert (s["flights"], s["collisions"], s["landed_at_truck"], s["failed"]) == (4, 0, 4, [])
    kinds = [x["fault"]["kind"] for x in s["results"]]
    assert kinds == ["none", "gps_outage", "low_battery", "none"]
    verdicts = [x["verdict"] for x in s["results"]]
    assert verdicts == ["delivered", "delivered", "returned", "delivered"]
    assert s["results"][2]["failsafes"] == ["battery"]  # the pack was too low for the route
    assert s["delivered"] == 3 and s["returned"] == 1
    assert "SIM: GPS outage (fault injection)" in (out / "flight-001" / "sitl.log").read_text()
    for x in s["results"]:
        folder = out / f"flight-{x['flight']:03d}"
        for name in ("flight.tlog", "report.json", "map.png", "sitl.log", "result.json"):
            assert (folder / name).is_file(), (folder, name)
        assert x["landing_offset_m"] < 1.5 and x["min_clearance_m"] > 0.5
    for name in ("clearance.png", "energy_error.png", "landing_offset.png"):
        assert (out / name).read_bytes().startswith(b"\x89PNG"), name
    assert json.loads((out / "campaign.json").read_text())["flights"] == 4
    assert "landed on the truck" in (out / "summary.txt").read_text()
    # not a terminal: one plain progress line per flight
    assert sum("] flight-" in ln for ln in r.stderr.splitlines()) == 4


def _sitl_pids(seed: int) -> list[int]:
    """This test's sitl processes of one flight (its seed), from /proc."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        text = [c.decode(errors="replace") for c in cmd]
        if "sitl.cli" in text and str(FIVE_BALCONIES) in text and "--wait-gcs" in text \
                and text[text.index("--seed") + 1] == str(seed):
            pids.append(int(d.name))
    return pids


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat").read_text().split()
    return stat[2] != "Z"


@pytest.fixture()
def dask_cluster(tmp_path):
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, ports chosen by the OS."""
    sched_file = tmp_path / "scheduler.json"
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("scheduler", "worker0", "worker1")]  # noqa: SIM115
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], stdout=logs[0], stderr=logs[0])]
    try:
        end = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < end:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for i in (1, 2):
            procs.append(subprocess.Popen(
                [str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                 "--no-dashboard", "--memory-limit", "0"], stdout=logs[i], stderr=logs[i], cwd=tmp_path))
        yield address, procs[1:], tmp_path
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs:
            f.close()


@pytest.mark.timeout(480)
def test_distributed_campaign_survives_a_killed_worker_with_the_local_results(local_run, dask_cluster):
    address, workers, tmp = dask_cluster
    out = tmp / "campaign"
    p = subprocess.Popen([PY, "-m", "gcs.cli", *CAMPAIGN, "--scheduler", address, "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        # wait until the first worker is flying something, then kill it
        victim, flight, sitl = workers[0], None, []
        end = time.monotonic() + 240
        while time.monotonic() < end and not sitl:
            for spec in out.glob("flight-*/spec.json"):
                try:
                    d = json.loads(spec.read_text())
                except ValueError:
                    continue
                if d["worker"]["pid"] == victim.pid:
                    flight, seed = d["spec"]["index"], d["spec"]["seed"]
                    sitl = _sitl_pids(seed)
            time.sleep(0.1)
        assert sitl, "no flight started on the first worker"
        victim.send_signal(signal.SIGKILL)
        stdout, stderr = p.communicate(timeout=400)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, stderr[-3000:]
    end = time.monotonic() + 15
    while any(_alive(pid) for pid in sitl) and time.monotonic() < end:
        time.sleep(0.2)
    assert not any(_alive(pid) for pid in sitl), "the killed worker's sitl outlived it"

    s = campaign_json(stdout)
    assert not s["engine"]["local"] and s["engine"]["scheduler"] == address
    assert s["failed"] == [] and s["flights"] == 4
    redone = json.loads((out / f"flight-{flight:03d}" / "result.json").read_text())
    assert redone["worker"]["pid"] == workers[1].pid  # flown again on the survivor
    local = campaign_json(local_run[1].stdout)
    for a, b in zip(local["results"], s["results"], strict=True):
        assert {k: a.get(k) for k in DETERMINISTIC_FIELDS} == {k: b.get(k) for k in DETERMINISTIC_FIELDS}
