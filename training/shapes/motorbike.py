"""Procedural motorbikes: sport, cruiser, scooter, dirt, touring and naked (roadster) bikes.

Built in metres. A bike runs along Z with the front axle at z = 0 and the rear axle at
z = wheelbase (the front wheel towards -Z); both tyres stand on the ground plane y = 0. Every
part is centred on X = 0 (wheels, frame spine, bodywork hulls) or built at x > 0 and mirrored
(fork legs, swingarm arms, pipes, pegs, mirrors), so twin exhausts stand in for one-sided ones.

The sub-types differ in topology, not only in proportions:

- sport: full fairing (or an upper fairing only, headers on show) and screen, clip-on bars, fat
  rear tyre, cast wheels, humped tail; side, under-seat or belly exhaust; one or two headlights;
  optional hugger.
- touring: wide fairing with a tall screen, panniers, optional top box, boxer cylinders and
  crash bars, upright bars, two-level seat; or an adventure tourer: tall, 21" wire-spoked front
  wheel, small fairing with a beak, aluminium cases, skid plate.
- naked: no fairing, round headlight, flat bar on risers, exposed (optionally finned) engine
  with headers and radiator, trellis or twin-spar frame, optional flyscreen.
- cruiser: long and low, raked fork, teardrop tank, V-twin, deep fenders, wide pulled-back bars,
  wire/cast/disc wheels, twin shotgun pipes; optional screen, sissy bar, saddlebags.
- scooter: small cast or disc wheels, step-through floor (or a centre tunnel), leg shield with a
  nose panel, bulbous rear body, handlebar cowl; optional screen and top box.
- dirt: tall, long-travel upside-down fork, knobby wire-spoked tyres (or a supermoto on 17" cast
  wheels), high front fender, number plate, radiator shrouds, long flat seat, upswept tail, high
  pipes, mono-shock; enduros add a headlight, tail light and mirrors.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import trimesh

from .mesh_tools import sliver_free_mesh
from .parts import (
    CrossSection,
    Manifold,
    box,
    cylinder_between,
    ellipsoid,
    extrude_profile_x,
    mirrored,
    qhull,
    qhull_capsule,
    qhull_points,
    qhull_rounded_box,
    qhull_tube,
    sphere_cloud,
    union,
    wheel_x,
)

VARIANTS: tuple[str, ...] = ("sport", "cruiser", "scooter", "dirt", "touring", "naked")

#: segments around a tyre / rim, and around the tyre's cross-section
_WHEEL_SEGMENTS = 32
_TYRE_TUBE = 10
#: segments of the spheres whose hulls make the bodywork
_BLOB_SEGMENTS = 12

Point = Sequence[float]


# --------------------------------------------------------------------------- shared geometry


@dataclass(frozen=True)
class _Tyre:
    r: float  # outer radius
    radial: float  # half the section height
    axial: float  # half the section width


@dataclass(frozen=True)
class _Chassis:
    """Wheels and steering geometry: the skeleton every variant hangs its parts on."""

    wheelbase: float
    front: _Tyre
    rear: _Tyre
    rake: float  # degrees of the steering axis from vertical
    head_top: float  # height of the top of the steering head
    head_len: float  # length of the steering head along the axis
    fork_x: float  # half spacing of the fork legs

    @property
    def axis(self) -> np.ndarray:
        """Unit vector of the steering axis, pointing up and back (+Z)."""
        a = np.radians(self.rake)
        return np.array([0.0, np.cos(a), np.sin(a)])

    @property
    def front_axle(self) -> np.ndarray:
        return np.array([0.0, self.front.r, 0.0])

    @property
    def rear_axle(self) -> np.ndarray:
        return np.array([0.0, self.rear.r, self.wheelbase])

    @property
    def fork_len(self) -> float:
        return (self.head_top - self.front.r) / self.axis[1]

    @property
    def head_bottom(self) -> np.ndarray:
        return self.front_axle + (self.fork_len - self.head_len) * self.axis

    @property
    def head_upper(self) -> np.ndarray:
        return self.front_axle + self.fork_len * self.axis


def _xyz(x: float, p: np.ndarray) -> np.ndarray:
    """``p`` moved to abscissa ``x``."""
    return np.array([x, p[1], p[2]])


def _blob(points: Sequence[Point], radius: float, mirror: bool = True) -> Manifold:
    """Rounded convex body: the hull of spheres at ``points`` (x, y, z[, r]).

    With ``mirror`` every point at x > 0 also gets its mirror image, so the body is symmetric.
    """
    centers, radii = [], []
    for p in points:
        r = float(p[3]) if len(p) > 3 else radius
        centers.append((float(p[0]), float(p[1]), float(p[2])))
        radii.append(r)
        if mirror and p[0] > 1e-9:
            centers.append((-float(p[0]), float(p[1]), float(p[2])))
            radii.append(r)
    return qhull_points(sphere_cloud(centers, radii, _BLOB_SEGMENTS))


def _revolve_x(cs: CrossSection, center: Point, segments: int = _WHEEL_SEGMENTS) -> Manifold:
    """Revolve a (radius, axial) cross-section about the X axis through ``center``."""
    return Manifold.revolve(cs, segments).rotate((0.0, 90.0, 0.0)).translate(tuple(float(c) for c in center))


def _tyre(center: Point, t: _Tyre) -> Manifold:
    cs = CrossSection.circle(1.0, _TYRE_TUBE).scale((t.radial, t.axial)).translate((t.r - t.radial, 0.0))
    return _revolve_x(cs, center)


def _ring(center: Point, r_in: float, r_out: float, width: float) -> Manifold:
    cs = CrossSection.square((r_out - r_in, width)).translate((r_in, -width / 2))
    return _revolve_x(cs, center)


def _knobs(center: Point, t: _Tyre, count: int, height: float) -> list[Manifold]:
    """Tread blocks round the tyre: full-width blocks alternating with pairs of shoulder blocks."""
    c = np.asarray(center, float)
    length = 2 * np.pi * t.r / count * 0.42
    out = []
    for i in range(count):
        angle = 360.0 * i / count
        if i % 2 == 0:
            blocks = [box((0.0, t.r - height * 0.2, 0.0), (1.3 * t.axial, height, length))]
        else:
            pair = box((0.75 * t.axial, t.r - t.radial * 0.45, 0.0), (0.45 * t.axial, height * 1.4, length))
            blocks = [mirrored(pair)]
        out += [b.rotate((angle, 0.0, 0.0)).translate(tuple(c)) for b in blocks]
    return out


def _wheel(center: Point, t: _Tyre, style: str, spokes: int, hub_half: float, phase: float = 0.0,
           knobs: int = 0) -> list[Manifold]:
    """Tyre, rim, hub and spokes of a wheel with its axle along X.

    ``style``: ``cast`` (``spokes`` flat spokes), ``split`` (pairs of spokes), ``wire``
    (``spokes`` tangential wire spokes per side) or ``disc`` (a solid disc).
    """
    c = np.asarray(center, float)
    rim_r = t.r - 2 * t.radial
    parts = [_tyre(c, t), _ring(c, rim_r - 0.022, rim_r + 0.5 * t.radial, 1.5 * t.axial)]
    hub_r = 0.035 if style == "wire" else 0.05
    parts.append(wheel_x(c, hub_r, 2 * hub_half))
    if knobs:
        parts += _knobs(c, t, knobs, 0.028)

    def radial_point(angle: float, r: float, x: float = 0.0) -> np.ndarray:
        return c + np.array([x, r * np.sin(angle), r * np.cos(angle)])

    if style == "disc":
        parts.append(wheel_x(c, rim_r - 0.01, 0.7 * t.axial, segments=_WHEEL_SEGMENTS))
        parts.append(_ring(c, 0.45 * rim_r, 0.6 * rim_r, 1.0 * t.axial))
    elif style in ("cast", "split"):
        for i in range(spokes):
            a = phase + 2 * np.pi * i / spokes
            if style == "cast":
                parts.append(qhull_capsule(radial_point(a, 0.8 * hub_r), radial_point(a, rim_r - 0.012), 0.017, 8))
            else:
                for da in (-0.09, 0.09):
                    parts.append(qhull_capsule(radial_point(a, 0.8 * hub_r), radial_point(a + da, rim_r - 0.012),
                                               0.012, 8))
    else:  # wire: tangential lacing from the hub flange at +x to the rim centre, mirrored
        lace = np.arccos(min(0.9, 2.5 * hub_r / rim_r))
        side = [wheel_x(c + [hub_half * 0.8, 0, 0], 1.4 * hub_r, 0.024)]
        for i in range(spokes):
            a = phase + 2 * np.pi * i / spokes
            sign = 1 if i % 2 == 0 else -1
            side.append(cylinder_between(radial_point(a, hub_r * 0.9, hub_half * 0.8),
                                         radial_point(a + sign * lace, rim_r - 0.008, 0.008), 0.011,
                                         segments=6))
        parts.append(mirrored(union(side)))
    return parts


def _front_discs(ch: _Chassis, radius: float) -> list[Manifold]:
    """Twin brake discs and calipers on the front hub, inboard of the fork legs."""
    x = ch.fork_x - 0.035
    disc = wheel_x(_xyz(x, ch.front_axle), radius, 0.02, segments=_WHEEL_SEGMENTS)
    caliper = qhull_rounded_box(_xyz(x + 0.012, ch.front_axle + (radius - 0.025) * ch.axis), (0.04, 0.08, 0.05), 0.012)
    return [mirrored(union([disc, caliper]))]


def _fork(ch: _Chassis, r_thick: float, r_thin: float, upside_down: bool, split: float = 0.45) -> list[Manifold]:
    """Fork legs, axle, triple clamps and steering head."""
    a, ax, length = ch.front_axle, ch.axis, ch.fork_len
    bottom, top, mid = a - 0.05 * ax, a + (length + 0.03) * ax, a + split * length * ax
    fx = np.array([ch.fork_x, 0.0, 0.0])
    lower_r, upper_r = (r_thin, r_thick) if upside_down else (r_thick, r_thin)
    legs = [cylinder_between(bottom + fx, mid + fx + 0.04 * ax, lower_r),
            cylinder_between(mid + fx - 0.04 * ax, top + fx, upper_r)]
    parts = [mirrored(union(legs)), wheel_x(a, 0.018, 2 * ch.fork_x + 0.05)]
    for p in (ch.head_bottom, ch.head_upper):
        ends = [cylinder_between(p + s * fx - 0.02 * ax, p + s * fx + 0.02 * ax, upper_r + 0.014, segments=16)
                for s in (-1, 1)]
        parts.append(qhull(ends + [cylinder_between(p - 0.02 * ax, p + 0.02 * ax, 0.045)]))
    parts.append(cylinder_between(ch.head_bottom - 0.03 * ax, ch.head_upper + 0.01 * ax, 0.036))
    return parts


def _swingarm(ch: _Chassis, pivot: np.ndarray, pivot_x: float, depth: float = 0.07) -> list[Manifold]:
    """Two box-section arms from the pivot to the rear axle, the pivot spindle and the axle."""
    arm_x = ch.rear.axial + 0.04
    r = ch.rear_axle
    arm = qhull([box(_xyz(pivot_x, pivot), (0.05, depth + 0.01, 0.08)), box(_xyz(arm_x, r), (0.04, 0.045, 0.06))])
    return [mirrored(arm), wheel_x(pivot, 0.03, 2 * pivot_x + 0.04), wheel_x(r, 0.02, 2 * arm_x + 0.05)]


def _arc_fender(center: np.ndarray, r_in: float, thick: float, half_width: float, a0: float, a1: float,
                n: int = 16) -> Manifold:
    """A mudguard: an annular sector in the (z, y) plane, angles in degrees (90 = top, 180 = front)."""
    angles = np.radians(np.linspace(a0, a1, n))
    outer = [(center[2] + (r_in + thick) * np.cos(a), center[1] + (r_in + thick) * np.sin(a)) for a in angles]
    inner = [(center[2] + r_in * np.cos(a), center[1] + r_in * np.sin(a)) for a in angles[::-1]]
    return extrude_profile_x(outer + inner, 2 * half_width)


def _band(points_zy: Sequence[Sequence[float]], thick: float, width: float) -> Manifold:
    """A curved plate of ``thick`` along the polyline ``points_zy`` in the side view, ``width`` in X."""
    p = np.asarray(points_zy, float)
    seg = np.diff(p, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    tangent = np.vstack([seg[:1], seg[:-1] + seg[1:], seg[-1:]])
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    poly = np.vstack([p + normal * thick / 2, (p - normal * thick / 2)[::-1]])
    return extrude_profile_x(poly, width)


def _bar(half_path: Sequence[Point], radius: float = 0.012, grip: float = 0.12) -> Manifold:
    """A handlebar: the tube through ``half_path`` (x >= 0) ending in a grip, mirrored."""
    pts = np.asarray(half_path, float)
    end = pts[-1]
    direction = (end - pts[-2]) / np.linalg.norm(end - pts[-2])
    grip_part = cylinder_between(end - grip * direction, end + (radius + 0.008) * direction, radius * 1.6,
                                 segments=12)
    return mirrored(union([qhull_tube(pts, radius, 10), grip_part]))


def _mirror_stalk(base: Point, head: Point) -> Manifold:
    """A rear-view mirror on a stalk, mirrored to both sides."""
    return mirrored(union([qhull_capsule(base, head, 0.01, 8),
                           ellipsoid(head, (0.055, 0.035, 0.02), 12)]))


def _pegs(x0: float, x1: float, y: float, z: float) -> Manifold:
    return mirrored(cylinder_between((x0, y, z), (x1, y, z), 0.013, segments=10))


# --------------------------------------------------------------------------- road bikes


@dataclass(frozen=True)
class _Road:
    """Layout of a sport, touring or naked bike: chassis, seat, engine block and tail."""

    kind: str
    ch: _Chassis
    pivot: np.ndarray  # swingarm pivot on X = 0
    pivot_x: float  # half width of the frame at the pivot
    ys: float  # seat top
    z_s0: float  # seat front
    z_s1: float  # seat rear
    engine: tuple[float, float, float, float, float]  # crankcase z0, z1, y0, y1 and width
    tail: tuple[float, float, float]  # tail tip height, tail tip z, tail half width
    half_faired: bool  # sport: upper fairing only, engine on show
    adventure: bool  # touring: tall, 21" wire front wheel, beak, small fairing
    boxer: bool  # touring: cylinders sticking out sideways


def _road_layout(rng: np.random.Generator, kind: str) -> _Road:
    u = rng.uniform
    half_faired = kind == "sport" and rng.random() < 0.35
    adventure = kind == "touring" and rng.random() < 0.45
    boxer = kind == "touring" and rng.random() < 0.5
    if kind == "sport":
        wb, rake, head_top = u(1.36, 1.46), u(22.5, 25.5), u(0.84, 0.92)
        front = _Tyre(u(0.295, 0.31), u(0.04, 0.046), u(0.055, 0.062))
        rear = _Tyre(u(0.3, 0.32), u(0.05, 0.058), u(0.088, 0.102))
    elif adventure:
        wb, rake, head_top = u(1.5, 1.6), u(26.0, 28.0), u(1.08, 1.18)
        front = _Tyre(u(0.34, 0.355), u(0.042, 0.048), u(0.045, 0.05))
        rear = _Tyre(u(0.32, 0.335), u(0.05, 0.056), u(0.07, 0.08))
    elif kind == "touring":
        wb, rake, head_top = u(1.5, 1.62), u(25.5, 28.0), u(0.92, 1.0)
        front = _Tyre(u(0.3, 0.315), u(0.042, 0.048), u(0.055, 0.062))
        rear = _Tyre(u(0.31, 0.325), u(0.05, 0.056), u(0.075, 0.09))
    else:
        wb, rake, head_top = u(1.38, 1.5), u(23.5, 26.5), u(0.94, 1.03)
        front = _Tyre(u(0.295, 0.31), u(0.04, 0.046), u(0.055, 0.062))
        rear = _Tyre(u(0.3, 0.32), u(0.048, 0.056), u(0.075, 0.095))
    ch = _Chassis(wb, front, rear, rake, head_top, u(0.15, 0.19),
                  front.axial + u(0.05, 0.065) + (0.01 if kind == "touring" else 0.0))
    pivot = np.array([0.0, u(0.4, 0.47) + (0.08 if adventure else 0.0), wb - u(0.55, 0.61)])
    ys = u(0.79, 0.86) + (0.06 if adventure else 0.0)
    engine = (front.r + u(0.07, 0.1), pivot[2] + 0.02, u(0.15, 0.2), pivot[1] + u(0.05, 0.1), u(0.28, 0.36))
    if kind == "sport":
        yt, tl = ys + u(0.09, 0.17), u(0.08, 0.18)
    elif kind == "naked":
        yt, tl = ys + u(0.03, 0.1), u(0.04, 0.14)
    else:
        yt, tl = ys + u(0.04, 0.07), u(0.1, 0.16)
    return _Road(kind, ch, pivot, u(0.12, 0.15), ys, ch.head_bottom[2] + u(0.42, 0.5), wb - u(0.2, 0.3), engine,
                 (yt, wb + tl, 0.17 if kind == "touring" else 0.12), half_faired, adventure, boxer)


def _road_chassis(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Wheels, brakes, fork, swingarm and frame: twin spars, or a tube trellis on naked bikes."""
    u, ch, pivot, px = rng.uniform, L.ch, L.pivot, L.pivot_x
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    style = "wire" if L.adventure else str(rng.choice(["cast", "split"] + (["wire"] if L.kind == "touring" else [])))
    spokes = int(rng.choice([3, 5, 6])) if style != "wire" else int(rng.integers(12, 17))
    parts = _wheel(ch.front_axle, ch.front, style, spokes, ch.fork_x - 0.03, u(0, np.pi))
    parts += _wheel(ch.rear_axle, ch.rear, style, spokes, ch.rear.axial + 0.02, u(0, np.pi))
    parts += _front_discs(ch, u(0.14, 0.16))
    parts += _fork(ch, u(0.027, 0.032), u(0.02, 0.023), upside_down=bool(rng.random() < 0.65))
    parts += _swingarm(ch, pivot, px)
    if L.kind == "naked" and rng.random() < 0.6:
        top = [(0.03, ht[1] - 0.03, ht[2] + 0.02), (0.11, L.ys - 0.11, pivot[2] - 0.16),
               (px, pivot[1] + 0.05, pivot[2])]
        low = [(0.03, hb[1] + 0.01, hb[2] + 0.02), (0.13, pivot[1] + 0.1, hb[2] + 0.3),
               (px, pivot[1] - 0.04, pivot[2] - 0.03)]
        rail_end = (0.09, L.ys - 0.09, wb - 0.12)
        tubes = [qhull_tube(top, 0.016), qhull_tube(low, 0.016), qhull_tube([top[1], low[1]], 0.014),
                 qhull_tube([top[0], low[1]], 0.014),
                 qhull_tube([top[1], rail_end], 0.013), qhull_tube([top[2], rail_end], 0.013)]
        parts.append(mirrored(union(tubes)))
    else:
        spar = _blob([(0.045, hb[1] + 0.02, hb[2] + 0.02, 0.04), (0.045, ht[1] - 0.02, ht[2], 0.04),
                      (0.13, L.ys - 0.13, pivot[2] - 0.1, 0.045), (px, pivot[1] + 0.05, pivot[2] + 0.01, 0.04),
                      (px, pivot[1] - 0.06, pivot[2], 0.04)], 0.04, mirror=False)
        parts.append(mirrored(spar))
    return parts


