"""The imported-city file: every building's triangle mesh and source id in one ``.npz``.

``gcs city import`` writes it and a scenario's ``[city] buildings = "city.npz"``
reads it (both processes), so one file load gives the whole city instead
of one OBJ per building. Arrays (``numpy.savez_compressed``, no pickles):

- ``vertices_m`` (n, 3) float64: ENU metres about the scenario's home;
- ``triangles`` (k, 3) int32: indices into each building's own vertices;
- ``vertex_start``, ``triangle_start`` (b + 1) int64: building i owns
  vertices ``vertex_start[i]:vertex_start[i+1]`` and likewise triangles;
- ``source_ids`` (b,) str: the id in the source file; ``closed`` (b,) bool:
  the mesh is watertight (only then has it an inside);
- ``meta`` (): a JSON string (format, source file, CRS, origin, counts).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from protocol.obstacle_types import BuildingMesh
from protocol.scenario_error import ScenarioError

FORMAT = "gcs-city-1"
_KEYS = ("vertices_m", "triangles", "vertex_start", "triangle_start", "source_ids", "closed", "meta")


def write_city(path: str | Path, buildings: list[BuildingMesh], meta: dict) -> Path:
    """Write buildings (ENU metres) and a metadata dict to one compressed ``.npz``."""
    path = Path(path)
    vs = np.cumsum([0] + [len(b.vertices_m) for b in buildings]).astype(np.int64)
    ts = np.cumsum([0] + [len(b.triangles) for b in buildings]).astype(np.int64)
    verts = np.concatenate([b.vertices_m for b in buildings]) if buildings else np.zeros((0, 3))
    tris = np.concatenate([b.triangles for b in buildings]) if buildings else np.zeros((0, 3))
    with path.open("wb") as f:
        np.savez_compressed(
            f,
            vertices_m=verts.astype(np.float64),
            triangles=tris.astype(np.int32),
            vertex_start=vs,
            triangle_start=ts,
            source_ids=np.array([b.source_id for b in buildings], dtype=str),
            closed=np.array([b.closed for b in buildings], dtype=bool),
            meta=np.array(json.dumps({"format": FORMAT, **meta})),
        )
    return path


def read_city_meta(path: str | Path) -> dict:
    """The metadata dict of a city file."""
    with _open(path) as z:
        return json.loads(str(z["meta"]))


def read_city(path: str | Path) -> tuple[BuildingMesh, ...]:
    """Every building of a city file, checked for shape and finite coordinates."""
    path = Path(path)
    with _open(path) as z:
        missing = [k for k in _KEYS if k not in z.files]
        if missing:
            raise ScenarioError(f"{path}: not a city file (missing arrays {missing})")
        meta = json.loads(str(z["meta"]))
        if meta.get("format") != FORMAT:
            raise ScenarioError(f"{path}: format {meta.get('format')!r}, expected {FORMAT!r}")
        verts, tris = z["vertices_m"], z["triangles"]
        vs, ts, ids, closed = z["vertex_start"], z["triangle_start"], z["source_ids"], z["closed"]
    n = len(ids)
    if (verts.ndim != 2 or verts.shape[1] != 3 or tris.ndim != 2 or tris.shape[1] != 3
            or len(vs) != n + 1 or len(ts) != n + 1 or len(closed) != n
            or vs[-1] != len(verts) or ts[-1] != len(tris)):
        raise ScenarioError(f"{path}: inconsistent array shapes (damaged city file)")
    if not np.isfinite(verts).all():
        raise ScenarioError(f"{path}: vertices_m holds NaN or infinite values")
    out = []
    for i in range(n):
        v = verts[vs[i] : vs[i + 1]]
        t = tris[ts[i] : ts[i + 1]]
        if len(t) == 0 or t.min() < 0 or t.max() >= len(v):
            raise ScenarioError(f"{path}: building {ids[i]}: triangle indices out of range or no triangles")
        out.append(BuildingMesh(str(ids[i]), v, t, bool(closed[i])))
    return tuple(out)


def _open(path: str | Path):
    path = Path(path)
    try:
        return np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except (OSError, ValueError) as e:
        raise ScenarioError(f"{path}: not a city file: {e}") from None


__all__ = ["FORMAT", "read_city", "read_city_meta", "write_city"]
