"""Fixtures of the conformance suite: each vehicle kind, started fresh, stopped at the end."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from .vehicles import (
    ROOT,
    SCENARIO,
    Vehicle,
    arducopter_binary,
    arducopter_skip_reason,
    start_arducopter,
    start_fidelity,
)

KINDS = [pytest.param("fidelity", id="fidelity"),
         pytest.param("arducopter", id="arducopter", marks=pytest.mark.slow)]


def start(kind: str, scratch: Path, *, tcp: bool = False, speedup: int | None = None) -> Vehicle:
    """A fresh vehicle of ``kind`` in ``scratch`` (skips when the real ArduCopter is absent)."""
    if kind == "fidelity":  # (UDP only: ``tcp`` is ArduPilot SITL's)
        return start_fidelity(scratch, **({"speedup": str(speedup)} if speedup else {}))
    binary = arducopter_binary()
    if binary is None:
        pytest.skip(arducopter_skip_reason())
    return start_arducopter(binary, scratch, tcp=tcp, **({"speedup": speedup} if speedup else {}))


@pytest.fixture
def launch(tmp_path) -> Iterator:
    """``launch(kind, ...)`` -> a started :class:`Vehicle`; every one is stopped after the test."""
    started: list[Vehicle] = []

    def go(kind: str, **kw) -> Vehicle:
        v = start(kind, tmp_path / f"{kind}{len(started)}", **kw)
        started.append(v)
        return v

    yield go
    for v in started:
        v.stop()


def gcs(*argv: str, timeout_s: float = 240.0) -> subprocess.CompletedProcess:
    """``gcs ARGV`` as a process (the command a user runs), from the repository root."""
    return subprocess.run([sys.executable, "-m", "gcs.cli", *argv], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout_s)


@pytest.fixture(scope="session")
def sortie1_mission(tmp_path_factory) -> Path:
    """The suite scenario's first sortie as a QGC WPL file (``gcs plan``)."""
    out = tmp_path_factory.mktemp("plan")
    r = gcs("plan", str(SCENARIO), "--out", str(out), "--seed", "1")
    assert r.returncode == 0, r.stderr[-2000:]
    return out / "sortie1.waypoints"


@dataclass(frozen=True)
class Flight:
    """One ``gcs fly`` of the suite scenario, started together with a fresh vehicle."""

    kind: str
    code: int
    stdout: str
    stderr: str
    out: Path

    def report(self, sortie: int) -> dict:
        return json.loads((self.out / f"sortie{sortie}_report.json").read_text())

    def tlog(self, sortie: int) -> Path:
        return self.out / f"sortie{sortie}_flight.tlog"


@pytest.fixture(scope="module", params=KINDS)
def flight(request, tmp_path_factory) -> Iterator[Flight]:
    """The delivery (two sorties) flown once per vehicle kind; the tests read its outputs."""
    kind = request.param
    scratch = tmp_path_factory.mktemp(f"flight-{kind}")
    v = start(kind, scratch / "vehicle")
    try:
        r = gcs("fly", str(SCENARIO), "--connect", v.connect, "--out", str(scratch / "out"), "--seed", "1",
                "--timeout", "60")
    finally:
        v.stop()
    yield Flight(kind, r.returncode, r.stdout, r.stderr, scratch / "out")
