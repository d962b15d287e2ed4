"""Sofas: two- and three-seaters, the modern low-armed sofa on tall thin legs, U-shaped sectional,
loveseat, wood-framed settee with open arms, curved (crescent) sofa, armless and chaise longue.

Convention: the floor is y = 0, the seats span X, the seat front faces -Z and the back is at +Z.
A sofa is a base frame on legs (or a plinth), a back frame, two arms and loose cushions: seat
cushions side by side with small gaps and rounded edges, back cushions leaning against the back.
Mirror symmetry across X = 0 is kept by building the right half (x > 0) and mirroring it, with
odd cushions centred on X = 0. An L-shaped corner sofa is not symmetric, so the sectional is a
U-ish one: a straight sofa with a chaise extension at *both* ends reaching forward (-Z). The chaise
longue is the symmetric lounger: one long seat along Z with a reclined back at its +Z end. The
curved sofa is a ring sector about a centre in front of it, its back on the outer rim.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import trimesh

from .mesh_tools import refined_variant
from .parts import (
    Manifold,
    box,
    capsule_between,
    cylinder_between,
    ellipsoid,
    extrude_profile_x,
    hull,
    prism_y,
    rounded_box,
    section,
    tube_path,
    union,
    with_mirrors,
)

VARIANTS: tuple[str, ...] = ("three_seat", "modern", "sectional", "two_seat", "loveseat", "wood_frame", "curved",
                             "armless", "chaise_longue")

ARMS = ("square", "track", "rolled", "sloped")
LEGS = ("none", "block", "tapered", "bun", "sled", "pin")
#: a model with fewer vertices gets its long edges split (so that an FFD bends its flat panels)
MIN_VERTICES = 1800


@dataclass(frozen=True)
class Frame:
    """The dimensions every part of one sofa agrees on (metres)."""

    inner: float      # width between the arms (X)
    depth: float      # front to back (Z), the seat part without chaise extensions
    legs: str
    leg_h: float      # underside of the base
    seat_base: float  # top of the base frame = underside of the seat cushions
    seat_h: float     # top of the seat cushions
    back_h: float     # top of the back frame
    back_t: float     # thickness of the back frame (Z)
    arm: str          # an ARMS style or "none"
    arm_w: float
    arm_h: float


def _cushion(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, radius: float) -> Manifold:
    return rounded_box(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2), (x1 - x0, y1 - y0, z1 - z0), radius)


def _draw_frame(rng: np.random.Generator, inner: float, arm: str | None = None, high: bool | None = None,
                legs: str | None = None) -> Frame:
    legs = str(rng.choice(LEGS)) if legs is None else legs
    leg_h = {"none": 0.0, "block": rng.uniform(0.04, 0.1), "tapered": rng.uniform(0.12, 0.2),
             "bun": rng.uniform(0.06, 0.1), "sled": rng.uniform(0.1, 0.17), "pin": rng.uniform(0.12, 0.22)}[legs]
    seat_h = rng.uniform(0.4, 0.47)
    cushion = min(rng.uniform(0.1, 0.18), seat_h - leg_h - 0.12)
    high = rng.random() < 0.5 if high is None else high
    arm = str(rng.choice(ARMS)) if arm is None else arm
    arm_w = {"square": rng.uniform(0.13, 0.25), "track": rng.uniform(0.08, 0.14),
             "rolled": rng.uniform(0.15, 0.24), "sloped": rng.uniform(0.12, 0.2), "none": 0.0}[arm]
    arm_h = seat_h + rng.uniform(0.14, 0.26)
    back_h = rng.uniform(0.85, 1.0) if high else rng.uniform(0.66, 0.78)
    return Frame(inner=inner, depth=rng.uniform(0.82, 1.0), legs=legs, leg_h=leg_h,
                 seat_base=seat_h - cushion, seat_h=seat_h, back_h=max(back_h, arm_h + 0.06),
                 back_t=rng.uniform(0.13, 0.2), arm=arm, arm_w=arm_w, arm_h=arm_h)


def _floor(fr: Frame) -> float:
    """Underside of the upholstery: the legs' top, or the top of a recessed plinth."""
    return max(fr.leg_h, 0.04) if fr.legs == "none" else fr.leg_h


# ---------------------------------------------------------------------------------------- frame