def _road_engine(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Crankcase, forward-tilted cylinder block (finned on some naked bikes), covers, radiator,
    boxer cylinders, and the exhaust: side, under-seat or belly muffler, or low touring pipes."""
    u, ch, pivot = rng.uniform, L.ch, L.pivot
    hb, wb = ch.head_bottom, ch.wheelbase
    ze0, ze1, ye0, ye1, ew = L.engine
    parts = [qhull_rounded_box((0, (ye0 + ye1) / 2, (ze0 + ze1) / 2), (ew, ye1 - ye0, ze1 - ze0), 0.04)]
    tilt = np.radians(u(18, 34))
    up = np.array([0.0, np.cos(tilt), -np.sin(tilt)])
    fwd = np.array([0.0, -np.sin(tilt), -np.cos(tilt)])
    base = np.array([0.0, ye1 - 0.03, ze0 + 0.14])
    block_len = (min(L.ys - 0.1, hb[1] - 0.02) - base[1]) / np.cos(tilt)
    finned = L.kind == "naked" and rng.random() < 0.5
    block = qhull_rounded_box((0, block_len / 2, 0), (0.85 * ew, block_len, 0.2), 0.03)
    if finned:
        block = union([block] + [box((0, block_len * f, 0), (0.85 * ew + 0.04, 0.022, 0.23))
                                 for f in np.linspace(0.2, 0.75, 5)])
    parts.append(block.rotate((-np.degrees(tilt), 0.0, 0.0)).translate(tuple(base)))
    parts.append(mirrored(ellipsoid((ew / 2, ye0 + 0.11, ze0 + 0.11), (0.03, 0.085, 0.085), 16)))
    if not finned and L.kind != "touring":
        rad = qhull_rounded_box((0, 0, 0), (ew * 1.05, hb[1] - ye1 + 0.06, 0.05), 0.015)
        rad_c = (0.0, (ye1 + hb[1]) / 2 + 0.02, ch.front.r + u(0.14, 0.18))
        parts.append(rad.rotate((ch.rake, 0.0, 0.0)).translate(rad_c))
    if L.boxer:
        cy = ye1 - 0.06
        parts.append(mirrored(union([cylinder_between((0.1, cy, ze0 + 0.14), (0.37, cy + 0.04, ze0 + 0.1), 0.065),
                                     qhull_rounded_box((0.38, cy + 0.04, ze0 + 0.1), (0.07, 0.15, 0.18), 0.03)])))

    pipes = []
    if not (L.kind == "sport" and not L.half_faired):  # headers behind a full fairing are left out
        port = base + 0.1 * up + 0.1 * fwd
        for x in (0.05 * ew / 0.3, 0.12 * ew / 0.3):
            pipes.append(qhull_tube([(x, port[1], port[2]), (x, ye0 + 0.07, ze0 - 0.03),
                                     (0.5 * x, ye0 - 0.01, ze0 + 0.14), (0.06, ye0 - 0.01, ze1 - 0.08)], 0.018))
    collector = (0.06, ye0 - 0.01, ze1 - 0.08)
    exhaust = {"sport": str(rng.choice(["side", "under", "belly"])), "touring": "low",
               "naked": str(rng.choice(["side", "under"]))}[L.kind]
    mx = ch.rear.axial + 0.12
    if exhaust == "side":
        m0 = np.array([mx, pivot[1] + 0.02, pivot[2] + 0.12])
        rise = np.radians(u(10, 25))
        m1 = m0 + u(0.38, 0.5) * np.array([0.0, np.sin(rise), np.cos(rise)])
        pipes += [qhull_tube([collector, (mx - 0.02, pivot[1] - 0.1, pivot[2] - 0.02), m0], 0.024),
                  cylinder_between(m0, m1, u(0.048, 0.06), segments=16), wheel_x(m0 * [0, 1, 1], 0.02, 2 * mx)]
    elif exhaust == "under":
        m0, m1 = np.array([0.07, L.ys - 0.14, wb - 0.3]), np.array([0.07, L.ys - 0.06, wb + 0.02])
        pipes += [qhull_tube([collector, (0.06, pivot[1] - 0.07, pivot[2] + 0.06), m0], 0.024),
                  qhull_capsule(m0, m1, 0.045, 12)]
    elif exhaust == "belly":
        pipes += [qhull_rounded_box((0.0, ye0 - 0.02, (ze0 + ze1) / 2 + 0.05), (0.24, 0.1, ze1 - ze0), 0.04),
                  cylinder_between((0.1, ye0 - 0.02, ze1), (0.13, ye0 + 0.02, ze1 + 0.12), 0.03)]
    else:
        m0, m1 = np.array([mx + 0.05, 0.3, wb - 0.45]), np.array([mx + 0.05, 0.36, wb + 0.08])
        pipes += [qhull_tube([collector, (mx, 0.22, pivot[2] - 0.05), m0], 0.024), qhull_capsule(m0, m1, 0.05, 14)]
    parts.append(mirrored(union(pipes)))
    return parts


def _road_body(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Tank, seat, tail with light and plate (or a pillion pad), fenders, optional hugger, pegs."""
    u, ch, pivot, ys = rng.uniform, L.ch, L.pivot, L.ys
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    touring = L.kind == "touring"
    y_tank = ch.head_top + (u(0.0, 0.05) if touring else u(-0.02, 0.04))
    tank_w = u(0.15, 0.18) if touring else u(0.12, 0.15)
    zm = (ht[2] + L.z_s0) / 2
    parts = [_blob([(0.07, y_tank - 0.04, ht[2] + 0.08), (0.1, hb[1] - 0.08, hb[2] + 0.1), (tank_w, y_tank - 0.03, zm),
                    (0.0, y_tank, zm), (tank_w, ys - 0.1, zm + 0.05), (0.1, ys + 0.04, L.z_s0 + 0.02),
                    (0.09, ys - 0.12, L.z_s0 - 0.02)], 0.035)]
    seat_w = 0.16 if touring else 0.12
    parts.append(_blob([(seat_w - 0.03, ys - 0.025, L.z_s0 + 0.02), (seat_w, ys - 0.025, L.z_s1),
                        (seat_w - 0.04, ys - 0.1, L.z_s0), (seat_w - 0.01, ys - 0.13, L.z_s1)], 0.025))
    yt, zt, tail_w = L.tail
    parts.append(_blob([(tail_w, ys - 0.03, L.z_s1 - 0.06), (tail_w, ys - 0.15, L.z_s1 - 0.1), (0.05, yt, zt - 0.06),
                        (0.03, yt - 0.03, zt), (0.03, yt - 0.1, zt - 0.03),
                        (tail_w - 0.03, yt - 0.02, (L.z_s1 + zt) / 2)], 0.025))
    parts.append(box((0, yt - 0.06, zt + 0.01), (0.12, 0.04, 0.04)))  # tail light
    if touring:  # raised pillion pad
        parts.append(_blob([(0.14, ys + 0.05, L.z_s1 + 0.02), (0.14, ys + 0.05, wb - 0.05), (0.14, ys - 0.05, L.z_s1),
                            (0.14, ys - 0.05, wb - 0.05)], 0.03))
    else:  # number-plate hanger
        plate = qhull_rounded_box((0, 0, 0), (0.19, 0.13, 0.02), 0.008).rotate((-20.0, 0.0, 0.0))
        parts += [plate.translate((0.0, yt - 0.25, zt - 0.02)),
                  cylinder_between((0, yt - 0.08, zt - 0.08), (0, yt - 0.2, zt - 0.03), 0.012, segments=10)]

    fender_r = ch.front.r + 0.02
    parts.append(_arc_fender(ch.front_axle, fender_r, 0.022, ch.front.axial + 0.012, 40, 165 if touring else 150))
    brace = ch.front_axle + (fender_r + 0.012) * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, brace), _xyz(ch.fork_x, brace), 0.014, 8))
    if L.kind == "sport" and rng.random() < 0.5:  # hugger over the rear tyre, braced to the arm
        arm_x = ch.rear.axial + 0.04
        parts.append(_arc_fender(ch.rear_axle, ch.rear.r + 0.015, 0.02, ch.rear.axial + 0.015, 60, 160))
        zb = wb - 0.21
        y_arm = pivot[1] + (ch.rear.r - pivot[1]) * (zb - pivot[2]) / (wb - pivot[2])
        top = ch.rear_axle + (ch.rear.r + 0.025) * np.array([0, np.sin(np.radians(125)), np.cos(np.radians(125))])
        parts.append(mirrored(qhull_capsule((arm_x, y_arm, zb), _xyz(ch.rear.axial, top), 0.012, 8)))
    peg_y, peg_z = (pivot[1], pivot[2]) if L.kind == "sport" else (pivot[1] - 0.06, pivot[2] - 0.1)
    parts.append(_pegs(L.pivot_x - 0.02, L.pivot_x + 0.12, peg_y, peg_z))
    return parts


