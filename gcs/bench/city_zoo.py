"""A zoo of seeded box cities the planner has never seen, for ``gcs bench cities`` and the tests.

Each family builds the kind of place where a planner tuned on one city goes
wrong; every city is a plain :class:`~protocol.scenario.Scenario` (boxes as
given: a floating slab is a real overhang or bridge, nothing is extended to
the ground), with a truck on the ground and balconies 1 m from a wall:

- ``dead_end``: a 22-30 m wide street between two long buildings that reach
  almost to the ceiling, closed at one end; the truck stands behind one of
  them near the closed end and a balcony is deep inside (the only way in is
  round the building, several times the straight line);
- ``courtyard``: a ring of buildings round a 30-60 m courtyard, a balcony
  inside 1 m from a wall and 2 m under a slab (the balcony above it);
- ``overhang``: towers with floating slabs sticking out; balconies under them;
- ``bridge``: towers joined by sky bridges; balconies under the bridges;
- ``slot``: pairs of buildings 11.5-14 m apart, balconies inside the slot
  (no point 8 m away is clear by the full margin: the approach is shorter);
- ``dense_grid``: 36-300 buildings on a street grid, some with overhangs;
- ``random_blocks``: 10-40 random, overlapping boxes;
- ``enclosed``: a balcony inside a closed hall (roofed, or with doors
  narrower than twice the clearance) beside one outside; the inner one is
  truly unreachable and listed in :attr:`ZooCity.enclosed`.

Deterministic: city ``i`` of ``zoo(count, seed)`` depends only on (seed, i).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from protocol.geodesy import GeoOrigin
from protocol.obstacles import ObstacleSet
from protocol.scenario import Bounds, Box, FlightLimits, Scenario, Target, Truck

LIMITS = FlightLimits(
    safety_margin_m=5.0, vehicle_radius_m=0.3, balcony_margin_m=0.5, approach_distance_m=8.0
)
"""The reference scenario's limits: every zoo city is flown with the same clearances."""
BALCONY_OFFSET_M = 1.0
"""Balconies sit this far from their wall."""


@dataclass(frozen=True)
class ZooCity:
    name: str
    """``family-index``, e.g. ``dead_end-007``."""
    family: str
    index: int
    scenario: Scenario
    enclosed: tuple[str, ...] = ()
    """Targets that are shut in by construction (no path exists at the clearance)."""