def _base(fr: Frame, z0: float, z1: float, x0: float | None = None, x1: float | None = None) -> Manifold:
    """The upholstered base under the seat cushions (on a recessed plinth without legs), spanning
    the inner width and half the arms unless x0, x1 say otherwise."""
    # Parts that meet never share a face plane (coplanar faces leave slivers in the union): the
    # base starts 1 cm above the arms' underside and stops 1 cm short of the back's rear face.
    y0 = _floor(fr) + 0.01
    if x0 is None or x1 is None:
        x1 = fr.inner / 2 + (0.3 * fr.arm_w if fr.arm != "none" else -0.003)
        x0 = -x1
    base = _cushion(x0, x1, y0, fr.seat_base + 0.01, z0, z1, 0.02)
    if fr.legs != "none":
        return base
    plinth = box(((x0 + x1) / 2, y0 / 2 + 0.008, (z0 + z1) / 2), (x1 - x0 - 0.06, y0 + 0.016, z1 - z0 - 0.06))
    return union([base, plinth])


def _back(rng: np.random.Generator, fr: Frame, shape: str, width: float, hump: float = 0.0) -> Manifold:
    """The back frame at the rear: a front-view outline extruded along Z; a camel back rises
    ``hump`` above its ends in the middle."""
    d = fr.depth
    y0 = _floor(fr) + 0.005
    half = width / 2
    if shape == "camel":
        xs = np.linspace(0.0, half, 9)
        top = fr.back_h - hump + hump * np.cos(0.5 * np.pi * xs / half) ** 2
        right = np.c_[xs, top][::-1]
    else:  # straight top with rounded corners
        r = rng.uniform(0.03, 0.1)
        t = np.radians(np.linspace(0.0, 90.0, 6))
        arc = np.c_[half - r + r * np.cos(t), fr.back_h - r + r * np.sin(t)]
        right = np.vstack([arc, [[0.0, fr.back_h]]])
    right = np.vstack([[[half, y0]], right])  # from the bottom right corner up to the apex at x = 0
    outline = np.vstack([right, (right[::-1] * [-1.0, 1.0])[1:]])
    solid = Manifold.extrude(section(outline), fr.back_t)
    return solid.translate((0.0, 0.0, d / 2 - fr.back_t))


def _arm(fr: Frame, z0: float, z1: float) -> Manifold:
    """The right arm (x > 0) running from z0 (front) to z1 (back)."""
    x0, w = fr.inner / 2, fr.arm_w
    y0 = _floor(fr)
    ah = fr.arm_h
    if fr.arm == "square":
        return _cushion(x0, x0 + w, y0, ah, z0, z1, min(0.05, w / 3))
    if fr.arm == "track":
        return _cushion(x0, x0 + w, y0, ah, z0, z1, 0.015)
    if fr.arm == "sloped":  # higher at the back, lower at the front
        return hull([_cushion(x0, x0 + w, y0, ah - 0.06, z0, z0 + 0.15, 0.03),
                     _cushion(x0, x0 + w, y0, ah + 0.04, z1 - 0.2, z1, 0.03)])
    rr = 0.42 * w  # rolled: a panel under a roll that overhangs outwards, a scroll at the front
    xr = x0 + w - rr
    panel = _cushion(x0 - 0.01, xr + 0.5 * rr, y0, ah - rr, z0 + 0.01, z1, 0.02)
    roll = cylinder_between((xr, ah - rr, z0 + 0.01), (xr, ah - rr, z1 - 0.004), rr, segments=20)
    scroll = cylinder_between((xr, ah - rr, z0 - 0.015), (xr, ah - rr, z0 + 0.02), 1.08 * rr, segments=20)
    inner = box((x0 + (xr - x0) / 2, ah - rr, (z0 + z1) / 2 + 0.01), (xr - x0 + 0.01, 2 * rr * 0.98, z1 - z0))
    return union([panel, roll, scroll, inner])


