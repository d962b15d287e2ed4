"""Dining tables: rectangular (four or, when long, six legs), round pedestal, frame-leg, square,
bistro/bar, trestle and oval tables.

Convention: the floor is y = 0, the top surface at the table height (0.72-0.78 m); a table's long
side lies along X, so a diner sits at -Z facing +Z (the front is -Z). Tops are convex plans
(rounded rectangle, circle, ellipse, stadium) given as ``plan(inset) -> (n, 2)`` outlines in the
(x, z) plane and built as the convex hull of stacked rings, which gives square, bevelled or
rounded edges for free. Legs are square, tapered (inner faces), turned (a revolved lathe profile
under a square block), raked (square, tapered and splayed) or splayed round; aprons (deep ones
with corner brackets) and stretchers are optional. Frame-leg tables stand on two end frames of
square tube or two slab panels; bistro tables are small round or square tops on a single column,
at cafe or bar height. Everything is built in metres at x >= 0 (or centred on X = 0) and mirrored.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh

from .mesh_tools import refined_variant
from .parts import CrossSection, Manifold, box, cylinder_between, extrude_profile_x, hull, union, with_mirrors

VARIANTS: tuple[str, ...] = ("four_leg", "round_pedestal", "frame_leg", "square", "bistro", "trestle", "oval")

Plan = Callable[[float], np.ndarray]

#: lathe segments: even, so a revolved part centred on X = 0 is itself mirror-symmetric
LATHE_SEGMENTS = 16
#: a model with fewer vertices is refined (flat faces split) so that an FFD bends its top and legs
MIN_VERTICES = 1800


# ----------------------------------------------------------------------------------- primitives

def _lathe(profile_ry: np.ndarray, x: float, z: float, y0: float = 0.0,
           segments: int = LATHE_SEGMENTS) -> Manifold:
    """Solid of revolution about a vertical axis at (x, z): ``profile_ry`` (n, 2) of (radius, height)."""
    cs = CrossSection([np.asarray(profile_ry, float).tolist()])
    return Manifold.revolve(cs, segments).rotate((-90.0, 0.0, 0.0)).translate((x, y0, z))


def _rail(p0, p1, width: float, height: float) -> Manifold:
    """A horizontal beam of section ``width`` x ``height`` from p0 to p1 (3,), ends included."""
    return hull([box(p0, (width, height, width)), box(p1, (width, height, width))])


# ---------------------------------------------------------------------------------------- tops

def _rounded_rect(hx: float, hz: float, rc: float, n: int = 6) -> Plan:
    def plan(inset: float) -> np.ndarray:
        r = max(rc - inset, 0.0)
        ax, az = hx - inset - r, hz - inset - r
        pts = []
        for cx, cz, a0 in ((ax, az, 0.0), (-ax, az, 90.0), (-ax, -az, 180.0), (ax, -az, 270.0)):
            t = np.radians(a0 + np.linspace(0.0, 90.0, n + 1))
            pts.append(np.c_[cx + r * np.cos(t), cz + r * np.sin(t)])
        return np.vstack(pts)
    return plan


def _ellipse(a: float, b: float, n: int = 48) -> Plan:
    t = 2 * np.pi * np.arange(n) / n  # n divisible by 4: symmetric across both axes
    return lambda inset: np.c_[(a - inset) * np.cos(t), (b - inset) * np.sin(t)]


def _top(plan: Plan, y_top: float, t: float, edge: str) -> Manifold:
    """The table top between y_top - t and y_top with a square, bevelled or rounded edge."""
    if edge == "square":
        rings = [(y_top - t, 0.0), (y_top, 0.0)]
    elif edge == "bevel":
        rings = [(y_top - t, 0.9 * t), (y_top - 0.45 * t, 0.0), (y_top, 0.0)]
    else:  # rounded: a half-round of radius t / 2
        ang = np.radians(np.linspace(-90.0, 90.0, 7))
        rings = [(y_top - t / 2 + t / 2 * np.sin(a), t / 2 * (1 - np.cos(a))) for a in ang]
    pts = [np.c_[p[:, 0], np.full(len(p), y), p[:, 1]] for y, inset in rings for p in [plan(inset)]]
    return Manifold.hull_points(np.vstack(pts))


def _draw_top(rng: np.random.Generator, plan: Plan, height: float) -> tuple[Manifold, float]:
    """A top of random thickness and edge; returns it and the height of its underside."""
    t = rng.uniform(0.022, 0.035) if rng.random() < 0.5 else rng.uniform(0.045, 0.085)
    edge = str(rng.choice(["square", "bevel", "round"]))
    return _top(plan, height, t, edge), height - t


# ---------------------------------------------------------------------------------------- legs

@dataclass(frozen=True)
class LegStyle:
    kind: str            # square | tapered | turned | raked | splayed | round
    size: float          # side (or diameter) at the top
    foot: float          # size at the floor, as a fraction of ``size``
    splay: float         # outward offset of the foot (splayed and raked legs)
    block: float         # height of the square block of a turned leg
    knots: np.ndarray    # turned profile: (k, 2) of (radius fraction, height fraction)


LEG_KINDS = ("square", "tapered", "turned", "raked", "splayed", "round")
#: how common each kind is among real tables: plain and tapered square legs most of all
LEG_WEIGHTS = {"square": 0.27, "tapered": 0.25, "turned": 0.14, "raked": 0.14, "splayed": 0.1, "round": 0.1}


def _draw_leg_style(rng: np.random.Generator, kinds: tuple[str, ...] = LEG_KINDS) -> LegStyle:
    w = np.array([LEG_WEIGHTS[k] for k in kinds])
    kind = str(rng.choice(kinds, p=w / w.sum()))
    size = rng.uniform(0.05, 0.085) if kind != "splayed" else rng.uniform(0.045, 0.065)
    vase = rng.uniform(0.4, 0.65)
    knots = np.array([
        [rng.uniform(0.55, 0.7), 0.0], [rng.uniform(0.55, 0.7), 0.05], [0.5, 0.08],
        [rng.uniform(0.5, 0.6), 0.12], [rng.uniform(0.75, 0.95), vase], [0.5, vase + 0.12],
        [rng.uniform(0.8, 1.0), vase + 0.17], [0.55, vase + 0.21], [0.55, 0.93], [0.95, 0.97], [0.95, 1.02],
    ])
    splay = rng.uniform(0.04, 0.1) if kind != "raked" else rng.uniform(0.025, 0.06)
    return LegStyle(kind=kind, size=size, foot=rng.uniform(0.6, 0.8), splay=splay,
                    block=rng.uniform(0.09, 0.14), knots=knots)


def _leg(st: LegStyle, x: float, z: float, sx: float, sz: float, y1: float):
    """One leg whose top centre is (x, y1, z), (sx, sz) its outward direction (signs or 0).

    Returns the solid and ``axis(y) -> (x, z)``, where its centre line is at height y.
    """
    s = st.size
    out = np.array([sx, sz], float)
    if st.kind in ("splayed", "raked"):
        foot = np.array([x, z]) + out * st.splay
        if st.kind == "splayed":
            solid = cylinder_between((foot[0], 0.0, foot[1]), (x, y1, z), s * st.foot / 2, s / 2,
                                     segments=LATHE_SEGMENTS)
        else:
            b = s * st.foot
            solid = hull([box((x, y1 - 0.01, z), (s, 0.02, s)), box((foot[0], 0.005, foot[1]), (b, 0.01, b))])
        return solid, lambda y: tuple(foot + (np.array([x, z]) - foot) * y / y1)

    def axis(y: float) -> tuple[float, float]:
        return x, z

    if st.kind == "square":
        return box((x, y1 / 2, z), (s, y1, s)), axis
    if st.kind == "tapered":  # inner faces taper, outer faces stay plumb
        b = s * st.foot
        shift = out * (s - b) / 2
        return hull([box((x, y1 - 0.01, z), (s, 0.02, s)),
                     box((x + shift[0], 0.005, z + shift[1]), (b, 0.01, b))]), axis
    if st.kind == "round":
        return cylinder_between((x, 0.0, z), (x, y1, z), s * st.foot / 2, s / 2,
                                segments=LATHE_SEGMENTS), axis
    turned_h = y1 - st.block
    profile = np.vstack([[0.0, 0.0], st.knots * [0.5 * s, turned_h], [0.0, st.knots[-1, 1] * turned_h]])
    return union([box((x, y1 - st.block / 2, z), (s, st.block, s)), _lathe(profile, x, z)]), axis


def _brackets(x: float, lz: float, s: float, yb: float, zb: float, xb: float, at: float,
              bl: float, bh: float) -> list[Manifold]:
    """Triangular corner brackets under the aprons, beside the leg at (x, +-lz) of side ``s``.

    The front/back boards lie at z = +-zb, the end board at x = xb, their undersides at ``yb``.
    """
    t = 0.8 * at  # slimmer than the boards: no coplanar faces
    parts = []
    for sz in (-1.0, 1.0):
        xi = x - s / 2
        parts.append(hull([box((xi - bl / 2 + 0.005, yb + 0.005, sz * zb), (bl + 0.01, 0.01, t)),
                           box((xi, yb - bh, sz * zb), (0.01, 0.01, t))]))
        zi = sz * (lz - s / 2)
        parts.append(hull([box((xb, yb + 0.005, zi - sz * (bl / 2 - 0.005)), (t, 0.01, bl + 0.01)),
                           box((xb, yb - bh, zi), (t, 0.01, 0.01))]))
    return parts


def _legs_and_frame(rng: np.random.Generator, st: LegStyle, xs: list[float], lz: float, y1: float,
                    apron: bool, stretcher: str, apron_h: tuple[float, float] = (0.06, 0.12),
                    brackets: bool = False) -> tuple[list[Manifold], list[Manifold]]:
    """Legs at (x, +-lz) for x in ``xs`` (x >= 0; x == 0 is a centre leg), aprons (of a height in
    ``apron_h``, optionally with corner ``brackets``) and stretchers.

    Returns (side parts at x > 0, parts centred on X = 0).
    """
    side, centre = [], []
    axes = {}
    for x in xs:
        for sz in (-1.0, 1.0):
            leg, axis = _leg(st, x, sz * lz, np.sign(x), sz, y1 + 0.004)
            (centre if x == 0 else side).append(leg)
            axes[(x, sz)] = axis
    s = st.size
    xmax = max(xs)
    if apron:
        ah, at = rng.uniform(*apron_h), rng.uniform(0.018, 0.028)
        back = rng.uniform(0.0, 0.012)
        yc = y1 - ah / 2 + 0.002
        inner = s / 2 - at / 2 - back
        if st.kind == "splayed":
            inner = 0.0
        # boards end inside the legs, off their axes (where a lathe has vertices)
        for sz in (-1.0, 1.0):
            centre.append(box((0.0, yc, sz * (lz + inner)), (2 * xmax - 0.35 * s, ah, at)))
        side.append(box((xmax + inner, yc, 0.0), (at, ah, 2 * lz - 0.35 * s)))
        if brackets and st.kind != "splayed":
            bl = rng.uniform(0.06, 0.14)
            side += _brackets(xmax, lz, s, y1 - ah + 0.002, lz + inner, xmax + inner, at,
                              bl, rng.uniform(0.5, 0.9) * bl)
    if stretcher != "none":
        ys = rng.uniform(0.1, 0.22)
        w, h = rng.uniform(0.026, 0.036), rng.uniform(0.03, 0.045)

        def axis_at(x: float, sz: float) -> tuple[float, float, float]:
            ax, az = axes[(x, sz)](ys)
            return ax, ys, az

        for x in xs:  # rails along Z between each front/back pair
            (centre if x == 0 else side).append(_rail(axis_at(x, -1.0), axis_at(x, 1.0), w, h))
        # rails along X end inside the rails along Z, slightly slimmer, so no faces coincide
        if stretcher == "h":
            ex = axis_at(xmax, 1.0)[0] - 0.3 * w
            centre.append(_rail((-ex, ys, 0.0), (ex, ys, 0.0), 0.9 * w, 0.9 * h))
        else:  # box: rails along X at front and back
            for sz in (-1.0, 1.0):
                ex, _, ez = axis_at(xmax, sz)
                centre.append(_rail((-ex + 0.3 * w, ys, ez), (ex - 0.3 * w, ys, ez), 0.9 * w, 0.9 * h))
    return side, centre


# ----------------------------------------------------------------------------------- pedestals

def _foot(reach: float, hub_h: float, width: float, arch: float) -> Manifold:
    """A curved foot pointing along +Z from the axis, ``reach`` long, centred on x = 0."""
    tip_h, pad = max(0.3 * hub_h, 0.04), 0.07 * reach
    zt = np.linspace(0.0, reach, 9)
    top = np.c_[zt, tip_h + (hub_h - tip_h) * (1 - zt / reach) ** 1.7]
    zb = np.linspace(reach - pad, 0.0, 6)
    bottom = np.c_[zb, arch * np.sin(0.5 * np.pi * (1 - zb / (reach - pad))) ** 0.6]
    profile = np.vstack([top, [[reach, 0.0]], bottom])
    return extrude_profile_x(profile, width)


def _pedestal(rng: np.random.Generator, y1: float, span: float, feet: int | str,
              x: float = 0.0, angles: list[float] | None = None) -> list[Manifold]:
    """Column under a top (underside at y1) on feet reaching ``span`` from its axis at (x, 0)."""
    rc = rng.uniform(0.045, 0.09)
    style = str(rng.choice(["turned", "cylinder", "tapered", "square"]))
    parts = []
    hub_h = rng.uniform(0.12, 0.24)
    if feet == "tulip":  # trumpet rising from a disc base
        ys = np.linspace(0.0, 1.0, 10) ** 2 * (y1 - 0.04)
        rs = rc + (span - rc) * np.exp(-ys / rng.uniform(0.05, 0.12))
        prof = np.vstack([[0.0, 0.0], [span, 0.0], np.c_[rs, ys + 0.015],
                          [[rc, y1 + 0.004], [0.0, y1 + 0.004]]])
        return [_lathe(prof, x, 0.0, segments=24)]
    if style == "turned":
        ks = np.array([[1.3, 0.0], [1.3, 0.05], [0.8, 0.1], [rng.uniform(1.1, 1.6), rng.uniform(0.3, 0.45)],
                       [0.7, 0.62], [rng.uniform(0.9, 1.2), 0.7], [0.75, 0.76], [0.75, 0.92],
                       [1.2, 0.96], [1.2, 1.0]])
        prof = np.vstack([[0.0, 0.0], ks * [rc, y1 + 0.004], [0.0, y1 + 0.004]])
        parts.append(_lathe(prof, x, 0.0, segments=20))
    elif style == "square":
        parts.append(box((x, y1 / 2 + 0.002, 0.0), (1.6 * rc, y1 + 0.004, 1.6 * rc)))
    else:
        r0 = rc * (rng.uniform(1.3, 1.8) if style == "tapered" else 1.0)
        parts.append(cylinder_between((x, 0.0, 0.0), (x, y1 + 0.004, 0.0), r0, rc, segments=20))
    # a cleat under the top carries it
    parts.append(box((x, y1 - 0.015, 0.0), (rng.uniform(0.25, 0.45) * span + rc, 0.03, 0.6 * span)))
    if feet == "disc":
        parts.append(_lathe(np.array([[0.0, 0.0], [span, 0.0], [span, 0.02], [0.85 * span, 0.04],
                                      [0.0, 0.04]]), x, 0.0, segments=24))
        return parts
    if feet == "cross":
        w = rng.uniform(0.06, 0.09)
        parts.append(box((x, hub_h / 4, 0.0), (2 * span, hub_h / 2, w)))
        parts.append(box((x, hub_h / 4, 0.0), (w, hub_h / 2, 2 * span)))
        return parts
    foot = _foot(span, hub_h, rng.uniform(0.055, 0.09), rng.uniform(0.1, 0.3) * hub_h)
    if angles is None:
        angles = ([0.0, 120.0, -120.0] if rng.random() < 0.5 else [180.0, 60.0, -60.0]) if feet == 3 \
            else ([45.0, 135.0, -45.0, -135.0] if rng.random() < 0.6 else [0.0, 90.0, 180.0, -90.0])
    parts += [foot.rotate((0.0, a, 0.0)).translate((x, 0.0, 0.0)) for a in angles]
    parts.append(cylinder_between((x, 0.0, 0.0), (x, 1.08 * hub_h, 0.0), 1.25 * rc, 1.1 * rc, segments=20))
    return parts


# -------------------------------------------------------------------------------------- tables

def _height(rng: np.random.Generator) -> float:
    return rng.uniform(0.72, 0.78)


def _leg_table(rng: np.random.Generator, hx: float, hz: float, plan: Plan, n_pairs: int,
               kinds: tuple[str, ...] = LEG_KINDS, deep_apron: bool = False) -> Manifold:
    """Legs at the corners of a top (and a centre pair when ``n_pairs`` is 3). A ``deep_apron``
    is a tall, always present apron with corner brackets (a Chinese or farmhouse square table)."""
    top, y1 = _draw_top(rng, plan, _height(rng))
    st = _draw_leg_style(rng, kinds)
    ox, oz = rng.uniform(0.0, 0.12), rng.uniform(0.0, 0.08)
    if st.kind in ("splayed", "raked"):
        ox, oz = ox + st.splay, oz + st.splay
    lx, lz = hx - ox - st.size / 2, hz - oz - st.size / 2
    xs = [lx, 0.0] if n_pairs == 3 else [lx]
    stretcher = str(rng.choice(["none", "h", "box"], p=[0.6, 0.2, 0.2]))
    if deep_apron:
        side, centre = _legs_and_frame(rng, st, xs, lz, y1, True, stretcher, (0.1, 0.17), True)
    else:
        apron = st.kind in ("turned", "tapered") or rng.random() < 0.6
        side, centre = _legs_and_frame(rng, st, xs, lz, y1, apron, stretcher)
    return union(with_mirrors(side, centre + [top]))


def make_four_leg(rng: np.random.Generator) -> Manifold:
    """The common rectangular table, from a 1 m kitchen table to a 2.4 m one (long ones often
    with a centre pair of legs); the plan from 1.2:1 to 2.4:1."""
    hx = rng.uniform(0.5, 1.1)
    hz = float(np.clip(hx / rng.uniform(1.3, 2.2), 0.33, 0.62))
    rc = rng.choice([0.005, rng.uniform(0.02, 0.15)])
    n_pairs = 3 if hx > 1.0 and rng.random() < 0.6 else 2
    deep = rng.random() < 0.2  # a farmhouse table's deep apron
    kinds = ("square", "tapered", "turned", "raked") if deep else LEG_KINDS
    return _leg_table(rng, hx, hz, _rounded_rect(hx, hz, rc), n_pairs, kinds, deep)


def make_square(rng: np.random.Generator) -> Manifold:
    h = rng.uniform(0.45, 0.65)
    plan = _rounded_rect(h, h, rng.choice([0.005, rng.uniform(0.02, 0.12)]))
    drawn = rng.random()
    if drawn < 0.4:
        return _leg_table(rng, h, h, plan, 2, ("square", "tapered", "turned", "raked"), deep_apron=True)
    if drawn < 0.75:
        return _leg_table(rng, h, h, plan, 2)
    top, y1 = _draw_top(rng, plan, _height(rng))
    feet = str(rng.choice(["cross", "4", "disc"]))
    return union([top] + _pedestal(rng, y1, rng.uniform(0.6, 0.8) * h, int(feet) if feet == "4" else feet))


def make_round_pedestal(rng: np.random.Generator) -> Manifold:
    r = rng.uniform(0.45, 0.75)
    top, y1 = _draw_top(rng, _ellipse(r, r, 56), _height(rng))
    drawn = str(rng.choice(["3", "4", "tulip", "disc"], p=[0.35, 0.35, 0.15, 0.15]))
    feet: int | str = int(drawn) if drawn.isdigit() else drawn
    span = rng.uniform(0.55, 0.8) * r if feet != "disc" else rng.uniform(0.45, 0.6) * r
    return union([top] + _pedestal(rng, y1, span, feet))


def make_oval(rng: np.random.Generator) -> Manifold:
    a, b = rng.uniform(0.75, 1.2), rng.uniform(0.45, 0.6)
    plan = _ellipse(a, b) if rng.random() < 0.6 else _rounded_rect(a, b, b)
    if rng.random() < 0.5:  # two pedestals, each on a pair of feet along Z, joined by a stretcher
        top, y1 = _draw_top(rng, plan, _height(rng))
        px = rng.uniform(0.4, 0.6) * a
        ped = _pedestal(rng, y1, rng.uniform(0.7, 0.9) * b, 2, x=px, angles=[0.0, 180.0])
        ys = rng.uniform(0.15, 0.35)
        return union(with_mirrors(ped) + [top, _rail((-px, ys, 0.0), (px, ys, 0.0), 0.04, rng.uniform(0.05, 0.09))])
    top, y1 = _draw_top(rng, plan, _height(rng))
    st = _draw_leg_style(rng, ("tapered", "turned", "splayed", "round"))
    lx, lz = rng.uniform(0.5, 0.62) * a, rng.uniform(0.5, 0.62) * b
    side, centre = _legs_and_frame(rng, st, [lx], lz, y1, False, str(rng.choice(["none", "h"])))
    if rng.random() < 0.7:  # an elliptical apron ring
        ah, at = rng.uniform(0.06, 0.1), 0.022
        k = float(np.hypot(lx / a, lz / b))  # the ellipse of the plan's shape through the leg centres
        ring = _ellipse(k * a + at / 2, k * b + at / 2, 40)
        outer = _plan_prism(ring(0.0), y1 - ah, y1 + 0.003)
        centre.append(outer - _plan_prism(ring(at), y1 - ah - 0.01, y1 + 0.01))
    return union(with_mirrors(side, centre + [top]))


def _end_frame(kind: str, fz: float, y1: float, w: float, t: float, x: float) -> Manifold:
    """One end of a frame-leg table at x: a ``sled`` (closed loop standing on its floor bar), an
    inverted ``u``, a ``trapezoid`` (feet wider than the top) of square tube ``w`` (along X ``t``)
    or a solid ``panel``, spanning z in +-fz from the floor to above the top's underside y1."""
    yt = y1 + 0.004
    if kind == "panel":
        return box((x, yt / 2, 0.0), (t, yt, 2 * fz))
    if kind == "trapezoid":
        k = 0.8 * fz
        outer = [[-fz, 0.0], [fz, 0.0], [k, yt], [-k, yt]]
        slope = (fz - k) / yt
        dz = w * np.hypot(1.0, slope)  # horizontal inset of the slanted posts' inner faces
        inner = [[-fz + dz + slope * w, w], [fz - dz - slope * w, w],
                 [k - dz + slope * w, yt - w], [-k + dz - slope * w, yt - w]]
    else:
        outer = [[-fz, 0.0], [fz, 0.0], [fz, yt], [-fz, yt]]
        y0 = w if kind == "sled" else -0.05
        inner = [[-fz + w, y0], [fz - w, y0], [fz - w, yt - w], [-fz + w, yt - w]]
    return extrude_profile_x(outer, t, x) - extrude_profile_x(inner, t + 0.02, x)


