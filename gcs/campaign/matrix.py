"""Monte-Carlo flight campaigns: which flights to fly, what each one proved, and the sum of them.

Pure logic (no processes, no sockets, no Dask): ``gcs campaign`` builds the
flight list here, :mod:`gcs.campaign.flight` flies one flight,
:mod:`gcs.campaign.dask_runner` spreads them over a Dask cluster, and the results
come back here to be judged and summed up.

The matrix. Every combination of scenario x wind speed x fault kind is a
*cell*; flight ``i`` flies cell ``i mod cells`` with seed ``seed + i`` (the
sitl's sensor-noise seed and the planner's seed, so every flight has its own
noise and its own route candidates). What varies inside a fault (when the GPS
drops out, for how long, how charged the pack is, the wind's direction) is
drawn from ``numpy.random.default_rng([seed, i])``: the same arguments give
the same flight list on any machine, and flight ``i`` is the same flight
whatever ``--flights`` says.

Faults, from the product's own features (each drawn per flight):

==============  ==========================================================================
kind            what happens, and what the flight must then do
==============  ==========================================================================
none            nothing: deliver every parcel, land on the truck
gps_outage      the receiver reports no fix for 5-20 s, after 10-60 % of the predicted
                flight time (simulated, from arming; ``sitl --gps-outage``); the
                estimator dead-reckons on IMU and barometer: deliver every parcel
link_loss       after parcel k (1..3) is released, the vehicle hears nothing from the
                ground station for 18-24 wall seconds (the relay drops the uplink from the
                ground station's ParcelReleased event on), longer than
                the vehicle's GCS failsafe (no heartbeat for 5 s: BRAKE; 10 s more: RTL):
                the vehicle returns and lands on the truck on its own (or finishes first);
                the sitl runs at 20x in these flights so the wall-clock failsafe has flight
                left to act on (``gcs.campaign.flight.LINK_LOSS_SPEEDUP``)
lossy_link      the relay drops 5-20 %, duplicates 5 % and reorders 5 % of the datagrams
                both ways for the whole flight: deliver every parcel
low_battery     the pack boots at the reserve plus 30-70 % of what the delivery is predicted
                to use (``sitl --battery-pct``): the battery failsafe brings the vehicle
                back to the truck part way through the route
turbulence      gusts of 0.5-1.5 m/s (1 sigma per axis) on top of the cell's wind
                (``sitl --turbulence``, seeded by the flight's seed): deliver
==============  ==========================================================================

A cell's steady wind is the operator's forecast too: ``gcs fly`` plans the
sorties and predicts their energy for it (as a delivery is planned against
the day's forecast), and the sitl flies in it; turbulence is never forecast.

The link faults need the lossy relay (``protocol.relay``), wind and turbulence
the sitl's wind model; :func:`unavailable_faults` says what this installation
lacks so a campaign asks for it before it starts.

Judging a flight (:func:`judge`): **delivered** (every parcel, mission
completed, 0 collisions, touchdown on the truck pad), **returned** (a failsafe
the fault demands brought it back onto the pad, 0 collisions), else
**failed** with the reason.

Which figures repeat exactly. The sitl runs lockstep at ``--speedup max``
holding its clock until the ground station's first packet, so the flight
starts at nearly the same simulated time; but the ground station and the
wall-clock failsafes run in wall time, so the simulated instant each command
lands at varies by a few physics steps from run to run. Deterministic for a
given seed: the flight list, every fault parameter, the planned route and its
predicted energy and length, and (as far as we have measured) the outcome:
verdict, parcels delivered, collisions, landed on the truck, failsafes
triggered. Not bit-identical: the flown figures (clearance, energy used,
landing offset, flight time), which scatter by centimetres / a few per cent
(the campaign reports them, the repeatability test bounds them).
"""

from __future__ import annotations

import itertools
import math
import re
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from protocol.vehicle_texts import FAILSAFE_KINDS
from protocol.vehicle_texts import failsafes_in as vehicle_failsafes

FAULT_KINDS = ("none", "gps_outage", "link_loss", "lossy_link", "low_battery", "turbulence")
LINK_FAULTS = ("link_loss", "lossy_link")
RETURN_FAULTS = {"link_loss": "gcs", "low_battery": "battery"}
"""Faults whose answer is a failsafe return, and that failsafe (protocol.vehicle_texts.FAILSAFE_KINDS)."""

DETERMINISTIC_FIELDS = ("flight", "seed", "scenario", "fault", "wind_mps", "wind_from_deg", "verdict",
                        "parcels_planned", "parcels_delivered", "collisions", "landed_at_truck",
                        "failsafes", "energy_predicted_wh", "planned_length_m")
"""Per-flight results that the same seeds reproduce exactly (the module docstring says why)."""


