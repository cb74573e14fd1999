"""The fleet's separation figures: one documented place (docs/FLEET.md quotes them).

Why these numbers: a Hummingbird's position is known to ~1-2 m (GPS + the
estimator, docs/ESTIMATION.md) and the guidance tracks its path within ~1 m in
still air; 3 m per drone covers both with a margin. The planned timing comes
from the flight model (``protocol.flight_model``), which predicts the SITL's
sortie times within a few per cent; a sortie's clock error is taken as 5 s at
release (the pad time varies with the link and the pack swap) growing by 4 %
of the time flown (wind, corners, the balcony stops).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SeparationRules:
    """Strategic and tactical separation between drones of one fleet."""

    min_separation_m: float = 10.0
    """Least distance between any two drones outside the truck's column (the issue's minimum)."""
    position_uncertainty_m: float = 3.0
    """Per drone: where it may be off its planned path (estimator + tracking)."""
    timing_uncertainty_s: float = 5.0
    """Per drone, at release: how early or late it may be along its planned path."""
    timing_growth: float = 0.04
    """Per drone: the timing uncertainty grows by this many seconds per second flown."""
    sample_dt_s: float = 0.5
    """Planned tracks are compared at this step (a 10 m/s drone moves 5 m: half a step is added)."""
    cruise_speed_mps: float = 10.0
    """For the half-step allowance of the sampling."""
    lookahead_s: float = 6.0
    """Tactical: how far ahead the pairwise closest approach is predicted from telemetry."""
    resume_margin_m: float = 5.0
    """Tactical: a held drone resumes when the predicted separation is this much above the minimum."""
    release_step_s: float = 10.0
    """Strategic: a sortie that conflicts at every altitude and route is tried again this much later."""
    max_release_delay_s: float = 1800.0
    """Strategic: give up releasing a sortie after waiting this long (an error, never a silent overlap)."""
    altitude_offsets_m: tuple[float, ...] = (15.0, 30.0)
    """Strategic: the other altitudes tried, above the planned path's cruise points."""

    def __post_init__(self) -> None:
        for name in ("min_separation_m", "sample_dt_s", "cruise_speed_mps", "lookahead_s",
                     "release_step_s", "max_release_delay_s"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"SeparationRules.{name} = {v!r}: must be positive")
        for name in ("position_uncertainty_m", "timing_uncertainty_s", "timing_growth", "resume_margin_m"):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"SeparationRules.{name} = {v!r}: must not be negative")

    @property
    def strategic_distance_m(self) -> float:
        """Two planned volumes meet when their centre lines come closer than this."""
        return (self.min_separation_m + 2.0 * self.position_uncertainty_m
                + 0.5 * self.sample_dt_s * self.cruise_speed_mps)


__all__ = ["SeparationRules"]
