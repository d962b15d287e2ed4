"""Procedural chairs: four-legged, dining, office, open and club armchairs, folding, monobloc, bentwood,
lounge, cantilever (or sled) chairs and bar stools.

Built in metres on the floor y = 0, the seat centred on X = 0 with its front edge towards -Z and
the back at +Z. Parts are centred on X = 0 (seat, back, rails) or built at x > 0 and mirrored
(legs, posts, arms). The sub-types differ in topology, not only in proportions:

- four_leg: square, round-tapered or splayed legs; board or padded seat; solid flat, curved or
  upholstered back on continuous rear posts (or on two uprights for splayed legs); optional
  apron, H or box stretchers.
- dining: turned or square legs, a slatted back (3-7 vertical slats under a straight or curved
  top rail, or 2-5 horizontal slats), optional carver arms, stretchers.
- office: five-star base (one arm along +Z, so the star is mirror-symmetric) on casters, gas
  column with an optional shroud, contoured seat, winged back pad on a spine, optional T-arms and
  headrest.
- cantilever: one bent steel tube per side (floor U, front bend, seat rail, back post) and a
  floor crossbar, or a sled (each side one closed tube loop standing on a floor runner), with
  optional arm loops; slab or padded seat and back.
- armchair: open wooden armchair, upright or lounging: arm posts on the front legs or set back,
  open, panelled or spindled sides, padded or slatted back, loose seat cushion.
- bar_stool: tall, round or square seat, a low back, and either four splayed legs through a
  footrest ring or a pedestal with a foot ring on spokes.
- club: upholstered club chair: block arms, seat cushion, a thick back (a low modern one just over
  the arms or a tall one), optional back cushion and wings, short legs or a plinth.
- folding: an X in side view per side (front leg bending into the back post, rear leg crossing
  it), cross rails between the feet, thin seat, curved back plate.
- monobloc: moulded plastic stacking chair: thick seat, four broad splayed legs, a back shell
  curved in plan with vertical slots, mostly arms on the front legs.
- bentwood: café chair: round seat on a ring, splayed legs with a leg ring, the rear legs bent
  on up into a hooped back, optional inner hoop.
- lounge: low lounge chair between two closed bar side frames, a seat sloping back and a
  leaning padded back.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from .mesh_tools import sliver_free_mesh
from .parts import (
    CrossSection,
    Manifold,
    box,
    cylinder_between,
    extrude_profile_y,
    mirrored,
    qhull,
    qhull_points,
    qhull_rounded_box,
    qhull_tube,
    section,
    union,
)

VARIANTS: tuple[str, ...] = ("four_leg", "dining", "office", "armchair", "club", "folding", "monobloc", "bentwood",
                             "lounge", "cantilever", "bar_stool")

#: segments of the corner spheres of upholstery and of round legs
_SOFT = 24
_ROUND = 32
#: metres; no edge of a finished chair is longer (a leg or panel of one long facet would not
#: bend under the free-form deformation)
_MAX_EDGE = 0.15

Point = Sequence[float]


# --------------------------------------------------------------------------- primitives


def _rounded_rect(sx: float, sz: float, r: float, n: int = 4) -> list[tuple[float, float]]:
    """Polygon (x, z) of a rectangle ``sx`` x ``sz`` centred on the origin with corner radius ``r``."""
    r = min(r, 0.49 * min(sx, sz))
    pts = []
    for cx, cz, a0 in ((sx / 2 - r, sz / 2 - r, 0.0), (-sx / 2 + r, sz / 2 - r, 90.0),
                       (-sx / 2 + r, -sz / 2 + r, 180.0), (sx / 2 - r, -sz / 2 + r, 270.0)):
        for a in np.radians(np.linspace(a0, a0 + 90.0, n)):
            pts.append((cx + r * np.cos(a), cz + r * np.sin(a)))
    return pts


def _square_post(p0: Point, p1: Point, s0: float, s1: float | None = None, r: float = 0.004) -> Manifold:
    """A (tapered) square leg or post with rounded edges from ``p0`` to ``p1``, mostly vertical:
    the hull of two horizontal rounded squares of side ``s0`` at ``p0`` and ``s1`` at ``p1``."""
    s1 = s0 if s1 is None else s1
    ends = []
    for p, s in ((p0, s0), (p1, s1)):
        xz = np.asarray(_rounded_rect(s, s, r, 4))
        ends.append(np.column_stack([xz[:, 0] + p[0], np.full(len(xz), float(p[1])), xz[:, 1] + p[2]]))
    return qhull_points(np.vstack(ends))


def _lathe(profile_ry: Sequence[tuple[float, float]], x: float = 0.0, z: float = 0.0,
           segments: int = _ROUND) -> Manifold:
    """Solid of revolution about the vertical line through (x, z): ``profile_ry`` (r, y), r > 0."""
    prof = [(float(r), float(y)) for r, y in profile_ry]
    poly = [(0.0, prof[0][1])] + prof + [(0.0, prof[-1][1])]
    solid = Manifold.revolve(section(poly), segments)  # axis Z
    return solid.rotate((-90.0, 0.0, 0.0)).translate((float(x), 0.0, float(z)))


def _ring_y(center: Point, major: float, minor: float, segments: int = 36) -> Manifold:
    """Torus with a vertical axis (a foot ring)."""
    circle = CrossSection.circle(float(minor), 10).translate((float(major), 0.0))
    return Manifold.revolve(circle, segments).rotate((90.0, 0.0, 0.0)).translate(tuple(float(c) for c in center))


def _tilted(part: Manifold, degrees: float, pivot: Point) -> Manifold:
    """``part`` (built around the origin) leaned back by ``degrees`` about X, then moved to ``pivot``."""
    return part.rotate((float(degrees), 0.0, 0.0)).translate(tuple(float(c) for c in pivot))


def _arc_band(radius: float, span: float, thick: float, height: float, base_y: float,
              x_post: float, n: int = 12) -> Manifold:
    """A rail curved in plan, bowed towards +Z in the middle, spanning ``span`` in X.

    The arc of ``radius`` passes through (+-x_post, 0) in (x, z), where the rail meets its posts;
    ``thick`` radially, ``height`` upwards from ``base_y``; symmetric about X = 0.
    """
    half = np.arcsin(min(0.95, span / 2 / radius))
    zc = -np.sqrt(radius**2 - min(x_post, 0.95 * radius) ** 2)
    angles = np.linspace(-half, half, n)
    outer = [(np.sin(a) * (radius + thick / 2), zc + np.cos(a) * (radius + thick / 2)) for a in angles]
    inner = [(np.sin(a) * (radius - thick / 2), zc + np.cos(a) * (radius - thick / 2)) for a in angles[::-1]]
    return extrude_profile_y(outer + inner, height, base_y)


def _back_at(y: float, seat_y: float, z0: float, tilt: float) -> float:
    """z of a back leaning ``tilt`` degrees, at height ``y``, rising from (seat_y, z0)."""
    return z0 + (y - seat_y) * np.tan(np.radians(tilt))


# --------------------------------------------------------------------------- shared pieces


def _leg(style: str, top: Point, bottom: Point, s: float) -> Manifold:
    """One leg: ``square`` tapered, ``round`` tapered or ``turned`` (vertical only)."""
    if style == "square":
        return _square_post(bottom, top, 0.75 * s, s)
    if style == "round":
        return cylinder_between(bottom, top, 0.35 * s, 0.5 * s, segments=_ROUND)
    r = s / 2
    height = top[1] - bottom[1]
    prof = [(0.6 * r, 0.0), (0.7 * r, 0.08 * height), (0.55 * r, 0.2 * height), (0.85 * r, 0.5 * height),
            (1.0 * r, 0.56 * height), (0.6 * r, 0.62 * height), (0.8 * r, 0.8 * height), (r, 0.86 * height),
            (r, height)]
    return _lathe(prof, top[0], top[2], _ROUND).translate((0.0, float(bottom[1]), 0.0))


def _stretchers(kind: str, xf: float, zf: float, zb: float, y: float, s: float) -> list[Manifold]:
    """Rails between legs at (+-xf, zf) front and (+-xf, zb) back: ``box``, ``h`` or ``side``."""
    parts = []
    side = box((xf, y, (zf + zb) / 2), (s, s, zb - zf))
    parts.append(mirrored(side))
    if kind == "box":
        parts += [box((0, y + 0.04, zf), (2 * xf, s, s)), box((0, y + 0.04, zb), (2 * xf, s, s))]
    elif kind == "h":
        parts.append(box((0, y, (zf + zb) / 2), (2 * xf, s, s)))
    return parts


def _apron(w: float, d: float, y_top: float, height: float, inset: float, th: float = 0.02) -> list[Manifold]:
    """Four rails under the seat joining the tops of the legs."""
    y = y_top - height / 2
    front_back = [box((0, y, z), (w - 2 * inset, height, th)) for z in (-d / 2 + inset, d / 2 - inset)]
    return front_back + [mirrored(box((w / 2 - inset, y, 0), (th, height, d - 2 * inset)))]


def _cushion(center: Point, size: Point, r: float) -> Manifold:
    return qhull_rounded_box(center, size, r, _SOFT)


# --------------------------------------------------------------------------- variants


@dataclass(frozen=True)
class _Seat:
    """A chair's seat as its legs and back read it: height, width, depth, thickness,
    leg size and style, the legs' corner (x, front z, back z), the back's tilt and height."""

    h: float
    w: float
    d: float
    t: float
    s: float
    leg_style: str
    padded: bool
    xl: float
    zf: float
    zb: float
    tilt: float
    hb: float


def _four_leg_seat(rng: np.random.Generator) -> tuple[_Seat, str, list[Manifold]]:
    """The seat slab (padded or thin) and the layout the legs and the back follow; the back's kind."""
    u = rng.uniform
    h, w, d = u(0.43, 0.48), u(0.4, 0.5), u(0.4, 0.48)
    leg_style = str(rng.choice(["square", "round", "splayed"]))
    s = u(0.03, 0.045)
    padded = rng.random() < 0.5
    t = u(0.05, 0.08) if padded else u(0.022, 0.04)
    parts = [_cushion((0, h - t / 2, 0), (w, t, d), t * 0.45 if padded else 0.008)]
    inset = s / 2 + u(0.01, 0.03)
    S = _Seat(h, w, d, t, s, leg_style, padded, w / 2 - inset, -d / 2 + inset, d / 2 - inset, u(4.0, 14.0),
              u(0.36, 0.56))
    return S, str(rng.choice(["flat", "curved", "padded"])), parts


