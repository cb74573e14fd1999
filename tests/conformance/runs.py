"""Repeated runs against a fresh real ArduCopter SITL, started together with gcs (issue 18's targets).

    python -m tests.conformance.runs fly 10 [--speedup 20] [--tcp]
    python -m tests.conformance.runs upload 10 [--speedup 1] [--tcp]

Each run starts the binary (tests/conformance/vehicles.py: own scratch directory, own ``-I``)
and, at once, ``gcs fly`` of the conformance scenario (or ``gcs upload`` of its first sortie);
for a flight it replays each sortie's tlog and compares the report with the live one, and reads
the last HEARTBEAT of each tlog (never armed at the end). One line per run, then the count of
good runs. Not a test: it takes minutes; the suite (test_contract.py) is the kept form.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.logs.tlog import read_tlog

from .vehicles import ROOT, SCENARIO, arducopter_binary, arducopter_skip_reason, start_arducopter


def _gcs(*argv: str, timeout_s: float) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs.cli", *argv], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout_s)


def _sortie_line(d: Path, s: int) -> tuple[str, bool]:
    rep = d / "out" / f"sortie{s}_report.json"
    if not rep.is_file():
        return f" | s{s}: no report", False
    live = json.loads(rep.read_text())
    tlog = d / "out" / f"sortie{s}_flight.tlog"
    r = _gcs("replay", str(tlog), "--scenario", str(SCENARIO), "--json", "--out", str(d / f"replay{s}"),
             timeout_s=120)
    replayed = json.loads(r.stdout) if r.stdout.strip().startswith("{") else {}
    diff = [k for k in live if k != "log" and replayed.get(k) != live[k]]
    beats = [m for m in read_tlog(tlog).messages
             if m.get_type() == "HEARTBEAT" and m.type != mavlink.MAV_TYPE_GCS]
    armed = bool(beats and beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    good = (not diff and live["landed"] and live["mission_completed"] and not armed
            and live["parcels_delivered"] == live["parcels_planned"])
    return (f" | s{s}: {live['parcels_delivered']}/{live['parcels_planned']} landed={live['landed']} "
            f"completed={live['mission_completed']} replay_diff={diff} armed_at_end={armed}"), good


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.conformance.runs", description=__doc__.split("\n\n")[0])
    p.add_argument("what", choices=["fly", "upload"])
    p.add_argument("runs", type=int)
    p.add_argument("--speedup", type=int, default=None, help="ArduCopter --speedup (fly 20, upload 1)")
    p.add_argument("--tcp", action="store_true", help="connect tcp: (else the vehicle sends to our udpin:)")
    args = p.parse_args(argv)
    binary = arducopter_binary()
    if binary is None:
        print(arducopter_skip_reason(), file=sys.stderr)
        return 2
    speedup = args.speedup or (20 if args.what == "fly" else 1)
    good_runs = 0
    with tempfile.TemporaryDirectory(prefix="ardu-runs-") as tmp:
        mission = None
        if args.what == "upload":
            r = _gcs("plan", str(SCENARIO), "--out", f"{tmp}/plan", timeout_s=300)
            if r.returncode:
                print(r.stderr, file=sys.stderr)
                return 2
            mission = f"{tmp}/plan/sortie1.waypoints"
        for i in range(args.runs):
            d = Path(tmp) / f"run{i}"
            v = start_arducopter(binary, d / "vehicle", tcp=args.tcp, speedup=speedup)
            t0 = time.monotonic()
            try:
                if args.what == "fly":
                    r = _gcs("fly", str(SCENARIO), "--connect", v.connect, "--out", str(d / "out"),
                             "--timeout", "60", timeout_s=600)
                else:
                    r = _gcs("upload", mission, "--connect", v.connect, "--timeout", "60", timeout_s=120)
            finally:
                v.stop()
            line = f"run {i}: exit {r.returncode} wall {time.monotonic() - t0:.1f} s"
            good = r.returncode == 0
            if "may still be booting" in r.stderr:
                line += " (met NO_SPACE, retried)"
            if args.what == "fly":
                for s in (1, 2):
                    text, ok = _sortie_line(d, s)
                    line += text
                    good = good and ok
            if not good and r.stderr.strip():
                line += " FAIL: " + r.stderr.strip().splitlines()[-1][:300]
            good_runs += good
            print(line, flush=True)
    print(f"{args.what}: {good_runs}/{args.runs} good (ArduCopter --speedup {speedup}, "
          f"{'tcp' if args.tcp else 'udpin'})")
    return 0 if good_runs == args.runs else 1


if __name__ == "__main__":
    sys.exit(main())