def make_frame_leg(rng: np.random.Generator) -> Manifold:
    """A modern rectangular table on two end frames (sled, inverted U or trapezoid of square
    tube) or two slab panels, often with a rail under each long edge."""
    hx = rng.uniform(0.6, 1.1)
    hz = float(np.clip(hx / rng.uniform(1.6, 2.4), 0.3, 0.55))
    rc = rng.choice([0.004, rng.uniform(0.01, 0.05)])
    plan = _rounded_rect(hx, hz, rc)
    t_top = rng.uniform(0.018, 0.04) if rng.random() < 0.6 else rng.uniform(0.05, 0.08)
    height = _height(rng)
    top, y1 = _top(plan, height, t_top, str(rng.choice(["square", "bevel"]))), height - t_top
    kind = str(rng.choice(["sled", "u", "trapezoid", "panel"], p=[0.4, 0.25, 0.2, 0.15]))
    w = rng.uniform(0.03, 0.06)
    t = rng.uniform(0.03, 0.06) if kind != "panel" else rng.uniform(0.04, 0.09)
    x = hx - rng.uniform(0.01, 0.12) - t / 2
    fz = hz - rng.uniform(0.01, 0.05)
    side = [_end_frame(kind, fz, y1, w, t, x)]
    centre = [top]
    if rng.random() < 0.6:  # rails under the long edges, ending inside the frames
        rh, rt = rng.uniform(0.03, 0.08), rng.uniform(0.02, 0.04)
        edge = 0.8 * fz if kind == "trapezoid" else fz  # half-width of the frames' tops
        rz = edge - (w / 2 if kind != "panel" else rt / 2 + 0.01) - 0.004
        for sz in (-1.0, 1.0):
            centre.append(box((0.0, y1 - rh / 2 + 0.002, sz * rz), (2 * x + 0.4 * t, rh, rt)))
    return union(with_mirrors(side, centre))