def _splayed_legs(rng: np.random.Generator, S: _Seat, parts: list[Manifold]) -> tuple[float, float] | None:
    """Splayed round legs under a sub-frame; then a moulded shell (seat and back in one piece,
    None: the chair is done) or two uprights behind the seat, whose (x, z) it returns."""
    u, y_under = rng.uniform, S.h - S.t
    splay = u(0.03, 0.07)
    for z, dz in ((S.zf, -splay), (S.zb, splay)):
        parts.append(mirrored(cylinder_between((S.xl + splay, 0, z + dz), (S.xl, y_under + 0.01, z), 0.35 * S.s,
                                               0.5 * S.s, segments=_ROUND)))
    parts.append(_cushion((0, y_under - 0.012, 0), (S.w - 0.04, 0.025, S.d - 0.04), 0.008))
    if not S.padded and rng.random() < 0.6:  # moulded shell: seat and back in one piece
        h, t, tilt = S.h, S.t, S.tilt
        z0 = S.d / 2 - t / 2
        bw, bh = S.w - u(0.0, 0.06), S.hb - u(0.0, 0.06)
        y_strip, y_mid = h + 0.04, h + 0.02 + bh / 2
        strip = _tilted(_cushion((0, 0, 0), (bw, 0.06, t), t * 0.45), tilt, (0, y_strip, _back_at(y_strip, h, z0,
                                                                                                      tilt)))
        parts.append(qhull([_cushion((0, h - t / 2, S.d / 2 - 0.05), (S.w, t, 0.1), t * 0.45), strip]))
        back_shell = _cushion((0, 0, 0), (bw, bh, t), t * 0.45)
        parts.append(_tilted(back_shell, tilt, (0, y_mid, _back_at(y_mid, h, z0, tilt))))
        return None
    xp, zp = S.xl - 0.02, S.zb - 0.03  # two uprights behind the seat carry the back
    top = (xp, S.h + S.hb - 0.03, _back_at(S.h + S.hb - 0.03, S.h, zp, S.tilt))
    parts.append(mirrored(_square_post((xp, y_under - 0.01, zp), top, 0.025)))
    return xp, zp


def _straight_legs(rng: np.random.Generator, S: _Seat, parts: list[Manifold]) -> tuple[float, float]:
    """Square or round legs, an optional apron and stretchers; the rear legs rise into the back
    posts, whose (x, z) it returns."""
    u, s, y_under = rng.uniform, S.s, S.h - S.t
    for z in (S.zf, S.zb):
        bottom_z = z + (0.02 if z == S.zb and rng.random() < 0.5 else 0.0)
        parts.append(mirrored(_leg(S.leg_style, (S.xl, y_under + 0.005, z), (S.xl, 0.0, bottom_z), s)))
    if rng.random() < 0.7:
        parts += _apron(2 * S.xl + s, S.zb - S.zf + s, y_under + 0.005, u(0.05, 0.09), s / 2)
    stretch = str(rng.choice(["none", "h", "box"]))
    if stretch != "none":
        parts += _stretchers(stretch, S.xl, S.zf, S.zb, u(0.12, 0.2), 0.7 * s)
    xp, zp = S.xl, S.zb
    top = (xp, S.h + S.hb, _back_at(S.h + S.hb, S.h, zp, S.tilt))
    post = _square_post((xp, y_under, zp), top, s, 0.8 * s) if S.leg_style == "square" else \
        cylinder_between((xp, y_under, zp), top, 0.42 * s, 0.36 * s, segments=_ROUND)
    parts.append(mirrored(post))
    return xp, zp