def _legs(rng: np.random.Generator, fr: Frame, spots: list[tuple[float, float]]) -> tuple[list, list]:
    """Legs under the base at the (x, z) ``spots`` (x >= 0); returns (side parts, centred parts).

    Sled legs are one bent rod along Z per x, from the smallest to the largest z at that x.
    """
    side: list[Manifold] = []
    centre: list[Manifold] = []
    h = fr.leg_h + 0.03  # into the base
    if fr.legs == "none":
        return side, centre
    if fr.legs == "sled":
        r = rng.uniform(0.013, 0.018)
        for x in sorted({x for x, _ in spots}):
            z0, z1 = min(z for u, z in spots if u == x), max(z for u, z in spots if u == x)
            rod = tube_path([(x, h + 0.01, z0), (x, r, z0 + 0.06), (x, r, z1 - 0.06), (x, h + 0.01, z1)], r)
            (centre if x == 0 else side).append(rod)
        return side, centre
    size = rng.uniform(0.05, 0.08) if fr.legs != "pin" else rng.uniform(0.035, 0.05)
    splay = rng.uniform(0.0, 0.04) if fr.legs != "pin" else rng.uniform(0.0, 0.09)
    for x, z in spots:
        if fr.legs == "block":
            leg = box((x, h / 2, z), (size, h, size))
        elif fr.legs == "bun":
            leg = ellipsoid((x, h / 2, z), (size * 0.75, h / 2 + 0.004, size * 0.75), segments=16)
        else:
            foot = (x + np.sign(x) * splay, 0.0, z + np.sign(z) * splay)
            leg = cylinder_between(foot, (x, h, z), 0.36 * size, 0.5 * size, segments=16)
        (centre if x == 0 else side).append(leg)
    return side, centre


# ----------------------------------------------------------------------------------- cushions

def _seat_cushions(rng: np.random.Generator, fr: Frame, widths: list[float], z0s: list[float],
                   z1: float) -> tuple[list, list]:
    """Seat cushions side by side across the inner width; cushion i runs from z0s[i] to z1."""
    gap, r = rng.uniform(0.008, 0.02), rng.uniform(0.03, 0.06)
    side, centre = [], []
    edges = np.concatenate([[0.0], np.cumsum(widths)]) - fr.inner / 2
    for i in range(len(widths)):
        x0, x1 = edges[i] + gap / 2, edges[i + 1] - gap / 2
        c = _cushion(x0, x1, fr.seat_base - 0.01, fr.seat_h, z0s[i], z1, r)
        if abs(x0 + x1) < 1e-9:
            centre.append(c)
        elif x0 + x1 > 0:
            side.append(c)
    return side, centre


def _back_cushions(rng: np.random.Generator, fr: Frame, n: int, width: float,
                   tight: bool = False, hump: float = 0.0, top: float | None = None) -> tuple[list, list]:
    """``n`` cushions leaning against the back frame, tilted back by a few degrees; ``tight``:
    one thin upholstered pad instead. Under a camel back (``hump`` > 0) they stay below its ends;
    ``top``: their top, well above a low back frame (the modern sofa's loose back cushions)."""
    gap, r = rng.uniform(0.008, 0.02), rng.uniform(0.03, 0.06)
    t = rng.uniform(0.06, 0.09) if tight else rng.uniform(0.14, 0.22)
    above = rng.uniform(-0.05, -0.02) if tight or hump > 0 else rng.uniform(-0.03, 0.04)
    h = fr.back_h - hump - fr.seat_h + above if top is None else top - fr.seat_h
    # leaning back, but with the top still inside the back frame
    tilt = min(rng.uniform(6.0, 14.0), float(np.degrees(np.arcsin(min(1.0, (fr.back_t - 0.05) / h)))))
    zb = fr.depth / 2 - fr.back_t  # front face of the back frame
    cw = width / n
    side, centre = [], []
    for i in range(n):
        xc = -width / 2 + cw * (i + 0.5)
        if xc < -1e-9:
            continue
        c = rounded_box((0.0, h / 2, -t / 2), (cw - gap, h, t), r).rotate((tilt, 0.0, 0.0))
        # the rotation keeps the bottom-back edge at the origin: put it on the seat at the back frame
        c = c.translate((xc, fr.seat_h - 0.03, zb + 0.02))
        (centre if abs(xc) < 1e-9 else side).append(c)
    return side, centre


# -------------------------------------------------------------------------------------- sofas