def _sport_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Upper fairing with screen and one or two headlights, side panels, clip-ons, mirrors."""
    u, ch = rng.uniform, L.ch
    hb, ht = ch.head_bottom, ch.head_upper
    ze0, ze1, ye0, ye1, ew = L.engine
    chin_y = 2 * ch.front.r + 0.09
    zn, yn = hb[2] - u(0.22, 0.3), max(hb[1] - u(0.0, 0.05), chin_y + 0.07)
    parts = [_blob([(0.0, yn, zn), (0.09, yn + 0.015, zn + 0.06), (0.07, hb[1] + 0.1, zn + 0.12),
                    (0.19, hb[1] + 0.07, hb[2] + 0.1), (0.2, chin_y + 0.02, hb[2] + 0.06), (0.08, chin_y, zn + 0.12)],
                   0.03)]
    xs = ew / 2 + 0.03  # the side panels clear the crankcase
    lower = _blob([(0.19, chin_y + 0.04, hb[2] + 0.05), (0.19, hb[1] + 0.0, hb[2] + 0.22),
                   (xs, ye1 + 0.04, ze0 + u(0.2, 0.3)), (xs - 0.02, ye0 + 0.06, ze1 - 0.04),
                   (xs - 0.03, ye0 - 0.03, ze1 - 0.08), (xs - 0.03, ye0 - 0.05, ze0 + 0.12),
                   (0.0, ye0 - 0.09, (ze0 + ze1) / 2), (xs, (ye0 + ye1) / 2, ze0 + 0.01)], 0.025)
    if not L.half_faired:
        parts.append(lower)
    sh = u(0.09, 0.16)
    parts.append(_blob([(0.09, hb[1] + 0.1, zn + 0.11), (0.07, hb[1] + 0.1 + sh, zn + 0.11 + 1.4 * sh),
                        (0.13, hb[1] + 0.07, zn + 0.2)], 0.011))
    if rng.random() < 0.5:
        parts.append(mirrored(ellipsoid((0.055, yn + 0.01, zn + 0.035), (0.045, 0.028, 0.03), 12)))
    else:
        parts.append(ellipsoid((0.0, yn + 0.035, zn + 0.02), (0.075, 0.03, 0.03), 14))
        parts.append(box((0.0, yn - 0.045, zn + 0.04), (0.09, 0.05, 0.06)))  # ram-air intake
    p = ht - 0.05 * ch.axis
    parts.append(_bar([_xyz(ch.fork_x, p), (ch.fork_x + u(0.15, 0.2), p[1] - 0.03, p[2] + 0.08)], 0.013, 0.1))
    parts.append(_mirror_stalk((0.19, hb[1] + 0.08, hb[2] + 0.1), (0.27, hb[1] + 0.13, hb[2] + 0.08)))
    return parts


def _touring_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Wide fairing (or a small one with a beak on adventure bikes), tall screen, bars, panniers,
    optional top box and crash bars."""
    u, ch, ys = rng.uniform, L.ch, L.ys
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    ze0, ze1, ye0, ye1, ew = L.engine
    chin_y = 2 * ch.front.r + 0.09
    zn, yn = hb[2] - u(0.3, 0.38), hb[1] + u(-0.02, 0.03)
    fw = u(0.22, 0.27) if L.adventure else u(0.36, 0.42)
    chin = max(chin_y, yn - 0.12)
    parts = [_blob([(0.0, yn, zn), (0.16, yn + 0.02, zn + 0.06), (0.2, hb[1] + 0.16, zn + 0.16),
                    (fw, hb[1] + 0.1, hb[2] + 0.18), (fw + 0.02, hb[1] - 0.22, hb[2] + 0.22),
                    (0.16, chin, zn + 0.12)], 0.035)]
    if L.adventure:  # beak under the headlights, running back into the fairing's chin; skid plate
        beak = [(zn - u(0.08, 0.14), chin - 0.07), (zn + 0.05, chin - 0.02), (zn + 0.16, chin)]
        parts.append(_band(beak, 0.024, 0.16))
        parts.append(qhull_rounded_box((0, ye0 - 0.02, (ze0 + ze1) / 2), (ew + 0.02, 0.03, ze1 - ze0 + 0.04), 0.01))
    elif not L.boxer:
        parts.append(_blob([(fw - 0.06, hb[1] - 0.2, hb[2] + 0.2), (0.28, ye1 + 0.04, ze0 + 0.02),
                            (0.26, ye0 + 0.05, ze0 + 0.05), (0.24, ye1 + 0.05, ze1 - 0.12),
                            (0.2, ye0 + 0.05, ze1 - 0.15)], 0.03))
    sh, lean = (u(0.2, 0.3), u(0.5, 0.8)) if L.adventure else (u(0.3, 0.45), u(0.4, 0.65))
    parts.append(_blob([(0.2, hb[1] + 0.15, zn + 0.16), (u(0.15, 0.21), hb[1] + 0.15 + sh, zn + 0.16 + lean * sh),
                        (0.25, hb[1] + 0.12, zn + 0.22)], 0.012))
    parts.append(mirrored(ellipsoid((0.1, yn + 0.02, zn + 0.04), (0.07, 0.035, 0.03), 12)))
    parts.append(mirrored(ellipsoid((fw + 0.04, hb[1] + 0.08, hb[2] + 0.14), (0.07, 0.045, 0.03), 12)))
    if L.adventure:
        bar = [(0.0, ht[1] + 0.07, ht[2]), (0.16, ht[1] + 0.09, ht[2] + 0.01),
               (u(0.38, 0.42), ht[1] + 0.12, ht[2] + 0.05)]
    else:  # higher and pulled back
        bar = [(0.0, ht[1] + 0.06, ht[2] + 0.04), (0.15, ht[1] + 0.09, ht[2] + 0.08),
               (u(0.3, 0.35), ht[1] + 0.12, ht[2] + 0.2)]
    parts += [_bar(bar, 0.013), cylinder_between(ht, ht + [0, 0.07, 0.04], 0.03)]

    pw, pl = u(0.15, 0.2), u(0.42, 0.52)
    p_bottom, p_top = u(0.3, 0.38) + (0.08 if L.adventure else 0.0), ys - 0.05
    pz = wb - u(0.0, 0.08)
    px = ch.rear.axial + 0.05 + pw / 2
    corner = 0.015 if L.adventure else 0.05  # aluminium cases or moulded bags
    tail_w = L.tail[2]
    parts.append(mirrored(qhull_rounded_box((px, (p_bottom + p_top) / 2, pz), (pw, p_top - p_bottom, pl), corner)))
    parts.append(mirrored(qhull_tube([(tail_w - 0.02, ys - 0.12, L.z_s1), (px - pw / 2 + 0.01, p_top - 0.04,
                                                                      pz - pl / 2 + 0.06)], 0.014)))
    if rng.random() < 0.7:
        tb = (u(0.36, 0.44), u(0.26, 0.32), u(0.32, 0.4))
        parts.append(qhull_rounded_box((0.0, ys + tb[1] / 2 - 0.02, wb + 0.08), tb, corner + 0.01))
        parts.append(box((0.0, ys - 0.04, wb + 0.02), (2 * tail_w - 0.04, 0.05, 0.3)))  # rack
    if rng.random() < (0.8 if L.adventure else 0.4):
        parts.append(mirrored(qhull_tube([(0.08, hb[1] - 0.05, hb[2] + 0.12), (0.3, 0.45, ze0 + 0.03),
                                     (0.28, 0.26, ze0 + 0.14), (0.13, 0.22, ze0 + 0.24)], 0.016)))
    return parts


