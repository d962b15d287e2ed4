"""Procedural buses: city, coach, electric, double-decker, school, minibus and articulated buses.

A bus is drawn in metres with its front at z = 0 and its tail at z = L (front towards -Z), the
ground at y = 0 and the body centred on X = 0. Each body section is a side profile (flat,
raked, snouted or bonneted front; rounded roof ends) extruded across the width and intersected
with a front section (rounded roof corners) and a plan outline (rounded corners). Into it are
recessed one or two window bands split by pillars, doors, windscreens, a destination display,
headlamps and, per type, luggage bays or rub rails; an electric bus carries its roof batteries under
side fairings flush with the flanks. Wheels are single at the front and twinned on driven axles
(a school bus's front axle sits under its bonnet), sit in arch pockets and touch y = 0; axles run
through the body so the model is one connected solid. An articulated bus is two sections joined by
a ribbed bellows, with three axles (now and then three sections and four axles).

The sub-types differ in deck count, front shape, axle count, wheel layout, door and window
layout and optional parts (roof pods and fairings, mirrors on stalks, open top, bonnet), not only in scale.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from manifold3d import OpType

from .mesh_tools import crumb_free_mesh
from .parts import (
    CrossSection,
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
    tube_path,
    tyre_x,
    union,
)

#: most-seen first: ``generate`` cycles the variants over a fixed count, so the first ones get a model more
VARIANTS: tuple[str, ...] = ("city", "coach", "electric", "double_decker", "school", "minibus", "articulated")

#: tilt of recessed glass (run per rise): deeper at the bottom, so under the renderer's headlight
#: the panes come out darker than the panels around them
GLASS_LEAN = 0.2

#: at most this much extra depth (metres), so tilted panes never cut through a corner pillar
MAX_TILT = 0.15


@dataclass
class BusSpec:
    """Dimensions of one bus in metres; z runs from the front (0) to the tail (``length``)."""

    length: float
    width: float
    height: float
    floor: float  # underside of the body skirt
    tyre_r: float
    tyre_w: float
    axles: list[float]
    dual: list[bool]  # twin tyres per axle
    front: str  # "flat", "raked", "snout" (van-like bonnet) or "hood" (separate narrow bonnet)
    rake: float  # how far the windscreen top sits behind its base
    end_r: float  # radius of the roof's front and rear edges in the side view
    roof_r: float  # radius of the roof's side edges in the front view
    bands: list[tuple[float, float]]  # window bands (y0, y1), lowest first
    pitch: float  # window spacing
    pillar: float  # pillar width between windows
    screens: list[tuple[float, float]]  # windscreens (y0, y1) on the front face
    sections: list[tuple[float, float]]  # body sections (z0, z1); two for an articulated bus
    doors: list[tuple[float, float]] = field(default_factory=list)
    display: tuple[float, float] | None = None  # destination display (y0, y1) above the screen
    rear_screen: tuple[float, float] | None = None
    pods: list[tuple[float, float, float, float]] = field(default_factory=list)  # (z0, z1, width, height)
    #: roof side fairings (z0, z1, width of each, height), flush with the flanks: the covers over an
    #: electric bus's roof batteries, with a trough between them
    fairings: list[tuple[float, float, float, float]] = field(default_factory=list)
    nose: float = 0.0  # bonnet height (snout / hood)
    bonnet: float = 0.0  # bonnet length (snout / hood)
    ears: bool = True  # mirrors on stalks from the roof corners (else door mirrors)
    open_top: float = 0.0  # height of the upper deck floor of an open-top bus (0: closed)
    bays: bool = False  # coach luggage lockers
    rub_rails: list[float] = field(default_factory=list)
    lamp_y: float = 0.6  # headlamp height

    @property
    def track_x(self) -> float:
        return self.width / 2 - self.tyre_w / 2 - 0.03


# --------------------------------------------------------------------------- body


def _arc(cz: float, cy: float, r: float, a0: float, a1: float, n: int = 7) -> list[tuple[float, float]]:
    return [(cz + r * np.cos(a), cy + r * np.sin(a)) for a in np.radians(np.linspace(a0, a1, n))]


def _profile(s: BusSpec, z0: float, z1: float, first: bool, last: bool) -> list[tuple[float, float]]:
    """Side outline (z, y) of one body section, bottom front first."""
    H, f = s.height, s.floor
    if not first:  # the rear section's front, at the bellows
        pts = [(z0 + 0.05, f), (z0, f + 0.1), *_arc(z0 + 0.12, H - 0.12, 0.12, 180, 90, 3)]
    elif s.front == "snout":
        top = H - s.end_r
        zs = z0 + s.bonnet + s.rake
        pts = [(z0 + 0.12, f), (z0, f + 0.2), (z0, s.nose - 0.1), (z0 + 0.12, s.nose),
               (z0 + s.bonnet, s.nose + 0.12), (zs, min(top, s.screens[0][1] + 0.05)),
               *_arc(zs + s.end_r, top, s.end_r, 180, 90)]
    else:
        zs = z0 + s.rake
        base = s.screens[0][0] - 0.1 if s.front == "raked" else f + 0.3
        pts = [(z0 + 0.12, f), (z0, f + 0.25), (z0, base), *_arc(zs + s.end_r, H - s.end_r, s.end_r, 180, 90)]
    if last:
        pts += [*_arc(z1 - s.end_r, H - s.end_r, s.end_r, 90, 0), (z1, f + 0.3), (z1 - 0.15, f)]
    else:  # the front section's tail, at the bellows
        pts += [*_arc(z1 - 0.12, H - 0.12, 0.12, 90, 0, 3), (z1, f + 0.1), (z1 - 0.05, f)]
    return pts


def _outline(s: BusSpec, inset: float = 0.0, bottom: float | None = None) -> CrossSection:
    """Front-view outline: vertical sides, rounded roof edges, a slight crown.

    The roof-edge circles reach a little above the side profile's roof, and the bottom ones a
    little below its underside, so the surfaces cross instead of touching (a tangency leaves
    zero-area triangles in the boolean result).
    """
    hw, H = s.width / 2 - inset, s.height - inset + 0.03
    y0 = s.floor if bottom is None else bottom
    r, rb = s.roof_r, 0.05
    yb = y0 + rb - 0.02
    return rounded_outline([(-hw + rb, yb), (hw - rb, yb), (hw - r, H - r), (-hw + r, H - r), (0, H + 0.04)],
                           [rb, rb, r, r, 0.02], 32)


def _shell(s: BusSpec, z0: float, z1: float, first: bool, last: bool) -> Manifold:
    hw = s.width / 2
    side = prism_x(section(_profile(s, z0, z1, first, last)), -hw - 0.1, hw + 0.1)
    rf = 0.2 if first else 0.06
    rr = 0.18 if last else 0.06
    plan = rounded_outline([(-hw + rf, z0 + rf), (hw - rf, z0 + rf), (hw - rr, z1 - rr), (-hw + rr, z1 - rr)],
                           [rf, rf, rr, rr], 20)
    return side ^ prism_z(_outline(s), z0 - 1, z1 + 1) ^ prism_y(plan, s.floor - 0.1, s.height + 0.5)


def _hood(s: BusSpec) -> Manifold:
    """A school bus's bonnet and front wings: a trapezoid in front view, sloping to the nose."""
    hw = s.width / 2
    b = s.bonnet + 0.3
    side = section([(0.1, s.floor), (0.0, s.floor + 0.25), (0.0, s.nose - 0.1), (0.12, s.nose),
                    (b, s.nose + 0.18), (b, s.floor)])
    front = section([(-0.96 * hw, s.floor), (0.96 * hw, s.floor), (0.96 * hw, s.floor + 0.8),
                     (0.62 * hw, s.nose + 0.25), (-0.62 * hw, s.nose + 0.25), (-0.96 * hw, s.floor + 0.8)])
    hood = prism_x(side, -hw, hw) ^ prism_z(front, -0.1, b + 0.1)
    grille = box([0, (s.floor + 0.35 + s.nose - 0.16) / 2, -0.5], [0.7 * hw, s.nose - 0.51 - s.floor, 1.2])
    lamps = mirrored(box([0.62 * hw, s.nose - 0.35, -0.5], [0.3, 0.22, 1.2]))
    return recess(hood, union([grille, lamps]), 0.05, [(0, 0, -1)])


