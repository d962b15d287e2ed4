"""Bicycles: hybrid (urban, fitness, fixie), road, city (step-through), mountain, BMX and tandem.

Built in metres with the bicycle along Z, the front wheel towards -Z, the ground at y = 0 (both
tyres touch it) and the frame in the plane x = 0. The frame follows real geometry: the bottom
bracket (BB) sits ``bb_drop`` below the axles, the head tube is placed by stack and reach from
the BB, and the fork's length follows from the head angle and rake so that the front axle lands
at wheel height; the stack (or chain stays) grow where a tyre would otherwise hit the crown, down
tube or seat tube. Stays, fork blades, spokes, cranks and pedals are built at x > 0 and mirrored;
both cranks point the same way so the model stays mirror-symmetric. No rod is thinner than
``floor`` in radius (a diameter of about 0.9 % of the model's size), so spokes survive a 32^3
voxelisation.

Each builder returns ``(centre, side)``: solids that are symmetric themselves, and solids on the
+X side whose mirror images complete the model.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from math import cos, radians, sin, sqrt

import numpy as np
import trimesh

from .mesh_tools import needle_free_mesh
from .parts import (
    CrossSection,
    Manifold,
    capsule_between,
    cylinder_between,
    ellipsoid,
    sphere,
    torus_x,
    union,
)

VARIANTS: tuple[str, ...] = ("hybrid", "road", "city", "mountain", "bmx", "tandem")

_FLOOR = 0.0045  # thinnest rod radius as a fraction of the model's size (diameter 0.9 %)
_Parts = tuple[list[Manifold], list[Manifold]]
_DROPOUT_X = 0.065  # half the rear axle's width: where the stays end
_STAY_TOP_X = 0.012  # where the seat stays leave the seat tube


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One watertight, mirror-symmetric bicycle of ``variant`` drawn from ``rng``."""
    builders = {"hybrid": _hybrid, "road": _road, "mountain": _mountain, "bmx": _bmx, "tandem": _tandem, "city": _city}
    if variant not in builders:
        raise ValueError(f"unknown bicycle variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    centre, side = builders[variant](rng)
    solid = union(centre + side + [p.mirror((1.0, 0.0, 0.0)) for p in side])
    return needle_free_mesh(solid)


def _p(z: float, y: float, x: float = 0.0) -> np.ndarray:
    """A point given side-view first: (z, y), then x."""
    return np.array([x, y, z], float)


def _at(p: np.ndarray, x: float) -> np.ndarray:
    return np.array([x, p[1], p[2]])


def _rod(a: np.ndarray, b: np.ndarray, r: float, segments: int = 10) -> Manifold:
    return capsule_between(a, b, r, segments=segments)


# --------------------------------------------------------------------------- frame geometry

@dataclass(frozen=True)
class _Frame:
    """Side-view geometry of a diamond frame (angles in degrees from the horizontal)."""

    wheel: float  # outer radius of the tyres
    bb_drop: float
    chainstay: float
    seat_angle: float
    head_angle: float
    stack: float
    reach: float
    head_len: float
    rake: float

    @property
    def bb(self) -> np.ndarray:
        """The (captain's) bottom bracket, at z = 0."""
        return _p(0.0, self.wheel - self.bb_drop)

    @property
    def rear(self) -> np.ndarray:
        return _p(sqrt(self.chainstay**2 - self.bb_drop**2), self.wheel)

    @property
    def down(self) -> np.ndarray:
        """Unit vector down the steering axis (forwards and down)."""
        h = radians(self.head_angle)
        return _p(-cos(h), -sin(h))

    @property
    def ahead(self) -> np.ndarray:
        """Unit vector perpendicular to the steering axis, forwards (and up)."""
        h = radians(self.head_angle)
        return _p(-sin(h), cos(h))

    @property
    def head_top(self) -> np.ndarray:
        return self.bb + _p(-self.reach, self.stack)

    @property
    def head_bottom(self) -> np.ndarray:
        return self.head_top + self.head_len * self.down

    @property
    def front(self) -> np.ndarray:
        """Front axle: down the steering axis from the head tube, offset by the rake, at wheel height."""
        hb, h = self.head_bottom, radians(self.head_angle)
        length = (hb[1] + self.rake * cos(h) - self.wheel) / sin(h)
        return hb + length * self.down + self.rake * self.ahead

    def seat(self, distance: float, bb: np.ndarray | None = None) -> np.ndarray:
        """The point ``distance`` up the seat tube line from ``bb`` (default: this frame's BB)."""
        a = radians(self.seat_angle)
        return (self.bb if bb is None else bb) + distance * _p(cos(a), sin(a))

    def seat_at_height(self, y: float, bb: np.ndarray | None = None) -> np.ndarray:
        base = self.bb if bb is None else bb
        return self.seat((y - base[1]) / sin(radians(self.seat_angle)), base)


def _clearances(frame: _Frame, fork: float, tube: float) -> _Frame:
    """``frame`` adjusted (if need be) so that the wheels clear it: the stack raised until the fork,
    axle to head tube, is at least the wheel radius plus ``fork`` long and the front tyre misses
    the down tube, the chain stays lengthened until the rear tyre misses the seat tube (``tube``:
    the tubes' radius plus a gap)."""
    a = radians(frame.seat_angle)
    chainstay_z = (frame.wheel + tube + frame.bb_drop * cos(a)) / sin(a)
    if chainstay_z > frame.rear[2]:
        frame = replace(frame, chainstay=sqrt(chainstay_z**2 + frame.bb_drop**2))
    for _ in range(60):
        length = float(np.linalg.norm(frame.front - frame.head_bottom))
        if length >= frame.wheel + fork and _distance(frame.front, frame.bb, frame.head_bottom) >= frame.wheel + tube:
            break
        frame = replace(frame, stack=frame.stack + 0.005)
    return frame


def _distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from ``p`` to the segment ``a`` - ``b``."""
    t = float(np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
    return float(np.linalg.norm(p - a - t * (b - a)))


def _size(frame: _Frame, rear_z: float, top: float, width: float) -> float:
    """Bounding-box diagonal estimate: wheel to wheel, ground to the top, bar width."""
    return float(np.linalg.norm([rear_z - frame.front[2] + 2 * frame.wheel, top, width]))


def _diamond(frame: _Frame, junction: float, r: float, floor: float, stays_to: np.ndarray | None = None
             ) -> _Parts:
    """Head tube, top, down and seat tubes meeting at ``junction`` height, chain and seat stays.

    ``stays_to`` overrides where the seat stays meet the seat tube (a full-suspension rocker).
    """
    bb, rear, ht, hb = frame.bb, frame.rear, frame.head_top, frame.head_bottom
    st_top = frame.seat_at_height(junction)
    centre = [
        _head_tube(frame, r),
        _rod(st_top, ht + 0.025 * frame.down, r),
        _rod(bb, hb - 0.03 * frame.down, r * 1.1),
        _rod(bb, frame.seat(np.linalg.norm(st_top - bb) + 0.03), r),
        cylinder_between(_at(bb, -0.045), _at(bb, 0.045), r * 1.2, segments=16),
    ]
    side = _stays(bb, stays_to if stays_to is not None else st_top - 0.02 * (st_top - bb) / np.linalg.norm(
        st_top - bb), rear, max(0.55 * r, floor))
    return centre, side


def _head_tube(frame: _Frame, r: float) -> Manifold:
    return cylinder_between(frame.head_bottom + 0.01 * frame.down, frame.head_top - 0.01 * frame.down, r * 1.25,
                            segments=16)


def _stays(bb: np.ndarray, seat: np.ndarray, rear: np.ndarray, r: float) -> list[Manifold]:
    """Chain stays from the BB and seat stays from ``seat`` to the rear dropout (x > 0 side)."""
    drop = _at(rear, _DROPOUT_X)
    return [_rod(_at(bb, 0.03), drop, r), _rod(_at(seat, _STAY_TOP_X), drop, r)]


# --------------------------------------------------------------------------- wheels

def _wheel(hub: np.ndarray, radius: float, tyre: float, style: str, spokes: int, floor: float,
           rim_depth: float = 0.0) -> _Parts:
    """Tyre and rim (tori about X), hub, and ``style`` "spoked" (``spokes`` rim angles, each
    laced from both flanges), "mag" (``spokes`` broad blades) or "disc"."""
    rim_r = max(floor * 1.1, 0.6 * tyre)
    hub_r = max(0.025, 1.5 * floor)
    rim_major = radius - 2 * tyre - 0.3 * rim_r
    centre = [torus_x(hub, radius - tyre, tyre, segments=48, tube_segments=12),
              torus_x(hub, rim_major, rim_r, segments=48, tube_segments=8),
              cylinder_between(_at(hub, -0.07), _at(hub, 0.07), hub_r, segments=16)]
    side = []
    inner = rim_major - 0.5 * rim_r
    if rim_depth > 0:  # a deep-section rim: a ring between the rim and a smaller radius
        inner = rim_major - rim_depth
        centre.append(_ring_x(hub, inner, rim_major, 2 * rim_r * 0.9))
    if style == "disc":
        centre.append(cylinder_between(_at(hub, -max(floor, 0.012)), _at(hub, max(floor, 0.012)), inner + 0.3 * rim_r,
                                       segments=48))
    elif style == "mag":
        for i in range(spokes):
            a = 2 * np.pi * (i + 0.5 * (spokes % 2 == 0)) / spokes
            centre.append(_blade(hub, a, 0.5 * hub_r, inner + 0.5 * rim_r, 0.045, 0.03, max(2 * floor, 0.02)))
    else:
        r_spoke = floor
        for i in range(spokes):
            a = 2 * np.pi * i / spokes
            d = _p(cos(a), sin(a))
            flange = hub + 0.8 * hub_r * _p(cos(a + 0.25), sin(a + 0.25)) + [0.032, 0.0, 0.0]
            side.append(cylinder_between(flange, hub + (inner + 0.5 * rim_r) * d, r_spoke, segments=6))
    return centre, side


def _ring_x(centre: np.ndarray, r_in: float, r_out: float, width: float, segments: int = 48) -> Manifold:
    """Flat ring about X (a deep rim): a rectangle in (radius, axial) revolved."""
    rect = CrossSection.square((r_out - r_in, width)).translate((r_in, -width / 2))
    return Manifold.revolve(rect, segments).rotate((0.0, 90.0, 0.0)).translate(tuple(centre))


def _arc_x(centre: np.ndarray, radius: float, depth: float, width: float, start: float, end: float,
           segments: int = 24) -> Manifold:
    """Part of a ring about X (a mudguard) from angle ``start`` to ``end`` (degrees; 0 points
    forwards (-Z), 90 up), ``depth`` radially outwards from ``radius`` and ``width`` along X."""
    rect = CrossSection.square((depth, width)).translate((radius, -width / 2))
    arc = Manifold.revolve(rect, segments, end - start)
    return arc.rotate((0.0, 0.0, start)).rotate((0.0, 90.0, 0.0)).translate(tuple(centre))


def _blade(hub: np.ndarray, angle: float, r0: float, r1: float, w0: float, w1: float,
           thick: float) -> Manifold:
    """A flat wheel spoke centred on x = 0 from radius ``r0`` to ``r1``, tapering ``w0`` -> ``w1``."""
    d, n = _p(cos(angle), sin(angle)), _p(-sin(angle), cos(angle))
    pts = [hub + r * d + s * w / 2 * n + [t * thick / 2, 0.0, 0.0]
           for r, w in ((r0, w0), (r1, w1)) for s in (-1, 1) for t in (-1, 1)]
    return Manifold.hull_points(np.array(pts))


# --------------------------------------------------------------------------- contact points

def _saddle(top: np.ndarray, post_from: np.ndarray, length: float, width: float, floor: float
            ) -> list[Manifold]:
    """A seat post from ``post_from`` (inside the seat tube) up to ``top``, and a saddle on it."""
    rear = top + _p(0.25 * length, 0.015)
    nose = top + _p(-0.7 * length, 0.005)
    saddle = Manifold.batch_hull([ellipsoid(rear, (width / 2, 0.028, 0.3 * length), segments=16),
                                  ellipsoid(nose, (0.022, 0.02, 0.12 * length), segments=12)])
    post = _rod(post_from, top + _p(0, 0.01), max(0.014, floor))
    return [post, saddle]


def _steerer(frame: _Frame, spacer: float, stem_len: float, stem_angle: float, r: float
             ) -> tuple[np.ndarray, list[Manifold]]:
    """Steerer above the head tube and a stem; returns the bar clamp point."""
    top = frame.head_top - spacer * frame.down
    a = radians(stem_angle)
    clamp = top + stem_len * _p(-cos(a), sin(a))
    return clamp, [_rod(frame.head_top, top, r), _rod(top, clamp, r)]


def _drop_bar(clamp: np.ndarray, width: float, reach: float, drop: float, r: float) -> _Parts:
    half = width / 2
    tops = _rod(_at(clamp, -half), _at(clamp, half), r)
    c = _at(clamp, half)
    path = [c, c + _p(-0.6 * reach, -0.005), c + _p(-reach, -0.03), c + _p(-reach * 1.05, -0.6 * drop),
            c + _p(-0.6 * reach, -drop), c + _p(0.05, -drop * 1.02)]
    side = [_rod(path[i], path[i + 1], r) for i in range(len(path) - 1)]
    side.append(ellipsoid(c + _p(-reach * 0.9, 0.005), (r * 1.4, r * 2.2, 0.035), segments=12))  # brake hood
    return [tops], side


def _bullhorn_bar(clamp: np.ndarray, width: float, reach: float, rise: float, r: float) -> _Parts:
    """A track/fixie bullhorn bar: straight across the clamp, then horns curving forwards and up."""
    half = width / 2
    c = _at(clamp, half)
    path = [c, c + _p(-0.45 * reach, 0.004), c + _p(-0.85 * reach, 0.35 * rise, -0.01),
            c + _p(-reach, rise, -0.015)]
    side = [_rod(path[i], path[i + 1], r) for i in range(len(path) - 1)]
    return [_rod(_at(clamp, -half), _at(clamp, half), r)], side


def _flat_bar(clamp: np.ndarray, width: float, rise: float, r: float, floor: float, sweep: float = 0.0
              ) -> _Parts:
    """A riser/flat bar (``sweep`` > 0 swings the grips back towards the rider) with grips."""
    half = width / 2
    c = _at(clamp, 0.0)
    knee = c + _p(0.0, rise, 0.12 * half)
    end = c + _p(sweep, rise + 0.01, half)
    grip_start = c + _p(0.6 * sweep, rise + 0.008, 0.75 * half)
    centre = [_rod(c + _p(0, 0, -0.04), c + _p(0, 0, 0.04), r * 1.2)]
    side = [_rod(c + _p(0, 0, 0.03), knee, r), _rod(knee, grip_start, r),
            _rod(grip_start, end, max(r * 1.6, floor * 1.5))]
    return centre, side


def _cranks(bb: np.ndarray, angle: float, length: float, floor: float, ring: float) -> list[Manifold]:
    """One crank arm, pedal and chainring (x > 0 side); ``angle`` in degrees, 0 = forwards."""
    a = radians(angle)
    end = _at(bb, 0.08) + length * _p(-cos(a), sin(a))
    r = max(0.011, floor)
    pedal = Manifold.cube((0.085, max(0.022, 2 * floor), 0.075), center=True).translate(
        tuple(end + [0.06, 0.0, 0.0]))
    return [_rod(_at(bb, 0.0), _at(bb, 0.08), r),
            _rod(_at(bb, 0.08), end, r * 1.1),
            cylinder_between(end, end + [0.03, 0.0, 0.0], r * 0.8, segments=10),
            pedal,
            cylinder_between(_at(bb, 0.045), _at(bb, 0.045 + max(2 * floor, 0.012)), ring, segments=40)]


# --------------------------------------------------------------------------- forks

def _rigid_fork(frame: _Frame, r: float, floor: float, straight: bool = False) -> _Parts:
    crown = frame.head_bottom + 0.02 * frame.down
    front = frame.front
    mid = crown + 0.55 * (front - crown) + (0.0 if straight else 0.3 * frame.rake) * frame.ahead
    blade = max(0.8 * r, floor)
    centre = [_rod(_at(crown, -0.05), _at(crown, 0.05), r * 1.1), _rod(frame.head_bottom, crown, r)]
    side = [_rod(_at(crown, 0.05), _at(mid, 0.05), blade),
            _rod(_at(mid, 0.05), _at(front, 0.055), max(0.85 * blade, floor))]
    return centre, side


def _suspension_fork(frame: _Frame, floor: float, dual_crown: bool = False) -> _Parts:
    """Stanchions parallel to the steering axis sliding into thicker lowers, with a brace; a
    downhill fork's stanchions run on up past the head tube to a second crown at its top."""
    crown = frame.head_bottom + 0.03 * frame.down
    front = frame.front
    # the lowers run parallel to the steering axis, offset forward by the rake, down to the axle
    axis_point = front - frame.rake * frame.ahead
    length = float(np.dot(axis_point - crown, frame.down))
    lower_top = front - 0.55 * length * frame.down
    x = 0.058
    top = crown + frame.rake * frame.ahead  # the crown carries the stanchions ahead of the steerer
    brace = lower_top + 0.02 * frame.ahead
    centre = [Manifold.batch_hull([_rod(_at(top, -x), _at(top, x), 0.022), sphere(crown, 0.024, segments=12)]),
              _rod(frame.head_bottom, crown, 0.02),
              _rod(_at(brace, -x), _at(brace, x), max(0.014, floor))]
    if dual_crown:
        upper = frame.head_top - 0.015 * frame.down
        top = upper + frame.rake * frame.ahead
        centre.append(Manifold.batch_hull([_rod(_at(top, -x), _at(top, x), 0.02), sphere(upper, 0.022, segments=12)]))
    side = [_rod(_at(top, x), _at(lower_top, x), max(0.017, floor)),
            _rod(_at(lower_top, x), _at(front, x), max(0.023, floor))]
    return centre, side


# --------------------------------------------------------------------------- variants

def _common(rng: np.random.Generator, frame: _Frame, floor: float, style: str, spokes: int, tyre: float,
            rim_depth: float = 0.0, rear_style: str | None = None) -> _Parts:
    """Both wheels and the crankset."""
    centre, side = [], []
    for hub, st in ((frame.front, style), (frame.rear, rear_style or style)):
        c, s = _wheel(hub, frame.wheel, tyre, st, spokes, floor, rim_depth)
        centre += c
        side += s
    side += _cranks(frame.bb, rng.uniform(-35, 35), 0.17, floor, rng.uniform(0.085, 0.105))
    return centre, side


def _hybrid(rng: np.random.Generator) -> _Parts:
    """The commonest street bike: a 700c diamond frame with a near-level top tube, a rigid fork and
    a flat, riser or (fixie) bullhorn bar near saddle height; sometimes mudguards or deep rims."""
    fit = rng.uniform(0.88, 1.12)
    wheel = rng.uniform(0.335, 0.35)  # 700c with 28 - 40 mm tyres
    frame = _Frame(wheel=wheel, bb_drop=rng.uniform(0.06, 0.075),
                   chainstay=rng.uniform(0.41, 0.45), seat_angle=rng.uniform(72, 74),
                   head_angle=rng.uniform(70, 73), stack=0.59 * fit + (wheel - 0.34) + rng.uniform(-0.02, 0.02),
                   reach=0.385 * sqrt(fit), head_len=0.16 * fit**2 + rng.uniform(-0.02, 0.03),
                   rake=rng.uniform(0.04, 0.05))
    frame = _clearances(frame, 0.05, 0.04)
    bar = str(rng.choice(["flat", "flat", "riser", "bullhorn"]))
    width = rng.uniform(0.38, 0.44) if bar == "bullhorn" else rng.uniform(0.5, 0.66)
    saddle_h = 0.7 * fit + rng.uniform(-0.03, 0.02)
    floor = _FLOOR * _size(frame, frame.rear[2], frame.seat(saddle_h)[1] + 0.05, width)
    junction = frame.head_top[1] - rng.uniform(0.0, 0.08)
    r = max(rng.uniform(0.017, 0.023), floor)
    centre, side = _diamond(frame, junction, r, floor)
    c, s = _rigid_fork(frame, r * 0.9, floor, straight=rng.random() < 0.5)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.01, 0.04), rng.uniform(0.07, 0.11), rng.uniform(-8, 12), r * 0.85)
    centre += stem
    if bar == "bullhorn":
        c, s = _bullhorn_bar(clamp, width, rng.uniform(0.12, 0.16), rng.uniform(0.04, 0.07), max(0.012, floor))
    else:
        c, s = _flat_bar(clamp, width, rng.uniform(0.03, 0.06) if bar == "riser" else rng.uniform(0.0, 0.015),
                         max(0.012, floor), floor, sweep=rng.uniform(0.0, 0.04))
    centre += c
    side += s
    centre += _saddle(frame.seat(saddle_h), frame.seat_at_height(junction), rng.uniform(0.25, 0.28),
                      rng.uniform(0.13, 0.16), floor)
    tyre = rng.uniform(0.02, 0.026)  # 40 - 50 mm: hybrids and urban bikes run fat tyres
    if rng.random() < 0.35:
        c, s = _mudguards(frame, tyre, floor)
        centre += c
        side += s
    deep = bar == "bullhorn" or rng.random() < 0.2
    c, s = _common(rng, frame, floor, "spoked", int(rng.integers(8, 13)), tyre,
                   rim_depth=rng.uniform(0.03, 0.05) if deep else 0.0)
    return centre + c, side + s