def _back_panel(rng: np.random.Generator, S: _Seat, back: str, xp: float, zp: float) -> Manifold:
    """A flat, curved or padded back panel between (or on) the posts at (xp, zp)."""
    u = rng.uniform
    bh = u(0.16, 0.3) if back != "padded" else S.hb - u(0.02, 0.12)
    y_mid = S.h + S.hb - bh / 2
    z_mid = _back_at(y_mid, S.h, zp, S.tilt)
    bw = 2 * xp + (S.s if S.leg_style != "splayed" else u(0.06, 0.12))
    if back == "flat":
        return _tilted(_cushion((0, 0, 0), (bw, bh, 0.022), 0.008), S.tilt, (0, y_mid, z_mid))
    if back == "curved":
        return _tilted(_arc_band(u(0.35, 0.6), bw, 0.022, bh, -bh / 2, xp, 14), S.tilt, (0, y_mid, z_mid - 0.005))
    return _tilted(_cushion((0, 0, 0), (bw + 0.02, bh, u(0.05, 0.08)), 0.02), S.tilt, (0, y_mid, z_mid + 0.01))


def _four_leg(rng: np.random.Generator) -> list[Manifold]:
    """A seat on four square, round or splayed legs, with a flat, curved or padded back."""
    S, back, parts = _four_leg_seat(rng)
    posts = _splayed_legs(rng, S, parts) if S.leg_style == "splayed" else _straight_legs(rng, S, parts)
    if posts is None:
        return parts
    return parts + [_back_panel(rng, S, back, *posts)]


def _dining_base(rng: np.random.Generator) -> tuple[_Seat, list[Manifold]]:
    """Seat (with an optional pad), square or turned legs, apron and stretchers."""
    u = rng.uniform
    h, w, d = u(0.44, 0.48), u(0.42, 0.5), u(0.4, 0.47)
    leg_style = str(rng.choice(["square", "turned"]))
    s = u(0.035, 0.045)
    t = u(0.025, 0.04)
    parts = [_cushion((0, h - t / 2, 0), (w, t, d), 0.008)]
    if rng.random() < 0.5:
        parts.append(_cushion((0, h + 0.02, -0.01), (w - 0.05, 0.045, d - 0.06), 0.018))
    y_under = h - t
    inset = s / 2 + u(0.005, 0.02)
    xl, zf, zb = w / 2 - inset, -d / 2 + inset, d / 2 - inset
    for z in (zf, zb):
        parts.append(mirrored(_leg(leg_style, (xl, y_under + 0.005, z), (xl, 0.0, z), s)))
    parts += _apron(2 * xl + s, zb - zf + s, y_under + 0.005, u(0.06, 0.1), s / 2)
    parts += _stretchers(str(rng.choice(["box", "h", "side"])), xl, zf, zb, u(0.1, 0.18), 0.6 * s)
    return _Seat(h, w, d, t, s, leg_style, False, xl, zf, zb, u(3.0, 10.0), u(0.42, 0.56)), parts


def _dining_back(rng: np.random.Generator, S: _Seat) -> list[Manifold]:
    """Back posts (turned ones with finials), then vertical slats between a low and a top rail,
    or horizontal slats; rails straight or curved in plan."""
    u, h, xl, zb, tilt, s = rng.uniform, S.h, S.xl, S.zb, S.tilt, S.s
    top = (xl, h + S.hb, _back_at(h + S.hb, h, zb, tilt))
    parts = [mirrored(_square_post((xl, h - S.t, zb), top, 0.9 * s, 0.75 * s))]
    if S.leg_style == "turned":
        parts.append(mirrored(_lathe([(0.7 * s / 2, 0.0), (0.7 * s / 2, 0.02), (0.55 * s, 0.04), (0.3 * s, 0.07)],
                                     top[0], top[2], 16).translate((0, top[1] - 0.01, 0))))
    rail_h = u(0.05, 0.09)
    y_top = h + S.hb - rail_h / 2 - 0.01
    y_low = h + u(0.1, 0.16)
    rail_r = u(0.5, 0.8) if rng.random() < 0.5 else 0.0  # plan radius of curved rails

    def bow(x: float) -> float:
        """How far behind the posts a curved rail runs at ``x``."""
        return np.sqrt(rail_r**2 - x**2) - np.sqrt(rail_r**2 - xl**2) if rail_r else 0.0

    def rail(y: float, height: float) -> Manifold:
        z = _back_at(y, h, zb, tilt)
        if rail_r:
            band = _arc_band(rail_r, 2 * xl + 0.01, 0.025, height, -height / 2, xl, 14)
        else:
            band = box((0, 0, 0), (2 * xl, height, 0.025))
        return _tilted(band, tilt, (0, y, z))

    if rng.random() < 0.55:  # vertical slats between a low rail and the top rail
        parts += [rail(y_top, rail_h), rail(y_low, 0.04)]
        n = int(rng.integers(3, 8))
        span = 2 * xl - 0.03
        slat_w = min(u(0.025, 0.06), span / n * 0.6)
        length = (y_top - y_low) / np.cos(np.radians(tilt))  # along the leaning back
        for x in np.linspace(-span / 2 + span / (2 * n), span / 2 - span / (2 * n), n):
            slat = box((0, 0, bow(x)), (slat_w, length, 0.016))
            parts.append(_tilted(slat, tilt, (x, (y_top + y_low) / 2, _back_at((y_top + y_low) / 2, h, zb, tilt))))
    else:  # horizontal slats
        n = int(rng.integers(2, 6))
        sh = u(0.035, 0.07)
        for y in np.linspace(y_top, y_low + sh / 2, n):
            parts.append(rail(y, sh if y != y_top else rail_h))
    return parts


def _carver_arms(rng: np.random.Generator, S: _Seat) -> Manifold:
    """Carver arms: the front legs rise into arm posts carrying an arm to the back."""
    y_arm = S.h + rng.uniform(0.2, 0.25)
    z_arm = _back_at(y_arm, S.h, S.zb, S.tilt)
    post = _square_post((S.xl, S.h - S.t, S.zf + 0.04), (S.xl, y_arm, S.zf + 0.06), 0.8 * S.s, 0.7 * S.s)
    arm = qhull_rounded_box((S.xl + 0.005, y_arm + 0.012, (S.zf + z_arm) / 2), (0.05, 0.025, z_arm - S.zf + 0.03),
                            0.01, 8)
    return mirrored(union([post, arm]))