def _window_boxes(spans: list[tuple[float, float]], pitch: float, pillar: float, y0: float,
                  y1: float) -> list[Manifold]:
    """Window regions across the full width: each span (z0, z1) split into equal panes."""
    out = []
    for a, b in spans:
        n = max(1, int(round((b - a) / pitch)))
        edges = np.linspace(a, b, n + 1)
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            if hi - lo > pillar + 0.2:
                out.append(box([0, (y0 + y1) / 2, (lo + hi) / 2], [20.0, y1 - y0, hi - lo - pillar]))
    return out


def _free_spans(z0: float, z1: float, blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    spans, cur = [], z0
    for a, b in sorted(blocked):
        if b <= z0 or a >= z1:
            continue
        if a > cur:
            spans.append((cur, a))
        cur = max(cur, b)
    if cur < z1:
        spans.append((cur, z1))
    return spans


def _screen_line(s: BusSpec, z0: float) -> tuple[float, float, float, float]:
    """The front face the windscreen sits in, as two side-view points (z_bottom, y_bottom, z_top, y_top)."""
    if s.front == "snout":
        zs = z0 + s.bonnet + s.rake
        return z0 + s.bonnet, s.nose + 0.12, zs, min(s.height - s.end_r, s.screens[0][1] + 0.05)
    base = s.screens[0][0] - 0.1 if s.front == "raked" else s.floor + 0.3
    return z0, base, z0 + s.rake, s.height - s.end_r


def _tilt(height: float) -> float:
    """Extra depth at the bottom of a tilted pane of ``height``."""
    return min(GLASS_LEAN * height, MAX_TILT)


def _flank_wedge(s: BusSpec, y0: float, y1: float, d0: float, d1: float, z0: float, z1: float) -> Manifold:
    """Both flanks' outer layer over y in [y0, y1], ``d0`` deep at the bottom and ``d1`` at the top."""
    hw = s.width / 2
    wedge = section([(hw - d0, y0 - 0.01), (hw + 1, y0 - 0.01), (hw + 1, y1 + 0.01), (hw - d1, y1 + 0.01)])
    return mirrored(prism_z(wedge, z0 - 1, z1 + 1))


def _cut_windows(body: Manifold, s: BusSpec, z0: float, z1: float, first: bool, last: bool,
                 doors: list[tuple[float, float]]) -> Manifold:
    """The side window bands of a section, interrupted by its doors on the lower deck."""
    front_gap = s.bonnet + s.rake + 0.5 if (first and s.front == "snout") else (s.rake + 0.35 if first else 0.25)
    wz0, wz1 = z0 + front_gap, z1 - (0.45 if last else 0.25)
    cutters = []
    for k, (y0, y1) in enumerate(s.bands):
        blocked = [(a - 0.1, b + 0.1) for a, b in doors] if k == 0 else []
        top_z0 = z0 + (s.rake + 0.2 if first else 0.25) if k > 0 else wz0
        panes = union(_window_boxes(_free_spans(top_z0, wz1, blocked), s.pitch, s.pillar, y0, y1))
        # glass deeper at the bottom (see GLASS_LEAN), so the band reads
        cutters.append(panes ^ _flank_wedge(s, y0, y1, 0.04 + _tilt(y1 - y0), 0.04, z0, z1))
    return body - union(cutters)


def _cut_doors(body: Manifold, s: BusSpec, doors: list[tuple[float, float]]) -> Manifold:
    """Door recesses, each leaf split in two by a mullion."""
    hw, top = s.width / 2, s.bands[0][1]
    door_boxes = [box([0, (s.floor + 0.12 + top) / 2, (a + b) / 2], [2 * hw + 1, top - s.floor - 0.12, b - a])
                  for a, b in doors]
    # a door leaf split in two: a mullion 0.04 below the flank keeps the opening readable; cut
    # from the body itself, it stays inside wherever the front face leans back
    core = Manifold.batch_boolean([body.translate((d, 0.0, 0.0)) for d in (-0.04, 0.04)], OpType.Intersect)
    body = recess(body, union(door_boxes), 0.1, [(1, 0, 0), (-1, 0, 0)])
    mullions = [box([0, (s.floor + 0.1 + top) / 2, (a + b) / 2], [2 * hw + 1, top - s.floor - 0.1, 0.06])
                for a, b in doors]
    return union([body, core ^ union(mullions)])


def _cut_bays(body: Manifold, s: BusSpec, z0: float, z1: float) -> Manifold:
    """Luggage bay doors between the axles."""
    hw = s.width / 2
    a, b = s.axles[0] + s.tyre_r + 0.35, s.axles[-1] - s.tyre_r - 0.35
    if len(s.axles) == 3:
        b = s.axles[1] - s.tyre_r - 0.35
    n = max(1, int(round((b - a) / 1.6)))
    edges = np.linspace(a, b, n + 1)
    bays = [box([0, (s.floor + 0.25 + s.bands[0][0] - 0.3) / 2, (lo + hi) / 2],
                [2 * hw + 1, s.bands[0][0] - 0.55 - s.floor, hi - lo - 0.1])
            for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
    y0, y1 = s.floor + 0.25, s.bands[0][0] - 0.3
    return body - (union(bays) ^ _flank_wedge(s, y0, y1, 0.03 + 0.6 * _tilt(y1 - y0), 0.03, z0, z1))


def _cut_front(body: Manifold, s: BusSpec, z0: float, z1: float) -> Manifold:
    """The windscreen panes, framed by the body outline; the destination display and lamp recesses."""
    hw = s.width / 2
    zb, yb, zt, yt = _screen_line(s, z0)
    slope = (zt - zb) / (yt - yb)
    panes = []
    for y0, y1 in s.screens:
        # glass deeper at the bottom (see GLASS_LEAN)
        f0, f1 = zb + slope * (y0 - yb), zb + slope * (y1 - yb)
        side = section([(f0 - 1, y0), (f0 + 0.05 + _tilt(y1 - y0), y0), (f1 + 0.05, y1), (f1 - 1, y1)])
        panes.append(prism_x(side, -hw, hw))
    # framed by the body outline inset all round, clear of the door and window recesses
    body = body - (union(panes) ^ prism_z(_outline(s, 0.15), z0 - 1, z1))
    zf = z0 + s.bonnet if s.front == "snout" else z0
    shields = []
    if s.display:
        y0, y1 = s.display
        shields.append(box([0, (y0 + y1) / 2, zt - 0.5], [2 * (hw - 0.4), y1 - y0, 2.0]))
    if s.front != "hood":
        shields.append(mirrored(box([hw - 0.15 - 0.22, s.lamp_y, zf + 0.3 - 1.0], [0.44, 0.2, 2.0])))
    if shields:
        body = recess(body, union(shields), 0.05 * np.hypot(1.0, slope), [(0, 0, -1)])
    return body


def _cut_rear(body: Manifold, s: BusSpec, z1: float) -> Manifold:
    """The rear screen (where there is one) and the tail lamps."""
    hw = s.width / 2
    if s.rear_screen:
        y0, y1 = s.rear_screen
        body = recess(body, box([0, (y0 + y1) / 2, z1 + 0.5], [2 * (hw - 0.2), y1 - y0, 1.6]), 0.06, [(0, 0, 1)])
    tails = mirrored(box([hw - 0.12 - 0.12, s.floor + 0.75, z1 + 0.5], [0.24, 0.35, 1.6]))
    return recess(body, tails, 0.04, [(0, 0, 1)])


def _section_features(body: Manifold, s: BusSpec, z0: float, z1: float, first: bool, last: bool) -> Manifold:
    """A body section's windows, doors, luggage bays, rub rails, and on the first and last ones
    the windscreen and lamps, the rear screen and tail lamps."""
    doors = [d for d in s.doors if z0 <= d[0] and d[1] <= z1]
    body = _cut_windows(body, s, z0, z1, first, last, doors)
    if doors:
        body = _cut_doors(body, s, doors)
    if s.bays and first:
        body = _cut_bays(body, s, z0, z1)
    if s.rub_rails:
        # stopping short of the rounded corners, where a groove would run into the windscreen cut
        rails = [box([0, y, (z0 + z1) / 2], [s.width + 1, 0.08, z1 - z0 - 0.8]) for y in s.rub_rails]
        body = recess(body, union(rails), 0.04, [(1, 0, 0), (-1, 0, 0)])
    if first:
        body = _cut_front(body, s, z0, z1)
    if last:
        body = _cut_rear(body, s, z1)
    return body


def _bellows(s: BusSpec, z0: float, z1: float) -> Manifold:
    """Ribbed concertina between two sections, overlapping both."""
    core = prism_z(_outline(s, 0.14, s.floor + 0.2), z0 - 0.2, z1 + 0.2)
    n = max(2, int(round((z1 - z0) / 0.22)))
    ribs = [prism_z(_outline(s, 0.07, s.floor + 0.18), z - 0.05, z + 0.05)
            for z in np.linspace(z0 + 0.08, z1 - 0.08, n)]
    return union([core, *ribs])


# --------------------------------------------------------------------------- running gear and fittings


def _wheels(body: Manifold, s: BusSpec) -> tuple[Manifold, list[Manifold]]:
    hw, xc, tw, R = s.width / 2, s.track_x, s.tyre_w, s.tyre_r
    gap = 0.07
    pockets, tyres = [], []
    for z, dual in zip(s.axles, s.dual, strict=True):
        x_in = xc - tw / 2 - (tw + 0.02 if dual else 0) - 0.05
        pockets.append(arch_pocket(x_in, hw + 0.5, R + 0.03, z, R + gap))
        tyres.append(tyre_x([xc, R, z], R, tw, 1.0, rim=0.62, spokes=0, dish=0.35 * tw))
        if dual:
            tyres.append(cylinder_between([xc - tw / 2 - tw - 0.02, R, z], [xc - tw / 2 + 0.01, R, z], 0.97 * R,
                                          segments=20))
    body = body - mirrored(union(pockets))
    axle_r = 0.09
    axles = [cylinder_between([-xc, R, z], [xc, R, z], axle_r, segments=12) for z in s.axles]
    return body, [mirrored(union(tyres)), *axles]


def _fittings(s: BusSpec) -> list[Manifold]:
    hw, H = s.width / 2, s.height
    out = []
    for z0, z1, w, h in s.pods:
        out.append(rounded_box([0, H + h / 2 - 0.05, (z0 + z1) / 2], [w, h + 0.05, z1 - z0], 0.1, 6))
    for z0, z1, w, h in s.fairings:
        x = hw - 0.03 - w / 2
        out.append(mirrored(rounded_box([x, H + h / 2 - 0.08, (z0 + z1) / 2], [w, h + 0.08, z1 - z0], 0.1, 6)))
    stalk = max(0.05, 0.0045 * s.length)
    if s.ears:
        # anchored above the window band and door tops, the head hanging clear of the front face:
        # a stalk touching the body twice would add a handle
        zf = s.rake
        top = min(max(H - s.end_r * 0.6, s.bands[-1][1] + stalk + 0.08), H - 0.08)
        zb, yb, zt, yt = _screen_line(s, 0.0)
        y_head = top - 0.55
        z_head = min(zf - 0.36, zb + (zt - zb) * (y_head - 0.25 - yb) / (yt - yb) - 0.25)
        path = [(hw - 0.2, top, zf + 0.45), (hw + 0.12, top + 0.02, zf - 0.05), (hw + 0.22, top - 0.35, z_head + 0.01)]
        head = rounded_box([hw + 0.22, y_head, z_head], [max(0.12, 2 * stalk), 0.5, 0.26], 0.04, 4)
        out.append(mirrored(union([tube_path(path, stalk, 8), head])))
    else:
        zf = s.bonnet + (s.rake * 0.2 if s.front == "snout" else 0.4)
        y = (s.nose + 0.45) if s.front == "snout" else s.bands[0][0] + 0.1
        stalk_pts = [(hw - 0.1, y, zf + 0.2), (hw + 0.16, y, zf + 0.1)]
        head = rounded_box([hw + 0.2, y + 0.05, zf + 0.1], [max(0.1, 2 * stalk), 0.32, 0.2], 0.03, 4)
        out.append(mirrored(union([tube_path(stalk_pts, stalk, 8), head])))
    return out


def _open_deck_seats(s: BusSpec, z0: float, z1: float) -> list[Manifold]:
    """Rows of double seats on an open upper deck, either side of the aisle."""
    hw, y = s.width / 2 - 0.1, s.open_top
    rows = np.arange(z0 + 0.9, z1 - 0.3, 0.85)
    seat_w = hw - 0.25
    x = 0.25 + seat_w / 2
    seats = [union([box([x, y + 0.2, z - 0.2], [seat_w, 0.5, 0.5]), box([x, y + 0.5, z + 0.02], [seat_w, 1.1, 0.1])])
             for z in rows]
    return [mirrored(union(seats))] if seats else []


def build(s: BusSpec) -> trimesh.Trimesh:
    parts = []
    n = len(s.sections)
    for k, (z0, z1) in enumerate(s.sections):
        shell = _shell(s, z0, z1, k == 0, k == n - 1)
        if s.open_top and k == 0:
            deck = box([0, s.open_top + 2.0, (z0 + 0.4 + z1 - 0.3) / 2], [s.width - 0.2, 4.0, z1 - z0 - 0.7])
            shell = union([shell - deck, *_open_deck_seats(s, z0 + 0.4, z1 - 0.3)])
        parts.append(_section_features(shell, s, z0, z1, k == 0, k == n - 1))
    for (_, a), (b, _) in zip(s.sections[:-1], s.sections[1:], strict=True):
        parts.append(_bellows(s, a, b))
    if s.front == "hood":
        parts.append(_hood(s))
    body = union(parts)
    body, running = _wheels(body, s)
    return crumb_free_mesh(union([body, *running, *_fittings(s)]))


# --------------------------------------------------------------------------- sub-types


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _pods(rng: np.random.Generator, z0: float, z1: float, width: float,
          count: int) -> list[tuple[float, float, float, float]]:
    """``count`` roof units (z0, z1, width, height) spread over z in [z0, z1]."""
    pods = []
    span = (z1 - z0) / max(count, 1)
    for k in range(count):
        length = _u(rng, 1.4, min(3.2, 0.85 * span))
        zc = z0 + (k + 0.5) * span + _u(rng, -0.15, 0.15) * (span - length)
        pods.append((zc - length / 2, zc + length / 2, _u(rng, 0.55, 0.8) * width, _u(rng, 0.2, 0.35)))
    return pods


def _city(rng: np.random.Generator) -> BusSpec:
    three = rng.random() < 0.25
    L = _u(rng, 14.2, 15.0) if three else _u(rng, 10.5, 12.6)
    W, H, R = _u(rng, 2.45, 2.55), _u(rng, 2.95, 3.25), _u(rng, 0.48, 0.52)
    fo, ro = _u(rng, 2.5, 2.9), _u(rng, 2.9, 3.6)
    axles, dual = [fo, L - ro], [False, True]
    if three:
        axles.append(L - ro - _u(rng, 1.4, 1.6))
        axles.sort()
        dual = [False, True, False]
    y0, y1 = _u(rng, 1.05, 1.25), H - _u(rng, 0.35, 0.5)
    doors = [(0.35, 0.35 + _u(rng, 1.1, 1.3))]
    mid = fo + R + 0.4 + _u(rng, 0.5, 2.0)
    doors.append((mid, mid + _u(rng, 1.1, 1.3)))
    if rng.random() < 0.5 and L - ro - R - 0.4 - (mid + 3.5) > 1.2:
        back = L - ro - R - 0.5 - 1.2 if not three else axles[1] - R - 0.5 - 1.2
        doors.append((back, back + 1.2))
    rake = _u(rng, 0.03, 0.25)
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.26, 0.34), tyre_r=R, tyre_w=_u(rng, 0.28, 0.32),
                   axles=axles, dual=dual, front="flat", rake=rake, end_r=_u(rng, 0.15, 0.35),
                   roof_r=_u(rng, 0.12, 0.3),
                   bands=[(y0, y1)], pitch=_u(rng, 1.1, 1.7), pillar=_u(rng, 0.1, 0.2),
                   screens=[(_u(rng, 0.75, 1.0), y1 - 0.05)], display=(y1 + 0.08, H - 0.12), sections=[(0.0, L)],
                   doors=doors, rear_screen=(H - _u(rng, 0.9, 1.3), H - 0.35) if rng.random() < 0.6 else None,
                   pods=_pods(rng, 1.5, L - 1.0, W, int(rng.integers(0, 3))), lamp_y=_u(rng, 0.5, 0.7))


