"""Procedural cars: eleven body styles over one parametric builder.

A car is drawn in metres with its front bumper at z = 0 and its tail at z = L (front towards
-Z), the ground at y = 0 and the body centred on X = 0. The builder combines

- a lower body: the side profile (bonnet, belt line, boot deck, pickup bed or none) extruded
  across the width, intersected with a front section (rounded sill and shoulder) and a plan
  outline (rounded, tapered corners); wheel-arch pockets cut into its flanks;
- a glasshouse: the convex hull of the belt-line rectangle and a narrower crowned roof, so the
  sides lean in (tumblehome); side windows, windscreen and rear window are recessed into it;
- tyres (rounded cylinders touching y = 0) with recessed rims and spokes, joined to the body by
  axles and an underbody block so the model is one connected solid;
- per-style parts: bumpers, lights, grille, mirrors, wings and fender flares over the wheels,
  roof rails, a rear wing, a spare wheel, a pickup bed and a third axle;
- an open top (roadster): no glasshouse but a cockpit sunk into the body, two seat backs, a raked
  windscreen frame and now and then roll hoops;
- a fastback: a crowned roof that slopes in one long line to the tail, over a short, rounded nose
  (from the rear-engined coupes to the round small cars of the fifties);
- separate fenders (classic): a narrow body between wheels set outboard of it, each under a deep
  wing, with running boards between the wings, an upright windscreen and a tall grille.

The sub-types differ in the profile itself (bonnet length, roof line, boot or none, bed), in the
window layout (two, four or five doors, quarter windows, panel van) and in optional parts, not
only in scale.
"""
from __future__ import annotations

from dataclasses import dataclass

import manifold3d as m3d
import numpy as np
import trimesh

from .mesh_tools import crumb_free_mesh
from .parts import (
    WHEEL_SEGMENTS,
    Manifold,
    arch_pocket,
    box,
    cylinder_between,
    mirrored,
    prism_x,
    prism_y,
    prism_z,
    recess,
    rounded_box,
    rounded_outline,
    section,
    tyre_x,
    union,
)

VARIANTS: tuple[str, ...] = ("sedan", "hatchback", "suv", "pickup", "van", "sports", "estate", "coupe", "roadster",
                             "classic", "fastback")

#: width of the pillars and roof rail framing the side windows (side view, metres)
GLASS_INSET = 0.075

#: the glasshouse's faces each contain the X or Z direction, so a copy shifted exactly along an
#: axis would be coplanar with some of them (micro-tunnels and specks in the boolean); window
#: recesses shift along slightly skewed directions instead
SKEW = 0.15


# --------------------------------------------------------------------------- car description


@dataclass
class CarSpec:
    """Dimensions of one car in metres; z runs from the front bumper (0) to the tail (``length``)."""

    length: float
    width: float
    tyre_r: float
    tyre_w: float
    axles: list[float]
    sill: float  # underside of the body
    nose: float  # top of the front face
    belt: float  # base of the side windows at the windscreen
    wedge: float  # rise of the belt line towards the rear
    roof: float
    deck: float  # boot lid / bed rail / tail height
    screen_base: float  # z of the windscreen base (A-pillar foot)
    roof_front: float
    roof_rear: float
    pillar_foot: float  # z of the rearmost pillar's foot
    rear: str  # "deck" (boot), "hatch" (glasshouse to the tail) or "bed"
    tumble: float  # roof half-width / glasshouse half-width at the belt
    window_cuts: list[float]  # z of the pillars between side windows
    window_keep: int = 0  # panel van: only the first ``window_keep`` side windows (0: all)
    nose_round: float = 0.12
    arch_gap: float = 0.05
    arch_lift: float = 0.02
    flare: float = 0.0
    rails: bool = False
    wing: bool = False
    roof_spoiler: bool = False
    spare: bool = False
    spokes: int = 5
    rim: float = 0.65
    grille_slots: int = 2
    bed_floor: float = 0.0
    track_inset: float = 0.01  # tyre face inboard of the flank (negative: the wheels stand outboard)
    crown: float = 0.035  # how much the roof's centre line rises above its edges
    open_top: bool = False  # roadster: a cockpit instead of a glasshouse
    hoops: bool = False  # roll hoops behind the seats (open top only)
    running_boards: bool = False  # classic: boards between the front and rear wings

    @property
    def track_x(self) -> float:
        return self.width / 2 - self.tyre_w / 2 - self.track_inset