def _sofa(rng: np.random.Generator, n: int, cw: float, arm: str | None = None,
          back: str | None = None, legs: str | None = None, low: bool = False) -> Manifold:
    """A straight sofa of ``n`` seats of width ``cw``; ``low``: the modern one, a low back frame
    about as high as the low arms, with loose back cushions rising well above it."""
    back = str(rng.choice(["straight", "straight", "camel", "tight"])) if back is None else back
    fr = _draw_frame(rng, n * cw, arm=arm, legs=legs, high=True if back == "camel" else None)
    cushion_top = None
    if low:
        arm_h = fr.seat_h + rng.uniform(0.1, 0.2)
        cushion_top = rng.uniform(0.72, 0.86)
        fr = replace(fr, depth=rng.uniform(0.86, 1.04), arm_h=arm_h, back_t=rng.uniform(0.14, 0.22),
                     back_h=min(arm_h + rng.uniform(-0.02, 0.1), cushion_top - 0.1))
    d = fr.depth
    has_arms = fr.arm != "none"
    bw = fr.inner + (fr.arm_w if has_arms else 0.0)
    hump = rng.uniform(0.06, min(0.14, fr.back_h - fr.seat_h - 0.3)) if back == "camel" else 0.0
    parts_side, parts_centre = [], [_base(fr, -d / 2, d / 2 - 0.01), _back(rng, fr, back, bw, hump)]
    if has_arms:
        parts_side.append(_arm(fr, -d / 2 - rng.uniform(0.005, 0.03), d / 2 - 0.004))
    bench = rng.random() < 0.2
    widths = [fr.inner] if bench else [cw] * n
    z1 = d / 2 - fr.back_t + 0.03
    s, c = _seat_cushions(rng, fr, widths, [-d / 2 - rng.uniform(0.0, 0.025)] * len(widths), z1)
    parts_side += s
    parts_centre += c
    nb = 1 if back == "tight" else n if rng.random() < 0.75 else max(1, n - 1)
    s, c = _back_cushions(rng, fr, nb, fr.inner, tight=back == "tight", hump=hump, top=cushion_top)
    parts_side += s
    parts_centre += c
    half_w = fr.inner / 2 + (fr.arm_w if has_arms else 0.0)
    inset = 0.06 if fr.legs != "sled" else 0.1
    xs = [half_w - inset] + ([0.0] if n >= 3 and fr.legs not in ("sled", "pin") else [])
    s, c = _legs(rng, fr, [(x, z) for x in xs for z in (-d / 2 + inset, d / 2 - inset)])
    return union(with_mirrors(parts_side + s, parts_centre + c))


def make_two_seat(rng: np.random.Generator) -> Manifold:
    return _sofa(rng, 2, rng.uniform(0.6, 0.78))


def make_three_seat(rng: np.random.Generator) -> Manifold:
    return _sofa(rng, 3, rng.uniform(0.58, 0.72))


def make_modern(rng: np.random.Generator) -> Manifold:
    """The contemporary two- or three-seater: thin low arms, a deep seat, loose back cushions over
    a low back frame, tall thin (often splayed) legs."""
    arm = str(rng.choice(["track", "track", "square"]))
    legs = str(rng.choice(["pin", "pin", "tapered", "block"]))
    n = int(rng.choice([2, 3, 3]))
    return _sofa(rng, n, rng.uniform(0.6, 0.75), arm=arm, back="straight", legs=legs, low=True)


def make_armless(rng: np.random.Generator) -> Manifold:
    return _sofa(rng, int(rng.choice([2, 3])), rng.uniform(0.6, 0.75), arm="none",
                 legs=str(rng.choice(["tapered", "block", "sled", "none"])))


def make_loveseat(rng: np.random.Generator) -> Manifold:
    arm = str(rng.choice(["rolled", "rolled", "sloped", "square"]))
    back = str(rng.choice(["camel", "straight", "tight"]))
    legs = str(rng.choice(["bun", "tapered", "block"]))
    return _sofa(rng, 2, rng.uniform(0.5, 0.62), arm=arm, back=back, legs=legs)


