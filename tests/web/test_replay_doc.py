"""The replay document of a real delivery in several sorties (real sitl, ``gcs demo`` at --speedup max)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from gcs.web.replay_doc import replay_document

pytestmark = [pytest.mark.slow, pytest.mark.timeout(420)]  # a loaded machine flies slower


@pytest.fixture(scope="module")
def sorties(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo3")
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "demo", "--targets", "3", "--out", str(out),
                        "--json"], capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr[-2000:]
    logs = sorted(out.glob("sortie*_flight.tlog"))
    assert len(logs) >= 2, "three parcels need more than one sortie on the stock pack"
    return logs


def test_the_sorties_of_a_delivery_play_as_one_flight(sorties):
    doc = replay_document(list(reversed(sorties)))  # any order: the vehicle's clock orders them
    (v,) = doc["vehicles"].values()
    t = v["t_s"]
    assert t == sorted(t)
    assert set(v["sortie"]) == set(range(1, len(sorties) + 1))
    assert doc["t_min_s"] == t[0] and doc["t_max_s"] == t[-1]
    releases = [e for e in doc["events"] if e["kind"] == "parcel_released"]
    assert sorted(e["target"] for e in releases) == ["G1", "G2", "G3"]
    assert all(e["delivered"] for e in releases)
    assert [e["sortie"] for e in doc["events"] if e["kind"] == "sortie_started"] == \
        list(range(1, len(sorties) + 1))
    assert len(doc["scene"]["routes"]) == len(sorties)
    # the log is dense enough to replay at --speedup max: a position every 0.2 s while armed
    gaps = [b - a for a, b, armed in zip(t, t[1:], v["armed"][1:], strict=False) if armed]
    assert len(gaps) > 500 and max(gaps) <= 0.25
