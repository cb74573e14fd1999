"""Battery: energy from rotor power, voltage sag, remaining charge."""

import math

import numpy as np
import pytest

from protocol.airframe import (
    AVIONICS_POWER_W,
    DRIVE_EFFICIENCY,
    MAX_TAKEOFF_MASS_KG,
    PUBLISHED_HOVER_ENDURANCE_S,
    STOCK_PACK,
)
from sitl.battery import Battery, BatteryParams, cell_ocv_v, hover_endurance_s
from sitl.dynamics import ROTOR, RPM_TO_RADPS
from sitl.simulation import Simulation


def test_battery_energy_matches_integrated_rotor_power(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 50.0))
    p = sim.params
    bp = sim.battery.params
    rng = np.random.default_rng(7)
    shaft_j = 0.0
    n = 5000
    for _ in range(n):
        cmd = np.full(4, p.hover_rpm + rng.uniform(-300, 300))  # collective only: no tumbling
        w0 = sim.x[ROTOR].copy()
        sim.step(cmd)
        w1 = sim.x[ROTOR]
        # Independent check: trapezoid of sum kM w^2 * Omega over the step.
        pw = [float(np.sum(p.k_moment_nm_per_rpm2 * w**3 * RPM_TO_RADPS)) for w in (w0, w1)]
        shaft_j += 0.5 * (pw[0] + pw[1]) * sim.dt_s
    assert not sim.crashed and not sim.landed
    b = sim.battery_state()
    t = n * sim.dt_s
    expected_load_j = shaft_j / bp.motor_efficiency + bp.avionics_w * t
    assert b.load_energy_j == pytest.approx(expected_load_j, rel=1e-3)
    assert sim.rotor_energy_j == pytest.approx(shaft_j, rel=1e-3)
    # Hover shaft power of the Hummingbird: 4 kM w^3 2pi/60 ~ 56 W.
    assert shaft_j / t == pytest.approx(56.0, rel=0.05)
    # Cells give load plus I^2 R heat.
    assert b.energy_used_j > b.load_energy_j


def test_voltage_sags_under_load_and_with_discharge():
    bat = Battery(BatteryParams(capacity_wh=45.0))
    assert bat.state().voltage_v == pytest.approx(12.6)
    bat.update(60.0 * 1.0, 1.0)  # 60 W shaft for 1 s
    light = bat.state()
    assert light.voltage_v < 12.6 and light.current_a > 0
    ocv = 3 * cell_ocv_v(bat.soc)  # the OCV the next update starts from
    bat.update(200.0 * 1.0, 1.0)
    heavy = bat.state()
    assert heavy.current_a > light.current_a and heavy.voltage_v < light.voltage_v
    assert heavy.voltage_v == pytest.approx(ocv - heavy.current_a * bat.params.internal_resistance_ohm)
    assert heavy.power_w == pytest.approx(200.0 / DRIVE_EFFICIENCY + AVIONICS_POWER_W)


def test_remaining_percent_counts_charge_against_capacity():
    bp = BatteryParams(capacity_wh=45.0)
    bat = Battery(bp)
    for _ in range(600):  # 10 min at ~70 W load
        bat.update(56.0, 1.0)
    s = bat.state()
    assert s.remaining_pct == pytest.approx(100.0 * (1 - s.consumed_mah * 3.6 / bp.capacity_c))
    # 70 W for 10 min is ~12 Wh of 45 Wh: roughly 25 % used.
    assert 65.0 < s.remaining_pct < 80.0
    assert s.voltage_v < 12.0


def test_ocv_curve_is_monotonic():
    v = [cell_ocv_v(s) for s in np.linspace(0, 1, 101)]
    assert all(b >= a for a, b in zip(v, v[1:], strict=False))
    assert v[0] == pytest.approx(3.27) and v[-1] == pytest.approx(4.2)
    assert cell_ocv_v(-1.0) == v[0] and cell_ocv_v(2.0) == v[-1]


@pytest.mark.parametrize("bad", [{"capacity_wh": 0.0}, {"motor_efficiency": 1.5}, {"cells": 0}])
def test_bad_battery_parameters_are_named(bad):
    with pytest.raises(ValueError, match="BatteryParams"):
        BatteryParams(**bad)


def test_battery_state_is_current_between_updates(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 50.0))
    hover = np.full(4, sim.params.hover_rpm)
    sim.run(hover, 3)  # fewer steps than the battery's update period
    assert sim.battery_state().load_energy_j > 0
    assert math.isfinite(sim.battery_state().voltage_v)


def test_hover_endurance_on_the_stock_pack_is_the_published_figure_within_10_percent():
    """AscTec: ~20 min hover without payload, ~12 min with the full 200 g (stock 3S 2100 mAh)."""
    assert STOCK_PACK.capacity_wh == pytest.approx(23.31)
    for mass_kg, published_s in PUBLISHED_HOVER_ENDURANCE_S:
        model_s = hover_endurance_s(mass_kg)
        assert model_s == pytest.approx(published_s, rel=0.10), (mass_kg, model_s / 60)
    # The heavier vehicle empties the pack sooner, as momentum theory says (P ~ m^1.5).
    assert hover_endurance_s(MAX_TAKEOFF_MASS_KG) < 0.65 * hover_endurance_s(0.5)


def test_a_pack_fitted_part_charged_starts_there():
    bat = Battery(BatteryParams(), remaining_pct=40.0)
    assert bat.state().remaining_pct == pytest.approx(40.0)
    assert bat.state().voltage_v == pytest.approx(3 * cell_ocv_v(0.4))
    with pytest.raises(ValueError, match="remaining_pct"):
        Battery(BatteryParams(), remaining_pct=120.0)