def _naked_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Round headlight on brackets, instruments, optional flyscreen, flat bar on risers, mirrors."""
    u, ch = rng.uniform, L.ch
    hb, ht = ch.head_bottom, ch.head_upper
    light_r = u(0.08, 0.1)
    lc = np.array([0.0, hb[1] - 0.05, hb[2] - 0.1 - light_r])
    parts = [cylinder_between(lc - [0, 0, 0.02], lc + [0, 0, 0.09], light_r, segments=20),
             ellipsoid(lc + [0, 0, 0.09], (light_r, light_r, 0.06), 16),
             mirrored(qhull_capsule(_xyz(ch.fork_x, hb - 0.06 * ch.axis), (light_r * 0.8, lc[1], lc[2] + 0.05),
                                    0.013, 8)),
             qhull_rounded_box(ht + [0, 0.04, -0.03], (0.2, 0.06, 0.12), 0.02)]  # instruments
    if rng.random() < 0.5:  # flyscreen
        parts.append(_blob([(0.08, lc[1] + 0.05, lc[2] - 0.02), (0.06, lc[1] + 0.2, lc[2] + 0.08)], 0.011))
    w = u(0.34, 0.4)
    parts.append(mirrored(cylinder_between(ht + [0.04, 0, 0], ht + [0.04, 0.07, 0.0], 0.014, segments=10)))
    parts.append(_bar([(0.0, ht[1] + 0.07, ht[2] + 0.02), (0.15, ht[1] + 0.08, ht[2] + 0.04),
                       (w, ht[1] + 0.11, ht[2] + 0.1)], 0.012))
    parts.append(_mirror_stalk((w - 0.1, ht[1] + 0.1, ht[2] + 0.08), (w - 0.05, ht[1] + 0.3, ht[2] + 0.02)))
    return parts


def _road(rng: np.random.Generator, kind: str) -> list[Manifold]:
    """Sport, touring and naked bikes: twin-spar or trellis frame, inline engine, swingarm."""
    layout = _road_layout(rng, kind)
    front = {"sport": _sport_front, "touring": _touring_front, "naked": _naked_front}[kind]
    return (_road_chassis(rng, layout) + _road_engine(rng, layout) + _road_body(rng, layout)
            + front(rng, layout))


# --------------------------------------------------------------------------- cruiser


@dataclass(frozen=True)
class _Cruiser:
    """Layout of a cruiser: chassis, swingarm pivot, seat height; the V-twin's centre, vee angle
    and cylinder length once the engine is drawn (``_vtwin``)."""

    ch: _Chassis
    pivot: np.ndarray
    pivot_x: float
    ys: float
    yc: float = 0.0
    zc: float = 0.0
    vee: float = 0.0
    cyl_len: float = 0.0

    @property
    def fender_r(self) -> float:
        return self.ch.rear.r + 0.03

    def cylinder(self, sign: int) -> np.ndarray:
        """Unit vector of the front (-1) or rear (+1) cylinder in the (z, y) plane."""
        return np.array([0.0, np.cos(self.vee), sign * np.sin(self.vee)])


def _cruiser_layout(rng: np.random.Generator) -> _Cruiser:
    u = rng.uniform
    wb = u(1.55, 1.75)
    if rng.random() < 0.5:
        front = _Tyre(u(0.33, 0.35), u(0.038, 0.044), u(0.04, 0.048))  # tall skinny 21"
    else:
        front = _Tyre(u(0.31, 0.33), u(0.055, 0.065), u(0.062, 0.075))  # fat 16"
    rear = _Tyre(u(0.31, 0.33), u(0.055, 0.065), u(0.075, 0.11))
    ch = _Chassis(wb, front, rear, u(30.0, 38.0), u(0.95, 1.08), u(0.17, 0.22), front.axial + u(0.07, 0.1))
    pivot = np.array([0.0, u(0.33, 0.4), wb - u(0.5, 0.58)])
    return _Cruiser(ch, pivot, u(0.13, 0.16), u(0.62, 0.7))


def _cruiser_wheels(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Wire, cast or disc wheels, front discs, a conventional fork and the swingarm."""
    u, ch = rng.uniform, L.ch
    style = str(rng.choice(["wire", "wire", "cast", "disc"]))
    spokes = int(rng.integers(12, 17)) if style == "wire" else int(rng.choice([5, 7, 9]))
    parts = _wheel(ch.front_axle, ch.front, style, spokes, ch.fork_x - 0.03, u(0, np.pi))
    parts += _wheel(ch.rear_axle, ch.rear, style, spokes, ch.rear.axial + 0.025, u(0, np.pi))
    parts += _front_discs(ch, u(0.13, 0.15))
    parts += _fork(ch, u(0.03, 0.036), u(0.022, 0.026), upside_down=False, split=0.4)
    return parts + _swingarm(ch, L.pivot, L.pivot_x, depth=0.05)


