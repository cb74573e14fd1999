"""The study's city format: one box per line, ``min_x,min_y,min_z,len_x,len_y,len_z``.

The study's model is at 1:100, so its files load with ``scale=100`` to get
metres. Other cities in the same format load the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

from protocol.obstacle_types import Box
from protocol.scenario_error import ScenarioError


def load_boxes_csv(path: str | Path, scale: float = 1.0, decimals: int = 3) -> list[Box]:
    """Read a box CSV, multiply by ``scale`` and round to ``decimals`` (mm).

    Rounding removes the float32 noise of the study's export (277.50008 m).
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read: {e}") from None
    boxes = []
    for n, line in enumerate(lines, start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split(",")
        if len(parts) != 6:
            raise ScenarioError(f"{path}:{n}: expected 6 comma-separated numbers, got {len(parts)}")
        try:
            v = [float(p) for p in parts]
        except ValueError:
            raise ScenarioError(f"{path}:{n}: {line!r}: not a number") from None
        if not all(math.isfinite(x) for x in v):
            raise ScenarioError(f"{path}:{n}: {line!r}: not finite")
        v = [round(x * scale, decimals) for x in v]
        if min(v[3:]) <= 0:
            raise ScenarioError(f"{path}:{n}: box size {v[3:]} must be positive")
        boxes.append(Box(tuple(v[:3]), tuple(v[3:])))
    if not boxes:
        raise ScenarioError(f"{path}: no boxes")
    return boxes


def load_points_csv(path: str | Path, scale: float = 1.0, decimals: int = 3) -> list[tuple]:
    """Read ``x,y,z`` points, one per line (targets), or one coordinate per line (the start)."""
    path = Path(path)
    try:
        rows = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read: {e}") from None
    try:
        if all("," not in r for r in rows) and len(rows) == 3:
            vals = [[float(r) for r in rows]]
        else:
            vals = [[float(x) for x in r.split(",")] for r in rows]
    except ValueError:
        raise ScenarioError(f"{path}: not numbers") from None
    out = []
    for n, v in enumerate(vals, start=1):
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            raise ScenarioError(f"{path}:{n}: expected 3 finite numbers, got {v}")
        out.append(tuple(round(x * scale, decimals) for x in v))
    return out


def study_scenario_dict(
    boxes_csv: str | Path,
    start_csv: str | Path,
    targets_csv: str | Path,
    *,
    name: str,
    home_lat_deg: float,
    home_lon_deg: float,
    scale: float = 100.0,
    margin_m: float = 50.0,
    ceiling_m: float = 1000.0,
) -> dict:
    """A scenario (as the TOML table tree) from the study's three CSV files.

    Bounds are the boxes' footprint plus ``margin_m``, from the ground to ``ceiling_m``.
    """
    boxes = load_boxes_csv(boxes_csv, scale)
    (start,) = load_points_csv(start_csv, scale)
    targets = load_points_csv(targets_csv, scale)
    lo = [min(b.min_m[i] for b in boxes) - margin_m for i in range(2)]
    hi = [max(b.max_m[i] for b in boxes) + margin_m for i in range(2)]
    return {
        "name": name,
        "home": {"lat_deg": home_lat_deg, "lon_deg": home_lon_deg, "alt_amsl_m": 0.0},
        "truck": {"position_m": list(start), "pad_size_m": [3.0, 3.0]},
        "limits": {},
        "city": {
            "bounds_min_m": [round(lo[0], 3), round(lo[1], 3), 0.0],
            "bounds_max_m": [round(hi[0], 3), round(hi[1], 3), ceiling_m],
            "extend_to_ground": True,
            "boxes": [{"min_m": list(b.min_m), "size_m": list(b.size_m)} for b in boxes],
        },
        "targets": [{"name": f"G{i + 1}", "position_m": list(t)} for i, t in enumerate(targets)],
    }
