"""The airframe both processes describe: the AscTec Hummingbird of the study's Table I.

The simulator flies it as truth (``sitl.dynamics.HummingbirdParams`` adds the
motor lag and drag a real airframe has but no autopilot knows exactly), the
autopilot's controller mixes for it (``autopilot.control.AirframeParams``),
and the ground station predicts flight energy from its rotor constants. They
run in different processes but describe one vehicle type, so its numbers are
written down once, here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

GRAVITY_MPS2 = 9.80665
"""Standard gravity (CGPM 1901): the one value the simulator, the autopilot and the ground station use."""


@dataclass(frozen=True)
class Airframe:
    """Rigid-body and rotor constants; rotor force F = kF*w², moment M = kM*w², w in rpm."""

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


HUMMINGBIRD = Airframe()
