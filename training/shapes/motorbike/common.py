"""What every motorbike hangs its parts on: tyres and the chassis (wheelbase, steering geometry), and
the parts the variants share: wheels (wire, cast, disc, knobby), discs, forks, swingarm, fenders,
bars, mirrors, pegs, hulls of spheres."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from training.shapes.parts import (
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
