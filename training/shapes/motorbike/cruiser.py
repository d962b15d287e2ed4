"""Cruisers: long and low, raked fork, V-twin, teardrop tank, deep fenders, shotgun pipes; and power
cruisers: a fat rear tyre, a liquid-cooled V-twin behind a shrouded radiator, a long airbox cover
for a tank, a low scooped seat on a short tail, bobbed fenders, a drag bar."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from training.shapes.parts import (
    Manifold,
    box,
    cylinder_between,
    ellipsoid,
    mirrored,
    qhull,
    qhull_capsule,
    qhull_rounded_box,
    qhull_tube,
    union,
)

from .common import (
    _arc_fender,
    _bar,
    _blob,
    _Chassis,
    _fork,
    _front_discs,
    _mirror_stalk,
    _swingarm,
    _Tyre,
    _wheel,
    _xyz,
)

# --------------------------------------------------------------------------- cruiser


@dataclass(frozen=True)
class _Cruiser:
    """Layout of a cruiser: chassis, swingarm pivot, seat height; the V-twin's centre, vee angle
    and cylinder length once the engine is drawn (``_vtwin``)."""

    ch: _Chassis
    pivot: np.ndarray
    pivot_x: float
    ys: float
    power: bool = False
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


def _cruiser_layout(rng: np.random.Generator, power: bool = False) -> _Cruiser:
    u = rng.uniform
    if power:  # 19" front, 240-section rear, long and raked
        wb = u(1.58, 1.72)
        front = _Tyre(u(0.32, 0.34), u(0.042, 0.05), u(0.05, 0.06))
        rear = _Tyre(u(0.31, 0.33), u(0.055, 0.065), u(0.1, 0.13))
        ch = _Chassis(wb, front, rear, u(32.0, 38.0), u(0.9, 1.0), u(0.17, 0.21), front.axial + u(0.08, 0.1))
        pivot = np.array([0.0, u(0.34, 0.4), wb - u(0.52, 0.6)])
        return _Cruiser(ch, pivot, u(0.14, 0.17), u(0.64, 0.7), power=True)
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
    style = str(rng.choice(["disc", "cast", "split"] if L.power else ["wire", "wire", "cast", "disc"]))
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
    cw = u(0.32, 0.4) if L.power else 0.26  # crankcase width: wide covers on a liquid-cooled engine
    cover = (0.05, 0.13, 0.19) if L.power else (0.04, 0.11, 0.16)
    parts = [qhull_rounded_box((0, yc - 0.03, zc), (cw, 0.24, pivot[2] - front.r - 0.2), 0.05),
             mirrored(ellipsoid((cw / 2, yc - 0.06, zc + 0.05), cover, 16))]
    L = replace(L, yc=yc, zc=zc, vee=np.radians(u(22.0, 30.0)), cyl_len=u(0.32, 0.38))
    for sign in (-1, 1):
        d = L.cylinder(sign)
        c0 = np.array([0.0, yc, zc])
        c1 = c0 + L.cyl_len * d
        if L.power:  # liquid-cooled: smooth square barrels
            parts.append(qhull_rounded_box((0, L.cyl_len / 2, 0), (0.2, L.cyl_len, 0.17), 0.03)
                         .rotate((sign * np.degrees(L.vee), 0, 0)).translate((0.0, yc, zc)))
            continue
        parts.append(cylinder_between(c0, c1, 0.07))
        parts += [cylinder_between(c0 + t * d, c0 + (t + 0.022) * d, 0.092, segments=16)
                  for t in np.linspace(0.13, L.cyl_len - 0.06, 4)]
        parts.append(qhull_rounded_box((0, 0, 0), (0.17, 0.08, 0.17), 0.025).rotate((sign * np.degrees(L.vee), 0, 0))
                     .translate(tuple(c1)))
    air = np.array([0.0, yc + 0.18, zc])
    if L.power:
        return L, parts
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


def _power_body(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """The radiator in front of the engine with side shrouds, the long airbox cover that stands in for
    a tank, the low scooped seat and the tail over the fat rear tyre."""
    u, ch, ys, wb = rng.uniform, L.ch, L.ys, L.ch.wheelbase
    hb, ht, rear = ch.head_bottom, ch.head_upper, ch.rear
    rad_w, rad_h = u(0.32, 0.4), u(0.24, 0.32)
    head = np.array([0.0, L.yc, L.zc]) + L.cyl_len * L.cylinder(-1)
    rad_c = np.array([0.0, head[1] + 0.02, head[2] - u(0.1, 0.14)])
    rad = qhull_rounded_box((0, 0, 0), (rad_w, rad_h, 0.06), 0.015).rotate((ch.rake, 0.0, 0.0))
    parts = [rad.translate(tuple(rad_c))]
    s0 = ht[2] + u(0.5, 0.62)
    tw = u(0.12, 0.15)
    top = ht[1] + u(-0.07, -0.01)
    zm = (ht[2] + s0) / 2
    parts.append(_blob([(0.08, ht[1] - 0.04, ht[2] + 0.04), (0.09, hb[1] - 0.04, hb[2] + 0.1), (tw, top, zm),
                        (tw, L.yc + 0.2, zm + 0.05), (0.1, ys + 0.07, s0), (0.09, ys - 0.06, s0)], 0.03))
    shroud = _blob([(rad_w / 2, rad_c[1] + rad_h / 2 - 0.02, rad_c[2] + 0.02),
                    (rad_w / 2, rad_c[1] - rad_h / 2 + 0.02, rad_c[2] + 0.08), (tw + 0.01, top - 0.06, zm - 0.04),
                    (tw, L.yc + 0.2, zm), (0.12, rad_c[1] - rad_h / 2, rad_c[2] + 0.2)], 0.015, mirror=False)
    parts.append(mirrored(shroud))
    sw = u(0.15, 0.18)
    parts.append(_blob([(0.1, ys + 0.02, s0 + 0.02), (sw, ys - 0.01, s0 + 0.26), (sw - 0.02, ys + 0.06, s0 + 0.36),
                        (0.07, ys - 0.09, s0), (sw - 0.03, ys - 0.08, s0 + 0.3)], 0.03))
    low, tail = 2 * rear.r + 0.045, wb + u(0.08, 0.2)
    lift = u(0.03, 0.1)
    parts.append(_blob([(sw - 0.03, ys + 0.05, s0 + 0.34), (0.12, low + lift + 0.06, wb - 0.05),
                        (0.08, low + lift, tail), (0.05, low + lift - 0.05, tail - 0.02), (0.13, low, wb - 0.1),
                        (sw - 0.03, ys - 0.06, s0 + 0.34)], 0.025))
    parts.append(qhull_rounded_box((0, low + lift - 0.03, tail + 0.01), (0.12, 0.04, 0.04), 0.012))
    return parts


def _cruiser_fenders(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Deep fenders, the front one braced across the fork."""
    u, ch = rng.uniform, L.ch
    if L.power:  # bobbed: hugging the rear tyre under the tail
        parts = [_arc_fender(ch.rear_axle, L.fender_r, 0.024, ch.rear.axial + 0.02, u(15, 40), u(140, 160))]
    else:
        parts = [_arc_fender(ch.rear_axle, L.fender_r, 0.024, ch.rear.axial + 0.035, u(-30, -5), u(125, 140))]
    fr = ch.front.r + 0.025
    if rng.random() < (0.0 if L.power else 0.6):
        parts.append(_arc_fender(ch.front_axle, fr, 0.022, ch.front.axial + 0.03, u(15, 40), u(150, 175)))
    else:
        parts.append(_arc_fender(ch.front_axle, fr, 0.022, ch.front.axial + 0.02, 50, 130))
    brace = ch.front_axle + (fr + 0.011) * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, brace), _xyz(ch.fork_x, brace), 0.014, 8))
    return parts