def _road(rng: np.random.Generator) -> _Parts:
    fit = rng.uniform(0.88, 1.12)  # frame size, following the rider's
    frame = _Frame(wheel=rng.uniform(0.333, 0.342), bb_drop=rng.uniform(0.065, 0.075),
                   chainstay=rng.uniform(0.405, 0.42), seat_angle=rng.uniform(72.5, 74),
                   head_angle=rng.uniform(71.5, 73.5), stack=0.565 * fit + rng.uniform(-0.02, 0.02),
                   reach=0.39 * sqrt(fit), head_len=0.15 * fit**2 + rng.uniform(-0.02, 0.02),
                   rake=rng.uniform(0.043, 0.05))
    frame = _clearances(frame, 0.045, 0.035)
    width = rng.uniform(0.38, 0.44)
    saddle_h = 0.72 * fit + rng.uniform(-0.02, 0.02)
    floor = _FLOOR * _size(frame, frame.rear[2], frame.seat(saddle_h)[1] + 0.05, max(width + 0.05, 0.32))
    compact = rng.random() < 0.5
    junction = frame.head_top[1] - (rng.uniform(0.06, 0.13) if compact else rng.uniform(0.0, 0.02))
    r = max(rng.uniform(0.014, 0.019), floor)
    centre, side = _diamond(frame, junction, r, floor)
    c, s = _rigid_fork(frame, r * 0.9, floor)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.02, 0.05), rng.uniform(0.09, 0.12), rng.uniform(-10, 2), r * 0.9)
    centre += stem
    c, s = _drop_bar(clamp, width, rng.uniform(0.07, 0.09), rng.uniform(0.12, 0.15), max(0.012, floor))
    centre += c
    side += s
    centre += _saddle(frame.seat(saddle_h), frame.seat_at_height(junction), rng.uniform(0.25, 0.28),
                      rng.uniform(0.13, 0.15), floor)
    wheels = str(rng.choice(["spoked", "spoked", "deep", "deep", "aero"]))
    c, s = _common(rng, frame, floor, "mag" if wheels == "aero" else "spoked",
                   3 if wheels == "aero" else int(rng.integers(8, 13)), rng.uniform(0.0135, 0.018),
                   rim_depth=rng.uniform(0.035, 0.06) if wheels != "spoked" else 0.0,
                   rear_style="disc" if wheels == "aero" else None)
    return centre + c, side + s


