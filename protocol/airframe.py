"""The vehicle both processes describe: the AscTec Hummingbird, its battery packs and its payload.

Every physical assumption of the product lives here (docs/PHYSICS.md gives
the sources, the fits and their residuals):

* the rigid-body and rotor constants of the study's Table I (:class:`Airframe`);
* the mass budget: the study's 0.5 kg is the Hummingbird *with* its stock pack,
  so the airframe without a pack is ``DRY_MASS_KG`` = 0.5 - ``STOCK_PACK.mass_kg``;
  the vehicle flies at dry mass + pack + the parcels on board; AscTec's 200 g
  payload on the stock pack makes the maximum take-off mass 0.70 kg;
* the battery packs (:class:`BatteryPack`, the default the stock 3S 2100 mAh LiPo);
* the electrical power model, calibrated against AscTec's published hover
  endurance (``DRIVE_EFFICIENCY``, ``AVIONICS_POWER_W``);
* the aerodynamic drag, which acts on the air-relative velocity (wind).

The simulator flies this as truth (``sitl.dynamics.HummingbirdParams`` adds the
motor lag), the autopilot's controller mixes for it
(``autopilot.control.AirframeParams``) and the ground station predicts time and
energy from it. They run in different processes but describe one vehicle type,
so its numbers are written down once, here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

GRAVITY_MPS2 = 9.80665
"""Standard gravity (CGPM 1901): the one value the simulator, the autopilot and the ground station use."""


@dataclass(frozen=True)
class Airframe:
    """Rigid-body and rotor constants; rotor force F = kF*w², moment M = kM*w², w in rpm.

    ``mass_kg`` is the flying mass (default: the study's 0.5 kg, the Hummingbird
    with its stock pack and no parcel); the simulation and the controller change
    it as packs and parcels change (:func:`vehicle_mass_kg`).
    """

    mass_kg: float = 0.5
    arm_length_m: float = 0.175
    """Centre of mass to rotor axis."""
    k_force_n_per_rpm2: float = 6.11e-8
    k_moment_nm_per_rpm2: float = 1.5e-9
    inertia_xx_kgm2: float = 2.32e-3
    inertia_yy_kgm2: float = 2.32e-3
    inertia_zz_kgm2: float = 4.0e-3
    rotor_min_rpm: float = 1200.0
    rotor_max_rpm: float = 7800.0
    gravity_mps2: float = GRAVITY_MPS2

    def __post_init__(self):
        for f in fields(Airframe):
            v = getattr(self, f.name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{type(self).__name__}.{f.name} = {v!r}: must be finite and >= 0")
            if v == 0 and f.name != "rotor_min_rpm":
                raise ValueError(f"{type(self).__name__}.{f.name} = {v!r}: must be positive")
        if self.rotor_min_rpm >= self.rotor_max_rpm:
            raise ValueError(f"{type(self).__name__}: rotor_min_rpm {self.rotor_min_rpm} >= "
                             f"rotor_max_rpm {self.rotor_max_rpm}")

    @property
    def hover_rpm(self) -> float:
        """Rotor speed at which the four rotors carry the weight."""
        return math.sqrt(self.mass_kg * self.gravity_mps2 / (4.0 * self.k_force_n_per_rpm2))

    @property
    def max_thrust_n(self) -> float:
        return 4.0 * self.k_force_n_per_rpm2 * self.rotor_max_rpm ** 2


HUMMINGBIRD = Airframe()


@dataclass(frozen=True)
class BatteryPack:
    """A LiPo pack: what the scenario's ``[battery]`` table describes."""

    name: str = "AscTec 3S 2100 mAh LiPo"
    cells: int = 3
    capacity_mah: float = 2100.0
    mass_kg: float = 0.17
    """The stock pack: 3S 2100 mAh LiPo packs of its class weigh 160-185 g (about
    140 Wh/kg); 170 g leaves 0.33 kg for the airframe within the study's 0.5 kg."""
    nominal_cell_v: float = 3.7
    internal_resistance_ohm: float = 0.06
    """Whole pack, series (about 20 mOhm per cell)."""

    def __post_init__(self):
        if not (isinstance(self.cells, int) and self.cells >= 1):
            raise ValueError(f"BatteryPack.cells = {self.cells!r}: must be an integer >= 1")
        for name in ("capacity_mah", "mass_kg", "nominal_cell_v"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"BatteryPack.{name} = {v!r}: must be positive")
        if not (math.isfinite(self.internal_resistance_ohm) and self.internal_resistance_ohm >= 0):
            raise ValueError(f"BatteryPack.internal_resistance_ohm = {self.internal_resistance_ohm!r}: "
                             "must be >= 0")

    @property
    def nominal_voltage_v(self) -> float:
        return self.cells * self.nominal_cell_v

    @property
    def capacity_wh(self) -> float:
        return self.capacity_mah / 1000.0 * self.nominal_voltage_v

    @property
    def specific_energy_wh_per_kg(self) -> float:
        return self.capacity_wh / self.mass_kg