class CampaignError(ValueError):
    """A campaign that cannot be built as asked (the message names the argument)."""


@dataclass(frozen=True)
class Fault:
    """One flight's fault and its drawn parameters (None where the kind has no such parameter)."""

    kind: str = "none"
    start_s: float | None = None
    """gps_outage: simulated seconds after arming."""
    duration_s: float | None = None
    """gps_outage: simulated seconds; link_loss: wall seconds (the vehicle's link failsafe runs in wall
    time)."""
    after_parcel: int | None = None
    """link_loss: starts when this parcel (1-based) is released."""
    battery_pct: float | None = None
    """low_battery: state of charge at boot."""
    drop: float | None = None
    duplicate: float | None = None
    reorder: float | None = None
    turbulence_mps: float | None = None
    """turbulence: 1-sigma gust speed per axis (``sitl --turbulence``), seeded by the flight's seed."""

    def describe(self) -> str:
        k = self.kind
        if k == "gps_outage":
            return f"gps_outage {self.duration_s:.1f} s at +{self.start_s:.1f} s"
        if k == "link_loss":
            return f"link_loss {self.duration_s:.1f} s after parcel {self.after_parcel}"
        if k == "lossy_link":
            return f"lossy_link drop {self.drop:.0%} dup {self.duplicate:.0%} reorder {self.reorder:.0%}"
        if k == "low_battery":
            return f"low_battery {self.battery_pct:.1f} %"
        if k == "turbulence":
            return f"turbulence {self.turbulence_mps:.2f} m/s"
        return k

    def to_dict(self) -> dict:
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass(frozen=True)
class FlightSpec:
    """Everything one flight needs; plain values, so it travels to any Dask worker."""

    index: int
    scenario: str
    """Scenario file path (absolute: workers on other machines need the same path)."""
    seed: int
    """sitl sensor-noise seed and gcs planner seed."""
    wind_mps: float | None = None
    """Steady wind replacing the scenario's (None: the scenario's own ``[wind]``)."""
    wind_from_deg: float | None = None
    """Where that wind blows from, degrees clockwise from north."""
    fault: Fault = field(default_factory=Fault)
    targets: int | None = None
    candidates: int = 4
    flight_timeout_s: float = 1800.0
    """Wall seconds before ``gcs fly`` gives up on the flight."""

    @property
    def name(self) -> str:
        return f"flight-{self.index:03d}"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["fault"] = self.fault.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> FlightSpec:
        return cls(**(d | {"fault": Fault(**d.get("fault", {}))}))


@dataclass(frozen=True)
class ScenarioFacts:
    """What the matrix needs to know of a scenario to draw its faults."""

    path: str
    targets: int
    battery_reserve_pct: float
    mission_energy_pct: float
    """Predicted energy of the delivery (one planned route) as a percentage of the pack."""
    mission_time_s: float
    """Predicted flight time of that route."""


@dataclass(frozen=True)
class MatrixConfig:
    scenarios: tuple[ScenarioFacts, ...]
    flights: int | None = None
    """None: one flight per cell."""
    seed: int = 1
    winds_mps: tuple[float | None, ...] = (None,)
    """None: the scenario's own wind."""
    faults: tuple[str, ...] = ("none",)
    targets: int | None = None
    candidates: int = 4
    flight_timeout_s: float = 1800.0


def parse_faults(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in FAULT_KINDS]
    if not kinds or bad:
        raise CampaignError(f"--faults {text!r}: unknown fault {', '.join(bad) or '(none given)'}; "
                            f"choose from {', '.join(FAULT_KINDS)}")
    return kinds


def parse_winds(text: str | None) -> tuple[float | None, ...]:
    """``--wind`` speeds (m/s); None: only the scenario's own wind."""
    if text is None:
        return (None,)
    try:
        winds = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise CampaignError(f"--wind {text!r}: comma-separated wind speeds in m/s") from None
    if not winds or any(not math.isfinite(w) or not 0.0 <= w <= 30.0 for w in winds):
        raise CampaignError(f"--wind {text!r}: wind speeds 0..30 m/s, comma-separated")
    return winds


def draw_fault(kind: str, rng: np.random.Generator, facts: ScenarioFacts, targets: int) -> Fault:
    """The parameters of one fault (ranges in the module docstring)."""
    if kind == "gps_outage":
        return Fault(kind, start_s=round(float(rng.uniform(0.1, 0.6)) * facts.mission_time_s, 2),
                     duration_s=round(float(rng.uniform(5.0, 20.0)), 2))
    if kind == "link_loss":
        return Fault(kind, after_parcel=int(rng.integers(1, min(3, targets) + 1)),
                     duration_s=round(float(rng.uniform(18.0, 24.0)), 2))
    if kind == "lossy_link":
        return Fault(kind, drop=round(float(rng.uniform(0.05, 0.20)), 3), duplicate=0.05, reorder=0.05)
    if kind == "low_battery":
        part = float(rng.uniform(0.3, 0.7)) * facts.mission_energy_pct
        return Fault(kind, battery_pct=round(min(100.0, facts.battery_reserve_pct + part), 2))
    if kind == "turbulence":
        return Fault(kind, turbulence_mps=round(float(rng.uniform(0.5, 1.5)), 3))
    return Fault()