def _electric(rng: np.random.Generator) -> BusSpec:
    """A battery-electric low-floor city bus: deep glazing, a large windscreen and the roof batteries
    under side fairings that run most of the length, now and then with a cooling unit between them."""
    L = _u(rng, 10.5, 12.8)
    W, H, R = _u(rng, 2.5, 2.55), _u(rng, 2.8, 3.0), _u(rng, 0.46, 0.5)
    fo, ro = _u(rng, 2.5, 2.8), _u(rng, 2.6, 3.4)
    y0, y1 = _u(rng, 0.95, 1.15), H - _u(rng, 0.3, 0.42)
    doors = [(0.35, 0.35 + _u(rng, 1.1, 1.3))]
    mid = fo + R + 0.4 + _u(rng, 0.8, 2.2)
    doors.append((mid, mid + _u(rng, 1.1, 1.3)))
    if rng.random() < 0.5:
        back = L - ro - R - 0.5 - 1.2
        if back - (mid + 1.3) > 1.5:
            doors.append((back, back + 1.2))
    fz0, fz1 = _u(rng, 0.4, 0.2 * L), L - _u(rng, 0.3, 1.0)
    fw, fh = _u(rng, 0.2, 0.32) * W, _u(rng, 0.25, 0.4)
    pods = []
    if rng.random() < 0.4:
        zc = _u(rng, fz0 + 1.2, fz1 - 1.2)
        pods.append((zc - 0.9, zc + 0.9, W - 2 * fw - 0.3, fh * _u(rng, 0.5, 0.8)))
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.22, 0.3), tyre_r=R, tyre_w=_u(rng, 0.28, 0.32),
                   axles=[fo, L - ro], dual=[False, True], front="flat", rake=_u(rng, 0.1, 0.4),
                   end_r=_u(rng, 0.2, 0.4), roof_r=_u(rng, 0.1, 0.25), bands=[(y0, y1)], pitch=_u(rng, 1.2, 1.9),
                   pillar=_u(rng, 0.08, 0.16), screens=[(_u(rng, 0.6, 0.85), y1 - 0.05)],
                   display=(y1 + 0.08, H - 0.12), sections=[(0.0, L)], doors=doors,
                   rear_screen=(H - _u(rng, 0.9, 1.3), H - 0.35) if rng.random() < 0.5 else None,
                   pods=pods, fairings=[(fz0, fz1, fw, fh)], lamp_y=_u(rng, 0.5, 0.7))