def _dining(rng: np.random.Generator) -> list[Manifold]:
    """A dining chair: apron and stretchers, a tall slatted back on two posts, optional arms."""
    S, parts = _dining_base(rng)
    parts += _dining_back(rng, S)
    if rng.random() < 0.3:
        parts.append(_carver_arms(rng, S))
    return parts


def _star_base(rng: np.random.Generator) -> tuple[float, list[Manifold]]:
    """A hub on five arms (flat or round) with casters; the hub's height."""
    u = rng.uniform
    R = u(0.29, 0.34)
    caster_r = u(0.025, 0.032)
    hub_y = 2 * caster_r + u(0.04, 0.07)
    parts = [cylinder_between((0, hub_y - 0.04, 0), (0, hub_y + 0.05, 0), 0.045, segments=_ROUND)]
    arm_style = str(rng.choice(["flat", "round"]))
    for k, deg in enumerate((0.0, 72.0, 144.0)):
        a = np.radians(deg)
        direction = np.array([np.sin(a), 0.0, np.cos(a)])
        tip = direction * R + [0, 2 * caster_r + 0.02, 0]
        root = np.array([0, hub_y, 0])
        if arm_style == "flat":
            arm = qhull([qhull_rounded_box(root, (0.05, 0.05, 0.05), 0.01, 8),
                         qhull_rounded_box(tip, (0.035, 0.03, 0.035), 0.008, 8)])
        else:
            arm = cylinder_between(root, tip, 0.022, 0.016, segments=12)
        caster_c = direction * R + [0, caster_r, 0]
        caster = union([
            arm,
            cylinder_between(tip - [0, 0.01, 0], caster_c + [0, caster_r * 0.3, 0], 0.01, segments=10),
            qhull_rounded_box(caster_c + [0, caster_r * 0.5, 0.0], (0.04, caster_r * 1.2, 0.04), 0.01, 8),
            cylinder_between(caster_c - [0.018, 0, 0], caster_c + [0.018, 0, 0], caster_r, segments=16)])
        parts.append(caster if k == 0 else mirrored(caster))
    return hub_y, parts


def _office_seat(rng: np.random.Generator, h: float, w: float, d: float, hub_y: float) -> tuple[float, list[Manifold]]:
    """The gas column (with an optional cover), the mechanism and a contoured seat with a rounded
    front lip; the mechanism's height."""
    u = rng.uniform
    seat_t = u(0.07, 0.1)
    y_mech = h - seat_t - 0.03
    parts = [cylinder_between((0, hub_y, 0), (0, y_mech, 0), 0.024, segments=_ROUND)]
    if rng.random() < 0.6:
        parts.append(cylinder_between((0, hub_y + 0.03, 0), (0, hub_y + u(0.12, 0.2), 0), u(0.035, 0.045),
                                      segments=_ROUND))
    parts.append(qhull_rounded_box((0, y_mech, 0.02), (0.2, 0.05, 0.24), 0.012, 8))
    parts.append(qhull([_cushion((0, h - seat_t / 2, 0.01), (w, seat_t, d - 0.04), seat_t * 0.45),
                        _cushion((0, h - seat_t / 2 - 0.01, -d / 2 + 0.04), (w - 0.04, seat_t, 0.08), seat_t * 0.48)]))
    return y_mech, parts


def _office_back(rng: np.random.Generator, h: float, d: float, y_mech: float) -> list[Manifold]:
    """A back with side wings on a spine from the mechanism, and an optional headrest on a stalk."""
    u = rng.uniform
    tilt = u(5.0, 15.0)
    b_low, b_h = h + u(0.05, 0.12), u(0.42, 0.62)
    bw = u(0.4, 0.48)
    zb0 = d / 2 + u(0.0, 0.04)
    y_spine = b_low + 0.08
    parts = [qhull_tube([(0, y_mech, 0.1), (0, y_mech - 0.01, zb0 + 0.02),
                         (0, y_spine, _back_at(y_spine, h, zb0, tilt) + 0.03)], 0.02)]
    y_mid = b_low + b_h / 2
    z_mid = _back_at(y_mid, h, zb0, tilt)
    bt = u(0.05, 0.08)
    wing_angle = u(8.0, 20.0)
    center = _cushion((0, 0, 0), (0.6 * bw, b_h, bt), bt * 0.45)
    wing = _cushion((0.15 * bw, 0, 0), (0.3 * bw, b_h * 0.94, bt), bt * 0.45).rotate((0, -wing_angle, 0))
    wing = wing.translate((0.15 * bw, 0, -0.015))
    parts.append(_tilted(union([center, mirrored(wing)]), tilt, (0, y_mid, z_mid)))
    if rng.random() < 0.4:  # headrest on a stalk
        y_head = b_low + b_h + u(0.1, 0.14)
        z_head = _back_at(y_head, h, zb0, tilt)
        parts.append(cylinder_between((0, b_low + b_h - 0.05, _back_at(b_low + b_h - 0.05, h, zb0, tilt) + 0.03),
                                      (0, y_head, z_head + 0.03), 0.015, segments=12))
        parts.append(_tilted(_cushion((0, 0, 0), (u(0.24, 0.3), 0.12, 0.06), 0.025), tilt, (0, y_head, z_head)))
    return parts


def _office(rng: np.random.Generator) -> list[Manifold]:
    """A swivel chair: a five-star base on casters, a contoured seat, a winged back, T-arms."""
    u = rng.uniform
    h = u(0.44, 0.52)
    w, d = u(0.46, 0.52), u(0.44, 0.5)
    hub_y, parts = _star_base(rng)
    y_mech, seat = _office_seat(rng, h, w, d, hub_y)
    parts += seat + _office_back(rng, h, d, y_mech)
    if rng.random() < 0.65:  # T-arms: a post from under the seat and a pad
        xa = w / 2 + u(0.0, 0.03)
        y_arm = h + u(0.18, 0.24)
        post = qhull_tube([(0.06, y_mech + 0.01, 0.04), (xa, y_mech + 0.01, 0.04), (xa, y_arm - 0.01, 0.04)], 0.018)
        pad_a = qhull_rounded_box((xa, y_arm, 0.02), (0.07, 0.03, u(0.22, 0.28)), 0.012, 8)
        parts.append(mirrored(union([post, pad_a])))
    return parts