def make_sectional(rng: np.random.Generator) -> Manifold:
    """A straight sofa with a chaise extension reaching forward at both ends (a symmetric U)."""
    n, cw = int(rng.choice([1, 2, 3])), rng.uniform(0.6, 0.72)
    ce, ext = rng.uniform(0.65, 0.9), rng.uniform(0.5, 1.3)  # a corner sofa's return is often long
    arm = str(rng.choice(["square", "track", "none"]))
    fr = _draw_frame(rng, n * cw + 2 * ce, arm=arm, legs=str(rng.choice(["none", "block", "tapered"])))
    top = None
    if rng.random() < 0.5:  # the low lounge kind: a low back frame, loose cushions above it
        top = rng.uniform(0.66, 0.82)
        arm_h = fr.seat_h + rng.uniform(0.08, 0.18)
        fr = replace(fr, arm_h=arm_h, back_h=min(arm_h + rng.uniform(0.0, 0.1), top - 0.1),
                     back_t=max(fr.back_t, 0.15))
    d = fr.depth
    zf = -d / 2 - ext  # front of the chaise ends
    has_arms = fr.arm != "none"
    x1 = fr.inner / 2 + (0.3 * fr.arm_w if has_arms else -0.003)
    side = [_base(fr, zf + 0.008, -d / 2 + 0.1, fr.inner / 2 - ce, x1)]
    bw = fr.inner + (fr.arm_w if has_arms else 0.0)
    centre = [_base(fr, -d / 2, d / 2 - 0.01), _back(rng, fr, "straight", bw)]
    if has_arms:
        side.append(_arm(fr, zf - 0.01, d / 2 - 0.004))
    z1 = d / 2 - fr.back_t + 0.03
    widths = [ce] + [cw] * n + [ce]
    z0s = [zf] + [-d / 2 - 0.01] * n + [zf]
    s, c = _seat_cushions(rng, fr, widths, z0s, z1)
    side += s
    centre += c
    s, c = _back_cushions(rng, fr, n + 2, fr.inner, top=top)
    side += s
    centre += c
    half_w = fr.inner / 2 + fr.arm_w
    xs = (half_w - 0.06, fr.inner / 2 - ce + 0.06)  # outer corners, and under the chaise ends' inner edge
    s, c = _legs(rng, fr, [(x, z) for x in xs for z in (zf + 0.06, d / 2 - 0.06)])
    side += s
    centre += c
    return union(with_mirrors(side, centre))


def make_chaise_longue(rng: np.random.Generator) -> Manifold:
    """One long seat along Z, a reclined back at +Z, optional low arms on both sides."""
    inner, length = rng.uniform(0.6, 0.85), rng.uniform(1.5, 1.9)
    arm = str(rng.choice(["none", "square", "rolled", "track"]))
    fr = _draw_frame(rng, inner, arm=arm, legs=str(rng.choice(["tapered", "block", "bun", "sled"])))
    fr = replace(fr, depth=length, arm_h=fr.seat_h + rng.uniform(0.1, 0.18))
    zb = length / 2
    recline = rng.uniform(0.3, 0.5)            # horizontal run of the back
    bt = rng.uniform(0.1, 0.16)
    top = rng.uniform(0.75, 0.95)
    half_w = inner / 2 + fr.arm_w
    base_x = inner / 2 + 0.3 * fr.arm_w if arm != "none" else inner / 2 - 0.003
    w = 2 * base_x + 0.01
    back = extrude_profile_x([[zb - recline - bt, fr.seat_base], [zb - bt, top], [zb, top - 0.03],
                              [zb, fr.leg_h + 0.017], [zb - recline * 0.4, fr.leg_h + 0.017]], w)
    # a padded cushion lying on the reclined face of the back
    pad_t = rng.uniform(0.06, 0.1)
    start = np.array([zb - recline - bt, fr.seat_base])
    run = np.array([recline, top - fr.seat_base])
    normal = np.array([-run[1], run[0]]) / np.linalg.norm(run)  # towards the front and up
    ends = [start + f * run + normal * (pad_t / 2 - 0.015) for f in (0.25, 0.93)]
    pad = hull([rounded_box((0.0, e[1], e[0]), (inner - 0.02, pad_t, pad_t), 0.45 * pad_t) for e in ends])
    parts = [_base(fr, -zb, zb - 0.05, -base_x, base_x), back, pad]
    seat_r = rng.uniform(0.03, 0.06)
    parts.append(_cushion(-inner / 2 + 0.01, inner / 2 - 0.01, fr.seat_base - 0.01, fr.seat_h,
                          -zb - 0.01, zb - recline * 0.6, seat_r))
    if rng.random() < 0.5:  # a bolster along the top of the back
        br = rng.uniform(0.07, 0.1)
        yb, zc = top - 0.02, zb - bt - 0.5 * br
        parts.append(capsule_between((-inner / 2 + br, yb, zc), (inner / 2 - br, yb, zc), br, segments=16))
    side = []
    if arm != "none":
        side.append(_arm(fr, rng.uniform(-0.3, 0.2) * length, zb - 0.02))
    # the arms may stop short of the foot end: legs there stand under the base
    inset = 0.07 if fr.legs != "sled" else 0.12
    front_x = base_x - inset if fr.legs == "sled" or arm == "none" else base_x - 0.05
    spots = [(front_x, -zb + inset), (base_x - inset if fr.legs == "sled" else half_w - inset, zb - inset)]
    if length > 1.7 and fr.legs != "sled":
        spots.append((front_x, 0.0))
    s, c = _legs(rng, fr, spots)
    return union(with_mirrors(side + s, parts + c))