def _mountain(rng: np.random.Generator) -> _Parts:
    """A hardtail, a full-suspension trail bike or a downhill bike (slack, dual-crown fork)."""
    kind = str(rng.choice(["hardtail", "hardtail", "full", "full", "downhill"]))
    downhill = kind == "downhill"
    fit = rng.uniform(0.88, 1.12)
    wheel = float(rng.choice([0.335, 0.352, 0.372])) + rng.uniform(-0.004, 0.004)  # 26, 27.5, 29 inch
    frame = _Frame(wheel=wheel, bb_drop=rng.uniform(0.03, 0.06),
                   chainstay=rng.uniform(0.42, 0.445), seat_angle=rng.uniform(73, 76),
                   head_angle=rng.uniform(62, 64.5) if downhill else rng.uniform(65, 69),
                   stack=0.6 * fit + (wheel - 0.352) + rng.uniform(-0.01, 0.01) + 0.03 * downhill,
                   reach=0.445 * sqrt(fit), head_len=0.115 * fit**2, rake=rng.uniform(0.042, 0.051))
    frame = _clearances(frame, 0.16 if downhill else 0.12, 0.045)
    width = rng.uniform(0.76, 0.8) if downhill else rng.uniform(0.68, 0.78)
    saddle_h = (0.6 if downhill else 0.68) * fit + rng.uniform(-0.02, 0.02)
    floor = _FLOOR * _size(frame, frame.rear[2], frame.seat(saddle_h)[1] + 0.05, width)
    junction = frame.head_top[1] - rng.uniform(0.1, 0.2)
    r = max(rng.uniform(0.02, 0.026), floor)
    full = kind != "hardtail"
    st_top = frame.seat_at_height(junction)
    rocker = frame.bb + rng.uniform(0.45, 0.6) * (st_top - frame.bb) if full else None
    centre, side = _diamond(frame, junction, r, floor, stays_to=rocker)
    if full:  # rear shock from the top tube down to the rocker, which pivots on the seat tube
        tt_point = st_top + rng.uniform(0.25, 0.4) * (frame.head_top - st_top)
        centre += [_rod(tt_point, rocker, 0.022), _rod(rocker + _p(0.0, 0.0, -0.03), rocker + _p(0, 0, 0.03), 0.02)]
        centre.append(cylinder_between(tt_point + 0.35 * (rocker - tt_point), rocker - 0.15 * (rocker - tt_point),
                                       0.036 if downhill else 0.03, segments=16))
    c, s = _suspension_fork(frame, floor, dual_crown=downhill)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.01, 0.03), rng.uniform(0.04, 0.07), rng.uniform(0, 10), r * 0.8)
    centre += stem
    c, s = _flat_bar(clamp, width, rng.uniform(0.0, 0.04), max(0.012, floor), floor)
    centre += c
    side += s
    centre += _saddle(frame.seat(saddle_h), st_top, rng.uniform(0.24, 0.27),
                      rng.uniform(0.13, 0.15), floor)
    c, s = _common(rng, frame, floor, "spoked", int(rng.integers(9, 14)),
                   rng.uniform(0.03, 0.034) if downhill else rng.uniform(0.025, 0.032))
    return centre + c, side + s