# --------------------------------------------------------------------------- builder


def _side_profile(s: CarSpec) -> list[tuple[float, float]]:
    """The lower body's side outline in the (z, y) plane, front bottom first."""
    L, belt_rear = s.length, s.belt + s.wedge
    chin = s.nose_round + 0.05
    pts = [(chin, s.sill), (0.0, s.sill + 0.45 * (s.nose - s.sill)), (0.02, s.nose - 0.04),
           (s.nose_round, s.nose)]
    for t in (0.3, 0.6):  # crowned bonnet rising to the cowl
        z = s.nose_round + t * (s.screen_base - s.nose_round)
        pts.append((z, s.nose + (s.belt - s.nose) * (1 - (1 - t) ** 2)))
    pts.append((s.screen_base, s.belt))
    if s.rear == "deck":
        pts += [(s.pillar_foot, belt_rear), (L - 0.12, s.deck), (L, s.deck - 0.1)]
    elif s.rear == "bed":
        # the cab's back wall stands just behind the glasshouse, not flush with it
        pts += [(s.pillar_foot + 0.03, belt_rear), (s.pillar_foot + 0.03, s.deck), (L, s.deck)]
    else:  # hatch: the glasshouse runs to the tail
        pts += [(L - 0.03, belt_rear), (L, belt_rear - 0.12)]
    pts += [(L, s.sill + 0.2), (L - 0.14, s.sill)]
    return pts


def _lower_body(s: CarSpec) -> Manifold:
    L, hw = s.length, s.width / 2
    side = prism_x(section(_side_profile(s)), -hw, hw)
    top = max(s.roof, s.deck) + 0.1
    r_sill, r_shoulder = 0.06, 0.08
    # the sill circles dip below the profile's underside: surfaces that cross, not touch
    y_sill = s.sill + r_sill - 0.02
    front = rounded_outline([(-hw + r_sill, y_sill), (hw - r_sill, y_sill), (hw - r_shoulder, top),
                             (-hw + r_shoulder, top)], [r_sill, r_sill, r_shoulder, r_shoulder])
    rf = min(0.42, 0.35 * s.width)
    taper = 0.05
    rr = 0.18
    plan = rounded_outline([(-hw + rf + taper, rf), (hw - rf - taper, rf), (hw - rr, L - rr), (-hw + rr, L - rr)],
                           [rf, rf, rr, rr], 24)
    body = side ^ prism_z(front, -1.0, L + 1.0) ^ prism_y(plan, s.sill - 0.1, top)
    # bumpers: a slightly larger plan outline over a low band, at the two ends
    y_band = s.sill + 0.04
    band = prism_y(plan.offset(0.035, m3d.JoinType.Round, 2.0, 24), y_band, y_band + 0.42 * (s.nose - s.sill))
    depth_f = max(0.15, min(0.45, s.axles[0] - s.tyre_r - s.arch_gap - 0.05))
    depth_r = max(0.15, min(0.45, L - s.axles[-1] - s.tyre_r - s.arch_gap - 0.05))
    bumpers = band ^ union([box([0, 1.5, depth_f / 2 - 0.5], [3 * hw, 3, depth_f + 1]),
                            box([0, 1.5, L - depth_r / 2 + 0.5], [3 * hw, 3, depth_r + 1])])
    return union([body, bumpers])


def _front_details(body: Manifold, s: CarSpec) -> Manifold:
    """Headlights, grille slots and tail lights, recessed into the body's end faces."""
    hw = s.width / 2
    y_lamp = s.nose - 0.13
    # headlamps wrap from the front face over the nose, so they read from above as well
    lamps = mirrored(box([hw - 0.1 - 0.19, y_lamp + 0.5, -0.5 + s.nose_round + 0.14], [0.38, 1.0, 1.0]))
    body = recess(body, lamps, 0.04, [(0, 0, -1), (0, 1, 0)])
    gw = min(0.22 * s.width, hw - 0.52)
    span = 0.5 * (s.nose - s.sill)
    slots = [box([0, y_lamp + 0.06 - (k + 0.5) * span / (s.grille_slots + 0.5), -0.2],
                 [2 * gw, 0.35 * span / s.grille_slots + 0.02, 1.0])
             for k in range(s.grille_slots)]
    body = recess(body, union(slots), 0.05, [(0, 0, -1)])
    y_tail = s.deck - 0.1 if s.rear != "hatch" else s.belt + s.wedge - 0.16
    tails = mirrored(box([hw - 0.12 - 0.13, y_tail - 0.06, s.length + 0.2], [0.26, 0.1, 1.0]))
    return recess(body, tails, 0.04, [(0, 0, 1)])