def make_bistro(rng: np.random.Generator) -> Manifold:
    """A small cafe or bar table: a round (or square) top 0.6-0.9 m across on one column with
    three or four feet, a cross or a disc base, at cafe (0.72-0.76 m) or bar (0.95-1.08 m) height."""
    r = rng.uniform(0.3, 0.45)
    plan = _ellipse(r, r, 48) if rng.random() < 0.7 else _rounded_rect(r, r, rng.uniform(0.005, 0.06))
    height = rng.uniform(0.72, 0.76) if rng.random() < 0.5 else rng.uniform(0.95, 1.08)
    t = rng.uniform(0.02, 0.045)
    top, y1 = _top(plan, height, t, str(rng.choice(["square", "bevel", "round"]))), height - t
    drawn = str(rng.choice(["3", "4", "disc", "cross"], p=[0.4, 0.25, 0.25, 0.1]))
    feet: int | str = int(drawn) if drawn.isdigit() else drawn
    span = rng.uniform(0.75, 1.0) * r if feet != "disc" else rng.uniform(0.55, 0.8) * r
    return union([top] + _pedestal(rng, y1, span, feet))


def _plan_prism(outline_xz: np.ndarray, y0: float, y1: float) -> Manifold:
    pts = [np.c_[outline_xz[:, 0], np.full(len(outline_xz), y), outline_xz[:, 1]] for y in (y0, y1)]
    return Manifold.hull_points(np.vstack(pts))