def make_flights(cfg: MatrixConfig) -> list[FlightSpec]:
    """The campaign's flights, in order (see the module docstring for the matrix)."""
    cells = list(itertools.product(cfg.scenarios, cfg.winds_mps, cfg.faults))
    n = cfg.flights if cfg.flights is not None else len(cells)
    out = []
    for i in range(n):
        facts, wind, kind = cells[i % len(cells)]
        rng = np.random.default_rng([cfg.seed, i])
        targets = min(cfg.targets or facts.targets, facts.targets)
        wind_from = round(float(rng.uniform(0.0, 360.0)), 1) if wind is not None else None
        fault = draw_fault(kind, rng, facts, targets)
        out.append(FlightSpec(index=i, scenario=facts.path, seed=cfg.seed + i, wind_mps=wind,
                              wind_from_deg=wind_from, fault=fault, targets=cfg.targets,
                              candidates=cfg.candidates, flight_timeout_s=cfg.flight_timeout_s))
    return out


def unavailable_faults(flights: Iterable[FlightSpec], sitl_flags: set[str]) -> list[str]:
    """What the flights need that this installation's sitl lacks (its ``--list-faults``), one line
    per missing piece. The lossy relay is ours (protocol.relay): always there."""
    missing = set()
    for f in flights:
        if f.wind_mps is not None and "--wind-speed" not in sitl_flags:
            missing.add("wind: needs the sitl's --wind-speed/--wind-from flags (wind model)")
        if f.fault.kind == "turbulence" and "--turbulence" not in sitl_flags:
            missing.add("turbulence: needs the sitl's --turbulence flag (wind model)")
        if f.fault.kind == "gps_outage" and "--gps-outage" not in sitl_flags:
            missing.add("gps_outage: needs the sitl's --gps-outage flag")
        if f.fault.kind == "low_battery" and "--battery-pct" not in sitl_flags:
            missing.add("low_battery: needs the sitl's --battery-pct flag")
    return sorted(missing)


# --------------------------------------------------------------------------
# One flight's verdict


_REPORT_WARNING = re.compile(r"^t=\S+ s ")
"""How a delivery report dates a vehicle warning ("t=80.1 s <the vehicle's text>")."""


def failsafes_in(warnings: Sequence[str]) -> list[str]:
    """Which failsafes the vehicle announced (its STATUSTEXTs, as a report lists them: dated or not),
    in :data:`protocol.vehicle_texts.FAILSAFE_KINDS` order, read by the contract."""
    return vehicle_failsafes([_REPORT_WARNING.sub("", w, count=1) for w in warnings])


def judge(fault_kind: str, *, parcels_planned: int, parcels_delivered: int, mission_completed: bool,
          collisions: int, landed_at_truck: bool, failsafes: Sequence[str]) -> tuple[str, str]:
    """(verdict, reason): 'delivered', 'returned' or 'failed' (reason '' unless failed)."""
    if collisions:
        return "failed", f"{collisions} collision(s)"
    if not landed_at_truck:
        return "failed", "did not land on the truck"
    if parcels_delivered == parcels_planned and mission_completed:
        return "delivered", ""
    demanded = RETURN_FAULTS.get(fault_kind)
    if demanded is not None and demanded in failsafes:
        return "returned", ""
    why = f"{parcels_delivered}/{parcels_planned} parcels delivered"
    if failsafes:
        why += f" after the {', '.join(failsafes)} failsafe (not what a {fault_kind} fault demands)"
    elif not mission_completed:
        why += ", mission not completed"
    return "failed", why


# --------------------------------------------------------------------------
# The whole campaign


def _quantiles(values: list[float]) -> dict | None:
    if not values:
        return None
    v = sorted(values)
    return {"n": len(v), "min": v[0], "median": statistics.median(v), "p95": v[min(len(v) - 1,
            math.ceil(0.95 * len(v)) - 1)], "max": v[-1]}