def _double_decker(rng: np.random.Generator) -> BusSpec:
    three = rng.random() < 0.3
    L = _u(rng, 11.8, 13.2) if three else _u(rng, 9.8, 11.4)
    W, R = _u(rng, 2.5, 2.55), _u(rng, 0.48, 0.52)
    open_top = rng.random() < 0.3
    upper = _u(rng, 2.3, 2.45)
    H = upper + _u(rng, 1.0, 1.15) if open_top else _u(rng, 4.15, 4.4)
    fo, ro = _u(rng, 2.3, 2.7), _u(rng, 2.5, 3.2)
    axles, dual = [fo, L - ro], [False, True]
    if three:
        axles.append(L - ro + _u(rng, 1.3, 1.5))
        axles.sort()
        dual = [False, True, False]
    low = (_u(rng, 1.05, 1.2), _u(rng, 2.0, 2.15))
    bands = [low] if open_top else [low, (upper + _u(rng, 0.35, 0.5), H - _u(rng, 0.3, 0.45))]
    screens = [(_u(rng, 0.8, 1.0), low[1])]
    if not open_top:
        screens.append(bands[1])
    doors = [(0.3, 0.3 + _u(rng, 1.1, 1.25))]
    if rng.random() < 0.6:
        mid = fo + R + 0.4 + _u(rng, 1.0, 2.5)
        doors.append((mid, mid + 1.1))
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.26, 0.34), tyre_r=R, tyre_w=_u(rng, 0.28, 0.32),
                   axles=axles, dual=dual, front="flat", rake=_u(rng, 0.02, 0.12), end_r=_u(rng, 0.12, 0.35),
                   roof_r=0.07 if open_top else _u(rng, 0.15, 0.35), bands=bands, pitch=_u(rng, 1.2, 1.8),
                   pillar=_u(rng, 0.1, 0.2),
                   screens=screens, display=(low[1] + 0.1, upper + 0.25), sections=[(0.0, L)], doors=doors,
                   rear_screen=None if open_top else (H - 1.0, H - 0.4), open_top=upper if open_top else 0.0,
                   ears=rng.random() < 0.5, lamp_y=_u(rng, 0.5, 0.7))