def _glasshouse(s: CarSpec) -> Manifold:
    """Hull of the belt-line rectangle and a crowned, narrower roof, with recessed windows."""
    hw_b = s.width / 2 - 0.07
    hw_t = s.tumble * hw_b
    belt_r = s.belt + s.wedge
    rc = min(0.16, 0.4 * hw_t)
    crown = s.crown
    pts = [(x, s.belt - 0.03, s.screen_base) for x in (-hw_b, hw_b)]
    pts += [(x, belt_r - 0.03, s.pillar_foot) for x in (-hw_b, hw_b)]
    for sx in (-1, 1):
        for zc, sz in ((s.roof_front + rc, -1), (s.roof_rear - rc, 1)):
            for a in np.linspace(0, np.pi / 2, 4):
                x, z = sx * (hw_t - rc + rc * np.cos(a)), zc + sz * rc * np.sin(a)
                pts.append((x, s.roof - crown, z))
                pts.append((0.6 * x, s.roof, z - sz * 0.04))
    gh = Manifold.hull_points(np.asarray(pts))
    # side windows: the side-view outline inset by the pillar width, split by the pillars
    outline = section([(s.screen_base, s.belt), (s.roof_front, s.roof), (s.roof_rear, s.roof), (s.pillar_foot, belt_r)])
    dlo = outline.offset(-GLASS_INSET, m3d.JoinType.Miter, 2.0) ^ section(
        [(-1, s.belt + 0.03), (s.length + 1, s.belt + 0.03), (s.length + 1, s.roof - 0.07), (-1, s.roof - 0.07)])
    cuts = sorted(s.window_cuts)
    for zc in cuts:
        dlo = dlo - section([(zc - 0.05, 0), (zc + 0.05, 0), (zc + 0.08, 3), (zc - 0.02, 3)])
    if s.window_keep:
        keep_to = cuts[s.window_keep - 1] if s.window_keep <= len(cuts) else s.length
        dlo = dlo ^ section([(-1, 0), (keep_to, 0), (keep_to, 3), (-1, 3)])
    rise = s.roof - s.belt
    lean = (hw_b - hw_t) / rise
    depth = 0.035
    gh = recess(gh, prism_x(dlo, -2, 2), depth * np.hypot(1, lean), [(1, -SKEW, SKEW), (-1, -SKEW, SKEW)])
    # windscreen and rear window: front-view trapezoids following the tumblehome
    y0, y1 = s.belt + 0.04, s.roof - 0.06
    w0 = hw_b - 0.08 - lean * 0.04
    w1 = hw_b - 0.08 - lean * (y1 - s.belt)
    screen = section([(-w0, y0), (w0, y0), (w1, y1), (-w1, y1)])
    mid = (s.roof_front + s.roof_rear) / 2
    rake_f = (s.roof_front - s.screen_base) / rise
    gh = recess(gh, prism_z(screen, -1, mid), depth * np.hypot(1, rake_f), [(0, -SKEW, -1)])
    rake_r = (s.pillar_foot - s.roof_rear) / rise
    y0r = belt_r + 0.04
    rear = section([(-w0, y0r), (w0, y0r), (w1, y1), (-w1, y1)])
    return recess(gh, prism_z(rear, mid, s.length + 1), depth * np.hypot(1, rake_r), [(0, -SKEW, 1)])