def _tubular(rng: np.random.Generator, sled: bool) -> list[Manifold]:
    """A chair of bent steel tube: a cantilever or a sled, with slab or padded seat and back."""
    u = rng.uniform
    h, w, d = u(0.44, 0.48), u(0.42, 0.5), u(0.42, 0.48)
    r = u(0.011, 0.014)
    xs = w / 2 - u(0.0, 0.02)
    t = u(0.02, 0.06)
    y_seat = h - t - r
    tilt = u(6.0, 16.0)
    hb = u(0.38, 0.5)
    zb = d / 2 - 0.02
    top = (xs, h + hb, _back_at(h + hb, h, zb, tilt))
    bend = 0.04
    if sled:  # closed loop: runner, front upright, seat rail, back upright, down to the runner
        zf_floor, zb_floor = -d / 2 - u(0.0, 0.04), d / 2 + u(0.0, 0.06)
        z_f = -d / 2 + 0.02
        loop = [(xs, r, zb_floor), (xs, r, zf_floor + bend), (xs, r + bend, zf_floor), (xs, y_seat - bend, z_f),
                (xs, y_seat, z_f + bend), (xs, y_seat, zb - bend), (xs, y_seat + bend * 0.5, zb), top]
        side = [qhull_tube(loop, r, 12),
                qhull_tube([(xs, y_seat, zb - 0.02), (xs, r + bend, zb_floor), (xs, r, zb_floor)], r, 12)]
    else:  # cantilever: floor U, front bend up, seat rail back, back post
        z_f = -d / 2 + u(0.0, 0.05)
        z_floor_back = d / 2 + u(-0.05, 0.05)
        side = [qhull_tube([(xs, r, z_floor_back), (xs, r, z_f + bend), (xs, r + bend * 0.3, z_f - 0.01),
                       (xs, y_seat - bend, z_f - 0.01), (xs, y_seat - bend * 0.2, z_f + bend * 0.6),
                       (xs, y_seat, zb - bend), (xs, y_seat + bend * 0.5, zb), top], r, 12)]
    if rng.random() < 0.4:  # arm loop from the front of the seat rail into the back post
        y_arm = h + u(0.18, 0.24)
        side.append(qhull_tube([(xs, y_seat, z_f + bend), (xs + 0.02, y_arm, z_f + 0.06),
                           (xs + 0.02, y_arm, _back_at(y_arm, h, zb, tilt) - 0.04),
                           (xs, y_arm + 0.02, _back_at(y_arm + 0.02, h, zb, tilt))], r, 12))
    parts = [mirrored(union(side))]
    if not sled:
        parts.append(cylinder_between((-xs, r, z_floor_back), (xs, r, z_floor_back), 0.92 * r, segments=12))
    if rng.random() < 0.4:  # the back posts meet in a bar across the top
        parts.append(cylinder_between((-xs, top[1], top[2]), top, 0.92 * r, segments=12))
    # seat and back: slabs or pads; the back spans the posts
    padded = rng.random() < 0.5
    seat_t = t if padded else 0.02
    parts.append(_cushion((0, y_seat + r + seat_t / 2 - 0.003, -0.01), (2 * xs + 0.01, seat_t, d - 0.01),
                          seat_t * 0.4 if padded else 0.006))
    parts.append(mirrored(box((xs - 0.01, y_seat + r * 0.5, -0.01), (0.03, r + 0.01, d - 0.06))))
    bh = u(0.2, 0.32)
    y_mid = h + hb - bh / 2 - 0.02
    z_mid = _back_at(y_mid, h, zb, tilt) + r
    bt = u(0.04, 0.06) if padded else 0.018
    panel = _cushion((0, 0, 0), (2 * xs + 0.02, bh, bt), bt * 0.4 if padded else 0.006)
    parts.append(_tilted(panel, tilt, (0, y_mid, z_mid)))
    return parts


def _club(rng: np.random.Generator) -> list[Manifold]:
    """An upholstered club chair: a base on legs or a plinth, a seat cushion between wide arms, a
    thick leaning back, optional back cushion and wings."""
    u = rng.uniform
    w, d = u(0.74, 0.98), u(0.72, 0.88)
    arm_w = u(0.08, 0.2)
    y_arm = u(0.5, 0.64)
    h = u(0.4, 0.46)
    legs = rng.random() < 0.7
    y0 = u(0.08, 0.2) if legs else 0.0
    parts = []
    if legs:
        x, z = w / 2 - 0.05, d / 2 - 0.05
        style = str(rng.choice(["round", "square"]))
        parts += [mirrored(_leg(style, (x, y0 + 0.01, z_), (x, 0.0, z_), 0.04)) for z_ in (-z, z)]
    else:
        parts.append(qhull_rounded_box((0, 0.03, 0), (w - 0.06, 0.06, d - 0.06), 0.01, 8))
    base_t = h - 0.1 - y0
    parts.append(_cushion((0, y0 + base_t / 2, 0), (w, base_t, d), 0.03))
    parts.append(_cushion((0, h - 0.05, -0.03), (w - 2 * arm_w + 0.01, 0.12, d - 0.14), 0.04))
    parts.append(mirrored(_cushion((w / 2 - arm_w / 2, (y0 + y_arm) / 2, 0), (arm_w, y_arm - y0, d),
                                   min(0.05, arm_w * 0.4))))
    tilt = u(8.0, 16.0)
    # a low modern back just over the arms, or a tall traditional one
    bh = (y_arm + u(0.03, 0.18) if rng.random() < 0.7 else u(0.8, 0.98)) - y0
    bt = u(0.14, 0.22)
    back = _cushion((0, 0, 0), (w, bh, bt), 0.05)
    parts.append(_tilted(back, tilt, (0, y0 + bh / 2, d / 2 - bt / 2 + 0.03)))
    if rng.random() < 0.5:  # back cushion
        parts.append(_tilted(_cushion((0, 0, 0), (w - 2 * arm_w, bh * 0.55, 0.12), 0.05), tilt,
                             (0, h + bh * 0.25, d / 2 - bt - 0.04)))
    if rng.random() < 0.4:  # wings
        wing = _cushion((w / 2 - 0.05, 0, 0), (0.1, 0.3, 0.3), 0.04)
        parts.append(mirrored(_tilted(wing, tilt, (0, y0 + bh - 0.2, d / 2 - 0.2))))
    return parts