def _shotgun_pipes(rng: np.random.Generator, L: _Cruiser) -> Manifold:
    """Twin shotgun pipes per side, from the cylinders' ports to beyond the rear axle (big, low
    mufflers on a power cruiser)."""
    z_end = L.ch.wheelbase + rng.uniform(0.05, 0.2)
    py = rng.uniform(0.2, 0.26)
    muffler_r = rng.uniform(0.045, 0.06) if L.power else 0.036
    px = L.ch.rear.axial + rng.uniform(0.1, 0.16) if L.power else 0.2
    pipes = []
    for k, sign in enumerate((-1, 1)):
        port = np.array([0.06, L.yc, L.zc]) + (L.cyl_len - 0.05) * L.cylinder(sign)
        y = py + 0.075 * k
        pipes.append(qhull_tube([port, (0.16, y + 0.05, port[2] + 0.05), (px, y, port[2] + 0.2),
                                 (px, y, z_end - 0.35)], 0.026))
        pipes.append(qhull_capsule((px, y, z_end - 0.45), (px, y + 0.01, z_end), muffler_r, 12))
    return mirrored(union(pipes))


def _cruiser_front(rng: np.random.Generator, L: _Cruiser) -> list[Manifold]:
    """Headlight, wide pulled-back bars on risers, forward pegs, optional screen and saddlebags."""
    u, ch, ys, wb = rng.uniform, L.ch, L.ys, L.ch.wheelbase
    hb, ht = ch.head_bottom, ch.head_upper
    light_r = u(0.07, 0.085) if L.power else u(0.085, 0.11)
    lc = np.array([0.0, hb[1] + 0.02, hb[2] - 0.08 - light_r])
    parts = [cylinder_between(lc - [0, 0, 0.02], lc + [0, 0, 0.08], light_r, segments=20),
             ellipsoid(lc + [0, 0, 0.08], (light_r, light_r, 0.07), 16)]
    mount = hb + 0.04 * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, mount), _xyz(ch.fork_x, mount), 0.016, 8))
    parts.append(cylinder_between(mount, lc + [0, 0, 0.1], 0.02, segments=10))
    rise = u(0.04, 0.12) if L.power else u(0.06, 0.3)
    w = u(0.36, 0.42) if L.power else u(0.38, 0.46)
    parts.append(mirrored(cylinder_between(ht + [0.05, 0, 0], ht + [0.05, rise, -0.02], 0.016, segments=10)))
    if L.power:  # a flat drag bar
        bar = [(0.0, ht[1] + rise, ht[2] - 0.02), (0.14, ht[1] + rise + 0.01, ht[2] - 0.01),
               (w, ht[1] + rise + 0.03, ht[2] + 0.06)]
    else:
        bar = [(0.0, ht[1] + rise, ht[2] - 0.02), (0.12, ht[1] + rise + 0.01, ht[2] - 0.02),
               (w - 0.08, ht[1] + rise + 0.08, ht[2] + 0.16), (w, ht[1] + rise + 0.08, ht[2] + 0.26)]
    parts.append(_bar(bar, 0.013))
    if rng.random() < 0.7:
        base = np.array(bar[-2]) + [0.0, 0.015, 0.0]
        parts.append(_mirror_stalk(base, base + [u(0.02, 0.08), u(0.18, 0.26), -0.03]))
    peg_z = ch.front.r + u(0.18, 0.26)
    parts.append(mirrored(union([cylinder_between((0.07, 0.15, peg_z), (0.28, 0.25, peg_z), 0.016, segments=10),
                                 qhull_rounded_box((0.3, 0.26, peg_z), (0.12, 0.03, 0.2), 0.01)])))
    if L.power:
        return parts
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


def _power_cruiser(rng: np.random.Generator) -> list[Manifold]:
    """Long, low and muscular: fat rear tyre, shrouded radiator, airbox cover, scooped seat, big mufflers."""
    layout = _cruiser_layout(rng, power=True)
    parts = _cruiser_wheels(rng, layout)
    layout, engine = _vtwin(rng, layout)
    return (parts + engine + _cruiser_frame(rng, layout) + _power_body(rng, layout)
            + _cruiser_fenders(rng, layout) + [_shotgun_pipes(rng, layout)] + _cruiser_front(rng, layout))


def _cruiser(rng: np.random.Generator) -> list[Manifold]:
    """Long and low: raked fork, V-twin, teardrop tank, deep fenders, shotgun pipes, wide bars."""
    layout = _cruiser_layout(rng)
    parts = _cruiser_wheels(rng, layout)
    layout, engine = _vtwin(rng, layout)
    return (parts + engine + _cruiser_frame(rng, layout) + _cruiser_seats(rng, layout)
            + _cruiser_fenders(rng, layout) + [_shotgun_pipes(rng, layout)] + _cruiser_front(rng, layout))