def _wheels_and_arches(body: Manifold, s: CarSpec) -> tuple[Manifold, list[Manifold]]:
    hw, xc = s.width / 2, s.track_x
    x_in = xc - s.tyre_w / 2 - 0.04
    arch_r = s.tyre_r + s.arch_gap
    yc = s.tyre_r + s.arch_lift
    pockets = mirrored(union(arch_pocket(x_in, hw + 0.5, yc, z, arch_r) for z in s.axles))
    # A ring over each wheel: a wing wherever a low bonnet or deck would let the arch break
    # through the top, and a fender flare proud of the flank. The pocket cut below hollows these
    # discs into arches; they run from inboard of the pocket to just past the flank (no open slot
    # above the wheel) and sink into the flank above the sill (no bridge under it).
    y_cut = max(yc - 0.05, s.sill + 0.03)
    rings = [cylinder_between([x_in - 0.05, yc, z], [hw + max(s.flare, 0.005), yc, z], arch_r + 0.07 + s.flare,
                              segments=WHEEL_SEGMENTS) for z in s.axles]
    body = union([body, mirrored(union(rings) ^ box([0, y_cut + 1.0, s.length / 2], [4 * hw, 2.0, 2 * s.length]))])
    body = body - pockets
    wheels = [tyre_x([xc, s.tyre_r, z], s.tyre_r, s.tyre_w, 1.0, s.rim, s.spokes) for z in s.axles]
    axle_r = max(0.045, 0.12 * s.tyre_r)
    axles = [cylinder_between([-xc, s.tyre_r, z], [xc, s.tyre_r, z], axle_r, segments=12) for z in s.axles]
    under = box([0, (min(s.tyre_r - axle_r, s.sill) + s.sill + 0.12) / 2, (s.axles[0] + s.axles[-1]) / 2],
                [2 * x_in - 0.04, s.sill + 0.12 - min(s.tyre_r - axle_r, s.sill), s.axles[-1] - s.axles[0] + 0.4])
    return body, [mirrored(union(wheels)), *axles, under]


def _extras(s: CarSpec) -> list[Manifold]:
    hw_b = s.width / 2 - 0.07
    hw_t = s.tumble * hw_b
    out = []
    # door mirrors on the shoulder at the A-pillar foot, ending ahead of the side glass: one that
    # overlapped the recessed pane would bridge it and add a handle to the surface
    rake = (s.roof_front - s.screen_base) / (s.roof - s.belt)
    z_end = s.screen_base + 0.03 * rake + GLASS_INSET * np.hypot(1, rake) - 0.02
    out.append(mirrored(rounded_box([hw_b + 0.08, s.belt + 0.06, z_end - 0.06], [0.26, 0.14, 0.12], 0.03, 4)))
    if s.rails:
        xr = 0.78 * hw_t
        z0, z1 = s.roof_front + 0.12, s.roof_rear - 0.1
        rail = box([xr, s.roof + 0.06, (z0 + z1) / 2], [0.05, 0.05, z1 - z0])
        feet = [box([xr, s.roof, z], [0.05, 0.14, 0.07]) for z in (z0 + 0.03, z1 - 0.03)]
        out.append(mirrored(union([rail, *feet])))
    if s.wing:
        zw = s.length - 0.22
        yw = s.deck + 0.2
        out.append(box([0, yw, zw], [0.86 * s.width, 0.05, 0.26]))
        strut = box([0.3 * s.width, (yw + s.deck - 0.08) / 2, zw + 0.02], [0.05, yw - s.deck + 0.08, 0.12])
        out.append(mirrored(strut))
    if s.roof_spoiler:
        out.append(box([0, s.roof - 0.04, s.roof_rear + 0.02], [1.8 * hw_t, 0.05, 0.22]))
    if s.spare:
        y = s.belt - 0.08
        L, r = s.length, s.tyre_r
        out.append(cylinder_between([0, y, L - 0.05], [0, y, L + 0.2], 0.92 * r, segments=WHEEL_SEGMENTS))
        out.append(cylinder_between([0, y, L + 0.15], [0, y, L + 0.25], 0.5 * r, segments=16))
    return out


def _bed(body: Manifold, s: CarSpec) -> Manifold:
    hw = s.width / 2
    wall = 0.07
    z0, z1 = s.pillar_foot + 0.1, s.length - 0.08
    return body - box([0, s.bed_floor + 1.5, (z0 + z1) / 2], [2 * (hw - wall), 3.0, z1 - z0])


def _cockpit(body: Manifold, s: CarSpec) -> tuple[Manifold, list[Manifold]]:
    """An open top: the cockpit sunk into the body behind the windscreen, two seat backs, the
    windscreen's frame (a thin raked slab) and, now and then, roll hoops behind the seats."""
    hw = s.width / 2
    z0, z1 = s.screen_base + 0.25, s.pillar_foot
    floor = s.belt - 0.38
    body = body - rounded_box([0, floor + 1.0, (z0 + z1) / 2], [2 * (hw - 0.16), 2.0, z1 - z0], 0.12, 6)
    seat_z = z1 - 0.22
    # seat backs stand on the cockpit floor and rise above the belt (headrests)
    seats = mirrored(rounded_box([0.26 * s.width, (floor - 0.04 + s.belt + 0.3) / 2, seat_z],
                                 [0.38, s.belt + 0.34 - floor, 0.14], 0.05, 4))
    top = s.belt + 0.3
    rake = np.tan(np.radians(60.0))
    hw_s = hw - 0.14
    screen = Manifold.hull_points(np.array([(x, y, z) for x in (-hw_s, hw_s) for y, z in
                                            ((s.belt - 0.08, s.screen_base), (top, s.screen_base + 0.38 * rake))
                                            for z in (z, z + 0.07)]))
    parts = [seats, screen]
    if s.hoops:
        for x in (-0.26 * s.width, 0.26 * s.width):
            parts.append(cylinder_between([x, floor - 0.04, seat_z + 0.12], [x, s.belt + 0.42, seat_z + 0.16], 0.05,
                                          segments=10))
    return body, parts