def _open_frame(rng: np.random.Generator) -> tuple[_Seat, float, float, float, list[Manifold]]:
    """An open wooden armchair's frame, upright or lounge: the seat rail, arm posts on the front
    legs or set back, back posts, arms; its layout, the frame rail's top, the arm height and the
    arm post's z."""
    u = rng.uniform
    lounge = rng.random() < 0.4
    h = u(0.36, 0.41) if lounge else u(0.42, 0.46)
    w, d = u(0.56, 0.68), (u(0.54, 0.64) if lounge else u(0.5, 0.58))
    s = u(0.035, 0.05)
    xl, zf, zb = w / 2 - s / 2, -d / 2 + s / 2, d / 2 - s / 2
    y_arm = h + u(0.18, 0.26)
    tilt = u(14.0, 24.0) if lounge else u(6.0, 14.0)
    hb = u(0.4, 0.55)
    t_cushion = u(0.07, 0.14)
    S = _Seat(h, w, d, t_cushion, s, "square", True, xl, zf, zb, tilt, hb)
    y_frame = h - t_cushion - 0.025  # the frame rail's top is 5 mm inside the cushion
    parts = [box((0, y_frame, 0), (w - 0.02, 0.06, d - 0.02))]
    z_post = zf + (0.0 if rng.random() < 0.5 else u(0.08, 0.16))
    if z_post == zf:  # the front legs rise into the arm posts
        parts.append(mirrored(_square_post((xl, 0.0, zf), (xl, y_arm, zf + 0.03), s, 0.85 * s)))
    else:
        parts.append(mirrored(_square_post((xl, 0.0, zf), (xl, y_frame + 0.02, zf), s)))
        parts.append(mirrored(_square_post((xl, y_frame - 0.02, z_post), (xl, y_arm, z_post + 0.02), 0.8 * s)))
    top = (xl, h + hb, _back_at(h + hb, h, zb, tilt))
    parts.append(mirrored(_square_post((xl, 0.0, zb + 0.03), (xl, y_frame, zb), s)))
    parts.append(mirrored(_square_post((xl, y_frame - 0.03, zb), top, s, 0.85 * s)))
    z_arm_back = _back_at(y_arm, h, zb, tilt)
    arm_w = u(0.05, 0.12)
    arm = qhull_rounded_box((xl + arm_w / 2 - s / 2, y_arm + 0.012, (zf + z_arm_back) / 2 - 0.02),
                            (arm_w, 0.025, z_arm_back - zf + 0.1), 0.01, 8)
    parts.append(mirrored(arm))
    return S, y_frame, y_arm, z_post, parts


def _open_sides(rng: np.random.Generator, S: _Seat, y_frame: float, y_arm: float, z_post: float) -> list[Manifold]:
    """Open sides (a side stretcher), a panel, or spindles under the arms."""
    xl, zf, zb = S.xl, S.zf, S.zb
    sides = str(rng.choice(["open", "panel", "spindles"]))
    if sides == "panel":
        return [mirrored(box((xl, (0.12 + y_arm) / 2, (zf + zb) / 2), (0.02, y_arm - 0.12, zb - zf)))]
    parts = _stretchers("side", xl, zf, zb, rng.uniform(0.12, 0.2), 0.7 * S.s)
    if sides == "spindles":
        n = int(rng.integers(2, 5))
        z_arm_back = _back_at(y_arm, S.h, zb, S.tilt)
        for z in np.linspace(z_post + 0.06, z_arm_back - 0.06, n):
            parts.append(mirrored(cylinder_between((xl, y_frame, z), (xl, y_arm + 0.005, z), 0.009, segments=12)))
    return parts


def _open_back(rng: np.random.Generator, S: _Seat) -> list[Manifold]:
    """The seat cushion, then a padded back, or a top rail over vertical slats."""
    u, h, hb, xl, zb, tilt, s = rng.uniform, S.h, S.hb, S.xl, S.zb, S.tilt, S.s
    parts = [_cushion((0, h - S.t / 2, -0.01), (S.w - 2 * s - 0.01, S.t, S.d - 0.04), 0.035)]
    bh = hb - u(0.05, 0.12)
    y_mid = h + hb - bh / 2 - 0.01
    z_mid = _back_at(y_mid, h, zb, tilt)
    if rng.random() < 0.6:
        back_pad = _cushion((0, 0, 0), (S.w - 2 * s + 0.01, bh, u(0.05, 0.09)), 0.025)
        parts.append(_tilted(back_pad, tilt, (0, y_mid, z_mid)))
        return parts
    y_rail = h + hb - 0.045
    parts.append(_tilted(box((0, 0, 0), (2 * xl, 0.07, 0.025)), tilt, (0, y_rail, _back_at(y_rail, h, zb, tilt))))
    n = int(rng.integers(3, 7))
    y0, y1 = h + 0.02, h + hb - 0.06
    for x in np.linspace(-xl + 0.06, xl - 0.06, n):
        parts.append(_tilted(box((0, 0, 0), (0.035, (y1 - y0) / np.cos(np.radians(tilt)), 0.018)), tilt,
                             (x, (y0 + y1) / 2, _back_at((y0 + y1) / 2, h, zb, tilt))))
    return parts


def _armchair(rng: np.random.Generator, club: bool) -> list[Manifold]:
    """An upholstered club chair or an open wooden armchair (open, panelled or spindled sides,
    padded or slatted back)."""
    if club:
        return _club(rng)
    S, y_frame, y_arm, z_post, parts = _open_frame(rng)
    return parts + _open_sides(rng, S, y_frame, y_arm, z_post) + _open_back(rng, S)


def _bar_stool(rng: np.random.Generator) -> list[Manifold]:
    u = rng.uniform
    h = u(0.62, 0.8)
    round_seat = rng.random() < 0.5
    t = u(0.04, 0.08)
    if round_seat:
        r_seat = u(0.17, 0.22)
        parts = [_lathe([(r_seat - t * 0.4, h - t), (r_seat, h - t * 0.5), (r_seat - t * 0.3, h - 0.005),
                         (r_seat - t * 0.8, h)], segments=32)]
        half = r_seat * 0.72
    else:
        side = u(0.36, 0.42)
        parts = [_cushion((0, h - t / 2, 0), (side, t, side), t * 0.4)]
        half = side / 2 - 0.03
    y_ring = u(0.22, 0.32)
    if rng.random() < 0.55:  # four splayed legs through a foot ring
        splay = u(0.04, 0.09)
        s = u(0.025, 0.035)
        y_top = h - t
        leg_top, leg_bottom = half * 0.85, half * 0.85 + splay
        for z in (-1, 1):
            parts.append(mirrored(cylinder_between((leg_bottom, 0, z * leg_bottom), (leg_top, y_top + 0.005,
                                                                                   z * leg_top), 0.45 * s, 0.5 * s,
                                                   segments=16)))
        parts.append(qhull_rounded_box((0, y_top - 0.013, 0), (2 * leg_top + s, 0.03, 2 * leg_top + s), 0.008, 8))
        at_ring = leg_bottom + (leg_top - leg_bottom) * y_ring / y_top
        parts.append(_ring_y((0, y_ring, 0), at_ring * np.sqrt(2), u(0.011, 0.015)))
    else:  # pedestal: base dish, column, foot ring on spokes
        rb = u(0.2, 0.25)
        parts.append(_lathe([(rb, 0.0), (rb, 0.012), (rb * 0.6, 0.035), (0.05, 0.05)], segments=32))
        parts.append(cylinder_between((0, 0.03, 0), (0, h - t + 0.005, 0), u(0.025, 0.035), segments=_ROUND))
        parts.append(_lathe([(0.09, h - t - 0.02), (0.12, h - t + 0.002)], segments=24))
        rr = u(0.15, 0.2)
        parts.append(_ring_y((0, y_ring, 0), rr, u(0.011, 0.015)))
        for a in (45.0, 135.0):
            c = np.radians(a)
            parts.append(mirrored(cylinder_between((0, y_ring, 0), (rr * np.sin(c), y_ring, rr * np.cos(c)), 0.01,
                                                   segments=10)))
    # low back: two posts from the seat rear and a curved rail or a pad
    tilt = u(5.0, 15.0)
    hb = u(0.2, 0.35)
    z0 = half * 0.9
    xp = u(0.08, 0.14)
    top_y = h + hb
    parts.append(mirrored(cylinder_between((xp, h - t / 2, z0), (xp, top_y, _back_at(top_y, h, z0, tilt)), 0.012,
                                           segments=12)))
    bh = u(0.06, 0.12)
    y_b = top_y - bh / 2
    z_b = _back_at(y_b, h, z0, tilt)
    if rng.random() < 0.5:
        band = _arc_band(u(0.2, 0.3), 2 * xp + u(0.12, 0.2), 0.02, bh, -bh / 2, xp, 12)
        parts.append(_tilted(band, tilt, (0, y_b, z_b + 0.005)))
    else:
        parts.append(_tilted(_cushion((0, 0, 0), (2 * xp + u(0.1, 0.16), bh + 0.04, 0.04), 0.015), tilt,
                             (0, y_b, z_b + 0.01)))
    return parts


