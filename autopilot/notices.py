"""Notices: what the executor and the commander tell the node to report to the ground station."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StatusText:
    severity: int
    """MAV_SEVERITY_*."""
    text: str


@dataclass(frozen=True)
class ItemReached:
    seq: int


@dataclass(frozen=True)
class CurrentChanged:
    seq: int


@dataclass(frozen=True)
class ParcelReleased:
    seq: int | None
    """The DO_GRIPPER mission item (None: a MAV_CMD_DO_GRIPPER command outside the mission)."""
    count: int
    position_m: tuple[float, float, float]
    mass_kg: float = 0.0
    """The mass the mission declared for it (DO_GRIPPER param3; 0: not declared)."""


@dataclass(frozen=True)
class LandedAndDisarm:
    """Touchdown detected at the end of a landing: the commander disarms."""


Notice = StatusText | ItemReached | CurrentChanged | ParcelReleased | LandedAndDisarm

__all__ = ["CurrentChanged", "ItemReached", "LandedAndDisarm", "Notice", "ParcelReleased", "StatusText"]
