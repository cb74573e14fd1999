"""The sitl's warm-up hop compiles (or loads) every kernel a delivery flight uses, before it listens.

Each check runs in a fresh interpreter, where no kernel has been loaded yet: numba registers a
kernel's signature when it first compiles or loads it from its cache. After ``warm_up`` a whole
short delivery (takeoff, corners, balcony hold and release, landing) registers none; without it,
the same flight registers them in the air, which on a cold cache is seconds of wall time.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import json, sys
import numba
sys.path.insert(0, "tests")
from vehicle.conftest import arm_in_auto, short_delivery, small_city
from protocol.scenario import scenario_from_dict
from sitl.process import Vehicle, VehicleConfig
from sitl.warmup import warm_up

scenario = scenario_from_dict(small_city())
if sys.argv[1] == "warm":
    warm_up(scenario, VehicleConfig(seed=5))

def kernels():
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith(("sitl", "autopilot")):
            for k, f in vars(mod).items():
                if isinstance(f, numba.core.registry.CPUDispatcher):
                    out[f"{name}.{k}"] = len(f.signatures)
    return out

v = Vehicle(scenario, VehicleConfig(seed=1))
v.autopilot.load_mission(short_delivery())
arm_in_auto(v)
before = kernels()
while v.autopilot.armed and v.sim.t_s < 300 and not v.sim.crashed:
    v.step(0.0)
after = kernels()
print(json.dumps({"landed": not v.autopilot.armed and not v.sim.crashed,
                  "loaded_in_flight": sorted(k for k in after if after[k] != before.get(k, 0))}))
"""


def _run(mode: str) -> dict:
    r = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, cwd=ROOT,
                       timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_after_the_warm_up_a_delivery_flight_loads_no_kernel_in_the_air():
    warm = _run("warm")
    assert warm["landed"] and warm["loaded_in_flight"] == []
    cold = _run("none")  # the check has teeth: without the warm-up the flight loads them itself
    assert cold["landed"] and any(k.startswith("autopilot.guidance") for k in cold["loaded_in_flight"])

