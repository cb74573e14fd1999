"""LiPo battery drained by rotor power: does the route fit the battery?

Electrical load = rotor shaft power / motor+ESC efficiency + avionics:
shaft power per rotor is ``M_i * Omega_i = kM w_i**2 * (w_i * 2 pi / 60)`` W
(w in rpm), integrated exactly inside the RK4 step (``sitl.dynamics``
``IX_MECH_ENERGY``), so the battery sees the energy of every physics step
however rarely it is updated.

Pack model (3S LiPo, as the Hummingbird flies): open-circuit voltage per cell
from a typical LiPo discharge curve against state of charge, a series
internal resistance, terminal voltage ``V = OCV - I R``; the current that
delivers load power P solves ``P = (OCV - I R) I``. Charge is counted in
coulombs against ``capacity_wh / nominal_voltage``; remaining percent is the
state of charge. Energy drawn from the cells is ``OCV * I`` (load plus the
``I^2 R`` heat).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from protocol.airframe import (
    AVIONICS_POWER_W,
    DRIVE_EFFICIENCY,
    GRAVITY_MPS2,
    STOCK_PACK,
    BatteryPack,
    rotor_shaft_power_w,
)

# Typical LiPo open-circuit voltage per cell vs state of charge (0..1).
_SOC = (0.0, 0.05, 0.10, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.0)
_OCV_CELL_V = (3.27, 3.61, 3.69, 3.73, 3.77, 3.79, 3.82, 3.87, 3.92, 3.97, 4.06, 4.20)


def cell_ocv_v(soc: float) -> float:
    """Open-circuit cell voltage at state of charge ``soc`` (clamped to 0..1)."""
    s = min(1.0, max(0.0, soc))
    for i in range(1, len(_SOC)):
        if s <= _SOC[i]:
            f = (s - _SOC[i - 1]) / (_SOC[i] - _SOC[i - 1])
            return _OCV_CELL_V[i - 1] + f * (_OCV_CELL_V[i] - _OCV_CELL_V[i - 1])
    return _OCV_CELL_V[-1]


@dataclass(frozen=True)
class BatteryParams:
    """The pack (default the Hummingbird's stock 3S 2100 mAh) and the drive it feeds
    (efficiency and avionics from ``protocol.airframe``, where they are calibrated)."""

    capacity_wh: float = STOCK_PACK.capacity_wh
    cells: int = STOCK_PACK.cells
    nominal_cell_v: float = STOCK_PACK.nominal_cell_v
    internal_resistance_ohm: float = STOCK_PACK.internal_resistance_ohm
    """Whole pack, series."""
    motor_efficiency: float = DRIVE_EFFICIENCY
    """Shaft power / electrical power of motor and ESC together."""
    avionics_w: float = AVIONICS_POWER_W
    """Autopilot, radio, GPS: drawn whenever the battery is connected."""

    @classmethod
    def from_pack(cls, pack: BatteryPack) -> BatteryParams:
        return cls(capacity_wh=pack.capacity_wh, cells=pack.cells, nominal_cell_v=pack.nominal_cell_v,
                   internal_resistance_ohm=pack.internal_resistance_ohm)

    def __post_init__(self):
        if not self.capacity_wh > 0:
            raise ValueError(f"BatteryParams.capacity_wh = {self.capacity_wh}: must be > 0")
        if self.cells < 1:
            raise ValueError(f"BatteryParams.cells = {self.cells}: must be >= 1")
        if not 0 < self.motor_efficiency <= 1:
            raise ValueError(f"BatteryParams.motor_efficiency = {self.motor_efficiency}: must be in (0, 1]")
        if self.internal_resistance_ohm < 0 or self.avionics_w < 0:
            raise ValueError("BatteryParams: internal_resistance_ohm and avionics_w must be >= 0")

    @property
    def capacity_c(self) -> float:
        return self.capacity_wh * 3600.0 / (self.cells * self.nominal_cell_v)


@dataclass(frozen=True)
class BatteryState:
    voltage_v: float
    current_a: float
    remaining_pct: float
    consumed_mah: float
    energy_used_j: float
    """Energy taken from the cells (load plus internal heat)."""
    load_energy_j: float
    """Energy delivered to motors and avionics."""
    power_w: float
    """Load power over the last update."""


class Battery:
    """Integrates the electrical load; call :meth:`update` with rotor shaft energy."""

    def __init__(self, params: BatteryParams | None = None, remaining_pct: float = 100.0):
        self.params = params or BatteryParams()
        if not 0 <= remaining_pct <= 100:
            raise ValueError(f"Battery remaining_pct = {remaining_pct!r}: must be within [0, 100]")
        self._charge_used_c = (1.0 - remaining_pct / 100.0) * self.params.capacity_c
        self._energy_used_j = 0.0
        self._load_energy_j = 0.0
        self._current_a = 0.0
        self._power_w = 0.0
        self._voltage_v = self.params.cells * cell_ocv_v(self.soc)

    @property
    def soc(self) -> float:
        return max(0.0, 1.0 - self._charge_used_c / self.params.capacity_c)

    def update(self, shaft_energy_j: float, dt_s: float) -> None:
        """Drain the battery by ``dt_s`` of flight whose rotors did ``shaft_energy_j`` of work."""
        if dt_s <= 0:
            return
        pr = self.params
        p_load = shaft_energy_j / dt_s / pr.motor_efficiency + pr.avionics_w
        ocv = pr.cells * cell_ocv_v(self.soc)
        r = pr.internal_resistance_ohm
        if r > 0:
            disc = ocv * ocv - 4.0 * r * p_load
            # Beyond the pack's maximum power the voltage collapses to OCV/2.
            i = (ocv - math.sqrt(disc)) / (2.0 * r) if disc > 0 else ocv / (2.0 * r)
        else:
            i = p_load / ocv
        self._current_a = i
        self._voltage_v = ocv - i * r
        self._power_w = p_load
        self._charge_used_c += i * dt_s
        self._energy_used_j += ocv * i * dt_s
        self._load_energy_j += p_load * dt_s

    def state(self) -> BatteryState:
        return BatteryState(
            voltage_v=self._voltage_v,
            current_a=self._current_a,
            remaining_pct=100.0 * self.soc,
            consumed_mah=self._charge_used_c / 3.6,
            energy_used_j=self._energy_used_j,
            load_energy_j=self._load_energy_j,
            power_w=self._power_w,
        )


def hover_endurance_s(mass_kg: float, params: BatteryParams | None = None, dt_s: float = 1.0) -> float:
    """Time a full pack keeps a vehicle of ``mass_kg`` hovering (to 0 % charge).

    The Table I rotors at hover thrust (``protocol.airframe.rotor_shaft_power_w``),
    drained through this module's pack model: the figure calibrated against
    AscTec's published endurance (docs/PHYSICS.md).
    """
    bat = Battery(params)
    capacity_mah = bat.params.capacity_c / 3.6
    shaft_w = rotor_shaft_power_w(mass_kg * GRAVITY_MPS2)
    t = 0.0
    while True:
        before = bat.state().consumed_mah
        bat.update(shaft_w * dt_s, dt_s)
        after = bat.state().consumed_mah
        if after >= capacity_mah:
            return t + dt_s * (capacity_mah - before) / (after - before)  # the last step, in part
        t += dt_s