def _bmx(rng: np.random.Generator) -> _Parts:
    wheel = rng.uniform(0.295, 0.305) if rng.random() < 0.25 else rng.uniform(0.245, 0.258)  # 24" cruiser or 20"
    frame = _Frame(wheel=wheel, bb_drop=-rng.uniform(0.0, 0.03),
                   chainstay=rng.uniform(0.33, 0.37) + (wheel - 0.25), seat_angle=rng.uniform(69, 71.5),
                   head_angle=rng.uniform(74, 75.5), stack=rng.uniform(0.3, 0.36) + 0.8 * (wheel - 0.25),
                   reach=rng.uniform(0.34, 0.4), head_len=rng.uniform(0.11, 0.15), rake=rng.uniform(0.02, 0.03))
    frame = _clearances(frame, 0.045, 0.035)
    width = rng.uniform(0.68, 0.74)
    rise = rng.uniform(0.18, 0.23)
    floor = _FLOOR * _size(frame, frame.rear[2], frame.head_top[1] + rise + 0.05, width)
    junction = frame.head_top[1] - rng.uniform(0.02, 0.07)
    r = max(rng.uniform(0.017, 0.021), floor)
    centre, side = _diamond(frame, junction, r, floor)
    c, s = _rigid_fork(frame, r, floor, straight=True)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.02, 0.04), rng.uniform(0.04, 0.055), rng.uniform(-5, 5), r)
    centre += stem
    c, s = _flat_bar(clamp, width, rise, max(0.012, floor), floor)
    centre += c + [_rod(clamp + _p(0, rise * 0.6, -0.12 * width), clamp + _p(0, rise * 0.6, 0.12 * width),
                        max(0.01, floor))]  # cross brace of the riser bar
    side += s
    saddle_top = frame.seat_at_height(junction + rng.uniform(0.04, 0.12))
    centre += _saddle(saddle_top, frame.seat_at_height(junction), rng.uniform(0.22, 0.25), rng.uniform(0.12, 0.14),
                      floor)
    if rng.random() < 0.5:  # stunt pegs on both axles
        for hub in (frame.front, frame.rear):
            side.append(cylinder_between(_at(hub, 0.05), _at(hub, 0.16), 0.019, segments=16))
    style = str(rng.choice(["spoked", "mag"]))
    c, s = _common(rng, frame, floor, style, int(rng.integers(5, 7)) if style == "mag" else int(rng.integers(8, 12)),
                   rng.uniform(0.023, 0.028))
    return centre + c, side + s