STOCK_PACK = BatteryPack()
"""The Hummingbird's stock pack: 3S 2100 mAh, 23.3 Wh, 0.17 kg."""

DRY_MASS_KG = round(HUMMINGBIRD.mass_kg - STOCK_PACK.mass_kg, 9)
"""Airframe, motors, avionics, gripper: the study's 0.5 kg without the stock pack (0.33 kg)."""
PAYLOAD_ON_STOCK_PACK_KG = 0.20
"""AscTec's published payload for the Hummingbird."""
MAX_TAKEOFF_MASS_KG = round(HUMMINGBIRD.mass_kg + PAYLOAD_ON_STOCK_PACK_KG, 9)
"""0.70 kg: a heavier pack takes its extra mass out of the payload."""
DEFAULT_PARCEL_KG = 0.05
"""A parcel whose mass the scenario does not give (a small package: medicine, keys, a phone)."""

DRIVE_EFFICIENCY = 0.84
"""Rotor shaft power / electrical power of motors and ESCs: fitted to AscTec's published
hover endurance (docs/PHYSICS.md: 20 min without payload, 12 min with 200 g)."""
AVIONICS_POWER_W = 3.0
"""AutoPilot board, GPS and radio (about 0.27 A at 11.1 V): an assumption, drawn whenever powered."""
DRAG_N_PER_MPS = 0.05
"""Linear body drag on the air-relative velocity: 0.5 N at 10 m/s airspeed (about a
3-4 degree cruise tilt at 0.5-0.7 kg); an assumption, the study gives no value."""

PUBLISHED_HOVER_ENDURANCE_S = ((HUMMINGBIRD.mass_kg, 20.0 * 60.0),
                               (MAX_TAKEOFF_MASS_KG, 12.0 * 60.0))
"""AscTec's published Hummingbird flight times on the stock pack: (flying mass, s)."""


def vehicle_mass_kg(pack: BatteryPack = STOCK_PACK, payload_kg: float = 0.0) -> float:
    """Flying mass: airframe + pack + parcels on board."""
    return DRY_MASS_KG + pack.mass_kg + payload_kg


def payload_limit_kg(pack: BatteryPack = STOCK_PACK) -> float:
    """Parcels the vehicle can carry with this pack (<= 0: it cannot take off with one).

    Rounded to the microgram, so parcels that add up to the limit in decimal fit.
    """
    return round(MAX_TAKEOFF_MASS_KG - DRY_MASS_KG - pack.mass_kg, 9)


def rotor_shaft_power_w(thrust_n: float, airframe: Airframe = HUMMINGBIRD) -> float:
    """Shaft power of four equal rotors giving ``thrust_n`` together: 4 kM w³ (2 pi / 60)."""
    w2 = max(thrust_n, 0.0) / (4.0 * airframe.k_force_n_per_rpm2)
    return 4.0 * airframe.k_moment_nm_per_rpm2 * w2 * math.sqrt(w2) * (2.0 * math.pi / 60.0)


def pack_current_a(load_w: float, ocv_v: float, resistance_ohm: float) -> float:
    """Current that delivers ``load_w`` from a pack of open-circuit ``ocv_v``: P = (OCV - I R) I."""
    if resistance_ohm <= 0:
        return load_w / ocv_v
    disc = ocv_v * ocv_v - 4.0 * resistance_ohm * load_w
    # Beyond the pack's maximum power the voltage collapses to OCV/2.
    return (ocv_v - math.sqrt(disc)) / (2.0 * resistance_ohm) if disc > 0 else ocv_v / (2.0 * resistance_ohm)