def _running_boards(s: CarSpec) -> Manifold:
    """Boards along both flanks between the wings, at sill height, out to the wheels' outer face."""
    z0 = s.axles[0] + s.tyre_r * 0.6
    z1 = s.axles[-1] - s.tyre_r * 0.6
    x1 = s.track_x + s.tyre_w / 2
    return mirrored(box([(s.width / 2 - 0.05 + x1) / 2, s.sill + 0.03, (z0 + z1) / 2],
                        [x1 - s.width / 2 + 0.1, 0.05, z1 - z0]))


def build(s: CarSpec) -> trimesh.Trimesh:
    body = _lower_body(s)
    body = _front_details(body, s)
    if s.rear == "bed":
        body = _bed(body, s)
    body, running = _wheels_and_arches(body, s)
    if s.open_top:
        body, top = _cockpit(body, s)
    else:
        top = [_glasshouse(s)]
    boards = [_running_boards(s)] if s.running_boards else []
    return crumb_free_mesh(union([body, *top, *running, *boards, *_extras(s)]))


# --------------------------------------------------------------------------- sub-types


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _glass(s: dict, rng: np.random.Generator, rake_front: tuple[float, float], roof_len: tuple[float, float]) -> None:
    """Fill in windscreen top and roof rear from rake angles (degrees from vertical)."""
    rise = s["roof"] - s["belt"]
    s["roof_front"] = s["screen_base"] + rise * np.tan(np.radians(_u(rng, *rake_front)))
    s["roof_rear"] = s["roof_front"] + _u(rng, *roof_len)


def _common(rng: np.random.Generator, length, width, tyre_r, tyre_w, front_oh, rear_oh) -> dict:
    L = _u(rng, *length)
    return dict(length=L, width=_u(rng, *width), tyre_r=_u(rng, *tyre_r), tyre_w=_u(rng, *tyre_w),
                axles=[_u(rng, *front_oh), L - _u(rng, *rear_oh)], spokes=int(rng.choice([0, 5, 5, 6, 10])),
                rim=_u(rng, 0.58, 0.72), grille_slots=int(rng.integers(1, 4)), track_inset=_u(rng, 0.0, 0.05))


def _sedan(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.4, 5.0), (1.75, 1.9), (0.31, 0.35), (0.2, 0.24), (0.85, 1.0), (0.95, 1.15))
    s.update(sill=_u(rng, 0.17, 0.23), nose=_u(rng, 0.62, 0.72), belt=_u(rng, 0.88, 0.97), wedge=_u(rng, 0.0, 0.07),
             roof=_u(rng, 1.38, 1.5), screen_base=_u(rng, 1.5, 1.85), rear="deck", tumble=_u(rng, 0.74, 0.86))
    _glass(s, rng, (55, 63), (0.95, 1.35))
    rise = s["roof"] - s["belt"]
    s["pillar_foot"] = min(s["roof_rear"] + rise * np.tan(np.radians(_u(rng, 55, 66))), s["length"] - 0.55)
    s["deck"] = s["belt"] + s["wedge"] + _u(rng, -0.02, 0.05)
    door = (s["screen_base"] + s["pillar_foot"]) / 2 + _u(rng, -0.05, 0.1)
    cuts = [door]
    if rng.random() < 0.5:  # rear quarter light in the C-pillar
        cuts.append(s["roof_rear"] - _u(rng, 0.05, 0.2))
    return CarSpec(**s, window_cuts=cuts)