def _tandem(rng: np.random.Generator) -> _Parts:
    """Captain (front) and stoker (rear) seats, two cranksets, a second bar on the captain's post."""
    stoker_bb = rng.uniform(0.65, 0.85)  # captain BB to stoker BB
    # the frame's BB is the captain's; the stoker's BB and the rear wheel sit behind it
    wheel = rng.uniform(0.325, 0.342)  # 26 inch to 700c
    frame = _Frame(wheel=wheel, bb_drop=rng.uniform(0.06, 0.075),
                   chainstay=stoker_bb + rng.uniform(0.42, 0.45), seat_angle=rng.uniform(72, 74),
                   head_angle=rng.uniform(71, 73), stack=rng.uniform(0.55, 0.62) + (wheel - 0.335),
                   reach=rng.uniform(0.37, 0.41), head_len=rng.uniform(0.15, 0.22), rake=rng.uniform(0.045, 0.055))
    frame = _clearances(frame, 0.045, 0.035)
    bb2 = frame.bb + _p(stoker_bb, 0.0)
    width = rng.uniform(0.4, 0.46)
    saddle_h, stoker_h = rng.uniform(0.66, 0.78, size=2)  # two riders, two saddle heights
    floor = _FLOOR * _size(frame, frame.rear[2], frame.seat(max(saddle_h, stoker_h))[1] + 0.05, width + 0.1)
    r = max(rng.uniform(0.017, 0.021), floor)
    junction = frame.head_top[1] - rng.uniform(0.0, 0.05)
    st1 = frame.seat_at_height(junction)
    st2 = frame.seat_at_height(junction - rng.uniform(0.0, 0.06), bb2)
    seat_dir = frame.seat(1.0) - frame.bb
    ht, hb = frame.head_top, frame.head_bottom
    centre = [
        _head_tube(frame, r),
        _rod(st1, ht + 0.025 * frame.down, r), _rod(frame.bb, hb - 0.03 * frame.down, r * 1.1),
        _rod(frame.bb, st1 + 0.03 * seat_dir, r), _rod(bb2, st2 + 0.03 * seat_dir, r),
        _rod(st1, st2, r), _rod(frame.bb, bb2, r * 1.05),
    ]
    centre += [cylinder_between(_at(b, -0.045), _at(b, 0.045), r * 1.2, segments=16) for b in (frame.bb, bb2)]
    if rng.random() < 0.6:  # the "marathon" tube from the head tube to the stoker's BB
        centre.append(_rod(hb - 0.06 * frame.down, bb2, r))
    side = _stays(bb2, st2 - 0.02 * seat_dir, frame.rear, max(0.55 * r, floor))
    if rng.random() < 0.5:  # twin laterals from the head tube straight to the rear dropouts
        side.append(_rod(_at(ht + 0.4 * (hb - ht), _STAY_TOP_X), _at(frame.rear, _DROPOUT_X), max(0.5 * r, floor)))
    c, s = _rigid_fork(frame, r * 0.95, floor)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.02, 0.06), rng.uniform(0.08, 0.11), rng.uniform(-6, 6), r * 0.9)
    centre += stem
    bar = (_drop_bar(clamp, width, rng.uniform(0.07, 0.09), rng.uniform(0.12, 0.14), max(0.012, floor))
           if rng.random() < 0.5 else _flat_bar(clamp, width + 0.15, rng.uniform(0.0, 0.03), max(0.012, floor), floor,
                                                sweep=rng.uniform(0.0, 0.08)))
    centre += bar[0]
    side += bar[1]
    saddle1 = frame.seat(saddle_h)
    saddle2 = frame.seat(stoker_h, bb2)
    centre += _saddle(saddle1, st1, 0.26, rng.uniform(0.13, 0.16), floor)
    centre += _saddle(saddle2, st2, 0.26, rng.uniform(0.14, 0.18), floor)
    # the stoker's bar hangs on an extension from the captain's seat post
    post = saddle1 - 0.1 * seat_dir / np.linalg.norm(seat_dir)
    stoker_clamp = post + _p(rng.uniform(0.14, 0.2), rng.uniform(-0.02, 0.03))
    centre.append(_rod(post, stoker_clamp, max(0.012, floor)))
    c, s = _flat_bar(stoker_clamp, rng.uniform(0.38, 0.46), 0.0, max(0.011, floor), floor, sweep=-0.04)
    centre += c
    side += s
    c, s = _common(rng, frame, floor, "spoked", int(rng.integers(12, 17)), rng.uniform(0.014, 0.02))
    side += _cranks(bb2, rng.uniform(-35, 35), 0.17, floor, rng.uniform(0.085, 0.1))
    return centre + c, side + s