def make_wood_frame(rng: np.random.Generator) -> Manifold:
    """A settee on an exposed wooden frame: corner posts that rise into open arms (a plank on the
    front and back posts, spindles or nothing under it), a slab under loose seat cushions and an
    upholstered back pad (straight or camel topped) between the raked back posts."""
    n, cw = int(rng.choice([2, 2, 3])), rng.uniform(0.55, 0.68)
    inner, d = n * cw, rng.uniform(0.7, 0.88)
    p = rng.uniform(0.04, 0.06)                          # square posts
    leg_h = rng.uniform(0.18, 0.3)                       # underside of the seat rails
    seat_base = leg_h + rng.uniform(0.05, 0.09)
    seat_h = seat_base + rng.uniform(0.09, 0.15)
    arm_h = seat_h + rng.uniform(0.17, 0.26)
    back_h = rng.uniform(0.82, 1.0)
    rake = rng.uniform(0.0, 0.12)                        # the back posts' lean at the top
    fr = Frame(inner=inner, depth=d, legs="block", leg_h=leg_h, seat_base=seat_base, seat_h=seat_h,
               back_h=back_h, back_t=0.1, arm="none", arm_w=0.0, arm_h=arm_h)
    xp, zf, zb = inner / 2 + p / 2, -d / 2 + p / 2, d / 2 - p / 2
    pt = rng.uniform(0.025, 0.04)                        # armrest plank
    pw = rng.uniform(1.0, 1.8) * p
    side = [box((xp, (arm_h - pt / 2) / 2, zf), (p, arm_h - pt / 2, p)),
            hull([box((xp, 0.01, zb), (p, 0.02, p)), box((xp, back_h - 0.01, zb + rake), (p, 0.02, p))]),
            _cushion(xp - p / 2 - 0.004, xp + pw - p / 2 - 0.004, arm_h - pt, arm_h,
                     zf - rng.uniform(0.01, 0.06), zb + rake * arm_h / back_h, 0.3 * pt)]
    rails = rng.uniform(0.03, 0.05)  # side and front rails under the slab, between the posts
    side.append(box((xp, leg_h + 0.02 - rails / 2, 0.0), (0.7 * p, rails, d - p)))
    spindles = int(rng.choice([0, 0, 3, 4, 5]))
    for z in np.linspace(zf, zb, spindles + 2)[1:-1]:
        side.append(box((xp, (seat_base + arm_h) / 2, z), (0.5 * p, arm_h - seat_base, 0.5 * p)))
    centre = [box((0.0, (leg_h + seat_base) / 2, 0.0), (2 * xp, seat_base - leg_h, d - 0.01)),
              box((0.0, leg_h + 0.02 - rails / 2, zf), (2 * xp, rails, 0.7 * p))]
    s, c = _seat_cushions(rng, fr, [inner] if rng.random() < 0.4 else [cw] * n,
                          [-d / 2 - rng.uniform(0.0, 0.02)] * (n + 1), zb - p / 2 - 0.01)
    side += s
    centre += c
    # the back pad between the back posts, leaning with them
    shape = str(rng.choice(["straight", "camel"]))
    bt = rng.uniform(0.07, 0.12)
    top = back_h - rng.uniform(0.0, 0.06)
    hump = rng.uniform(0.05, 0.12) if shape == "camel" else 0.0
    pad_fr = replace(fr, leg_h=seat_h - 0.05, back_h=top, back_t=bt, depth=0.0, legs="block")
    pad = _back(rng, pad_fr, shape, 2 * xp - 0.01, hump)  # spans z in [-bt, 0]
    tilt = float(np.degrees(np.arctan2(rake, back_h)))
    # turned about the posts' foot line (y = 0), as the posts lean
    pad = pad.translate((0.0, 0.0, bt / 2)).rotate((tilt, 0.0, 0.0)).translate((0.0, 0.0, zb))
    centre.append(pad)
    return union(with_mirrors(side, centre))