class _City:
    """Boxes, targets and a truck under construction."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.boxes: list[Box] = []
        self.targets: list[tuple[float, float, float]] = []
        self.enclosed: list[int] = []
        self.truck: tuple[float, float, float] | None = None
        self.ceiling_m: float | None = None

    def box(self, lo, hi) -> Box:
        b = Box(tuple(float(v) for v in lo), tuple(float(h - v) for v, h in zip(lo, hi, strict=True)))
        self.boxes.append(b)
        return b

    def wall_balcony(self, b: Box, axis: int, side: int, z: float, along: float = 0.5) -> tuple:
        """A point 1 m out from one vertical face of ``b`` (``along``: 0..1 across the face)."""
        lo, hi = np.array(b.min_m), np.array(b.max_m)
        p = lo + (hi - lo) * 0.5
        other = 1 - axis
        p[other] = lo[other] + (hi[other] - lo[other]) * along
        p[axis] = (hi[axis] + BALCONY_OFFSET_M) if side > 0 else (lo[axis] - BALCONY_OFFSET_M)
        p[2] = z
        return tuple(float(v) for v in p)


def _finish(c: _City, name: str, min_targets: int = 1) -> Scenario | None:
    """The scenario, or None when the random draw left too few valid balconies or no truck spot."""
    need = LIMITS.vehicle_radius_m + LIMITS.balcony_margin_m
    truck = c.truck
    if truck is None:
        return None
    corners = [b.min_m for b in c.boxes] + [b.max_m for b in c.boxes]
    lo = np.minimum(np.min(corners, axis=0) - 60.0, np.array(truck) - 30.0)
    hi = np.maximum(np.max(corners, axis=0) + 60.0, np.array(truck) + 30.0)
    ceiling = c.ceiling_m if c.ceiling_m is not None else float(np.max(corners, axis=0)[2] + 40.0)
    bounds = Bounds((float(lo[0]), float(lo[1]), 0.0), (float(hi[0]), float(hi[1]), ceiling))
    obs = ObstacleSet(c.boxes)
    r = LIMITS.vehicle_radius_m + LIMITS.safety_margin_m
    world = CollisionWorld(obs, bounds, r)
    if obs.clearance_m((truck[0], truck[1], 1.0 + LIMITS.takeoff_altitude_m)) < r + 1.0:
        return None
    if obs.clearance_m((truck[0], truck[1], 0.5)) < 4.0:
        return None
    targets, enclosed = [], []
    for i, p in enumerate(c.targets):
        inside = all(bounds.min_m[k] + need < p[k] < bounds.max_m[k] - need for k in range(3))
        clear = inside and p[2] > need + 0.5 and obs.clearance_m(p) >= need + 0.05
        if clear and _approachable(world, p, c.rng):
            targets.append(Target(f"G{len(targets) + 1}", p))
            if i in c.enclosed:
                enclosed.append(targets[-1].name)
    if len(targets) < min_targets or (c.enclosed and not enclosed):
        return None
    scenario = Scenario(
        name=name,
        home=GeoOrigin(40.758, -73.9855),
        truck=Truck((float(truck[0]), float(truck[1]), 1.0)),
        targets=tuple(targets),
        obstacles=tuple(c.boxes),
        bounds=bounds,
        limits=LIMITS,
        source=f"city zoo {name}",
    )
    return scenario, tuple(enclosed)


def _approachable(world: CollisionWorld, p: tuple, rng: np.random.Generator, tries: int = 4000) -> bool:
    """Some point within the approach distance is clear by the full margin and in straight view.

    Random points of the ball round the balcony, independent of the planner's
    own search (which tries rings of directions): a balcony the planner then
    cannot approach counts against it.
    """
    need = LIMITS.vehicle_radius_m + LIMITS.balcony_margin_m
    d = rng.normal(size=(tries, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    q = np.asarray(p) + d * (LIMITS.approach_distance_m * np.cbrt(rng.random(tries)))[:, None]
    for x in q.tolist():
        if world.point_free(x) and world.segment_free(p, x, need):
            return True
    return False


def _dead_end(c: _City) -> None:
    rng = c.rng
    w, length, t = rng.uniform(22, 30), rng.uniform(150, 300), rng.uniform(20, 40)
    c.ceiling_m = ceiling = rng.uniform(80, 140)
    h = ceiling - rng.uniform(2, 8)  # no way over: the gap under the ceiling is narrower than 2 r
    south = c.box((0, -t, 0), (length + t, 0, h))
    north = c.box((0, w, 0), (length + t, w + t, h))
    end = c.box((length, 0, 0), (length + t, w, h))
    c.truck = (length - rng.uniform(10, 40), -t - rng.uniform(12, 25), 1.0)
    c.targets.append(c.wall_balcony(end, 0, -1, rng.uniform(10, h - 20), rng.uniform(0.3, 0.7)))
    side = south if rng.random() < 0.5 else north
    c.targets.append(
        c.wall_balcony(side, 1, 1 if side is south else -1, rng.uniform(10, h - 20), rng.uniform(0.6, 0.9))
    )
    c.targets.append(c.wall_balcony(north, 1, 1, rng.uniform(10, h - 20), rng.uniform(0.1, 0.9)))


def _slab_above(c: _City, balcony: tuple, wall_axis: int, wall_side: int, gap_m: float = 2.0) -> None:
    """The balcony above: a 0.5 m slab ``gap_m`` over this one, 3-12 m out from the wall, 6-14 m wide."""
    x, y, z = balcony
    p = np.array([x, y, z])
    wall = p[wall_axis] - wall_side * BALCONY_OFFSET_M
    depth, half = c.rng.uniform(3, 12), 0.5 * c.rng.uniform(6, 14)
    lo, hi = p - half, p + half
    lo[2], hi[2] = z + gap_m, z + gap_m + 0.5
    if wall_side > 0:
        lo[wall_axis], hi[wall_axis] = wall, wall + depth
    else:
        lo[wall_axis], hi[wall_axis] = wall - depth, wall
    c.box(lo, hi)


def _courtyard(c: _City) -> None:
    rng = c.rng
    side, t, h = rng.uniform(30, 60), rng.uniform(10, 25), rng.uniform(30, 90)
    c.ceiling_m = h + rng.uniform(30, 80)
    walls = [
        c.box((-t, -t, 0), (side + t, 0, h)),  # south
        c.box((-t, side, 0), (side + t, side + t, h)),  # north
        c.box((-t, 0, 0), (0, side, h)),  # west
        c.box((side, 0, 0), (side + t, side, h)),  # east
    ]
    k = int(rng.integers(4))
    axis, sgn = [(1, 1), (1, -1), (0, 1), (0, -1)][k]
    b = c.wall_balcony(walls[k], axis, sgn, rng.uniform(8, h - 6), rng.uniform(0.2, 0.8))
    c.targets.append(b)
    _slab_above(c, b, axis, sgn)
    out = walls[(k + 1) % 4]
    oaxis, osgn = [(1, -1), (1, 1), (0, -1), (0, 1)][(k + 1) % 4]  # the outer face
    ob = c.wall_balcony(out, oaxis, osgn, rng.uniform(8, h - 6), rng.uniform(0.2, 0.8))
    c.targets.append(ob)
    _slab_above(c, ob, oaxis, osgn)
    c.truck = (-t - rng.uniform(15, 40), side / 2 + rng.uniform(-20, 20), 1.0)
    for _ in range(int(rng.integers(0, 4))):  # neighbours
        x0, y0 = side + t + rng.uniform(15, 40), rng.uniform(-40, side)
        c.box((x0, y0, 0), (x0 + rng.uniform(15, 40), y0 + rng.uniform(15, 40), rng.uniform(20, 120)))


def _overhang(c: _City) -> None:
    rng = c.rng
    n = int(rng.integers(2, 6))
    for i in range(n):
        x0, y0 = i * rng.uniform(70, 110), rng.uniform(-30, 30)
        wx, wy, h = rng.uniform(20, 40), rng.uniform(20, 40), rng.uniform(40, 150)
        tower = c.box((x0, y0, 0), (x0 + wx, y0 + wy, h))
        zs = rng.uniform(15, h - 8)
        out = rng.uniform(10, 25)
        sgn = 1 if rng.random() < 0.5 else -1
        ylo, yhi = (y0 + wy, y0 + wy + out) if sgn > 0 else (y0 - out, y0)
        c.box((x0, ylo, zs), (x0 + wx, yhi, zs + rng.uniform(2, 4)))  # floating slab
        under = zs - rng.uniform(2.5, 6)
        c.targets.append(c.wall_balcony(tower, 1, sgn, under, rng.uniform(0.2, 0.8)))
        if rng.random() < 0.5:  # under the slab's middle, away from the wall
            p = list(c.targets[-1])
            p[1] += sgn * out * rng.uniform(0.3, 0.6)
            c.targets.append(tuple(p))
    c.truck = (-rng.uniform(20, 50), rng.uniform(-60, 60), 1.0)


def _bridge(c: _City) -> None:
    rng = c.rng
    for i in range(int(rng.integers(1, 4))):
        y0 = i * rng.uniform(90, 140)
        d = rng.uniform(30, 80)
        wx, wy = rng.uniform(20, 35), rng.uniform(25, 40)
        h1, h2 = rng.uniform(50, 140), rng.uniform(50, 140)
        a = c.box((0, y0, 0), (wx, y0 + wy, h1))
        c.box((wx + d, y0, 0), (2 * wx + d, y0 + wy, h2))
        zb = rng.uniform(15, min(h1, h2) - 10)
        bw = rng.uniform(10, 20)
        yb = y0 + rng.uniform(0, wy - bw)
        c.box((wx, yb, zb), (wx + d, yb + bw, zb + rng.uniform(3, 6)))  # sky bridge
        c.targets.append((wx + d * rng.uniform(0.3, 0.7), yb + bw / 2, zb - rng.uniform(3, 8)))
        if rng.random() < 0.6:
            c.targets.append(c.wall_balcony(a, 0, 1, rng.uniform(5, zb - 3), rng.uniform(0.0, 1.0)))
    c.truck = (-rng.uniform(30, 60), rng.uniform(-40, 40), 1.0)


def _slot(c: _City) -> None:
    rng = c.rng
    for i in range(int(rng.integers(2, 5))):
        x0 = i * rng.uniform(90, 130)
        w = rng.uniform(11.5, 14.0)  # wider than 2 r = 10.6 m, too narrow for an 8 m approach
        a_w, b_w, dep = rng.uniform(20, 40), rng.uniform(20, 40), rng.uniform(20, 50)
        h = rng.uniform(30, 120)
        a = c.box((x0, 0, 0), (x0 + a_w, dep, h))
        c.box((x0 + a_w + w, 0, 0), (x0 + a_w + w + b_w, dep, rng.uniform(30, 120)))
        c.targets.append(c.wall_balcony(a, 0, 1, rng.uniform(8, h - 8), rng.uniform(0.3, 0.7)))
    c.truck = (-rng.uniform(20, 50), rng.uniform(-50, 80), 1.0)


def _dense_grid(c: _City) -> None:
    rng = c.rng
    nx, ny = int(rng.integers(6, 21)), int(rng.integers(6, 16))
    street, block = rng.uniform(14, 30), rng.uniform(20, 45)
    pitch = street + block
    walls = []
    for i in range(nx):
        for j in range(ny):
            x0, y0 = i * pitch, j * pitch
            h = rng.uniform(15, 120)
            b = c.box((x0, y0, 0), (x0 + block, y0 + block, h))
            walls.append(b)
            if rng.random() < 0.2 and h > 30:  # an overhang into the street
                zs = rng.uniform(12, h - 6)
                out = rng.uniform(3, 0.4 * street)
                c.box((x0, y0 + block, zs), (x0 + block, y0 + block + out, zs + 1.0))
    for _ in range(3):
        b = walls[int(rng.integers(len(walls)))]
        axis, sgn = [(0, 1), (0, -1), (1, -1)][int(rng.integers(3))]
        c.targets.append(c.wall_balcony(b, axis, sgn, rng.uniform(5, b.max_m[2] - 5), rng.uniform(0.2, 0.8)))
    c.truck = (-street / 2 - 12, rng.uniform(0, ny * pitch), 1.0)


def _random_blocks(c: _City) -> None:
    rng = c.rng
    span = rng.uniform(250, 500)
    for _ in range(int(rng.integers(10, 41))):
        x0, y0 = rng.uniform(0, span), rng.uniform(0, span)
        c.box((x0, y0, 0), (x0 + rng.uniform(10, 60), y0 + rng.uniform(10, 60), rng.uniform(10, 150)))
    for _ in range(3):
        b = c.boxes[int(rng.integers(len(c.boxes)))]
        axis, sgn = int(rng.integers(2)), 1 if rng.random() < 0.5 else -1
        c.targets.append(
            c.wall_balcony(b, axis, sgn, rng.uniform(4, max(5.0, b.max_m[2] - 4)), rng.uniform(0.1, 0.9))
        )
    c.truck = (-30.0, rng.uniform(0, span), 1.0)


def _enclosed(c: _City) -> None:
    rng = c.rng
    side, t, h = rng.uniform(30, 60), rng.uniform(2, 10), rng.uniform(30, 80)
    roofed = rng.random() < 0.5
    door = 0.0 if roofed else rng.uniform(3, 9)  # narrower than 2 r = 10.6 m
    # Open to the sky, the walls reach so close to the ceiling that nothing passes over them.
    c.ceiling_m = h + (rng.uniform(30, 60) if roofed else rng.uniform(2, 8))
    c.box((-t, -t, 0), (side + t, 0, h))
    c.box((-t, side, 0), (side + t, side + t, h))
    west = c.box((-t, 0, 0), (0, side, h))
    # The east wall, with a door (a gap from the ground up) narrower than twice the clearance.
    y_door = rng.uniform(5, side - door - 5)
    c.box((side, 0, 0), (side + t, y_door, h))
    c.box((side, y_door + door, 0), (side + t, side, h))
    if roofed:
        c.box((-t, -t, h), (side + t, side + t, h + t))
    c.targets.append((rng.uniform(12, side - 12), rng.uniform(12, side - 12), rng.uniform(8, h - 8)))
    c.enclosed.append(0)
    c.targets.append(c.wall_balcony(west, 0, -1, rng.uniform(8, h - 5), rng.uniform(0.2, 0.8)))
    c.truck = (-t - rng.uniform(20, 50), rng.uniform(-20, side + 20), 1.0)


FAMILIES: dict[str, Callable[[_City], None]] = {
    "dead_end": _dead_end,
    "courtyard": _courtyard,
    "overhang": _overhang,
    "bridge": _bridge,
    "slot": _slot,
    "dense_grid": _dense_grid,
    "random_blocks": _random_blocks,
    "enclosed": _enclosed,
}


def make_city(family: str, index: int, seed: int = 0) -> ZooCity:
    """City ``index`` of ``family`` (redrawn until its balconies and truck spot are valid)."""
    build = FAMILIES.get(family)
    if build is None:
        raise ValueError(f"unknown city family {family!r} (known: {', '.join(FAMILIES)})")
    for attempt in range(100):
        c = _City(np.random.default_rng([seed, index, attempt, sorted(FAMILIES).index(family)]))
        build(c)
        name = f"{family}-{index:03d}"
        done = _finish(c, name)
        if done is not None:
            scenario, enclosed = done
            return ZooCity(name, family, index, scenario, enclosed)
    raise RuntimeError(f"city zoo: no valid {family} city for index {index} in 100 draws")


def zoo(count: int = 200, seed: int = 0, families: tuple[str, ...] | None = None) -> list[ZooCity]:
    """``count`` cities, the families taken in turn."""
    fams = tuple(FAMILIES) if families is None else families
    return [make_city(fams[i % len(fams)], i // len(fams), seed) for i in range(count)]


def straight_line_m(city: ZooCity) -> float:
    """The route's straight-line length truck -> G1 -> ... -> truck (for reports)."""
    pts = [
        city.scenario.truck.position_m,
        *(t.position_m for t in city.scenario.targets),
        city.scenario.truck.position_m,
    ]
    return float(sum(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False)))