def _city(rng: np.random.Generator) -> _Parts:
    """A step-through frame: no top tube, one (or two) tubes swooping low from the head tube."""
    fit = rng.uniform(0.88, 1.12)
    wheel = float(rng.choice([0.33, 0.35])) + rng.uniform(-0.004, 0.004)  # 26 or 28 inch
    frame = _Frame(wheel=wheel, bb_drop=rng.uniform(0.06, 0.075),
                   chainstay=rng.uniform(0.44, 0.47), seat_angle=rng.uniform(69, 72),
                   head_angle=rng.uniform(68, 71), stack=0.62 * fit + (wheel - 0.34) + rng.uniform(-0.02, 0.02),
                   reach=rng.uniform(0.33, 0.38) * sqrt(fit), head_len=0.19 * fit + rng.uniform(-0.02, 0.02),
                   rake=rng.uniform(0.045, 0.06))
    frame = _clearances(frame, 0.045, 0.035)
    width = rng.uniform(0.56, 0.64)
    saddle_h = 0.67 * fit + rng.uniform(-0.02, 0.02)
    floor = _FLOOR * _size(frame, frame.rear[2] + 0.15, frame.seat(saddle_h)[1] + 0.1, width)
    r = max(rng.uniform(0.018, 0.023), floor)
    bb, ht, hb = frame.bb, frame.head_top, frame.head_bottom
    centre = [_head_tube(frame, r * 0.95),
              _rod(bb, frame.seat(saddle_h - 0.2), r),
              cylinder_between(_at(bb, -0.045), _at(bb, 0.045), r * 1.2, segments=16)]
    low = rng.uniform(0.06, 0.14)  # how far above the BB the step is
    start = ht + rng.uniform(0.3, 0.6) * (hb - ht)
    centre.append(_tube_curve(start, bb + _p(-0.22, low), bb, r * 1.1))
    if rng.random() < 0.5:  # a second, higher swoop into the seat tube (twin-tube step-through)
        centre.append(_tube_curve(ht + 0.05 * (hb - ht), bb + _p(-0.25, low + 0.2), frame.seat(0.3), r * 0.8))
    stay_top = frame.seat(rng.uniform(0.32, 0.42))
    side = _stays(bb, stay_top, frame.rear, max(0.55 * r, floor))
    c, s = _rigid_fork(frame, r * 0.9, floor)
    centre += c
    side += s
    clamp, stem = _steerer(frame, rng.uniform(0.06, 0.12), rng.uniform(0.06, 0.1), rng.uniform(20, 40), r * 0.8)
    centre += stem
    c, s = _flat_bar(clamp, width, rng.uniform(0.02, 0.06), max(0.012, floor), floor, sweep=rng.uniform(0.12, 0.2))
    centre += c
    side += s
    centre += _saddle(frame.seat(saddle_h), frame.seat(saddle_h - 0.22), rng.uniform(0.24, 0.27),
                      rng.uniform(0.18, 0.23), floor)
    tyre = rng.uniform(0.018, 0.023)
    if rng.random() < 0.8:
        c, s = _mudguards(frame, tyre, floor)
        centre += c
        side += s
    if rng.random() < 0.6:
        c, s = _rack(frame, stay_top, floor)
        centre += c
        side += s
    if rng.random() < 0.4:
        centre += _basket(frame, clamp, rng, floor)
    c, s = _common(rng, frame, floor, "spoked", int(rng.integers(12, 17)), tyre)
    return centre + c, side + s