def make_trestle(rng: np.random.Generator) -> Manifold:
    hx, hz = rng.uniform(0.8, 1.3), rng.uniform(0.4, 0.5)
    plan = _rounded_rect(hx, hz, rng.choice([0.005, rng.uniform(0.02, 0.06)]))
    top, y1 = _draw_top(rng, plan, _height(rng))
    tx = hx - rng.uniform(0.18, 0.35)
    thick = rng.uniform(0.05, 0.09)                  # along X
    fl, fh = rng.uniform(0.75, 0.92) * hz, rng.uniform(0.05, 0.1)
    cl = rng.uniform(0.7, 0.9) * hz
    # foot and cleat: side profiles in (z, y) with chamfered ends; the foot stands on two pads
    cham = rng.uniform(0.2, 0.8) * fh
    relief = rng.uniform(0.0, 0.4) * fh
    foot = extrude_profile_x([[-fl, 0.0], [-0.7 * fl, 0.0], [-0.65 * fl, relief], [0.65 * fl, relief],
                              [0.7 * fl, 0.0], [fl, 0.0], [fl, fh - cham], [fl - cham, fh],
                              [-fl + cham, fh], [-fl, fh - cham]], 1.3 * thick, tx)
    ch = rng.uniform(0.04, 0.07)
    cleat = extrude_profile_x([[-cl, y1 - 0.6 * ch], [-cl + 0.5 * ch, y1 - ch], [cl - 0.5 * ch, y1 - ch],
                               [cl, y1 - 0.6 * ch], [cl, y1 + 0.003], [-cl, y1 + 0.003]], thick, tx)
    side = [foot, cleat]
    kind = str(rng.choice(["post", "twin", "x"]))
    ys = rng.uniform(0.2, 0.45)
    if kind == "post":
        pw = rng.uniform(0.1, 0.22)
        side.append(box((tx, y1 / 2, 0.0), (0.86 * thick, y1 - 0.01, pw)))
    elif kind == "twin":
        pz, pw = rng.uniform(0.3, 0.55) * fl, rng.uniform(0.05, 0.09)
        side += [box((tx, y1 / 2, sz * pz), (0.86 * thick, y1 - 0.01, pw)) for sz in (-1.0, 1.0)]
        side.append(box((tx, ys, 0.0), (thick * 0.8, rng.uniform(0.12, 0.2), 2 * pz)))
    else:
        bw, reach = rng.uniform(0.05, 0.08), 0.75 * min(fl, cl)
        ys = (fh + y1 - ch) / 2
        for sz, bt in ((-1.0, 0.8 * thick), (1.0, 0.74 * thick)):  # unequal: no coplanar faces
            side.append(hull([box((tx, fh, -sz * reach), (bt, 0.02, bw)),
                              box((tx, y1 - ch, sz * reach), (bt, 0.02, bw))]))
    tenon = rng.choice([-0.45 * thick, rng.uniform(0.03, 0.07)])  # hidden, or through with a wedge
    sw, sh = rng.uniform(0.035, 0.05), rng.uniform(0.07, 0.12)
    centre = [top, box((0.0, ys, 0.0), (2 * (tx + thick / 2 + tenon), sh, sw))]
    if tenon > 0:
        side.append(box((tx + thick / 2 + tenon / 2, ys + 0.01, 0.0), (0.018, sh + 0.05, sw + 0.014)))
    if rng.random() < 0.4:  # a long rail under the top as well
        centre.append(box((0.0, y1 - 0.022, 0.0), (2 * tx, 0.05, 0.04)))
    return union(with_mirrors(side, centre))


_MAKERS = {"four_leg": make_four_leg, "round_pedestal": make_round_pedestal, "frame_leg": make_frame_leg,
           "square": make_square, "bistro": make_bistro, "trestle": make_trestle, "oval": make_oval}


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One dining table of ``variant`` (see VARIANTS), in metres, +Y up, long side along X."""
    return refined_variant(_MAKERS, "diningtable", variant, rng, MIN_VERTICES)