def _vtwin(rng: np.random.Generator, L: _Cruiser) -> tuple[_Cruiser, list[Manifold]]:
    """Crankcase, two finned cylinders in the (z, y) plane, primary covers, air cleaner; the
    layout with the engine's geometry filled in."""
    u, front, pivot = rng.uniform, L.ch.front, L.pivot
    zc = (front.r + 0.25 + pivot[2]) / 2
    yc = u(0.3, 0.36)
    parts = [qhull_rounded_box((0, yc - 0.03, zc), (0.26, 0.24, pivot[2] - front.r - 0.2), 0.05),
             mirrored(ellipsoid((0.13, yc - 0.06, zc + 0.05), (0.04, 0.11, 0.16), 16))]
    L = replace(L, yc=yc, zc=zc, vee=np.radians(u(22.0, 30.0)), cyl_len=u(0.32, 0.38))
    for sign in (-1, 1):
        d = L.cylinder(sign)
        c0 = np.array([0.0, yc, zc])
        c1 = c0 + L.cyl_len * d
        parts.append(cylinder_between(c0, c1, 0.07))
        parts += [cylinder_between(c0 + t * d, c0 + (t + 0.022) * d, 0.092, segments=16)
                  for t in np.linspace(0.13, L.cyl_len - 0.06, 4)]
        parts.append(qhull_rounded_box((0, 0, 0), (0.17, 0.08, 0.17), 0.025).rotate((sign * np.degrees(L.vee), 0, 0))
                     .translate(tuple(c1)))
    air = np.array([0.0, yc + 0.18, zc])
    parts.append(mirrored(cylinder_between((0.08, air[1], air[2]), (0.17, air[1], air[2]), u(0.08, 0.1))))
    return L, parts