def _estate(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.5, 5.0), (1.75, 1.9), (0.31, 0.35), (0.2, 0.24), (0.85, 1.0), (0.95, 1.15))
    s.update(sill=_u(rng, 0.17, 0.23), nose=_u(rng, 0.62, 0.74), belt=_u(rng, 0.9, 0.98), wedge=_u(rng, 0.0, 0.05),
             roof=_u(rng, 1.42, 1.55), screen_base=_u(rng, 1.45, 1.8), rear="hatch", tumble=_u(rng, 0.76, 0.88),
             rails=bool(rng.random() < 0.6))
    _glass(s, rng, (55, 62), (0.2, 0.3))
    s["roof_rear"] = s["length"] - _u(rng, 0.15, 0.32)
    s["pillar_foot"] = s["length"] - _u(rng, 0.03, 0.08)
    s["deck"] = s["belt"]
    door = s["screen_base"] + _u(rng, 0.95, 1.15)
    cuts = [door, door + _u(rng, 0.9, 1.1)]
    return CarSpec(**s, window_cuts=cuts)


def _hatchback(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (3.6, 4.3), (1.65, 1.8), (0.28, 0.32), (0.18, 0.21), (0.7, 0.85), (0.5, 0.72))
    s.update(sill=_u(rng, 0.16, 0.22), nose=_u(rng, 0.62, 0.72), belt=_u(rng, 0.9, 1.0), wedge=_u(rng, 0.0, 0.08),
             roof=_u(rng, 1.42, 1.55), screen_base=_u(rng, 1.15, 1.45), rear="hatch", tumble=_u(rng, 0.76, 0.86),
             roof_spoiler=bool(rng.random() < 0.5))
    _glass(s, rng, (55, 62), (0.2, 0.3))
    s["roof_rear"] = s["length"] - _u(rng, 0.12, 0.4)
    s["pillar_foot"] = s["length"] - _u(rng, 0.02, 0.06)
    s["deck"] = s["belt"]
    if rng.random() < 0.4:  # three-door: one long window
        cuts = [s["roof_rear"] - _u(rng, 0.25, 0.4)]
    else:
        cuts = [s["screen_base"] + _u(rng, 0.9, 1.05), s["roof_rear"] - _u(rng, 0.05, 0.15)]
    return CarSpec(**s, window_cuts=cuts)


def _suv(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.4, 4.95), (1.85, 2.0), (0.36, 0.42), (0.24, 0.28), (0.85, 1.0), (0.85, 1.1))
    s.update(sill=_u(rng, 0.34, 0.45), nose=_u(rng, 0.9, 1.02), belt=_u(rng, 1.08, 1.2), wedge=_u(rng, 0.0, 0.05),
             roof=_u(rng, 1.7, 1.88), screen_base=_u(rng, 1.5, 1.8), rear="hatch", tumble=_u(rng, 0.8, 0.9),
             rails=bool(rng.random() < 0.6), spare=bool(rng.random() < 0.4), flare=_u(rng, 0.0, 0.05),
             arch_gap=_u(rng, 0.05, 0.09), nose_round=_u(rng, 0.06, 0.12))
    _glass(s, rng, (48, 58), (0.2, 0.3))
    s["roof_rear"] = s["length"] - _u(rng, 0.06, 0.2)
    s["pillar_foot"] = s["length"] - _u(rng, 0.02, 0.05)
    s["deck"] = s["belt"]
    door = s["screen_base"] + _u(rng, 0.95, 1.15)
    cuts = [door, door + _u(rng, 0.9, 1.05)]
    return CarSpec(**s, window_cuts=cuts)


def _pickup(rng: np.random.Generator) -> CarSpec:
    six = rng.random() < 0.3
    s = _common(rng, (5.3, 5.9) if not six else (6.0, 6.6), (1.9, 2.02), (0.38, 0.43), (0.25, 0.29),
                (0.9, 1.05), (1.0, 1.3))
    s.update(sill=_u(rng, 0.4, 0.5), nose=_u(rng, 1.0, 1.12), belt=_u(rng, 1.15, 1.25), wedge=0.0,
             roof=_u(rng, 1.8, 1.95), screen_base=_u(rng, 1.7, 2.0), rear="bed", tumble=_u(rng, 0.84, 0.92),
             flare=_u(rng, 0.0, 0.06), arch_gap=_u(rng, 0.05, 0.09), nose_round=_u(rng, 0.05, 0.1),
             spokes=int(rng.choice([0, 6, 8])))
    crew = rng.random() < 0.6
    _glass(s, rng, (48, 56), (1.2, 1.45) if crew else (0.5, 0.7))
    s["pillar_foot"] = s["roof_rear"] + _u(rng, 0.03, 0.1)
    s["deck"] = s["belt"] + _u(rng, -0.04, 0.03)
    arch_top = s["tyre_r"] * 2 + s["arch_gap"] + 0.02
    s["bed_floor"] = max(s["deck"] - 0.5, arch_top + 0.04)
    if six:
        s["axles"].append(s["axles"][1] - 2 * (s["tyre_r"] + s["arch_gap"]) - 0.12)
        s["axles"].sort()
    cuts = [s["screen_base"] + _u(rng, 1.0, 1.15)] if crew else []
    return CarSpec(**s, window_cuts=cuts)


