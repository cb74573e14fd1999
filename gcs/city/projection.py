"""Any EPSG coordinate system -> WGS-84 -> the scenario's local ENU metres.

pyproj (PROJ) does the datum and grid work; the last step is
:class:`protocol.geodesy.GeoOrigin`'s own local mapping, so an imported
building sits exactly where the mission builder and the vehicle put the same
latitude and longitude. Heights: the project's world has flat ground at
z = 0, so each building keeps its height above its own lowest vertex and
stands on the ground (terrain is flattened; reported by the command).
"""

from __future__ import annotations

import numpy as np

from protocol.geodesy import GeoOrigin
from protocol.scenario_error import ScenarioError


def to_lonlat(xy: np.ndarray, crs: str) -> np.ndarray:
    """(n, 2) coordinates in ``crs`` -> (n, 2) longitude, latitude in degrees (WGS-84)."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    if crs.upper() in ("EPSG:4326", "EPSG:4979"):
        return xy.copy()
    from pyproj import CRS, Transformer
    from pyproj.exceptions import CRSError

    try:
        src = CRS.from_user_input(crs)
    except CRSError as e:
        raise ScenarioError(f"coordinate system {crs!r}: {e}") from None
    horizontal = src.sub_crs_list[0] if src.is_compound else src  # e.g. EPSG:7415 = RD New + NAP
    t = Transformer.from_crs(horizontal, "EPSG:4326", always_xy=True)
    lon, lat = t.transform(xy[:, 0], xy[:, 1])
    out = np.column_stack([lon, lat])
    if not np.isfinite(out).all():
        raise ScenarioError(f"coordinates outside the area of {crs} (the projection gave no position)")
    return out


def lonlat_to_enu(lonlat: np.ndarray, origin: GeoOrigin) -> np.ndarray:
    """(n, 2) lon, lat -> (n, 2) east, north metres, with ``GeoOrigin.to_enu``'s (linear) mapping."""
    lonlat = np.asarray(lonlat, float).reshape(-1, 2)
    base = origin.to_enu(origin.lat_deg, origin.lon_deg, 0.0)
    k_east = origin.to_enu(origin.lat_deg, origin.lon_deg + 1.0, 0.0)[0] - base[0]
    k_north = origin.to_enu(origin.lat_deg + 1.0, origin.lon_deg, 0.0)[1] - base[1]
    return np.column_stack([(lonlat[:, 0] - origin.lon_deg) * k_east + base[0],
                            (lonlat[:, 1] - origin.lat_deg) * k_north + base[1]])


__all__ = ["lonlat_to_enu", "to_lonlat"]
