"""Aeroplanes: airliner, fighter, glider, propeller plane and business jet.

Built in metres with the fuselage along Z, the nose at z = 0 (towards -Z), the tail at z = L,
wings spanning X and +Y up. Lifting surfaces are convex hulls of NACA-like aerofoil sections
(one hull per panel, so a wing may kink or bend), bodies are hulls of consecutive elliptical
rings. Wings and tailplanes are built tip to tip; everything else off the centre plane is built at
x > 0 and mirrored. No surface is thinner than about 0.85 % of the model's size (its bounding-box
diagonal), so wing tips and fins survive a 32^3 voxelisation.

Each builder returns ``(centre, side)``: solids that are symmetric themselves, and solids on the
+X side whose mirror images complete the model.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import cos, radians, sin, tan

import numpy as np
import trimesh
from scipy.interpolate import PchipInterpolator

from .mesh_tools import needle_free_mesh
from .parts import Manifold, cylinder_between, ellipsoid, sphere, union, wheel_x

VARIANTS: tuple[str, ...] = ("airliner", "business_jet", "propeller", "twin_prop", "fighter", "biplane", "glider")

_FLOOR = 0.0095  # thinnest surface as a fraction of (span, length): >= 0.83 % of the bounding-box diagonal
_Parts = tuple[list[Manifold], list[Manifold]]


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One watertight, mirror-symmetric aeroplane of ``variant`` drawn from ``rng``."""
    builders = {"airliner": _airliner, "fighter": _fighter, "glider": _glider,
                "propeller": _propeller, "business_jet": _business_jet, "twin_prop": _twin_prop,
                "biplane": _biplane}
    if variant not in builders:
        raise ValueError(f"unknown aeroplane variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    centre, side = builders[variant](rng)
    solid = union(centre + side + [p.mirror((1.0, 0.0, 0.0)) for p in side])
    return needle_free_mesh(solid)


# --------------------------------------------------------------------------- building blocks

def _section(le: np.ndarray, chord: float, thickness: float, normal: np.ndarray, n: int = 14) -> np.ndarray:
    """(2n, 3) points of a symmetric aerofoil from leading edge ``le`` back along +Z."""
    u = (1 - np.cos(np.linspace(0, np.pi, n))) / 2
    half = 5 * thickness * (0.2969 * np.sqrt(u) - 0.126 * u - 0.3516 * u**2 + 0.2843 * u**3 - 0.1015 * u**4)
    chordwise = le + np.outer(u * chord, [0.0, 0.0, 1.0])
    offset = np.outer(half, normal)
    return np.vstack([chordwise + offset, chordwise - offset])


def _fin(base: tuple[float, float, float], chord: float, height: float, sweep: float, taper: float,
         ratio: float, floor: float, cant: float = 0.0) -> Manifold:
    """A vertical (or outward-canted by ``cant`` degrees) surface rising from ``base``."""
    c = radians(cant)
    normal = np.array([cos(c), -sin(c), 0.0])
    root = np.asarray(base, float)
    tip = root + [height * sin(c), height * cos(c), height * tan(radians(sweep))]
    tip_chord = chord * taper
    return Manifold.hull_points(np.vstack([
        _section(root, chord, max(ratio * chord, floor), normal),
        _section(tip, tip_chord, max(ratio * tip_chord, floor), normal)]))


@dataclass(frozen=True)
class _Wing:
    """A straight-tapered wing or tailplane, symmetric about x = 0 (lengths in metres, angles in
    degrees, ``x`` below is the distance from the centre plane).

    ``kink`` (fraction of the semispan, 0 = none) breaks the trailing edge: inboard of it the
    trailing edge sweeps by ``kink_te`` only, as on an airliner's inner wing. ``outer_dihedral``
    (if given) bends the wing at the kink too: polyhedral or gull wings.
    """

    y: float
    z: float
    chord: float
    semispan: float
    sweep: float
    dihedral: float
    taper: float
    ratio: float
    floor: float
    kink: float = 0.0
    kink_te: float = 0.0
    outer_dihedral: float | None = None

    def le(self, x: float) -> float:
        return self.z + x * tan(radians(self.sweep))

    def height(self, x: float) -> float:
        if self.outer_dihedral is None or not self.kink:
            return self.y + x * tan(radians(self.dihedral))
        xk = self.kink * self.semispan
        return (self.y + min(x, xk) * tan(radians(self.dihedral))
                + max(x - xk, 0.0) * tan(radians(self.outer_dihedral)))

    def _knots(self) -> tuple[list[float], list[float]]:
        tip = self.chord * self.taper
        if not self.kink:
            return [0.0, self.semispan], [self.chord, tip]
        xk = self.kink * self.semispan
        te = self.z + self.chord + xk * tan(radians(self.kink_te))
        ck = float(np.clip(te - self.le(xk), min(tip, self.chord), max(tip, self.chord)))
        return [0.0, xk, self.semispan], [self.chord, ck, tip]

    def chord_at(self, x: float) -> float:
        xs, cs = self._knots()
        return float(np.interp(x, xs, cs))

    def thickness(self, x: float) -> float:
        return max(self.ratio * self.chord_at(x) * (1 - 0.3 * x / self.semispan), self.floor)

    def tip(self) -> np.ndarray:
        """Leading edge of the right tip section: (3,)."""
        s = self.semispan
        return np.array([s, self.height(s), self.le(s)])

    def solid(self) -> Manifold:
        """Both halves, tip to tip, as one solid.

        The halves meet in a shared root section on x = 0; that coincidence is resolved in this
        small union rather than in the model's big one, where it can leave a flat sliver behind.
        """
        xs, _ = self._knots()
        right = [_section(np.array([x, self.height(x), self.le(x)]), self.chord_at(x), self.thickness(x),
                          np.array([0.0, 1.0, 0.0])) for x in xs]
        chain = [r * [-1.0, 1.0, 1.0] for r in right[:0:-1]] + right
        return union(Manifold.hull_points(np.vstack([a, b])) for a, b in zip(chain, chain[1:], strict=False))


@dataclass(frozen=True)
class _Body:
    """A fuselage along Z through elliptical stations (z, half-width, bottom, top), (n,) each."""

    z: np.ndarray
    half_width: np.ndarray
    bottom: np.ndarray
    top: np.ndarray

    def at(self, z: float) -> tuple[float, float, float]:
        """(half-width, bottom, top) at ``z``."""
        hw, lo, hi = (float(np.interp(z, self.z, a)) for a in (self.half_width, self.bottom, self.top))
        return hw, lo, hi

    def centre(self, z: float) -> float:
        _, lo, hi = self.at(z)
        return (lo + hi) / 2

    def solid(self, segments: int = 40, refine: int = 3) -> Manifold:
        """The loft, with ``refine - 1`` smooth (monotone cubic) stations between given ones."""
        t = np.linspace(0, 1, refine + 1)[:-1]
        z = np.append((self.z[:-1, None] + np.outer(np.diff(self.z), t)).ravel(), self.z[-1])
        hw, lo, hi = (PchipInterpolator(self.z, a)(z) for a in (self.half_width, self.bottom, self.top))
        return _loft(z, hw, lo, hi, segments)


def _loft(z: np.ndarray, half_width: np.ndarray, bottom: np.ndarray, top: np.ndarray,
          segments: int) -> Manifold:
    """Hulls of consecutive elliptical rings of points (a ring of zero size is a single point).

    Unlike ``parts.loft_x_sections`` (hulls of thin discs) this leaves no sliver faces where a
    ring's rim meets the next segment. ``segments`` must be even for mirror symmetry.
    """
    angle = 2 * np.pi * np.arange(segments) / segments
    rings = []
    for zi, hw, lo, hi in zip(z, half_width, bottom, top, strict=True):
        ry, cy = (hi - lo) / 2, (hi + lo) / 2
        if min(hw, ry) < 1e-6 * (abs(zi) + 1):
            rings.append(np.array([[0.0, cy, zi]]))
        else:
            rings.append(np.column_stack([hw * np.cos(angle), cy + ry * np.sin(angle),
                                          np.full(segments, zi)]))
    return union(Manifold.hull_points(np.vstack([a, b])) for a, b in zip(rings, rings[1:], strict=False))


def _tube(length: float, radius: float, nose: float, tail: float, nose_drop: float, tail_rise: float,
          nose_power: float = 0.5) -> _Body:
    """A round fuselage: a rounded (``nose_power`` 0.5) or pointed (-> 1) nose, a straight barrel
    and a tail cone whose bottom sweeps up to an end ``tail_rise * radius`` above the axis."""
    t = np.array([0.0, 0.03, 0.1, 0.22, 0.38, 0.58, 0.8, 1.0])
    r = radius * np.maximum(2 * t - t**2, 0.0) ** nose_power
    c = -nose_drop * radius * (1 - t) ** 2
    zs, hw, lo, hi = list(t * nose), list(r), list(c - r), list(c + r)
    end_r, end_y = 0.1 * radius, tail_rise * radius
    for s in (0.0, 0.3, 0.55, 0.8, 1.0):
        zs.append(length - tail * (1 - s))
        hw.append(radius + (end_r - radius) * s**1.3)
        hi.append(radius + (end_y + end_r - radius) * s**2)
        lo.append(-radius + (end_y - end_r + radius) * (1 - (1 - s) ** 1.6))
    return _Body(np.array(zs), np.array(hw), np.array(lo), np.array(hi))


def _nacelle(front: tuple[float, float, float], radius: float, length: float) -> Manifold:
    """A jet engine pod starting at ``front`` (its axis point), with an exhaust cone."""
    f = np.array([0.0, 0.06, 0.3, 0.7, 1.0, 1.18]) * length
    r = np.array([0.9, 1.0, 1.02, 0.9, 0.68, 0.25]) * radius
    return _loft(f, r, -r, r, segments=24).translate(tuple(float(v) for v in front))


def _floor(*sizes: float) -> float:
    return _FLOOR * float(np.linalg.norm(sizes))


def _winglet(wing: _Wing, rng: np.random.Generator) -> Manifold:
    # rooted on the tip's mid-plane and inside its chord, so that no edge of the winglet runs
    # along an edge of the wing (that would leave sliver triangles)
    tip = wing.tip()
    chord = wing.chord_at(wing.semispan)
    base = (tip[0], tip[1], tip[2] + 0.08 * chord)
    return _fin(base, 0.82 * chord, chord * rng.uniform(0.9, 1.5), wing.sweep + 10, 0.4, 0.1, wing.floor,
                cant=rng.uniform(5, 20))


def _across_fin(fin_le: float, fin_chord: float, chord: float) -> tuple[float, float]:
    """(leading-edge z, chord) of a tailplane crossing a fin section: it overhangs the fin's
    leading and trailing edges, so their edges never coincide."""
    chord = max(chord, 1.3 * fin_chord)
    return fin_le - 0.12 * fin_chord, chord


def _strut(p0: tuple[float, float, float], wing: _Wing, x: float, chord_at: float, floor: float) -> Manifold:
    """A lift strut from ``p0`` up into the wing's underside at ``x``."""
    top = (x, wing.height(x) - 0.2 * wing.thickness(x), wing.le(x) + chord_at * wing.chord_at(x))
    return cylinder_between(p0, top, max(0.6 * floor, 0.04), segments=10)


# --------------------------------------------------------------------------- jets

def _airliner(rng: np.random.Generator) -> _Parts:
    length = rng.uniform(35, 70)
    radius = length * rng.uniform(0.045, 0.06)
    high = rng.random() < 0.25  # a high-wing T-tail transport (BAe 146, An-72 style)
    engines = 4 if high or rng.random() < 0.4 else 2
    body = _tube(length, radius, radius * rng.uniform(1.6, 2.2), radius * rng.uniform(2.8, 3.6),
                 0.25, rng.uniform(0.35, 0.6))
    semispan = length * rng.uniform(0.45, 0.57)
    floor = _floor(2 * semispan, length)
    wing = _Wing(y=radius * (0.72 if high else -0.6), z=length * rng.uniform(0.33, 0.42),
                 chord=length * rng.uniform(0.14, 0.2), semispan=semispan,
                 sweep=rng.uniform(15, 24) if high else rng.uniform(25, 36),
                 dihedral=rng.uniform(-4, -1) if high else rng.uniform(4, 7),
                 taper=rng.uniform(0.22, 0.35), ratio=0.13, floor=floor,
                 kink=0.0 if high else rng.uniform(0.3, 0.38), kink_te=rng.uniform(0, 6))
    centre, side = [body.solid(), wing.solid()], []
    if not high and engines == 4 and rng.random() < 0.5:  # a 747-like upper deck
        z0, z1 = radius * 1.2, length * rng.uniform(0.22, 0.32)
        _, _, top = body.at(z1)
        centre.append(_loft(np.array([z0, z0 + 0.35 * (z1 - z0), z1, z1 + 2 * radius]),
                            np.array([0.2, 0.6, 0.65, 0.2]) * radius, np.zeros(4),
                            np.array([1.05, 1.3, 1.3, 0.95]) * top, segments=24))
    if engines == 2:
        fractions = [rng.uniform(0.3, 0.38)]
        nacelle_r = radius * rng.uniform(0.4, 0.55)
    else:
        fractions = [rng.uniform(0.26, 0.32), rng.uniform(0.55, 0.65)]
        nacelle_r = radius * rng.uniform(0.28, 0.38)
    nacelle_len = nacelle_r * rng.uniform(3.2, 4.2)
    for f in fractions:
        side += _underwing_engine(wing, f * semispan, nacelle_r, nacelle_len)
    if not high and rng.random() < 0.5:
        side.append(_winglet(wing, rng))
    centre += _tail(rng, body, length, radius, floor, t_tail=high)
    return centre, side


def _underwing_engine(wing: _Wing, x: float, radius: float, length: float) -> list[Manifold]:
    under = wing.height(x) - wing.thickness(x) / 2
    front = (x, under - 0.35 * radius - radius, wing.le(x) - 0.55 * length)
    pylon = _fin((x, front[1] + 0.6 * radius, front[2] + 0.2 * length), 0.75 * length,
                 under + 0.4 * wing.thickness(x) - front[1] - 0.6 * radius, 0.0, 1.0, 0.12, wing.floor)
    return [_nacelle(front, radius, length), pylon]


@dataclass(frozen=True)
class _TailRanges:
    """The uniform ranges a tail is drawn from (``_tail``): the fin, then the tailplane on top of the
    fin (``t_*``) or on the tail cone (``low_*``); ``t_dihedral`` None: flat, no draw."""

    chord: tuple[float, float]
    height: tuple[float, float]
    taper_t: tuple[float, float]
    taper_low: tuple[float, float]
    sweep: tuple[float, float]
    t_chord: tuple[float, float]  # the tailplane's root chord over the fin's tip chord
    t_sweep: tuple[float, float]
    t_dihedral: tuple[float, float] | None
    t_taper: tuple[float, float]
    low_chord: tuple[float, float]
    low_semispan: tuple[float, float]
    low_sweep: tuple[float, float]
    low_dihedral: tuple[float, float]
    low_taper: tuple[float, float]
    fillet: bool = False  # a dorsal fillet ahead of the fin, half the time


_JET_TAIL = _TailRanges(chord=(0.13, 0.19), height=(0.12, 0.17), taper_t=(0.55, 0.75), taper_low=(0.32, 0.45),
                        sweep=(35, 50), t_chord=(1.3, 1.5), t_sweep=(25, 35), t_dihedral=(-3, 2), t_taper=(0.45, 0.6),
                        low_chord=(0.09, 0.12), low_semispan=(0.15, 0.2), low_sweep=(30, 38), low_dihedral=(4, 8),
                        low_taper=(0.3, 0.4))
#: propliners: an unswept tailplane
_PROP_TAIL = _TailRanges(chord=(0.14, 0.19), height=(0.12, 0.16), taper_t=(0.4, 0.55), taper_low=(0.4, 0.6),
                         sweep=(28, 45), t_chord=(1.2, 1.5), t_sweep=(5, 15), t_dihedral=None, t_taper=(0.5, 0.7),
                         low_chord=(0.08, 0.11), low_semispan=(0.16, 0.23), low_sweep=(3, 12), low_dihedral=(0, 8),
                         low_taper=(0.5, 0.75), fillet=True)


def _tail(rng: np.random.Generator, body: _Body, length: float, radius: float, floor: float, t_tail: bool,
          r: _TailRanges = _JET_TAIL) -> list[Manifold]:
    """Fin plus tailplane, either on the tail cone (conventional) or on top of the fin (T-tail)."""
    chord = length * rng.uniform(*r.chord)
    height = length * rng.uniform(*r.height)
    taper = rng.uniform(*r.taper_t) if t_tail else rng.uniform(*r.taper_low)
    sweep = rng.uniform(*r.sweep)
    z0 = length - chord - 0.01 * length
    base_y = min(body.at(z)[2] for z in np.linspace(z0, z0 + chord, 6)) - 0.15 * radius
    parts = [_fin((0.0, base_y, z0), chord, height, sweep, taper, 0.12, floor)]
    if r.fillet and rng.random() < 0.5:
        parts.append(_fin((0.0, base_y, z0 - 0.08 * length), chord + 0.08 * length, 0.03 * length, 70, 0.6, 0.1,
                          floor))
    tip_chord = chord * taper
    if t_tail:
        # the fin's tip face lies on the tailplane's mid-plane: a clean crossing, no sliver
        stab_z, stab_chord = _across_fin(z0 + height * tan(radians(sweep)), tip_chord,
                                         tip_chord * rng.uniform(*r.t_chord))
        stab = _Wing(y=base_y + height, z=stab_z, chord=stab_chord, semispan=length * rng.uniform(0.13, 0.17),
                     sweep=rng.uniform(*r.t_sweep), dihedral=rng.uniform(*r.t_dihedral) if r.t_dihedral else 0.0,
                     taper=rng.uniform(*r.t_taper), ratio=0.11, floor=floor)
    else:
        stab_chord = length * rng.uniform(*r.low_chord)
        stab_z = length - stab_chord - 0.03 * length
        stab = _Wing(y=body.centre(stab_z + 0.3 * stab_chord), z=stab_z, chord=stab_chord,
                     semispan=length * rng.uniform(*r.low_semispan), sweep=rng.uniform(*r.low_sweep),
                     dihedral=rng.uniform(*r.low_dihedral), taper=rng.uniform(*r.low_taper), ratio=0.11, floor=floor)
    return parts + [stab.solid()]


def _business_jet(rng: np.random.Generator) -> _Parts:
    """Rear-engined jets: business jets and (``regional``) the longer, slimmer DC-9 / Fokker 100 /
    CRJ / 727 airliners with their engines on the tail cone and a T-tail."""
    regional = rng.random() < 0.4
    length = rng.uniform(27, 45) if regional else rng.uniform(15, 26)
    radius = length * (rng.uniform(0.04, 0.05) if regional else rng.uniform(0.048, 0.065))
    body = _tube(length, radius, radius * rng.uniform(2.3, 3.0), radius * rng.uniform(3.0, 4.0),
                 0.3, rng.uniform(0.3, 0.5), nose_power=rng.uniform(0.6, 0.75))
    semispan = length * (rng.uniform(0.35, 0.43) if regional else rng.uniform(0.4, 0.52))
    floor = _floor(2 * semispan, length)
    wing = _Wing(y=-0.55 * radius, z=length * rng.uniform(0.36, 0.44),
                 chord=length * (rng.uniform(0.11, 0.15) if regional else rng.uniform(0.13, 0.17)),
                 semispan=semispan, sweep=rng.uniform(24, 35) if regional else rng.uniform(16, 33),
                 dihedral=rng.uniform(2.5, 5), taper=rng.uniform(0.3, 0.45), ratio=0.12, floor=floor)
    centre, side = [body.solid(), wing.solid()], []
    if rng.random() < 0.6:
        side.append(_winglet(wing, rng))
    # engines on pylons off the rear fuselage, between the wing's trailing edge and the tail
    nacelle_r = radius * rng.uniform(0.42, 0.52)
    nacelle_len = nacelle_r * rng.uniform(3.8, 4.8)
    z_front = max(wing.z + wing.chord + 0.05 * length, length * 0.6)
    x = radius * rng.uniform(0.95, 1.1) + nacelle_r
    y = body.centre(z_front) + radius * rng.uniform(0.2, 0.45)
    side.append(_nacelle((x, y, z_front), nacelle_r, nacelle_len))
    centre.append(_Wing(y=y, z=z_front + 0.25 * nacelle_len, chord=0.45 * nacelle_len, semispan=x, sweep=0.0,
                        dihedral=0.0, taper=1.0, ratio=0.12, floor=floor).solid())
    if rng.random() < 0.3:  # a third engine on the tail cone (Falcon 900 style)
        _, _, top = body.at(z_front + 0.5 * nacelle_len)
        centre.append(_nacelle((0.0, top - 0.1 * nacelle_r, z_front), nacelle_r * 0.95, nacelle_len))
    # T-tails (Learjet, Gulfstream, CRJ, DC-9) or a tailplane on the cone (Citations)
    centre += _tail(rng, body, length, radius, floor, t_tail=rng.random() < (0.9 if regional else 0.6))
    return centre, side


def _fighter_body(rng: np.random.Generator, length: float, hw: float, h: float) -> _Body:
    """Pointed ogive nose, a body that widens at the intakes and wing roots, flat tail."""
    nose = length * rng.uniform(0.26, 0.34)
    t = np.array([0.0, 0.05, 0.15, 0.3, 0.5, 0.75, 1.0])
    grow = (2 * t - t**2) ** 0.85
    zs = np.concatenate([t * nose, length * np.array([0.45, 0.62, 0.85, 1.0])])
    half = np.concatenate([grow * hw * 0.75, hw * np.array([0.95, 1.15, 1.1, 0.95])])
    centre_y = np.concatenate([-0.25 * h * (1 - t) ** 2, np.zeros(4)])
    half_h = np.concatenate([grow * h * 0.85, h * np.array([1.0, 1.0, 0.9, 0.75])])
    return _Body(zs, half, centre_y - half_h, centre_y + half_h)


def _fighter(rng: np.random.Generator) -> _Parts:
    length = rng.uniform(15, 22)
    delta = rng.random() < 0.5
    twin_fins = rng.random() < (0.55 if delta else 0.8)
    h = length * rng.uniform(0.04, 0.05)  # half-height of the fuselage
    hw = length * rng.uniform(0.045, 0.06)
    body = _fighter_body(rng, length, hw, h)
    semispan = length * rng.uniform(0.25, 0.33)
    floor = _floor(2 * semispan, length)
    if delta:
        sweep, taper, te = rng.uniform(50, 62), rng.uniform(0.04, 0.14), rng.uniform(-4, 0)
        chord = semispan * (tan(radians(sweep)) - tan(radians(te))) / (1 - taper)
        z_wing = length * 0.97 - chord
    else:
        sweep, taper = rng.uniform(35, 48), rng.uniform(0.22, 0.38)
        chord = length * rng.uniform(0.24, 0.3)
        z_wing = length * rng.uniform(0.42, 0.48)
    wing = _Wing(y=-0.2 * h, z=z_wing, chord=chord, semispan=semispan, sweep=sweep,
                 dihedral=rng.uniform(-4, 0), taper=taper, ratio=0.05, floor=floor)
    canopy_z = length * rng.uniform(0.2, 0.27)
    _, _, canopy_top = body.at(canopy_z)
    canopy = ellipsoid((0.0, canopy_top - 0.15 * h, canopy_z),
                       (0.55 * hw, 0.75 * h, length * rng.uniform(0.07, 0.1)), segments=24)
    centre, side = [body.solid(), wing.solid(), canopy], [_intake(body, length, hw, h, rng)]
    nozzle_r = hw * (0.45 if twin_fins else 0.7)
    nozzle_x = 0.5 * hw if twin_fins else 0.0
    nozzle = cylinder_between((nozzle_x, 0.0, length * 0.96), (nozzle_x, 0.0, length * 1.02), nozzle_r,
                              nozzle_r * 0.85, segments=20)
    (side if twin_fins else centre).append(nozzle)
    fin_chord = length * (rng.uniform(0.15, 0.2) if twin_fins else rng.uniform(0.2, 0.26))
    fin_height = length * (rng.uniform(0.14, 0.19) if twin_fins else rng.uniform(0.17, 0.22))
    fin_z = length * 0.97 - fin_chord
    _, _, top = body.at(fin_z + fin_chord)
    if twin_fins:
        side.append(_fin((0.55 * hw, top - 0.15 * h, fin_z), fin_chord, fin_height, rng.uniform(35, 50),
                         rng.uniform(0.3, 0.45), 0.05, floor, cant=rng.uniform(8, 25)))
    else:
        centre.append(_fin((0.0, top - 0.2 * h, fin_z), fin_chord, fin_height, rng.uniform(45, 58),
                           rng.uniform(0.25, 0.4), 0.05, floor))
    if not delta:
        stab_chord = length * rng.uniform(0.12, 0.15)
        centre.append(_Wing(y=-0.1 * h, z=length * 1.0 - stab_chord, chord=stab_chord,
                            semispan=length * rng.uniform(0.17, 0.21), sweep=rng.uniform(38, 50),
                            dihedral=rng.uniform(-5, 0), taper=rng.uniform(0.25, 0.4), ratio=0.05,
                            floor=floor).solid())
        if rng.random() < 0.5:  # leading-edge root extension
            centre.append(_Wing(y=-0.2 * h, z=z_wing - length * 0.15, chord=length * 0.15 + chord * 0.5,
                                semispan=hw * 1.4, sweep=75, dihedral=0, taper=0.3, ratio=0.03,
                                floor=floor).solid())
    elif rng.random() < 0.6:  # canards
        canard_chord = length * rng.uniform(0.08, 0.11)
        centre.append(_Wing(y=0.45 * h, z=z_wing - canard_chord * rng.uniform(0.6, 1.2), chord=canard_chord,
                            semispan=length * rng.uniform(0.12, 0.16), sweep=rng.uniform(40, 55),
                            dihedral=rng.uniform(0, 8), taper=0.35, ratio=0.05, floor=floor).solid())
    if rng.random() < 0.5:  # wing-tip missiles on their rails
        tip = wing.tip()
        r = max(0.55 * floor, 0.08)
        side.append(cylinder_between((tip[0], tip[1], tip[2] - 0.8), (tip[0], tip[1], tip[2] + 2.2), r,
                                     segments=12))
        side.append(sphere((tip[0], tip[1], tip[2] - 0.8), r, segments=12))
    return centre, side


def _intake(body: _Body, length: float, hw: float, h: float, rng: np.random.Generator) -> Manifold:
    """A side air intake: a box-section duct faired back into the fuselage."""
    z0 = length * rng.uniform(0.3, 0.36)
    depth = h * rng.uniform(0.9, 1.3)
    width = hw * rng.uniform(0.45, 0.6)
    half_at, _, _ = body.at(z0)
    y = -0.25 * h
    front = Manifold.cube((width, depth, 0.05), center=True).translate((half_at + width * 0.35, y, z0))
    back = Manifold.cube((half_at + width, depth * 0.9, 0.05), center=True).translate(
        ((half_at + width) / 2, y, length * 0.62))
    return Manifold.batch_hull([front, back])


# --------------------------------------------------------------------------- light aircraft

#: glider classes: ranges of (length, semispan, root chord, taper), in metres
_GLIDERS = {
    "standard": ((6.3, 7.2), (7.3, 9.0), (0.85, 1.0), (0.38, 0.45)),
    "open": ((6.8, 9.2), (10.0, 14.0), (0.9, 1.1), (0.3, 0.38)),
    "two_seat": ((8.2, 9.2), (8.5, 10.0), (0.95, 1.15), (0.4, 0.5)),
    "vintage": ((6.0, 7.2), (6.0, 7.2), (1.3, 1.6), (0.5, 0.7)),
}
#: the wing shapes each class picks from
_GLIDER_WINGS = {"standard": ["straight", "polyhedral"], "open": ["polyhedral", "polyhedral", "straight"],
                 "two_seat": ["straight", "straight", "polyhedral"], "vintage": ["gull", "braced"]}


def _glider(rng: np.random.Generator) -> _Parts:
    kind = str(rng.choice(list(_GLIDERS)))
    length, semispan, chord, taper = (rng.uniform(*r) for r in _GLIDERS[kind])
    k = length / 7.5
    pod = rng.uniform(0.85, 1.15) * (1.2 if kind == "vintage" else 1.0)
    boom = rng.uniform(0.8, 1.3)
    zs = np.array([0.0, 0.15, 0.6, 1.3, 2.2, 3.0, 3.9]) * k
    zs = np.append(zs, [length - 0.4 * k, length])
    hw = np.array([0.0, 0.2, 0.3, 0.33, 0.33, 0.25, 0.13 * boom, 0.09 * boom, 0.07 * boom]) * k * pod
    lo = np.array([-0.05, -0.22, -0.38, -0.42, -0.4, -0.25, -0.05, 0.0, 0.02]) * k * pod
    hi = np.array([-0.04, 0.1, 0.22, 0.3, 0.35, 0.3, 0.22, 0.18, 0.16]) * k * pod
    body = _Body(zs, hw, lo, hi)
    floor = _floor(2 * semispan, length)
    z_wing = 2.0 * k
    _, bottom, top = body.at(z_wing + 0.3 * chord)
    shape = str(rng.choice(_GLIDER_WINGS[kind]))
    outer: float | None = None
    if shape == "gull":
        inner, outer, kink = rng.uniform(8, 14), rng.uniform(0, 2), rng.uniform(0.25, 0.35)
    elif shape == "polyhedral":
        inner, outer, kink = rng.uniform(0, 2.5), rng.uniform(3, 12), rng.uniform(0.45, 0.7)
    else:
        inner, kink = rng.uniform(1, 6) if shape == "straight" else rng.uniform(1, 3), rng.uniform(0.45, 0.65)
    wing = _Wing(y=top - 0.05 * k, z=z_wing, chord=chord, semispan=semispan,
                 sweep=-rng.uniform(2, 5) if kind == "two_seat" else rng.uniform(-1, 1.5),
                 dihedral=inner, taper=taper, ratio=0.14, floor=floor, kink=kink,
                 kink_te=-rng.uniform(2, 5), outer_dihedral=outer)
    canopy_z = (1.45 if kind == "two_seat" else 1.25) * k
    _, _, canopy_top = body.at(canopy_z)
    canopy_len = (1.35 if kind == "two_seat" else 0.95) * k
    centre = [body.solid(), wing.solid(),
              ellipsoid((0.0, canopy_top - 0.06 * k, canopy_z), (0.26 * k * pod, 0.26 * k, canopy_len),
                        segments=24)]
    side = []
    if shape == "braced":
        side.append(_strut((0.2 * k, bottom + 0.1 * k, z_wing + 0.3 * chord), wing, 0.4 * semispan, 0.3,
                           floor))
    if rng.random() < {"standard": 0.6, "open": 0.7, "two_seat": 0.3, "vintage": 0.0}[kind]:
        side.append(_winglet(wing, rng))
    if rng.random() < 0.7:  # monowheel under the pod
        _, wheel_top, _ = body.at(1.9 * k)
        centre.append(wheel_x((0.0, wheel_top - 0.02, 1.9 * k), 0.18 * k, max(0.1 * k, floor), segments=24))
    tail = str(rng.choice(["T", "low"]) if kind == "vintage" else rng.choice(["T", "T", "T", "cross"]))
    centre += _glider_tail(rng, body, length, k, floor, tail)
    return centre, side


def _glider_tail(rng: np.random.Generator, body: _Body, length: float, k: float, floor: float,
                 tail: str) -> list[Manifold]:
    """Fin plus a tailplane on top of it ("T"), across it ("cross") or on the boom ("low")."""
    fin_chord = rng.uniform(0.85, 1.1) * k
    fin_z = length - fin_chord * 0.95
    _, _, tail_top = body.at(length - fin_chord)
    fin_height = rng.uniform(1.0, 1.35) * k
    fin_sweep = rng.uniform(12, 30)
    fin_taper = rng.uniform(0.55, 0.7)
    base = tail_top - 0.05 * k
    fin = _fin((0.0, base, fin_z), fin_chord, fin_height, fin_sweep, fin_taper, 0.12, floor)
    stab_chord = fin_chord * fin_taper * rng.uniform(0.9, 1.1)
    if tail != "low":
        at = 1.0 if tail == "T" else rng.uniform(0.4, 0.6)
        y = base + at * fin_height
        z, stab_chord = _across_fin(fin_z + at * fin_height * tan(radians(fin_sweep)),
                                    fin_chord * (1 - (1 - fin_taper) * at), stab_chord)
    else:
        z = length - stab_chord - 0.05 * k
        y = body.centre(z + 0.3 * stab_chord)
    stab = _Wing(y=y, z=z, chord=stab_chord, semispan=rng.uniform(1.2, 1.6) * k, sweep=rng.uniform(3, 10),
                 dihedral=0.0, taper=rng.uniform(0.55, 0.7), ratio=0.1, floor=floor)
    return [fin, stab.solid()]


def _propeller(rng: np.random.Generator) -> _Parts:
    length = rng.uniform(7.0, 10.0)
    k = length / 8.3
    high = rng.random() < 0.5
    cabin = rng.uniform(0.9, 1.15)
    zs = np.array([0.0, 0.5, 1.4, 2.2, 3.4, 5.0]) * k
    zs = np.append(zs, [length - 0.25 * k, length])
    hw = np.array([0.42, 0.52, 0.56, 0.6, 0.58, 0.35, 0.14, 0.08]) * k * cabin
    lo = np.array([-0.35, -0.45, -0.55, -0.58, -0.55, -0.22, 0.08, 0.15]) * k
    hi = np.array([0.32, 0.4, 0.5, 0.95, 0.9, 0.65, 0.45, 0.4]) * k * cabin
    body = _Body(zs, hw, lo, hi)
    semispan = rng.uniform(4.8, 5.9) * k
    floor = _floor(2 * semispan, length)
    chord = rng.uniform(1.35, 1.65) * k
    z_wing = rng.uniform(1.9, 2.2) * k
    _, bottom, top = body.at(z_wing + 0.5 * chord)
    rectangular = rng.random() < 0.5
    wing = _Wing(y=top - 0.02 * k if high else bottom + 0.12 * k, z=z_wing, chord=chord, semispan=semispan,
                 sweep=0.0 if rectangular else rng.uniform(1, 4),
                 dihedral=rng.uniform(1, 2.5) if high else rng.uniform(4, 7),
                 taper=1.0 if rectangular else rng.uniform(0.55, 0.75), ratio=0.13, floor=floor,
                 kink=0.0 if rectangular else rng.uniform(0.35, 0.5), kink_te=rng.uniform(-1, 1))
    centre = [body.solid(), wing.solid()] + _nose_propeller(rng, k, floor)
    side = []
    if high:  # lift struts from the lower fuselage to mid-wing
        side.append(_strut((0.4 * k, bottom + 0.2 * k, z_wing + 0.35 * chord), wing,
                           semispan * rng.uniform(0.45, 0.55), 0.3, floor))
    elif rng.random() < 0.6:  # a bubble canopy instead of a cabin roof
        _, _, roof = body.at(2.8 * k)
        centre.append(ellipsoid((0.0, roof - 0.1 * k, 2.8 * k), (0.5 * k, 0.45 * k, 1.2 * k), segments=24))
    gear = "retracted" if not high and rng.random() < 0.35 else ("spats" if rng.random() < 0.5 else "fixed")
    pitch = 0.0
    if gear != "retracted" and rng.random() < 0.35:  # a tail-dragger (Cub, Citabria, warbirds)
        (c, s), pitch = _tail_dragger(rng, body, k, z_wing - 0.1 * chord, length, floor)
        centre += c
        side += s
    elif gear != "retracted":
        c, s = _tricycle_gear(body, k, z_wing + 0.8 * chord, gear == "spats", floor)
        centre += c
        side += s
    centre += _light_tail(rng, body, length, k, floor, t_tail=rng.random() < 0.2)
    return _pitched((centre, side), pitch) if pitch else (centre, side)


def _tail_dragger(rng: np.random.Generator, body: _Body, k: float, z_main: float, length: float,
                  floor: float) -> tuple[_Parts, float]:
    """Two main wheels ahead of the wing and a tail wheel; and the nose-up angle (degrees) at
    which the model stands on them."""
    _, bottom, _ = body.at(z_main)
    wheel_r = rng.uniform(0.24, 0.3) * k
    leg_r = max(0.045 * k, 0.6 * floor)
    hub = (rng.uniform(0.9, 1.2) * k, bottom - rng.uniform(0.45, 0.6) * k, z_main)
    side = _leg_and_wheel((0.3 * k, bottom + 0.1 * k, z_main), hub, wheel_r, max(0.13 * k, floor), leg_r)
    pitch = rng.uniform(8, 12)
    z_tail = length - 0.4 * k
    tail_r = 0.09 * k
    tail_hub = (0.0, hub[1] - wheel_r + (z_tail - z_main) * tan(radians(pitch)) + tail_r, z_tail)
    _, tail_bottom, _ = body.at(z_tail)
    centre = _leg_and_wheel((0.0, tail_bottom + 0.1 * k, z_tail - 0.15 * k), tail_hub, tail_r,
                            max(0.06 * k, floor), leg_r)
    return (centre, side), pitch


def _nose_propeller(rng: np.random.Generator, k: float, floor: float) -> list[Manifold]:
    """Spinner and 2-4 flat blades in a plane z = const, one blade pointing up, so that the set is
    mirror-symmetric (blades with pitch would not be)."""
    spinner = ellipsoid((0.0, 0.0, 0.0), (0.2 * k, 0.2 * k, 0.35 * k), segments=20)
    blades = int(rng.integers(2, 5))
    radius = rng.uniform(0.85, 1.0) * k
    width = rng.uniform(0.14, 0.2) * k
    thickness = max(0.05 * k, floor)
    planform = ((0.1 * k, 0.5 * width), (0.35 * radius, width), (0.8 * radius, 0.9 * width),
                (radius, 0.3 * width))
    parts = [spinner]
    for i in range(blades):
        a = radians(90 + 360 * i / blades)
        along, across = np.array([cos(a), sin(a), 0.0]), np.array([-sin(a), cos(a), 0.0])
        pts = [r * along + s * w * across + [0.0, 0.0, -0.12 * k + dz]
               for r, w in planform for s in (-0.5, 0.5) for dz in (-thickness / 2, thickness / 2)]
        parts.append(Manifold.hull_points(np.array(pts)))
    return parts


def _tricycle_gear(body: _Body, k: float, z_main: float, spats: bool, floor: float) -> _Parts:
    """Nose wheel under the cowling and two main wheels, all standing on one ground plane."""
    _, nose_bottom, _ = body.at(0.5 * k)
    _, main_bottom, _ = body.at(z_main)
    wheel_r = 0.22 * k
    ground = min(nose_bottom, main_bottom) - 0.55 * k
    leg_r = max(0.045 * k, 0.6 * floor)
    nose_hub = (0.0, ground + wheel_r * 0.85, 0.55 * k)
    main_hub = (1.2 * k, ground + wheel_r, z_main)
    centre = [cylinder_between((0.0, nose_bottom + 0.1 * k, 0.5 * k), nose_hub, leg_r, segments=10),
              wheel_x(nose_hub, wheel_r * 0.85, 0.12 * k, segments=24)]
    side = [cylinder_between((0.3 * k, main_bottom + 0.1 * k, z_main), main_hub, leg_r, segments=10),
            wheel_x(main_hub, wheel_r, 0.14 * k, segments=24)]
    if spats:
        centre.append(ellipsoid(nose_hub, (0.1 * k, wheel_r * 1.05, wheel_r * 1.7), segments=16))
        side.append(ellipsoid(main_hub, (0.11 * k, wheel_r * 1.15, wheel_r * 1.9), segments=16))
    return centre, side


def _light_tail(rng: np.random.Generator, body: _Body, length: float, k: float, floor: float,
                t_tail: bool) -> list[Manifold]:
    fin_chord = rng.uniform(1.1, 1.5) * k
    fin_height = rng.uniform(1.2, 1.5) * k
    fin_sweep = rng.uniform(25, 45)
    fin_taper = rng.uniform(0.45, 0.65)
    fin_z = length - fin_chord
    _, _, top = body.at(fin_z + fin_chord)
    base = top - 0.08 * k
    parts = [_fin((0.0, base, fin_z), fin_chord, fin_height, fin_sweep, fin_taper, 0.12, floor)]
    if rng.random() < 0.5:  # dorsal fillet running forward from the fin
        parts.append(_fin((0.0, base, fin_z - 1.0 * k), fin_chord + 1.0 * k, 0.3 * k, 70, 0.6, 0.1, floor))
    stab_chord = rng.uniform(0.75, 0.95) * k
    if t_tail:
        y = base + fin_height
        z, stab_chord = _across_fin(fin_z + fin_height * tan(radians(fin_sweep)), fin_chord * fin_taper,
                                    stab_chord)
    else:
        z = length - stab_chord - 0.05 * k
        y = body.centre(z + 0.3 * stab_chord)
    stab = _Wing(y=y, z=z, chord=stab_chord, semispan=rng.uniform(1.5, 1.9) * k, sweep=rng.uniform(0, 8),
                 dihedral=rng.uniform(0, 3), taper=rng.uniform(0.6, 0.85), ratio=0.1, floor=floor)
    return parts + [stab.solid()]


def _pitched(parts: _Parts, degrees: float) -> _Parts:
    """Tilt the whole model nose-up by ``degrees`` about X: a tail-dragger standing on its wheels.
    A rotation about X keeps the mirror symmetry, so the side parts stay side parts."""
    centre, side = parts
    return [p.rotate((degrees, 0.0, 0.0)) for p in centre], [p.rotate((degrees, 0.0, 0.0)) for p in side]


def _propeller_at(rng: np.random.Generator, hub: tuple[float, float, float], radius: float,
                  floor: float) -> list[Manifold]:
    """Spinner and flat blades of ``radius`` turning about the Z axis through ``hub``."""
    return [p.translate(hub) for p in _nose_propeller(rng, radius / 0.92, floor)]


def _leg_and_wheel(top: tuple[float, float, float], hub: tuple[float, float, float], wheel_r: float,
                   width: float, leg_r: float) -> list[Manifold]:
    """A gear leg from ``top`` (inside the airframe) down to a wheel on an X axle at ``hub``."""
    return [cylinder_between(top, hub, leg_r, segments=10), wheel_x(hub, wheel_r, width, segments=24)]


# --------------------------------------------------------------------------- twin-engined propliners

#: twin classes: ranges of (length in metres, fuselage radius, semispan, root chord as fractions
#: of the length), leading-edge sweep and taper
_TWINS = {
    # Cessna 310 / Beech Baron / King Air: low wing, engines just outboard of the cabin
    "light": ((9.0, 13.0), (0.052, 0.065), (0.5, 0.62), (0.13, 0.17), (0.0, 4.0), (0.55, 0.8)),
    # ATR / Dash 8 / Twin Otter / C-130: high wing over a long slim cabin, nacelles slung under it
    "commuter": ((15.0, 30.0), (0.045, 0.06), (0.45, 0.6), (0.085, 0.12), (0.0, 4.0), (0.45, 0.65)),
    # DC-3 / Li-2 / Il-14: low wing with a swept leading edge, radial engines, tail wheel
    "classic": ((17.0, 24.0), (0.058, 0.07), (0.66, 0.8), (0.19, 0.24), (9.0, 16.0), (0.3, 0.45)),
}


def _twin_prop(rng: np.random.Generator) -> _Parts:
    kind = str(rng.choice(["light", "commuter", "classic"], p=[0.4, 0.35, 0.25]))
    (length, radius, semispan, chord), sweep, taper = (
        [rng.uniform(*r) for r in _TWINS[kind][:4]], rng.uniform(*_TWINS[kind][4]), rng.uniform(*_TWINS[kind][5]))
    radius, semispan, chord = radius * length, semispan * length, chord * length
    high = kind == "commuter"
    if kind == "light":
        body = _tube(length, radius, radius * rng.uniform(2.4, 3.4), radius * rng.uniform(4.0, 5.0), 0.3,
                     rng.uniform(0.3, 0.6), nose_power=rng.uniform(0.6, 0.8))
    elif kind == "commuter":
        body = _tube(length, radius, radius * rng.uniform(1.7, 2.4), radius * rng.uniform(3.4, 4.4), 0.3,
                     rng.uniform(0.5, 0.9), nose_power=rng.uniform(0.5, 0.65))
    else:
        body = _tube(length, radius, radius * rng.uniform(1.6, 2.2), radius * rng.uniform(3.8, 4.6), 0.25,
                     rng.uniform(0.3, 0.5))
    floor = _floor(2 * semispan, length)
    wing = _Wing(y=radius * (0.72 if high else -0.55), z=length * rng.uniform(0.3, 0.38), chord=chord,
                 semispan=semispan, sweep=sweep, dihedral=rng.uniform(0, 2.5) if high else rng.uniform(4, 7),
                 taper=taper, ratio=0.14, floor=floor)
    centre, side = [body.solid(), wing.solid()], []
    nacelle_r = length * {"light": rng.uniform(0.036, 0.046), "commuter": rng.uniform(0.03, 0.04),
                          "classic": rng.uniform(0.04, 0.05)}[kind]
    prop_r = length * {"light": rng.uniform(0.085, 0.1), "commuter": rng.uniform(0.06, 0.075),
                       "classic": rng.uniform(0.075, 0.09)}[kind]
    four = high and rng.random() < 0.25  # a four-engined transport (C-130, Dash 7)
    xs = [max(radius + 1.1 * prop_r, semispan * rng.uniform(0.24, 0.32))]
    if four:
        xs.append(xs[0] + 2.2 * prop_r)
    for x in xs:
        side += _prop_nacelle(rng, wing, x, nacelle_r, prop_r, length, high, floor)
    if kind == "light" and rng.random() < 0.4:  # tip tanks
        tip, tip_chord = wing.tip(), wing.chord_at(wing.semispan)
        side.append(ellipsoid((tip[0], tip[1], tip[2] + 0.4 * tip_chord),
                              (0.026 * length, 0.026 * length, rng.uniform(0.09, 0.12) * length), segments=20))
    centre += _tail(rng, body, length, radius, floor, high and rng.random() < 0.6, _PROP_TAIL)
    leg_r = max(0.6 * floor, 0.006 * length)
    if kind == "classic":  # main wheels under the nacelles, a tail wheel, standing nose-up
        wheel_r = length * rng.uniform(0.032, 0.04)
        x, z_main = xs[0], wing.le(xs[0]) + 0.15 * wing.chord_at(xs[0])
        hub_y = wing.height(x) - 1.1 * nacelle_r - 0.9 * wheel_r
        side += _leg_and_wheel((x, wing.height(x) - 0.5 * nacelle_r, z_main), (x, hub_y, z_main), wheel_r,
                               0.4 * wheel_r, 2 * leg_r)
        pitch = rng.uniform(7, 11)
        z_tail = length - 0.1 * length
        tail_r = 0.4 * wheel_r
        tail_hub = hub_y - wheel_r + (z_tail - z_main) * tan(radians(pitch)) + tail_r
        _, bottom, _ = body.at(z_tail)
        centre += _leg_and_wheel((0.0, bottom + 0.3 * radius, z_tail - 0.02 * length), (0.0, tail_hub, z_tail),
                                 tail_r, 0.5 * tail_r, leg_r)
        return _pitched((centre, side), pitch)
    if rng.random() < 0.8:  # tricycle gear down: mains under the nacelles (light) or the cabin
        wheel_r = length * (rng.uniform(0.028, 0.034) if kind == "light" else rng.uniform(0.02, 0.026))
        _, bottom, _ = body.at(0.1 * length)
        ground = -radius - length * (rng.uniform(0.06, 0.08) if kind == "light" else rng.uniform(0.02, 0.03))
        centre += _leg_and_wheel((0.0, bottom + 0.3 * radius, 0.1 * length), (0.0, ground + wheel_r, 0.1 * length),
                                 wheel_r * 0.85, 0.35 * wheel_r, leg_r)
        z_main = wing.z + 0.6 * wing.chord
        if kind == "light":
            x = xs[0]
            top = (x, wing.height(x), z_main)
        else:
            x = radius * 0.75
            _, bottom, _ = body.at(z_main)
            top = (x, bottom + 0.4 * radius, z_main)
            side.append(ellipsoid((x, bottom + 0.2 * radius, z_main),
                                  (0.4 * radius, 0.4 * radius, rng.uniform(0.09, 0.12) * length), segments=20))
        side += _leg_and_wheel(top, (x, ground + wheel_r, z_main), wheel_r, 0.4 * wheel_r, leg_r)
    return centre, side


def _prop_nacelle(rng: np.random.Generator, wing: _Wing, x: float, radius: float, prop_r: float, length: float,
                  high: bool, floor: float) -> list[Manifold]:
    """An engine nacelle on the wing at ``x``: above the wing's chord plane (low wings) or slung
    under it (high wings), from ahead of the leading edge to behind the trailing edge, with its
    propeller."""
    y = wing.height(x) + (-0.45 * radius if high else 0.2 * radius)
    front = wing.le(x) - length * (rng.uniform(0.07, 0.11) if high else rng.uniform(0.09, 0.15))
    run = wing.le(x) + wing.chord_at(x) * rng.uniform(1.0, 1.4) - front
    f = np.array([0.0, 0.04, 0.14, 0.4, 0.7, 0.9, 1.0]) * run
    r = np.array([0.75, 0.95, 1.0, 1.0, 0.8, 0.45, 0.15]) * radius
    drop = np.array([0.0, 0.0, 0.0, 0.0, 0.15, 0.3, 0.4]) * radius * (1 if high else -1)
    nacelle = _loft(f, r, drop - r, drop + r, segments=24).translate((x, y, front))
    return [nacelle] + _propeller_at(rng, (x, y, front - 0.02 * radius), prop_r, floor)


# --------------------------------------------------------------------------- biplanes

def _biplane(rng: np.random.Generator) -> _Parts:
    """Tiger Moth / Stearman / Pitts: two staggered, nearly rectangular wings braced by cabane and
    interplane struts, a nose propeller, a fixed tail-dragger undercarriage; it stands nose-up."""
    length = rng.uniform(5.8, 8.5)
    k = length / 7.0
    cowl = rng.uniform(0.3, 0.45)  # inline engine .. radial cowling
    zs = np.array([0.0, 0.25, 0.8, 1.6, 2.6, 4.0]) * k
    zs = np.append(zs, [length - 0.3 * k, length])
    deep = rng.uniform(1.0, 1.25)
    hw = np.array([0.85 * cowl, cowl, 0.42, 0.43, 0.38, 0.26, 0.1, 0.06]) * k
    lo = np.array([-0.85 * cowl, -cowl, -0.45 * deep, -0.47 * deep, -0.42 * deep, -0.2, 0.1, 0.14]) * k
    hi = np.array([0.85 * cowl, cowl, 0.4 * deep, 0.47 * deep, 0.45 * deep, 0.36, 0.3, 0.28]) * k
    body = _Body(zs, hw, lo, hi)
    semispan = rng.uniform(3.7, 5.3) * k
    chord = rng.uniform(1.1, 1.45) * k
    floor = _floor(2 * semispan, length)
    z_lower = rng.uniform(1.4, 1.9) * k
    _, bottom, _ = body.at(z_lower + 0.4 * chord)
    sweep = rng.uniform(0, 7) if rng.random() < 0.5 else 0.0
    lower = _Wing(y=bottom + 0.1 * k, z=z_lower, chord=chord * rng.uniform(0.85, 1.0),
                  semispan=semispan * rng.uniform(0.85, 1.0), sweep=sweep, dihedral=rng.uniform(2, 4.5),
                  taper=rng.uniform(0.85, 1.0), ratio=0.1, floor=floor)
    gap = chord * rng.uniform(1.0, 1.25)
    upper = _Wing(y=lower.y + gap, z=z_lower - chord * rng.uniform(0.15, 0.45), chord=chord, semispan=semispan,
                  sweep=sweep, dihedral=rng.uniform(0, 3), taper=rng.uniform(0.85, 1.0), ratio=0.1, floor=floor)
    centre = [body.solid(), lower.solid(), upper.solid()] + _nose_propeller(rng, k, floor)
    strut_r = max(0.6 * floor, 0.035 * k)
    side = []
    _, _, top = body.at(upper.z + 0.5 * chord)
    for f in (0.2, 0.7):  # cabane struts from the fuselage's shoulders up to the centre section
        side.append(cylinder_between((0.3 * k, top - 0.1 * k, lower.z + f * chord),
                                     (0.4 * k, upper.y, upper.z + f * chord), strut_r, segments=10))
    x_lower = lower.semispan * rng.uniform(0.7, 0.85)
    x_upper = min(x_lower + (upper.y - lower.y) * 0.05, upper.semispan * 0.95)
    for f in (0.2, 0.7):  # one bay of interplane struts, leaning forward with the stagger
        side.append(cylinder_between((x_lower, lower.height(x_lower), lower.le(x_lower) + f * lower.chord_at(x_lower)),
                                     (x_upper, upper.height(x_upper), upper.le(x_upper) + f * upper.chord_at(x_upper)),
                                     strut_r, segments=10))
    # main wheels on V legs just ahead of the lower wing, joined by an axle; a tail skid behind
    wheel_r = rng.uniform(0.28, 0.38) * k
    track = rng.uniform(0.75, 1.0) * k
    z_main = z_lower - rng.uniform(0.0, 0.25) * chord
    _, main_bottom, _ = body.at(z_main)
    hub = (track, main_bottom - rng.uniform(0.5, 0.7) * k, z_main)
    side += [cylinder_between((0.3 * k, main_bottom + 0.1 * k, z_main - 0.35 * k), hub, strut_r, segments=10),
             cylinder_between((0.3 * k, main_bottom + 0.1 * k, z_main + 0.45 * k), hub, strut_r, segments=10),
             wheel_x(hub, wheel_r, 0.14 * k, segments=24)]
    centre.append(cylinder_between((-track, hub[1], z_main), hub, strut_r, segments=10))
    pitch = rng.uniform(9, 14)
    z_skid = length - 0.35 * k
    _, tail_bottom, _ = body.at(z_skid - 0.2 * k)
    skid_end = (0.0, hub[1] - wheel_r + (z_skid - z_main) * tan(radians(pitch)) + strut_r, z_skid)
    centre.append(cylinder_between((0.0, tail_bottom + 0.1 * k, z_skid - 0.25 * k), skid_end, strut_r, segments=10))
    centre += _light_tail(rng, body, length, k, floor, t_tail=False)
    return _pitched((centre, side), pitch)