def _tube_curve(a: np.ndarray, control: np.ndarray, b: np.ndarray, r: float, n: int = 7) -> Manifold:
    """A bent tube along the quadratic Bezier curve a -> b pulled towards ``control``."""
    t = np.linspace(0, 1, n)[:, None]
    pts = (1 - t) ** 2 * a + 2 * t * (1 - t) * control + t**2 * b
    return union(_rod(pts[i], pts[i + 1], r) for i in range(n - 1))


def _mudguards(frame: _Frame, tyre: float, floor: float) -> _Parts:
    """Mudguards over both wheels, each held by a stay to its axle."""
    centre, side = [], []
    radius = frame.wheel + 0.02
    depth = max(2 * floor, 0.012)
    for hub, start, end in ((frame.front, 20.0, 150.0), (frame.rear, 60.0, 200.0)):
        centre.append(_arc_x(hub, radius, depth, max(3 * tyre, 0.05), start, end))
        for angle in (start + 8, end - 8):
            a = radians(angle)
            side.append(_rod(_at(hub, 0.055), hub + (radius + 0.5 * depth) * _p(-cos(a), sin(a)) + [0.02, 0, 0],
                             floor, segments=8))
    return centre, side


def _rack(frame: _Frame, stay_top: np.ndarray, floor: float) -> _Parts:
    """A rear carrier above the wheel: two rails, cross bars, struts to the axle and seat stays."""
    y = 2 * frame.wheel + 0.06
    z0, z1 = frame.rear[2] - 0.2, frame.rear[2] + 0.18
    r = max(floor, 0.008)
    centre = [_rod(_p(z, y, -0.07), _p(z, y, 0.07), r) for z in (z0, 0.5 * (z0 + z1), z1)]
    side = [_rod(_p(z0, y, 0.07), _p(z1, y, 0.07), r),
            _rod(_p(z1, y, 0.07), _at(frame.rear, _DROPOUT_X), r),
            _rod(_p(0.5 * (z0 + z1), y, 0.07), _at(frame.rear, _DROPOUT_X), r),
            _rod(_p(z0, y, 0.07), _at(stay_top + 0.15 * (frame.rear - stay_top),
                                      _STAY_TOP_X + 0.15 * (_DROPOUT_X - _STAY_TOP_X)), r)]
    return centre, side


def _basket(frame: _Frame, clamp: np.ndarray, rng: np.random.Generator, floor: float) -> list[Manifold]:
    """An open box ahead of the bar, on a bracket from the stem."""
    w, h, d = rng.uniform(0.3, 0.36), rng.uniform(0.18, 0.25), rng.uniform(0.22, 0.28)
    t = max(2 * floor, 0.012)
    back = clamp[2] - 0.06
    bottom = max(clamp[1] - 0.05 - h, 2 * frame.wheel + 0.03)
    cz, cy = back - d / 2, bottom + h / 2
    walls = [((w, t, d), (0.0, bottom + t / 2, cz)),
             ((w, h, t), (0.0, cy, back - t / 2)), ((w, h, t), (0.0, cy, back - d + t / 2)),
             ((t, h, d), (-(w - t) / 2, cy, cz)), ((t, h, d), ((w - t) / 2, cy, cz))]
    parts = [Manifold.cube(size, center=True).translate(centre) for size, centre in walls]
    parts.append(_rod(_p(back - t / 2, bottom + 0.7 * h), clamp, max(0.012, floor)))
    parts.append(sphere(clamp, max(0.018, floor), segments=10))
    return parts