def _arc(r0: float, r1: float, a0: float, a1: float, segments: int) -> np.ndarray:
    """Plan (x, z) outline of the ring sector between radii r0 < r1 and angles a0 < a1 (radians
    from +Z towards +X) about the origin; a sector symmetric about X = 0 gets mirrored vertices."""
    if abs(a0 + a1) < 1e-12:
        half = np.linspace(0.0, a1, max(2, segments // 2 + 1))
        a = np.concatenate([-half[::-1], half[1:]])
    else:
        a = np.linspace(a0, a1, max(2, segments + 1))
    outer = np.c_[r1 * np.sin(a), r1 * np.cos(a)]
    inner = np.c_[r0 * np.sin(a[::-1]), r0 * np.cos(a[::-1])]
    return np.vstack([outer, inner])


def _ring(r0: float, r1: float, a0: float, a1: float, y0: float, y1: float, step: float = np.radians(4.0)) -> Manifold:
    """The ring sector of ``_arc`` as a solid over y in [y0, y1]."""
    return prism_y(section(_arc(r0, r1, a0, a1, int(np.ceil((a1 - a0) / step)))), y0, y1)


def make_curved(rng: np.random.Generator) -> Manifold:
    """A curved (crescent) sofa: a ring sector around a centre in front of it, the back on the
    outer rim, wedge-shaped seat and back cushions around the inner one, low arms or open ends."""
    ro = rng.uniform(1.15, 2.0)                        # outer radius (the back's rear)
    fr = _draw_frame(rng, 1.0, arm=str(rng.choice(["square", "none", "none"])),
                     legs=str(rng.choice(["none", "none", "block", "bun"])), high=False)
    d = rng.uniform(0.85, 1.05)
    ri = ro - d
    span = rng.uniform(np.radians(45.0), min(np.radians(100.0), 3.2 / ro))  # half the angle
    arm_a = fr.arm_w / (ro - d / 2) if fr.arm != "none" else 0.0
    inner_a = span - arm_a                             # the seats' half angle
    n = int(np.clip(round(2 * inner_a * (ri + 0.3) / rng.uniform(0.6, 0.8)), 2, 6))
    y0 = _floor(fr) + 0.01
    bt = fr.back_t
    centre = [_ring(ri, ro - 0.01, -span + 0.005, span - 0.005, y0, fr.seat_base + 0.01),
              _ring(ro - bt, ro, -span, span, y0 - 0.005, fr.back_h)]
    if fr.legs == "none":
        centre.append(_ring(ri + 0.04, ro - 0.04, -span + 0.03, span - 0.03, 0.0, y0 + 0.016))
    side = []
    if fr.arm != "none":
        side.append(_ring(ri - 0.01, ro - 0.005, inner_a, span, y0 - 0.005, fr.arm_h))
    gap = rng.uniform(0.006, 0.015)
    edges = np.linspace(-inner_a, inner_a, n + 1)
    t = rng.uniform(0.14, 0.2)                         # back cushions' thickness
    top = fr.back_h + rng.uniform(-0.04, 0.02)
    front = ri - rng.uniform(0.0, 0.03)
    for i in range(n):
        a0, a1 = edges[i] + gap / ri, edges[i + 1] - gap / ri
        if a0 + a1 < -1e-9:
            continue
        seat = _ring(front, ro - bt + 0.02, a0, a1, fr.seat_base - 0.01, fr.seat_h)
        pad = _ring(ro - bt - t, ro - bt + 0.01, a0, a1, fr.seat_h - 0.03, top)
        (centre if abs(a0 + a1) < 1e-9 else side).extend([seat, pad])
    spots = [(r * np.sin(a), r * np.cos(a)) for r in (ri + 0.08, ro - 0.08) for a in (span - 0.06 / r, 0.0)]
    s, c = _legs(rng, fr, [(float(x), float(z)) for x, z in spots])
    # the centre of the ring lies in front of the sofa: move the back of the sofa to z = 0
    return union(with_mirrors(side + s, centre + c)).translate((0.0, 0.0, -ro / 2))


_MAKERS = {"three_seat": make_three_seat, "modern": make_modern, "sectional": make_sectional,
           "two_seat": make_two_seat, "loveseat": make_loveseat, "wood_frame": make_wood_frame,
           "curved": make_curved, "armless": make_armless, "chaise_longue": make_chaise_longue}


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One sofa of ``variant`` (see VARIANTS), in metres, +Y up, seats along X, front towards -Z."""
    return refined_variant(_MAKERS, "sofa", variant, rng, MIN_VERTICES)