def _cruiser_frame(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Backbone, downtubes and cradle, seat rails; twin shocks."""
    ch, pivot, pivot_x, ys, rear = L.ch, L.pivot, L.pivot_x, L.ys, L.ch.rear
    hb, ht, wb, arm_x = ch.head_bottom, ch.head_upper, ch.wheelbase, rear.axial + 0.04
    back_end = np.array([0.0, ys - 0.1, pivot[2] + 0.02])
    parts = [qhull_tube([ht - 0.02 * ch.axis + [0, 0, 0.02], (0, ys + 0.02, (ht[2] + back_end[2]) / 2), back_end],
                        0.03)]
    down = [(0.0, hb[1] - 0.02, hb[2] + 0.02), (0.07, 0.15, ch.front.r + 0.2), (0.1, 0.13, pivot[2] - 0.06),
            (pivot_x, pivot[1], pivot[2])]
    shock_top = np.array([arm_x + 0.02, ys - 0.04, wb - rng.uniform(0.22, 0.28)])
    shock_bottom = np.array([arm_x + 0.02, rear.r + 0.03, wb - 0.07])
    rail_end = _xyz(rear.axial + 0.03, ch.rear_axle + (L.fender_r + 0.012) * np.array([0, np.sin(1.2), np.cos(1.2)]))
    rail = [(0.05, back_end[1], back_end[2]), tuple(shock_top), tuple(rail_end)]
    parts.append(mirrored(union([qhull_tube(down, 0.022), qhull_tube(rail, 0.02),
                                 cylinder_between(shock_bottom, shock_top, 0.024),
                                 cylinder_between(shock_bottom + 0.05 * (shock_top - shock_bottom),
                                                  shock_bottom + 0.55 * (shock_top - shock_bottom), 0.035, segments=14),
                                 qhull_tube([(pivot_x, pivot[1], pivot[2]), (0.1, ys - 0.1, pivot[2] + 0.05)], 0.02)])))
    return parts


def _cruiser_seats(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Teardrop tank on the backbone, low scooped seat, optional pillion and sissy bar."""
    u, ys, wb, ht = rng.uniform, L.ys, L.ch.wheelbase, L.ch.head_upper
    t0 = ht[2] + u(0.06, 0.1)
    t_len = u(0.42, 0.55)
    y_tank = min(ht[1] + 0.02, ys + u(0.2, 0.3))
    parts = [qhull([ellipsoid((0, y_tank - 0.08, t0 + 0.13), (u(0.13, 0.16), 0.1, 0.14), 18),
                    ellipsoid((0, y_tank - 0.1, t0 + t_len), (0.06, 0.06, 0.08), 14)])]
    s0 = t0 + t_len - 0.05
    parts.append(_blob([(0.1, ys + 0.02, s0), (0.17, ys + 0.0, s0 + 0.28), (0.15, ys + 0.06, s0 + 0.36),
                        (0.06, ys - 0.09, s0), (0.13, ys - 0.08, s0 + 0.3)], 0.03))
    if rng.random() < 0.6:  # pillion
        parts.append(_blob([(0.11, ys + 0.06, s0 + 0.4), (0.1, ys + 0.08, wb - 0.02), (0.11, ys - 0.02, s0 + 0.4),
                            (0.1, ys - 0.0, wb - 0.02)], 0.025))
        if rng.random() < 0.5:
            bar_top = ys + u(0.3, 0.42)
            parts.append(mirrored(qhull_tube([(L.ch.rear.axial + 0.03, ys + 0.0, wb - 0.1), (0.12, bar_top, wb + 0.02),
                                              (0.0, bar_top + 0.02, wb + 0.02)], 0.016)))
            parts.append(qhull_rounded_box((0, bar_top - 0.08, wb + 0.0), (0.22, 0.16, 0.05), 0.02))
    return parts


def _cruiser_fenders(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Deep fenders, the front one braced across the fork."""
    u, ch = rng.uniform, L.ch
    parts = [_arc_fender(ch.rear_axle, L.fender_r, 0.024, ch.rear.axial + 0.035, u(-30, -5), u(125, 140))]
    fr = ch.front.r + 0.025
    if rng.random() < 0.6:
        parts.append(_arc_fender(ch.front_axle, fr, 0.022, ch.front.axial + 0.03, u(15, 40), u(150, 175)))
    else:
        parts.append(_arc_fender(ch.front_axle, fr, 0.022, ch.front.axial + 0.02, 50, 130))
    brace = ch.front_axle + (fr + 0.011) * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, brace), _xyz(ch.fork_x, brace), 0.014, 8))
    return parts


def _shotgun_pipes(rng: np.random.Generator, L: _Cruiser) -> Manifold:
    """Twin shotgun pipes per side, from the cylinders' ports to beyond the rear axle."""
    z_end = L.ch.wheelbase + rng.uniform(0.05, 0.2)
    py = rng.uniform(0.2, 0.26)
    pipes = []
    for k, sign in enumerate((-1, 1)):
        port = np.array([0.06, L.yc, L.zc]) + (L.cyl_len - 0.05) * L.cylinder(sign)
        y = py + 0.075 * k
        pipes.append(qhull_tube([port, (0.16, y + 0.05, port[2] + 0.05), (0.2, y, port[2] + 0.2),
                                 (0.2, y, z_end - 0.35)], 0.026))
        pipes.append(qhull_capsule((0.2, y, z_end - 0.4), (0.2, y + 0.01, z_end), 0.036, 12))
    return mirrored(union(pipes))


def _cruiser_front(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Headlight, wide pulled-back bars on risers, forward pegs, optional screen and saddlebags."""
    u, ch, ys, wb = rng.uniform, L.ch, L.ys, L.ch.wheelbase
    hb, ht = ch.head_bottom, ch.head_upper
    light_r = u(0.085, 0.11)
    lc = np.array([0.0, hb[1] + 0.02, hb[2] - 0.08 - light_r])
    parts = [cylinder_between(lc - [0, 0, 0.02], lc + [0, 0, 0.08], light_r, segments=20),
             ellipsoid(lc + [0, 0, 0.08], (light_r, light_r, 0.07), 16)]
    mount = hb + 0.04 * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, mount), _xyz(ch.fork_x, mount), 0.016, 8))
    parts.append(cylinder_between(mount, lc + [0, 0, 0.1], 0.02, segments=10))
    rise = u(0.06, 0.3)
    w = u(0.38, 0.46)
    parts.append(mirrored(cylinder_between(ht + [0.05, 0, 0], ht + [0.05, rise, -0.02], 0.016, segments=10)))
    parts.append(_bar([(0.0, ht[1] + rise, ht[2] - 0.02), (0.12, ht[1] + rise + 0.01, ht[2] - 0.02),
                       (w - 0.08, ht[1] + rise + 0.08, ht[2] + 0.16), (w, ht[1] + rise + 0.08, ht[2] + 0.26)], 0.013))
    peg_z = ch.front.r + u(0.18, 0.26)
    parts.append(mirrored(union([cylinder_between((0.07, 0.15, peg_z), (0.28, 0.25, peg_z), 0.016, segments=10),
                                 qhull_rounded_box((0.3, 0.26, peg_z), (0.12, 0.03, 0.2), 0.01)])))
    if rng.random() < 0.4:
        sh = u(0.3, 0.45)
        parts.append(_blob([(0.22, lc[1] + 0.02, lc[2] + 0.1), (0.2, lc[1] + sh, lc[2] + 0.1 + 0.4 * sh),
                            (0.24, lc[1] + 0.15, lc[2] + 0.15)], 0.011))
        stay_end = (0.22, lc[1] + 0.05, lc[2] + 0.12)
        parts.append(mirrored(qhull_capsule(_xyz(ch.fork_x, hb + 0.02 * ch.axis), stay_end, 0.012, 8)))
    if rng.random() < 0.35:
        bz, bl = wb - u(0.0, 0.06), u(0.4, 0.5)
        bw = u(0.14, 0.18)
        bx = ch.rear.axial + 0.06 + bw / 2
        parts.append(mirrored(qhull_rounded_box((bx, ys - 0.1, bz), (bw, 0.3, bl), 0.06)))
        parts.append(mirrored(box((bx - bw / 2 - 0.02, ys - 0.05, bz), (0.1, 0.08, 0.2))))
    return parts


def _cruiser(rng: np.random.Generator) -> list[Manifold]:
    """Long and low: raked fork, V-twin, teardrop tank, deep fenders, shotgun pipes, wide bars."""
    layout = _cruiser_layout(rng)
    parts = _cruiser_wheels(rng, layout)
    layout, engine = _vtwin(rng, layout)
    return (parts + engine + _cruiser_frame(rng, layout) + _cruiser_seats(rng, layout)
            + _cruiser_fenders(rng, layout) + [_shotgun_pipes(rng, layout)] + _cruiser_front(rng, layout))


# --------------------------------------------------------------------------- scooter


@dataclass
class _Scooter:
    """A scooter as its sections lay it out, front to back: the chassis, then the floor and leg
    shield (``floor``), the rear body (``rear_body``) whose heights the cowl and top box use."""

    ch: _Chassis
    y_fl: float = 0.0  # floor top
    fl_w: float = 0.0  # floor half width
    z_f0: float = 0.0  # floor front
    z_f1: float = 0.0  # floor rear
    top_y: float = 0.0  # leg shield top
    top_z: float = 0.0
    nose_y: float = 0.0  # nose panel top
    nz: float = 0.0
    ys: float = 0.0  # seat top
    tail: float = 0.0  # tail tip z


def _scooter_wheels(rng: np.random.Generator) -> tuple[_Scooter, list[Manifold]]:
    """Small cast, disc or split-spoke wheels on a short chassis."""
    u = rng.uniform
    wb = u(1.22, 1.4)
    r = u(0.2, 0.27)
    front = _Tyre(r, u(0.042, 0.052), u(0.045, 0.058))
    rear = _Tyre(r * u(0.95, 1.05), u(0.045, 0.055), u(0.05, 0.062))
    ch = _Chassis(wb, front, rear, u(24.0, 30.0), u(0.88, 0.98), u(0.2, 0.26), front.axial + 0.035)
    style = str(rng.choice(["cast", "disc", "split"]))
    spokes = int(rng.choice([5, 6, 7]))
    parts = _wheel(ch.front_axle, front, style, spokes, ch.fork_x - 0.02, u(0, np.pi))
    parts += _wheel(ch.rear_axle, rear, style, spokes, rear.axial + 0.02, u(0, np.pi))
    return _Scooter(ch), parts


def _scooter_fork(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """A short fork to a crown above the fender, then a steering column up into the cowl."""
    ch, front = S.ch, S.ch.front
    crown = ch.front_axle + (front.r + 0.08) / ch.axis[1] * ch.axis
    fx = np.array([ch.fork_x, 0, 0])
    return [mirrored(cylinder_between(ch.front_axle - 0.03 * ch.axis + fx, crown + fx, 0.024)),
            wheel_x(ch.front_axle, 0.016, 2 * ch.fork_x + 0.04),
            qhull([cylinder_between(crown + s * fx - 0.025 * ch.axis, crown + s * fx + 0.025 * ch.axis, 0.03,
                                    segments=12) for s in (-1, 1)]),
            cylinder_between(crown, ch.head_upper + 0.05 * ch.axis, 0.03),
            _arc_fender(ch.front_axle, front.r + 0.02, 0.022, front.axial + 0.015, rng.uniform(20, 40),
                        rng.uniform(150, 170)),
            box(crown - [0, 0.03, 0], (2 * ch.fork_x, 0.04, 0.08))]


def _scooter_floor(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The floor, the leg shield with its nose panel, an optional centre tunnel."""
    u, ch, ht = rng.uniform, S.ch, S.ch.head_upper
    S.y_fl = u(0.26, 0.33)
    S.fl_w = u(0.16, 0.21)
    S.z_f0 = ch.front.r * u(1.2, 1.35) + 0.03
    S.z_f1 = ch.wheelbase - ch.rear.r - u(0.25, 0.38)
    y_fl, fl_w, z_f0, z_f1 = S.y_fl, S.fl_w, S.z_f0, S.z_f1
    parts = [qhull_rounded_box((0, y_fl - 0.05, (z_f0 + z_f1) / 2), (2 * fl_w, 0.1, z_f1 - z_f0 + 0.1), 0.03)]
    S.top_y = ht[1] - u(0.06, 0.12)
    S.top_z = ht[2] + u(0.0, 0.06)
    top_y, top_z = S.top_y, S.top_z
    sw_b, sw_t = fl_w + u(0.04, 0.08), u(0.15, 0.21)
    bulge = u(0.03, 0.08)  # the shield curves forward between floor and cowl
    parts.append(_blob([(sw_b, y_fl - 0.05, z_f0 - 0.03), (sw_b, y_fl - 0.05, z_f0 + 0.05),
                        (sw_t, top_y, top_z - 0.03), (sw_t, top_y, top_z + 0.03), (0.0, top_y + 0.04, top_z),
                        (0.0, (y_fl + top_y) / 2, (z_f0 + top_z) / 2 - 0.02 - bulge)], 0.025))
    S.nose_y = 2 * ch.front.r + u(0.07, 0.11)
    S.nz = ch.front_axle[2] + (S.nose_y - ch.front.r) * np.tan(np.radians(ch.rake))
    nose = [(0.07, S.nose_y, S.nz - 0.07), (0.07, S.nose_y, S.nz + 0.06), (0.11, top_y - 0.03, top_z - 0.08),
            (0.11, top_y - 0.03, top_z), (sw_b - 0.04, y_fl + 0.02, z_f0 + 0.02)]
    parts.append(_blob(nose, 0.025))
    if rng.random() < 0.35:
        parts.append(_blob([(0.07, y_fl, z_f0 + 0.05), (0.06, y_fl + u(0.1, 0.18), (z_f0 + z_f1) / 2),
                            (0.09, y_fl, z_f1 + 0.05)], 0.03))
    return parts


def _scooter_rear(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The rear body over the engine and the top of the rear wheel, the seat, the tail light; the
    swing unit and the muffler beside the rear wheel."""
    u, rear, wb = rng.uniform, S.ch.rear, S.ch.wheelbase
    S.ys = ys = u(0.74, 0.82)
    bw = u(0.17, 0.21)
    S.tail = tail = wb + u(0.15, 0.28)
    body_low = u(rear.r + 0.05, 2 * rear.r - 0.02)
    top = ys - 0.09
    z_front = S.z_f1 + u(0.14, 0.26)
    parts = [_blob([(S.fl_w - 0.04, S.y_fl - 0.06, S.z_f1), (0.1, top, z_front),
                    (0.75 * bw, S.y_fl - 0.02, S.z_f1 + 0.12), (bw, top - 0.06, wb - 0.28),
                    (0.8 * bw, body_low + 0.03, wb - 0.3), (bw - 0.02, top - 0.05, wb - 0.02),
                    (0.7 * bw, body_low, wb + 0.02), (0.06, top + 0.01, tail), (0.05, top - 0.1, tail - 0.03)], 0.05)]
    seat_hump = u(0.0, 0.04)
    parts.append(_blob([(0.11, ys - 0.03, z_front + 0.02), (0.14, ys - 0.03, wb - 0.2),
                        (0.11, ys - 0.03 + seat_hump, wb - 0.05), (0.09, ys - 0.04 + seat_hump, tail - 0.12),
                        (0.11, top - 0.01, z_front), (0.1, top, tail - 0.1)], 0.035))
    parts.append(qhull_rounded_box((0, ys - 0.14, tail + 0.02), (0.14, 0.05, 0.04), 0.012))
    arm_x = rear.axial + 0.04
    parts.append(qhull_rounded_box((0, 0.26, wb - rear.r - 0.14), (0.24, 0.22, 0.26), 0.04))
    arm = qhull([box((arm_x, 0.25, wb - rear.r - 0.1), (0.05, 0.14, 0.1)),
                 box((arm_x, rear.r, wb), (0.05, 0.08, 0.08))])
    muffler = qhull_capsule((arm_x + 0.07, rear.r - 0.02, wb - 0.32), (arm_x + 0.08, rear.r + 0.06, wb + 0.12),
                            0.045, 12)
    bracket = cylinder_between((arm_x, rear.r, wb - 0.2), (arm_x + 0.08, rear.r + 0.02, wb - 0.2), 0.02)
    parts.append(mirrored(union([arm, muffler, bracket])))
    parts.append(wheel_x(S.ch.rear_axle, 0.02, 2 * arm_x + 0.04))
    return parts


def _scooter_cowl(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The handlebar cowl with its headlight, bars, mirrors, optional screen and top box."""
    u, ht, ys, tail, wb = rng.uniform, S.ch.head_upper, S.ys, S.tail, S.ch.wheelbase
    cowl_w = u(0.14, 0.2)
    cowl = [(cowl_w, ht[1] + 0.04, ht[2] - 0.04), (cowl_w, ht[1] + 0.04, ht[2] + 0.06), (0.06, ht[1] + 0.1, ht[2]),
            (0.08, ht[1] - 0.06, ht[2] - 0.06), (0.08, ht[1] - 0.06, ht[2] + 0.06)]
    parts = [_blob(cowl, 0.03)]
    if rng.random() < 0.5:
        parts.append(ellipsoid((0, ht[1] + 0.04, ht[2] - 0.08), (0.07, 0.05, 0.04), 14))
    else:
        parts.append(ellipsoid((0, (S.nose_y + S.top_y) / 2, (S.nz + S.top_z) / 2 - 0.1), (0.08, 0.055, 0.04), 14))
    w = u(0.3, 0.36)
    parts.append(_bar([(cowl_w, ht[1] + 0.04, ht[2] + 0.02), (w, ht[1] + 0.05, ht[2] + 0.06)], 0.013, 0.11))
    parts.append(_mirror_stalk((cowl_w - 0.02, ht[1] + 0.07, ht[2] + 0.02),
                               (cowl_w + 0.08, ht[1] + 0.25, ht[2] - 0.02)))
    if rng.random() < 0.4:
        sh = u(0.25, 0.4)
        parts.append(_blob([(0.15, ht[1] + 0.06, ht[2] - 0.06), (0.14, ht[1] + 0.06 + sh, ht[2] - 0.04 + 0.35 * sh),
                            (0.17, ht[1] + 0.1, ht[2] - 0.02)], 0.011))
    if rng.random() < 0.45:
        tb = (u(0.3, 0.38), u(0.22, 0.28), u(0.3, 0.36))
        parts.append(box((0, ys - 0.03, tail - 0.1), (0.26, 0.04, 0.28)))
        parts.append(qhull_rounded_box((0, ys + tb[1] / 2 - 0.02, tail - 0.1), tb, 0.05))
    else:
        parts.append(mirrored(qhull_tube([(0.1, ys - 0.04, wb - 0.15), (0.13, ys + 0.02, wb - 0.05),
                                          (0.08, ys + 0.02, tail - 0.04), (0.0, ys + 0.02, tail - 0.02)], 0.014)))
    return parts


def _scooter(rng: np.random.Generator) -> list[Manifold]:
    """Small wheels, a step-through floor behind a leg shield, a bulbous rear body, a cowl."""
    layout, parts = _scooter_wheels(rng)
    for section in (_scooter_fork, _scooter_floor, _scooter_rear, _scooter_cowl):
        parts += section(rng, layout)
    return parts


# --------------------------------------------------------------------------- dirt bike


@dataclass
class _Dirt:
    """A dirt bike as its sections lay it out: the chassis and swingarm pivot, the seat height,
    the engine block (``engine``) and the tail tip (``plastics``)."""

    ch: _Chassis
    supermoto: bool
    pivot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pivot_x: float = 0.12
    ys: float = 0.0  # seat top
    ze0: float = 0.0  # engine block front, rear, bottom, top
    ze1: float = 0.0
    ye0: float = 0.0
    ye1: float = 0.0
    tilt: float = 0.0  # cylinder tilt forward, degrees
    base: np.ndarray = field(default_factory=lambda: np.zeros(3))  # cylinder base
    tail: tuple[float, float] = (0.0, 0.0)  # tail tip (z, y)


def _dirt_chassis(rng: np.random.Generator) -> tuple[_Dirt, list[Manifold]]:
    """Knobby wire wheels (or a supermoto's cast ones), discs, an upside-down fork with optional
    guards, the swingarm."""
    u = rng.uniform
    wb = u(1.44, 1.52)
    supermoto = rng.random() < 0.3  # the same chassis on 17" cast wheels with road tyres
    if supermoto:
        front = _Tyre(u(0.295, 0.305), u(0.04, 0.045), u(0.055, 0.06))
        rear = _Tyre(u(0.305, 0.315), u(0.05, 0.055), u(0.072, 0.082))
    else:
        front = _Tyre(u(0.34, 0.36), u(0.042, 0.048), u(0.038, 0.045))
        rear = _Tyre(u(0.32, 0.345), u(0.05, 0.056), u(0.05, 0.06))
    ch = _Chassis(wb, front, rear, u(25.5, 28.5), u(1.06, 1.18) - (0.04 if supermoto else 0.0), u(0.17, 0.21),
                  front.axial + u(0.05, 0.065))
    if supermoto:
        style, spokes, knobs = str(rng.choice(["cast", "split"])), int(rng.choice([5, 6])), (0, 0)
    else:
        style, spokes = "wire", int(rng.integers(12, 16))
        knobs = (2 * int(rng.integers(10, 14)), 2 * int(rng.integers(10, 14)))
    parts = _wheel(ch.front_axle, front, style, spokes, ch.fork_x - 0.03, u(0, np.pi), knobs=knobs[0])
    parts += _wheel(ch.rear_axle, rear, style, spokes, rear.axial + 0.02, u(0, np.pi), knobs=knobs[1])
    parts += _front_discs(ch, u(0.14, 0.15) if supermoto else u(0.12, 0.135))
    parts += _fork(ch, u(0.03, 0.034), u(0.022, 0.025), upside_down=True, split=u(0.4, 0.5))
    if not supermoto and rng.random() < 0.6:  # fork guards
        guard = qhull_rounded_box(_xyz(ch.fork_x, ch.front_axle + 0.2 * ch.axis), (0.03, 0.25, 0.05), 0.01)
        parts.append(mirrored(guard.translate((0.0, 0.0, -0.02))))
    D = _Dirt(ch, supermoto, pivot=np.array([0.0, u(0.5, 0.56), wb - u(0.58, 0.63)]))
    parts += _swingarm(ch, D.pivot, D.pivot_x)
    D.ys = u(0.93, 1.0)
    return D, parts


def _dirt_engine(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """A compact single with a forward-tilted cylinder, a skid plate."""
    u, hb = rng.uniform, D.ch.head_bottom
    D.ze0, D.ze1 = D.ch.front.r + u(0.12, 0.17), D.pivot[2] + 0.02
    D.ye0, D.ye1 = u(0.32, 0.37), D.pivot[1] + 0.06
    ze0, ze1, ye0, ye1 = D.ze0, D.ze1, D.ye0, D.ye1
    parts = [qhull_rounded_box((0, (ye0 + ye1) / 2, (ze0 + ze1) / 2), (0.24, ye1 - ye0, ze1 - ze0), 0.04)]
    D.tilt = u(5.0, 20.0)
    D.base = np.array([0.0, ye1 - 0.03, ze0 + 0.12])
    cyl_len = hb[1] - 0.05 - D.base[1]
    parts.append(qhull_rounded_box((0, cyl_len / 2, 0), (0.14, cyl_len, 0.16), 0.03).rotate((-D.tilt, 0, 0))
                 .translate(tuple(D.base)))
    parts.append(qhull_rounded_box((0, ye0 - 0.02, (ze0 + ze1) / 2), (0.2, 0.03, ze1 - ze0 + 0.05), 0.01))
    return parts


def _dirt_frame(D: _Dirt) -> list[Manifold]:
    """A downtube to a cradle, spars to the pivot, the subframe; the mono-shock."""
    hb, ht, pivot, pivot_x, ys, wb = D.ch.head_bottom, D.ch.head_upper, D.pivot, D.pivot_x, D.ys, D.ch.wheelbase
    down = [hb + [0, 0.01, 0.03], (0.0, D.ye0 + 0.15, D.ze0 - 0.02), (0.06, D.ye0 - 0.02, D.ze0 + 0.04),
            (0.07, D.ye0 - 0.02, D.ze1 - 0.06), (pivot_x, pivot[1] - 0.04, pivot[2])]
    spar = [(0.03, ht[1] - 0.03, ht[2] + 0.03), (0.09, ys - 0.12, pivot[2] - 0.15),
            (pivot_x, pivot[1] + 0.05, pivot[2])]
    sub = [(0.09, ys - 0.12, pivot[2] - 0.15), (0.08, ys - 0.08, wb - 0.1)]
    return [mirrored(union([qhull_tube(down, 0.02), qhull_tube(spar, 0.022), qhull_tube(sub, 0.015),
                            qhull_tube([(pivot_x, pivot[1] + 0.05, pivot[2]), sub[1]], 0.013)])),
            cylinder_between((0, pivot[1] - 0.02, pivot[2] + 0.16), (0, ys - 0.1, pivot[2] - 0.04), 0.025),
            cylinder_between((0, pivot[1] + 0.05, pivot[2] + 0.13), (0, ys - 0.2, pivot[2] + 0.0), 0.04,
                             segments=14),
            box((0, pivot[1] - 0.02, pivot[2] + 0.14), (2 * pivot_x, 0.04, 0.05))]


def _dirt_plastics(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """A narrow tank, radiator shrouds, the long flat seat, side panels, the high fender, the tail."""
    u, ch, ys, wb = rng.uniform, D.ch, D.ys, D.ch.wheelbase
    hb, ht = ch.head_bottom, ch.head_upper
    z_s0 = hb[2] + u(0.3, 0.36)
    parts = [_blob([(0.06, ht[1] - 0.05, ht[2] + 0.07), (0.08, hb[1] - 0.12, hb[2] + 0.08),
                    (0.1, ys + 0.01, z_s0), (0.09, ys - 0.16, z_s0)], 0.03)]
    shroud = _blob([(0.1, ht[1] - 0.06, hb[2] + 0.16), (0.13, ht[1] - 0.1, hb[2] + 0.03),
                    (0.15, D.ye1 + 0.06, hb[2] + 0.05), (0.13, D.ye1 + 0.03, z_s0 - 0.05)], 0.018, mirror=False)
    parts.append(mirrored(shroud))
    z_s1 = wb - u(0.0, 0.08)
    parts.append(_blob([(0.1, ys, z_s0 + 0.02), (0.11, ys + 0.01, z_s1), (0.08, ys - 0.07, z_s0),
                        (0.09, ys - 0.06, z_s1)], 0.022))
    panel = _blob([(0.12, ys - 0.05, wb - 0.45), (0.13, ys - 0.06, wb - 0.12), (0.12, ys - 0.24, wb - 0.4),
                   (0.11, ys - 0.13, wb - 0.12)], 0.015, mirror=False)
    parts.append(mirrored(panel))
    lift = u(0.03, 0.12)
    D.tail = (wb + u(0.25, 0.33), ys + lift)
    parts.append(_band([(z_s1 - 0.15, ys - 0.05), (wb + 0.1, ys - 0.03 + lift / 3), D.tail], 0.024, u(0.17, 0.21)))
    hb_c = hb - 0.035 * ch.axis
    parts.append(_band([(hb_c[2] - u(0.3, 0.38), hb_c[1] - 0.08), (hb_c[2] - 0.12, hb_c[1] - 0.035),
                        (hb_c[2] + 0.05, hb_c[1] - 0.04), (hb_c[2] + u(0.18, 0.24), hb_c[1] - 0.11)],
                       0.024, 2 * ch.fork_x - 0.02))
    return parts


def _dirt_cockpit(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """The number plate (with a headlight and tail light on an enduro), bars with a crossbar pad,
    mirrors on an enduro, pegs."""
    u, ch, ht, tail = rng.uniform, D.ch, D.ch.head_upper, D.tail
    plate = qhull_rounded_box((0, 0, 0), (u(0.2, 0.25), u(0.22, 0.28), 0.03), 0.02).rotate((ch.rake, 0, 0))
    ahead = np.array([0.0, np.sin(np.radians(ch.rake)), -np.cos(np.radians(ch.rake))])
    pc = ch.head_bottom + 0.07 * ch.axis + 0.06 * ahead
    parts = [plate.translate(tuple(pc)), box(ch.head_bottom + 0.07 * ch.axis + 0.03 * ahead, (0.06, 0.06, 0.06))]
    enduro = rng.random() < 0.5  # road-legal: headlight, tail light, mirrors
    if enduro:
        parts.append(ellipsoid(pc + 0.015 * ahead, (0.06, 0.045, 0.03), 12))
        parts.append(qhull_rounded_box((0, tail[1] - 0.03, tail[0] - 0.06), (0.1, 0.05, 0.06), 0.015))
    rise = u(0.06, 0.11)
    w = u(0.38, 0.42)
    parts.append(mirrored(cylinder_between(ht + [0.04, 0, 0], ht + [0.04, rise, 0.0], 0.016, segments=10)))
    parts.append(_bar([(0.0, ht[1] + rise, ht[2]), (0.16, ht[1] + rise + 0.02, ht[2] + 0.01),
                       (w, ht[1] + rise + 0.05, ht[2] + 0.05)], 0.013))
    pad = np.array([0.12, ht[1] + rise + 0.07, ht[2] + 0.01])  # crossbar pad
    parts.append(qhull_capsule(pad * [-1, 1, 1], pad, 0.022, 10))
    parts.append(mirrored(cylinder_between((0.1, ht[1] + rise + 0.01, ht[2] + 0.01),
                                           (0.1, ht[1] + rise + 0.07, ht[2] + 0.01), 0.01, segments=8)))
    if enduro:
        parts.append(_mirror_stalk((w - 0.12, ht[1] + rise + 0.05, ht[2] + 0.05),
                                   (w - 0.06, ht[1] + rise + 0.25, ht[2])))
    parts.append(_pegs(0.06, 0.2, D.pivot[1] - 0.08, D.pivot[2] - 0.07))
    return parts


def _dirt_pipe(D: _Dirt) -> Manifold:
    """The high pipe from the cylinder's port, along the frame, to a muffler under the tail."""
    pivot = D.pivot
    port = D.base + 0.09 * np.array([0, np.cos(np.radians(D.tilt)), -np.sin(np.radians(D.tilt))]) + [0, -0.01, -0.08]
    m0 = np.array([0.15, pivot[1] + 0.1, pivot[2] + 0.12])
    m1 = np.array([0.15, D.ys - 0.08, D.ch.wheelbase - 0.02])
    pipe = [qhull_tube([_xyz(0.04, port), _xyz(0.11, port + [0, -0.08, -0.04]), (0.14, D.ye1 - 0.02, D.ze0 + 0.05),
                        (0.15, pivot[1] + 0.05, pivot[2] - 0.05), m0], 0.022),
            qhull_capsule(m0, m1, 0.045, 12)]
    return mirrored(union(pipe))


def _dirt(rng: np.random.Generator) -> list[Manifold]:
    """Tall and light: long-travel fork, knobby tyres, a compact single, plastics, high pipe."""
    layout, parts = _dirt_chassis(rng)
    parts += _dirt_engine(rng, layout) + _dirt_frame(layout) + _dirt_plastics(rng, layout)
    return parts + _dirt_cockpit(rng, layout) + [_dirt_pipe(layout)]


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One watertight, mirror-symmetric motorbike of ``variant`` (metres, +Y up, front towards -Z)."""
    if variant in ("sport", "touring", "naked"):
        parts = _road(rng, variant)
    elif variant == "cruiser":
        parts = _cruiser(rng)
    elif variant == "scooter":
        parts = _scooter(rng)
    elif variant == "dirt":
        parts = _dirt(rng)
    else:
        raise ValueError(f"unknown motorbike variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    return sliver_free_mesh(parts)