def _coach(rng: np.random.Generator) -> BusSpec:
    three = rng.random() < 0.4
    L = _u(rng, 13.0, 14.2) if three else _u(rng, 11.8, 13.0)
    W, H, R = _u(rng, 2.5, 2.55), _u(rng, 3.45, 3.9), _u(rng, 0.5, 0.54)
    fo, ro = _u(rng, 2.5, 2.9), _u(rng, 3.0, 3.6)
    axles, dual = [fo, L - ro], [False, True]
    if three:
        axles.append(L - ro + _u(rng, 1.35, 1.5))
        dual = [False, True, False]
    y0 = _u(rng, 1.75, 2.0)
    y1 = H - _u(rng, 0.28, 0.4)
    doors = [(0.45, 0.45 + _u(rng, 0.95, 1.1))]
    if rng.random() < 0.6:
        mid = (axles[0] + axles[1]) / 2 + _u(rng, 0.0, 1.5)
        doors.append((mid, mid + 0.95))
    base = _u(rng, 0.95, 1.25)
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.34, 0.44), tyre_r=R, tyre_w=_u(rng, 0.3, 0.33),
                   axles=sorted(axles), dual=dual, front="raked", rake=_u(rng, 0.45, 0.95), end_r=_u(rng, 0.35, 0.6),
                   roof_r=_u(rng, 0.3, 0.55), bands=[(y0, y1)], pitch=_u(rng, 1.6, 2.4), pillar=_u(rng, 0.12, 0.2),
                   screens=[(base, H - 0.32)], sections=[(0.0, L)], doors=doors,
                   rear_screen=(y0 + 0.1, y1) if rng.random() < 0.5 else None, bays=True,
                   pods=_pods(rng, 3.0, L - 3.0, W, 1) if rng.random() < 0.4 else [], lamp_y=_u(rng, 0.6, 0.8))