def _van(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.7, 5.3), (1.85, 2.0), (0.32, 0.36), (0.21, 0.24), (0.8, 0.95), (0.75, 0.95))
    s.update(sill=_u(rng, 0.22, 0.3), nose=_u(rng, 0.75, 0.88), belt=_u(rng, 1.0, 1.1), wedge=_u(rng, 0.0, 0.04),
             roof=_u(rng, 1.75, 2.05), screen_base=_u(rng, 0.95, 1.25), rear="hatch", tumble=_u(rng, 0.84, 0.92),
             rails=bool(rng.random() < 0.3), nose_round=_u(rng, 0.1, 0.2))
    _glass(s, rng, (56, 63), (0.2, 0.3))
    s["roof_rear"] = s["length"] - _u(rng, 0.04, 0.1)
    s["pillar_foot"] = s["length"] - _u(rng, 0.01, 0.04)
    s["deck"] = s["belt"]
    door = s["screen_base"] + _u(rng, 0.95, 1.15)
    cuts = [door, door + _u(rng, 1.0, 1.3), door + _u(rng, 2.2, 2.5)]
    panel = rng.random() < 0.35
    return CarSpec(**s, window_cuts=cuts, window_keep=1 if panel else 0)


def _sports(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.2, 4.7), (1.85, 2.0), (0.32, 0.35), (0.25, 0.3), (0.9, 1.1), (0.9, 1.1))
    mid_engine = rng.random() < 0.4
    s.update(sill=_u(rng, 0.1, 0.14), nose=_u(rng, 0.45, 0.55), belt=_u(rng, 0.78, 0.86), wedge=_u(rng, 0.0, 0.05),
             roof=_u(rng, 1.12, 1.25), screen_base=_u(rng, 1.25, 1.5) if mid_engine else _u(rng, 1.75, 2.1),
             rear="deck", tumble=_u(rng, 0.7, 0.8), wing=bool(rng.random() < 0.5), arch_gap=_u(rng, 0.02, 0.045),
             spokes=int(rng.choice([5, 6, 10])), rim=_u(rng, 0.68, 0.76), nose_round=_u(rng, 0.15, 0.3))
    _glass(s, rng, (62, 68), (0.55, 0.9))
    rise = s["roof"] - s["belt"]
    s["pillar_foot"] = min(s["roof_rear"] + rise * np.tan(np.radians(_u(rng, 62, 74))), s["length"] - 0.45)
    s["deck"] = s["belt"] + s["wedge"] + _u(rng, 0.0, 0.06)
    return CarSpec(**s, window_cuts=[])


def _coupe(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.3, 4.8), (1.78, 1.9), (0.31, 0.35), (0.21, 0.25), (0.85, 1.0), (0.9, 1.1))
    s.update(sill=_u(rng, 0.15, 0.2), nose=_u(rng, 0.58, 0.68), belt=_u(rng, 0.86, 0.95), wedge=_u(rng, 0.0, 0.06),
             roof=_u(rng, 1.3, 1.4), screen_base=_u(rng, 1.6, 1.9), rear="deck", tumble=_u(rng, 0.72, 0.84),
             nose_round=_u(rng, 0.12, 0.22))
    _glass(s, rng, (58, 64), (0.7, 1.0))
    rise = s["roof"] - s["belt"]
    s["pillar_foot"] = min(s["roof_rear"] + rise * np.tan(np.radians(_u(rng, 64, 72))), s["length"] - 0.5)
    s["deck"] = s["belt"] + s["wedge"] + _u(rng, 0.0, 0.05)
    cuts = [s["roof_rear"] - _u(rng, 0.0, 0.15)] if rng.random() < 0.6 else []
    return CarSpec(**s, window_cuts=cuts)