def _folding(rng: np.random.Generator) -> list[Manifold]:
    """A folding chair: per side a front leg that bends at the seat into the back post and a rear
    leg crossing it (an X in side view), low cross rails between the feet, a thin seat on side
    rails and a curved back plate between the tops of the posts."""
    u = rng.uniform
    h, w, d = u(0.43, 0.47), u(0.38, 0.46), u(0.36, 0.42)
    r = u(0.008, 0.012)
    xs = w / 2 - r
    t = u(0.02, 0.045)
    y_rail = h - t - r * 0.5
    z_cross = d / 2 - u(0.06, 0.12)  # where the front leg passes the seat rail
    lean, tilt = u(22.0, 32.0), u(8.0, 18.0)
    hb = u(0.36, 0.46)
    z_foot_f = z_cross - y_rail * np.tan(np.radians(lean))
    top = (xs, h + hb, _back_at(h + hb, y_rail, z_cross, tilt))
    post = qhull_tube([(xs, r, z_foot_f), (xs, y_rail, z_cross), top], r, 12)
    x_rear = xs - 1.5 * r  # the rear leg runs just inside the front one
    z_rear_top = -d / 2 + u(0.06, 0.12)
    z_foot_b = d / 2 + u(0.0, 0.06)
    rear = qhull_tube([(x_rear, r, z_foot_b), (x_rear, y_rail, z_rear_top)], r, 12)
    rail = qhull_tube([(xs, y_rail, -d / 2 + 0.01), (xs, y_rail, z_cross + 0.01)], r, 12)
    parts = [mirrored(union([post, rear, rail]))]
    y_low_f, y_low_b = u(0.06, 0.14), u(0.06, 0.14)
    z_low_f = z_foot_f + (z_cross - z_foot_f) * y_low_f / y_rail
    z_low_b = z_foot_b + (z_rear_top - z_foot_b) * y_low_b / y_rail
    parts.append(cylinder_between((-xs, y_low_f, z_low_f), (xs, y_low_f, z_low_f), 0.9 * r, segments=12))
    parts.append(cylinder_between((-x_rear, y_low_b, z_low_b), (x_rear, y_low_b, z_low_b), 0.9 * r, segments=12))
    parts.append(_cushion((0, y_rail + r * 0.5 + t / 2, 0), (w + 0.01, t, d), min(0.012, t * 0.4)))
    bh = u(0.12, 0.22)
    y_b = h + hb - bh / 2 - 0.01
    plate = _arc_band(u(0.4, 0.7), 2 * xs + 0.02, 0.02, bh, -bh / 2, xs, 14)
    parts.append(_tilted(plate, tilt, (0, y_b, _back_at(y_b, y_rail, z_cross, tilt) + 0.005)))
    return parts


def _flat_post(p0: Point, p1: Point, size0: tuple[float, float], size1: tuple[float, float],
               r: float = 0.008) -> Manifold:
    """A moulded leg of rounded rectangular section, (sx, sz) ``size0`` at ``p0`` to ``size1`` at ``p1``."""
    ends = []
    for p, (sx, sz) in ((p0, size0), (p1, size1)):
        xz = np.asarray(_rounded_rect(sx, sz, r, 4))
        ends.append(np.column_stack([xz[:, 0] + p[0], np.full(len(xz), float(p[1])), xz[:, 1] + p[2]]))
    return qhull_points(np.vstack(ends))


def _monobloc(rng: np.random.Generator) -> list[Manifold]:
    """A moulded plastic stacking chair (monobloc): a thick-rimmed seat on four broad splayed legs,
    a tall back curved in plan with vertical slots, and (mostly) arms on the front legs."""
    u = rng.uniform
    h, w, d = u(0.4, 0.45), u(0.46, 0.56), u(0.42, 0.48)
    t = u(0.04, 0.07)
    parts = [_cushion((0, h - t / 2, 0), (w, t, d), 0.012)]
    splay_x, splay_z = u(0.04, 0.08), u(0.05, 0.1)
    xl = w / 2 - 0.035
    arms = rng.random() < 0.75
    y_arm = h + u(0.18, 0.24)
    tilt, hb = u(10.0, 20.0), u(0.4, 0.5)
    z0 = d / 2 - 0.02
    for zl, sz in ((-d / 2 + 0.05, -splay_z), (d / 2 - 0.05, splay_z)):
        leg = _flat_post((xl + splay_x, 0.0, zl + sz), (xl, h - t / 2, zl), (0.035, 0.045), (0.055, u(0.08, 0.12)))
        parts.append(mirrored(leg))
    if arms:
        z_arm_back = _back_at(y_arm, h, z0, tilt)
        support = _flat_post((xl, h - t / 2, -d / 2 + 0.05), (xl + 0.01, y_arm, -d / 2 + 0.06), (0.05, 0.07),
                             (0.045, 0.05))
        arm = qhull_rounded_box((xl + 0.01, y_arm + 0.01, (-d / 2 + z_arm_back) / 2),
                                (u(0.05, 0.07), 0.025, z_arm_back + d / 2 + 0.04), 0.01, 8)
        parts.append(mirrored(union([support, arm])))
    # the back: a shell curved in plan, slotted between its rim and the seat
    bh = hb
    bw = w - u(0.0, 0.04)
    shell = _arc_band(u(0.3, 0.45), bw, 0.025, bh, -bh / 2, xl, 16)
    n = int(rng.integers(3, 7))
    if rng.random() < 0.7:
        slot_w = u(0.012, 0.025)
        slot_h = bh - u(0.1, 0.16)
        slots = [box((x, -0.02, 0.0), (slot_w, slot_h, 0.6)) for x in np.linspace(-bw * 0.3, bw * 0.3, n)]
        shell = shell - union(slots)
    y_mid = h + bh / 2 - 0.01
    parts.append(_tilted(shell, tilt, (0, y_mid, _back_at(y_mid, h, z0, tilt))))
    return parts