def _minibus(rng: np.random.Generator) -> BusSpec:
    L, W = _u(rng, 5.9, 7.4), _u(rng, 1.95, 2.05)
    H, R = _u(rng, 2.5, 2.9), _u(rng, 0.35, 0.38)
    fo, ro = _u(rng, 0.95, 1.1), _u(rng, 1.0, 1.6)
    nose = _u(rng, 0.85, 1.0)
    bonnet = _u(rng, 0.7, 1.0)
    ws_top = _u(rng, 1.9, 2.05)
    y0 = _u(rng, 1.15, 1.3)
    door = bonnet + _u(rng, 1.4, 1.7)
    dual = rng.random() < 0.4
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.28, 0.34), tyre_r=R, tyre_w=_u(rng, 0.21, 0.24),
                   axles=[fo, L - ro], dual=[False, dual], front="snout", rake=_u(rng, 0.7, 0.95),
                   end_r=_u(rng, 0.15, 0.3), roof_r=_u(rng, 0.12, 0.25), bands=[(y0, min(ws_top, H - 0.4))],
                   pitch=_u(rng, 0.9, 1.3), pillar=_u(rng, 0.1, 0.16), screens=[(nose + 0.2, ws_top - 0.08)],
                   sections=[(0.0, L)], doors=[(door, door + _u(rng, 1.1, 1.3))], nose=nose, bonnet=bonnet,
                   ears=False, rear_screen=(y0 + 0.05, ws_top) if rng.random() < 0.7 else None,
                   pods=_pods(rng, 2.0, L - 0.8, W, 1) if rng.random() < 0.3 else [], lamp_y=nose - 0.22)