def _roadster(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (3.9, 4.6), (1.7, 1.95), (0.3, 0.35), (0.21, 0.3), (0.8, 1.05), (0.75, 1.05))
    s.update(sill=_u(rng, 0.1, 0.16), nose=_u(rng, 0.48, 0.6), belt=_u(rng, 0.78, 0.9), wedge=_u(rng, 0.0, 0.04),
             roof=_u(rng, 1.1, 1.2), screen_base=_u(rng, 1.5, 2.1), rear="deck", tumble=0.8, open_top=True,
             hoops=bool(rng.random() < 0.4), arch_gap=_u(rng, 0.02, 0.05), nose_round=_u(rng, 0.15, 0.32),
             flare=_u(rng, 0.0, 0.05), spokes=int(rng.choice([5, 10, 10])))
    s["roof_front"] = s["screen_base"] + 0.4
    s["roof_rear"] = s["roof_front"] + 0.3
    s["pillar_foot"] = s["screen_base"] + _u(rng, 1.0, 1.35)
    s["deck"] = s["belt"] + s["wedge"] + _u(rng, -0.04, 0.04)
    return CarSpec(**s, window_cuts=[])


def _classic(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (4.2, 5.2), (1.45, 1.65), (0.36, 0.42), (0.14, 0.18), (0.7, 0.9), (0.6, 0.9))
    s.update(sill=_u(rng, 0.42, 0.52), nose=_u(rng, 1.0, 1.15), belt=_u(rng, 1.08, 1.2), wedge=0.0,
             roof=_u(rng, 1.75, 1.95), screen_base=_u(rng, 1.6, 2.1), rear="deck", tumble=_u(rng, 0.9, 0.96),
             arch_gap=_u(rng, 0.03, 0.06), nose_round=_u(rng, 0.03, 0.08), grille_slots=int(rng.integers(3, 6)),
             spare=bool(rng.random() < 0.5), running_boards=True, spokes=int(rng.choice([8, 10, 12])),
             rim=_u(rng, 0.5, 0.62))
    s["track_inset"] = -_u(rng, 0.1, 0.2)  # the wheels stand outboard of the narrow body
    s["flare"] = s["tyre_w"] - s["track_inset"] + 0.04  # the wings reach past the tyres
    _glass(s, rng, (8, 20), (1.0, 1.5))
    s["pillar_foot"] = min(s["roof_rear"] + _u(rng, 0.1, 0.3), s["length"] - 0.6)
    s["deck"] = s["belt"] - _u(rng, 0.1, 0.25)
    door = (s["screen_base"] + s["pillar_foot"]) / 2 + _u(rng, -0.05, 0.1)
    return CarSpec(**s, window_cuts=[door] if rng.random() < 0.7 else [])


def _fastback(rng: np.random.Generator) -> CarSpec:
    s = _common(rng, (3.9, 4.6), (1.55, 1.85), (0.3, 0.34), (0.16, 0.26), (0.7, 0.95), (0.7, 1.0))
    s.update(sill=_u(rng, 0.15, 0.24), nose=_u(rng, 0.5, 0.68), belt=_u(rng, 0.82, 0.95), wedge=_u(rng, 0.0, 0.04),
             roof=_u(rng, 1.28, 1.52), screen_base=_u(rng, 1.1, 1.5), rear="deck", tumble=_u(rng, 0.68, 0.8),
             crown=_u(rng, 0.06, 0.14), nose_round=_u(rng, 0.25, 0.45), flare=_u(rng, 0.0, 0.08),
             arch_gap=_u(rng, 0.03, 0.06))
    _glass(s, rng, (56, 64), (0.35, 0.7))
    s["pillar_foot"] = s["length"] - _u(rng, 0.3, 0.5)
    s["deck"] = s["belt"] + s["wedge"] - _u(rng, 0.0, 0.06)
    return CarSpec(**s, window_cuts=[s["roof_rear"] - _u(rng, 0.0, 0.2)] if rng.random() < 0.7 else [])


_SAMPLERS = {"sedan": _sedan, "hatchback": _hatchback, "suv": _suv, "pickup": _pickup, "van": _van,
             "sports": _sports, "estate": _estate, "coupe": _coupe, "roadster": _roadster, "classic": _classic,
             "fastback": _fastback}


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One car of sub-type ``variant`` (see ``VARIANTS``) with dimensions drawn from ``rng``."""
    if variant not in _SAMPLERS:
        raise ValueError(f"unknown car variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    return build(_SAMPLERS[variant](rng))