def _bentwood(rng: np.random.Generator) -> list[Manifold]:
    """A bentwood café chair: a round seat on a bent ring, four splayed round legs joined by a leg
    ring; the rear legs run on up into a hooped back, with an optional inner hoop."""
    u = rng.uniform
    h, r_seat, t = u(0.44, 0.48), u(0.19, 0.23), u(0.025, 0.04)
    r = u(0.01, 0.014)
    parts = [_lathe([(r_seat - 0.01, h - t), (r_seat, h - t * 0.5), (r_seat - 0.005, h)], segments=36)]
    y_under = h - t - 0.015
    parts.append(_ring_y((0, y_under, 0), r_seat - 0.03, 0.018))
    r_leg, splay = r_seat - 0.03, u(1.1, 1.25)
    y_ring = u(0.16, 0.26)
    a_front, a_back = np.radians(u(35.0, 45.0)), np.radians(u(125.0, 135.0))

    def foot(a: float, y: float) -> tuple[float, float, float]:
        """The leg at angle ``a`` (from -Z) at height ``y``."""
        k = splay + (1.0 - splay) * y / y_under
        return (r_leg * k * np.sin(a), y, -r_leg * k * np.cos(a))

    parts.append(mirrored(cylinder_between(foot(a_front, 0.0), foot(a_front, y_under + 0.01), 0.8 * r, r,
                                           segments=16)))
    # rear leg and back post in one bent piece, then the hoop over the top
    tilt, hb = u(6.0, 14.0), u(0.4, 0.5)
    xp, zp = foot(a_back, y_under)[0], foot(a_back, y_under)[2]
    x_wide = xp + u(0.03, 0.06)
    y_hoop = h + hb - u(0.14, 0.2)
    path = [foot(a_back, r), (xp, y_under, zp), (xp, h + 0.02, _back_at(h + 0.02, h, zp, tilt)),
            (x_wide, y_hoop, _back_at(y_hoop, h, zp, tilt))]
    for a in np.radians(np.linspace(15.0, 90.0, 6)):
        y = y_hoop + (h + hb - y_hoop) * np.sin(a)
        path.append((x_wide * np.cos(a), y, _back_at(y, h, zp, tilt)))
    parts.append(mirrored(qhull_tube(path, r, 12)))
    if rng.random() < 0.6:  # inner hoop, its feet on the posts at mid height
        y0, y1 = h + u(0.1, 0.16), y_hoop - u(0.0, 0.05)
        x_in, top_in = x_wide * u(0.55, 0.7), h + hb - u(0.04, 0.07)
        x0 = xp + (x_wide - xp) * (y0 - h - 0.02) / (y_hoop - h - 0.02)  # on the post
        inner = [(x0, y0, _back_at(y0, h, zp, tilt))]
        for a in np.radians(np.linspace(0.0, 90.0, 6)):
            y = y1 + (top_in - y1) * np.sin(a)
            inner.append((x_in * np.cos(a), y, _back_at(y, h, zp, tilt)))
        parts.append(mirrored(qhull_tube(inner, 0.8 * r, 12)))
    k = splay + (1.0 - splay) * y_ring / y_under
    parts.append(_ring_y((0, y_ring, 0), r_leg * k, 0.9 * r))
    return parts


def _lounge(rng: np.random.Generator) -> list[Manifold]:
    """A low lounge chair between two closed side frames of bar (runner, front upright, arm rail,
    rear upright): a seat sloping back and a leaning padded back on rails between the frames."""
    u = rng.uniform
    w, d = u(0.62, 0.8), u(0.72, 0.9)
    r = u(0.012, 0.02)
    xs = w / 2 - r
    h = u(0.34, 0.42)  # the seat's front edge
    y_arm = u(0.48, 0.6)
    zf, zb = -d / 2 + r, d / 2 - r
    bend = 0.05
    loop = [(xs, r, zf + bend), (xs, r + bend, zf), (xs, y_arm - bend, zf), (xs, y_arm, zf + bend),
            (xs, y_arm, zb - bend), (xs, y_arm - bend, zb), (xs, r + bend, zb), (xs, r, zb - bend), (xs, r, zf + bend)]
    seat_t, seat_tilt = u(0.08, 0.14), u(4.0, 10.0)
    seat_d = d - u(0.1, 0.2)
    z_seat = -d / 2 + seat_d / 2 + 0.02
    y_seat = h - seat_t / 2 - seat_d / 2 * np.sin(np.radians(seat_tilt))
    tilt = u(20.0, 32.0)
    z_seat_back = z_seat + seat_d / 2
    y_rail_f = h - seat_t - 0.02
    y_rail_b = y_seat - seat_t / 2 - seat_d / 2 * np.sin(np.radians(seat_tilt))
    rails = qhull_tube([(xs, y_rail_f, zf), (xs, y_rail_b, z_seat_back)], r, 12)
    parts = [mirrored(union([qhull_tube(loop, r, 12), rails]))]
    parts.append(_tilted(_cushion((0, 0, 0), (2 * xs, seat_t, seat_d), seat_t * 0.4), seat_tilt,
                         (0, y_seat, z_seat)))
    bh, bt = u(0.38, 0.55), u(0.08, 0.14)
    y_b0 = y_seat
    y_mid = y_b0 + bh / 2 * np.cos(np.radians(tilt))
    z0 = z_seat_back - bt / 2
    back = _tilted(_cushion((0, 0, 0), (2 * xs, bh, bt), bt * 0.4), tilt, (0, y_mid, _back_at(y_mid, y_b0, z0, tilt)))
    parts.append(back)
    y_bar = min(y_arm - 0.02, y_b0 + 0.25)
    z_bar = _back_at(y_bar, y_b0, z0, tilt) + bt / 2
    parts.append(mirrored(qhull_tube([(xs, y_bar, z_bar), (xs, y_arm, min(zb, z_bar + 0.1))], r, 12)))
    return parts


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One watertight, mirror-symmetric chair of ``variant`` (metres, +Y up, seat front towards -Z)."""
    builders = {"folding": _folding, "monobloc": _monobloc, "bentwood": _bentwood, "lounge": _lounge,
                "four_leg": _four_leg, "dining": _dining, "office": _office, "bar_stool": _bar_stool,
                "cantilever": lambda r: _tubular(r, sled=r.random() < 0.4),
                "armchair": lambda r: _armchair(r, club=False), "club": lambda r: _armchair(r, club=True)}
    if variant not in builders:
        raise ValueError(f"unknown chair variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    return sliver_free_mesh(builders[variant](rng), _MAX_EDGE)