def summarize(results: Sequence[dict], wall_time_s: float) -> dict:
    """The campaign's JSON: counts, failures with their seeds and faults, figure statistics."""
    results = sorted(results, key=lambda r: r["flight"])
    ok = [r for r in results if r["verdict"] != "failed"]
    failed = [{"flight": r["flight"], "seed": r["seed"], "scenario": r["scenario"],
               "faults": r["fault"], "wind_mps": r["wind_mps"], "reason": r["reason"]}
              for r in results if r["verdict"] == "failed"]

    def vals(key):
        return [r[key] for r in results if r.get(key) is not None]

    cpu = sum(r.get("cpu_s") or 0.0 for r in results)
    return {
        "flights": len(results),
        "passed": len(ok),
        "delivered": sum(r["verdict"] == "delivered" for r in results),
        "returned": sum(r["verdict"] == "returned" for r in results),
        "collisions": sum(r.get("collisions") or 0 for r in results),
        "landed_at_truck": sum(bool(r.get("landed_at_truck")) for r in results),
        "failed": failed,
        "failsafes": {k: sum(k in (r.get("failsafes") or []) for r in results) for k in FAILSAFE_KINDS},
        "min_clearance_m": _quantiles(vals("min_clearance_m")),
        "energy_error_pct": _quantiles(vals("energy_error_pct")),
        "landing_offset_m": _quantiles(vals("landing_offset_m")),
        "wall_time_s": round(wall_time_s, 2),
        "flight_wall_s": _quantiles(vals("wall_s")),
        "sim_time_s": _quantiles(vals("sim_s")),
        "cpu_time_s": round(cpu, 2),
        "flights_per_wall_hour": round(3600.0 * len(results) / wall_time_s, 1) if wall_time_s > 0 else None,
        "deterministic_fields": list(DETERMINISTIC_FIELDS),
        "results": list(results),
    }


def wind_text(wind_mps: float | None) -> str:
    return "the scenario's" if wind_mps is None else f"{wind_mps:g} m/s"


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_summary(s: dict) -> str:
    """The campaign's table: one row per flight, then the totals."""
    head = (f"{'flight':<10} {'seed':>5} {'fault':<34} {'wind':>5} {'verdict':<9} {'parcels':>7} "
            f"{'coll':>4} {'clear m':>7} {'pred Wh':>7} {'used Wh':>7} {'err %':>6} {'land m':>6} "
            f"{'failsafes':<11} {'wall s':>6} {'sim s':>6}")
    lines = [head, "-" * len(head)]
    for r in s["results"]:
        lines.append(
            f"flight-{r['flight']:03d} {r['seed']:>5} {r['fault_text'][:34]:<34} "
            f"{_f(r['wind_mps'], '5.1f'):>5} "
            f"{r['verdict']:<9} {r.get('parcels_delivered') or 0:>3}/{r.get('parcels_planned') or 0:<3} "
            f"{r.get('collisions') or 0:>4} {_f(r.get('min_clearance_m'), '7.2f'):>7} "
            f"{_f(r.get('energy_predicted_wh'), '7.2f'):>7} {_f(r.get('energy_used_wh'), '7.2f'):>7} "
            f"{_f(r.get('energy_error_pct'), '6.1f'):>6} {_f(r.get('landing_offset_m'), '6.2f'):>6} "
            f"{','.join(r.get('failsafes') or []) or '-':<11} {_f(r.get('wall_s'), '6.1f'):>6} "
            f"{_f(r.get('sim_s'), '6.0f'):>6}")
    lines.append("-" * len(head))
    n = s["flights"]
    lines.append(f"flights {n}: {s['delivered']} delivered, {s['returned']} returned by a failsafe as their "
                 f"fault demands, {len(s['failed'])} failed; {s['collisions']} collisions; "
                 f"{s['landed_at_truck']}/{n} landed on the truck")
    fs = ", ".join(f"{k} {v}" for k, v in s["failsafes"].items())
    lines.append(f"failsafes triggered: {fs}")

    def q(name, key, unit):
        d = s[key]
        if d is None:
            return f"{name}: -"
        return (f"{name}: min {d['min']:.2f} / median {d['median']:.2f} / p95 {d['p95']:.2f} / "
                f"max {d['max']:.2f} {unit} ({d['n']} flights)")

    lines.append(q("minimum clearance", "min_clearance_m", "m"))
    lines.append(q("energy used vs predicted (completed missions)", "energy_error_pct", "%"))
    lines.append(q("landing offset from the pad centre", "landing_offset_m", "m"))
    sim = s["sim_time_s"]
    lines.append(f"wall {s['wall_time_s']:.1f} s for the campaign ({s['flights_per_wall_hour']} flights per "
                 f"wall hour), CPU {s['cpu_time_s']:.1f} s in the flights' processes, simulated "
                 f"{_f(sim and sum(r.get('sim_s') or 0 for r in s['results']), '.0f')} s")
    for f in s["failed"]:
        lines.append(f"FAILED flight-{f['flight']:03d} seed {f['seed']} ({f['faults'].get('kind', 'none')}, "
                     f"wind {wind_text(f['wind_mps'])}): {f['reason']}")
    return "\n".join(lines)
