"""The air: steady wind and seeded turbulence (sitl.wind), and what the simulation does with it."""

import numpy as np
import pytest

from protocol.scenario import Wind
from sitl.simulation import Simulation
from sitl.wind import VERTICAL_SIGMA_RATIO, WindField


def test_steady_wind_blows_from_where_it_is_named_from():
    f = WindField(Wind(speed_mps=4.0, from_deg=0.0))
    assert f.update(0.02, (0, 0, 0)) == pytest.approx([0.0, -4.0, 0.0], abs=1e-12)
    assert not f.turbulent


@pytest.mark.slow
def test_turbulence_has_its_variance_and_correlation_length_and_is_seeded():
    w = Wind(speed_mps=5.0, from_deg=270.0, turbulence_mps=0.7, turbulence_length_m=100.0, seed=4)
    f = WindField(w)
    dt = 0.02
    samples = np.array([f.update(dt, (0.0, 0.0, 0.0)) for _ in range(200_000)])  # 4000 s
    gust = samples - w.velocity_mps
    assert gust.mean(axis=0) == pytest.approx([0, 0, 0], abs=0.15)
    assert gust.std(axis=0) == pytest.approx([0.7, 0.7, 0.7 * VERTICAL_SIGMA_RATIO], rel=0.15)
    # Correlation time L / airspeed = 100 m / 5 m/s = 20 s: correlation exp(-1) one lag later.
    lag = int(20.0 / dt)
    x = gust[:, 0]
    rho = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert rho == pytest.approx(np.exp(-1.0), abs=0.12)
    again = WindField(w)
    assert np.array_equal(again.update(dt, (0, 0, 0)), samples[0])
    other = WindField(Wind(speed_mps=5.0, turbulence_mps=0.7, seed=5))
    assert not np.allclose(other.update(dt, (0, 0, 0)), samples[0])


def test_the_simulation_flies_in_the_scenario_wind_and_carries_its_parcels(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 50.0),
                     wind=Wind(speed_mps=5.0, from_deg=270.0))
    assert sim.mass_kg == pytest.approx(0.5)
    sim.load_parcels([0.12, 0.08])
    assert sim.mass_kg == pytest.approx(0.7) and sim.payload_kg == pytest.approx(0.2)
    assert sim.release_parcel() == pytest.approx(0.12)
    assert sim.mass_kg == pytest.approx(0.58)
    sim.run(np.full(4, sim.params.hover_rpm), 500)
    # Pushed east by the westerly wind.
    assert sim.state.velocity_mps[0] > 0.1
    assert sim.wind_mps == pytest.approx([5.0, 0.0, 0.0], abs=1e-12)