def _articulated(rng: np.random.Generator) -> BusSpec:
    """Two sections and three axles, or now and then a bi-articulated bus: three sections, four axles."""
    bi = rng.random() < 0.25
    lf = _u(rng, 9.6, 11.0) if bi else _u(rng, 10.5, 12.2)
    W, H, R = _u(rng, 2.5, 2.55), _u(rng, 2.95, 3.2), _u(rng, 0.48, 0.52)
    fo = _u(rng, 2.5, 2.9)
    sections, axles, z = [(0.0, lf)], [fo, lf - _u(rng, 1.4, 2.0)], lf
    for _ in range(2 if bi else 1):
        gap, ln = _u(rng, 0.7, 1.1), _u(rng, 5.0, 8.0)
        sections.append((z + gap, z + gap + ln))
        axles.append(z + gap + ln - _u(rng, 1.8, min(2.9, ln - 2.0)))
        z += gap + ln
    L = z
    y0, y1 = _u(rng, 1.05, 1.25), H - _u(rng, 0.35, 0.5)
    mid = fo + R + 0.5 + _u(rng, 0.5, 2.0)
    doors = [(0.35, 1.55), (mid, mid + 1.2)]
    for a, b in sections[1:]:
        d = a + _u(rng, 0.5, max(0.6, b - a - 4.2))
        doors.append((d, d + 1.2))
    pods = _pods(rng, 1.5, lf - 0.5, W, int(rng.integers(1, 3)))
    if rng.random() < 0.5:
        pods += _pods(rng, sections[1][0] + 0.5, sections[1][1] - 1.0, W, 1)
    dual = [False] * len(axles)
    dual[2] = True  # the pusher's drive axle, under the first trailer
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.26, 0.34), tyre_r=R, tyre_w=_u(rng, 0.28, 0.32),
                   axles=axles, dual=dual, front="flat", rake=_u(rng, 0.03, 0.22),
                   end_r=_u(rng, 0.15, 0.35), roof_r=_u(rng, 0.12, 0.3), bands=[(y0, y1)], pitch=_u(rng, 1.1, 1.7),
                   pillar=_u(rng, 0.1, 0.2), screens=[(_u(rng, 0.75, 1.0), y1 - 0.05)], display=(y1 + 0.08, H - 0.12),
                   sections=sections, doors=doors,
                   rear_screen=(H - 1.1, H - 0.35) if rng.random() < 0.6 else None, pods=pods, lamp_y=_u(rng, 0.5, 0.7))


