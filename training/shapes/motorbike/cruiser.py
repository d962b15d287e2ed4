"""Cruisers: long and low, raked fork, V-twin, teardrop tank, deep fenders, shotgun pipes."""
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

from .common import _arc_fender, _bar, _blob, _Chassis, _fork, _front_discs, _swingarm, _Tyre, _wheel, _xyz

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