def _school(rng: np.random.Generator) -> BusSpec:
    bonnet = _u(rng, 1.4, 1.9)
    L, W = bonnet + _u(rng, 8.0, 10.5), _u(rng, 2.35, 2.5)
    H, R = _u(rng, 3.0, 3.25), _u(rng, 0.48, 0.52)
    fo = bonnet * _u(rng, 0.5, 0.65)  # a conventional: the front axle under the bonnet
    ro = L * _u(rng, 0.26, 0.33)  # and a long rear overhang behind the drive axle
    y0, y1 = _u(rng, 1.5, 1.7), _u(rng, 2.3, 2.5)
    door = bonnet + 0.15
    nose = _u(rng, 1.3, 1.5)
    return BusSpec(length=L, width=W, height=H, floor=_u(rng, 0.4, 0.48), tyre_r=R, tyre_w=_u(rng, 0.26, 0.3),
                   axles=[fo, L - ro], dual=[False, True], front="hood", rake=_u(rng, 0.0, 0.08),
                   end_r=_u(rng, 0.1, 0.25), roof_r=_u(rng, 0.3, 0.5), bands=[(y0, y1)], pitch=_u(rng, 0.75, 0.95),
                   pillar=_u(rng, 0.1, 0.14), screens=[(max(y0 - _u(rng, 0.0, 0.2), nose + 0.3), y1)], display=None,
                   sections=[(bonnet, L)], doors=[(door, door + _u(rng, 0.8, 0.95))], nose=nose,
                   bonnet=bonnet, ears=False, rear_screen=(y0, y1), rub_rails=[_u(rng, 0.8, 0.95), _u(rng, 1.25, 1.4)],
                   lamp_y=0.9)


_SAMPLERS = {"city": _city, "coach": _coach, "electric": _electric, "double_decker": _double_decker, "school": _school,
             "minibus": _minibus, "articulated": _articulated}


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One bus of sub-type ``variant`` (see ``VARIANTS``) with dimensions drawn from ``rng``."""
    if variant not in _SAMPLERS:
        raise ValueError(f"unknown bus variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    return build(_SAMPLERS[variant](rng))
