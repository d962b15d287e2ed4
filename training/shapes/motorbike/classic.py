"""Classic (Vespa-style) scooters: tiny wheels under a deep front fender, a raked leg shield, a flat
floor, bulbous side cowls over the rear wheel and a bench seat or solo saddle on a narrow spine."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from training.shapes.parts import (
    Manifold,
    box,
    cylinder_between,
    mirrored,
    qhull_capsule,
    qhull_rounded_box,
    qhull_tube,
    union,
    wheel_x,
)

from .common import _bar, _blob, _mirror_stalk, _Tyre, _wheel

# --------------------------------------------------------------------------- classic scooter


@dataclass
class _Classic:
    """A classic scooter as its sections lay it out: wheels, the floor (``y_fl``, ``fl_w``) between the
    shield's foot (``z_b``) and the rear body (``z_f1``), the headset, seat height and tail."""

    wb: float
    front: _Tyre
    rear: _Tyre
    y_fl: float  # floor top
    fl_w: float  # floor half width
    z_b: float  # foot of the leg shield
    z_f1: float  # front of the rear body
    knee: np.ndarray  # where the shield, coming up from the floor over the front wheel, turns up to the headset
    head: np.ndarray  # top of the steering column, inside the headset
    ys: float  # seat top
    tail: float  # tail tip z

    @property
    def front_axle(self) -> np.ndarray:
        return np.array([0.0, self.front.r, 0.0])

    @property
    def rear_axle(self) -> np.ndarray:
        return np.array([0.0, self.rear.r, self.wb])


def _classic_layout(rng: np.random.Generator) -> _Classic:
    u = rng.uniform
    r = u(0.18, 0.23)  # 8" to 12" wheels with fat tyres
    front = _Tyre(r, u(0.045, 0.055), u(0.045, 0.055))
    rear = _Tyre(r * u(0.97, 1.03), u(0.045, 0.055), u(0.048, 0.058))
    wb = u(1.16, 1.32)
    knee = np.array([0.0, 2 * r + u(0.06, 0.1), r * u(0.3, 0.6)])  # the shield's front over the fender
    head_y = u(0.9, 1.0)
    head = knee + [0.0, head_y - knee[1], (head_y - knee[1]) * np.tan(np.radians(u(14.0, 26.0)))]
    ys = u(0.74, 0.82)
    return _Classic(wb, front, rear, u(0.22, 0.29), u(0.15, 0.19), r + u(0.08, 0.12), wb - u(0.5, 0.62), knee, head,
                    ys, wb + u(0.2, 0.32))


def _classic_front(rng: np.random.Generator, C: _Classic) -> list[Manifold]:
    """Front wheel on a trailing link, the deep helmet fender and the steering column up to the headset."""
    u, f = rng.uniform, C.front
    parts = _wheel(C.front_axle, f, "disc", 0, f.axial + 0.02)
    link_x = f.axial + 0.035
    crown = np.array([0.0, 2 * f.r + 0.05, C.knee[2] - 0.06])
    elbow = (link_x, f.r + 0.06, crown[2] - 0.06)
    parts.append(mirrored(union([qhull_capsule((link_x, f.r, 0.0), elbow, 0.022, 10),
                                 qhull_capsule(elbow, (link_x, crown[1], crown[2]), 0.02, 10)])))
    parts.append(wheel_x(C.front_axle, 0.018, 2 * link_x + 0.03))
    fw = f.axial + u(0.03, 0.08)
    out = f.r + u(0.025, 0.04)
    a0, a1 = np.radians(u(15.0, 35.0)), np.radians(u(175.0, 195.0))
    arc = []
    for a in np.linspace(a0, a1, 7):
        p = (out * np.cos(a), f.r + out * np.sin(a))
        arc += [(fw, p[1], p[0]), (0.6 * fw, p[1] + 0.02 * np.sin(a), p[0] + 0.02 * np.cos(a))]
    parts.append(_blob(arc + [(0.0, crown[1] + 0.02, crown[2] + 0.02)], 0.012))
    parts.append(cylinder_between(crown, C.head + [0, 0.02, 0], 0.028, segments=12))
    return parts


def _classic_shield(rng: np.random.Generator, C: _Classic) -> list[Manifold]:
    """The leg shield (a tapered plate, curved forward, swept back at its edges), the horn-cast rib
    over the steering column, the floor with its running boards and an optional centre tunnel."""
    u = rng.uniform
    top_y = C.head[1] - u(0.06, 0.1)
    top_z = C.head[2] + 0.02
    w_b, w_t = C.fl_w + u(0.0, 0.06), u(0.1, 0.15)
    bulge, sweep = u(0.02, 0.06), u(0.03, 0.07)
    k, fl = C.knee, C.y_fl - 0.04
    path = [(fl, C.z_b), (fl + 0.45 * (k[1] - fl), C.z_b - 0.3 * (C.z_b - k[2])), (k[1], k[2]),
            ((k[1] + top_y) / 2, (k[2] + top_z) / 2 - bulge), (top_y, top_z)]
    widths = [w_b, w_b + 0.01, w_b - 0.02, (w_b + w_t) / 2 - 0.01, w_t]
    levels = [[(w, y, z + sweep), (0.6 * w, y, z + 0.3 * sweep), (0.0, y, z)]
              for (y, z), w in zip(path, widths, strict=True)]
    parts = [_blob(a + b, 0.014) for a, b in zip(levels[:-1], levels[1:], strict=True)]
    rib = [(0.03, k[1] - 0.02, k[2] - 0.05), (0.03, (k[1] + top_y) / 2, (k[2] + top_z) / 2 - bulge - 0.04),
           (0.025, top_y, top_z - 0.04)]
    parts.append(_blob(rib, 0.02))
    z0, z1 = C.z_b - 0.02, C.z_f1 + 0.05
    parts.append(qhull_rounded_box((0, C.y_fl - 0.04, (z0 + z1) / 2), (2 * C.fl_w, 0.08, z1 - z0), 0.025))
    parts.append(mirrored(box((C.fl_w - 0.03, C.y_fl + 0.006, (z0 + z1) / 2), (0.012, 0.012, z1 - z0 - 0.06))))
    if rng.random() < 0.3:  # a centre tunnel (Lambretta-like)
        parts.append(_blob([(0.06, C.y_fl, z0 + 0.05), (0.05, C.y_fl + u(0.08, 0.14), (z0 + z1) / 2),
                            (0.07, C.y_fl, z1)], 0.025))
    return parts


def _classic_rear(rng: np.random.Generator, C: _Classic) -> list[Manifold]:
    """The spine under the seat, the bulbous side cowls over the rear wheel, the rear wheel, muffler,
    tail light and a bench seat (or a solo saddle with a rack)."""
    u, rear, wb, ys, tail = rng.uniform, C.rear, C.wb, C.ys, C.tail
    parts = _wheel(C.rear_axle, rear, "disc", 0, rear.axial + 0.02)
    under = ys - u(0.08, 0.16)  # the body's top under the seat
    spine_w = u(0.09, 0.12)
    parts.append(_blob([(C.fl_w - 0.03, C.y_fl - 0.05, C.z_f1), (spine_w, C.y_fl + 0.1, C.z_f1 - 0.02),
                        (spine_w - 0.02, under, C.z_f1 + u(0.08, 0.16)), (spine_w, under, wb - 0.1),
                        (0.06, under - 0.03, tail), (0.05, under - 0.12, tail - 0.02),
                        (spine_w - 0.02, rear.r + 0.12, wb + 0.12), (spine_w - 0.02, C.y_fl - 0.05, C.z_f1 + 0.1)],
                       0.03))
    cw = u(0.19, 0.25)  # half width over the cowls
    c_top, c_low = under - u(0.0, 0.05), rear.r + u(0.0, 0.08)  # the rear wheel shows under the cowls
    c_front, c_back = C.z_f1 + u(0.0, 0.2), wb + u(0.12, 0.28)
    zm = (c_front + c_back) / 2 + 0.05
    fill = u(0.0, 1.0)  # from a teardrop bulge to a slab-sided cowl as long as the body
    x_front, x_back = 0.07 + fill * (cw - 0.12), 0.09 + fill * (cw - 0.14)
    cowl = _blob([(x_front, c_top, c_front, 0.03), (x_front, (c_top + c_low) / 2, c_front + 0.06, 0.03),
                  (cw - 0.04, c_top - 0.01, zm, 0.05), (cw - 0.05, c_low + 0.02, zm, 0.05),
                  (cw - 0.02, (c_top + c_low) / 2, zm + 0.05, 0.05), (x_back, c_top - 0.04, c_back, 0.04),
                  (x_back, c_low + 0.03, c_back - 0.05, 0.04), (0.06, c_low, c_front + 0.15, 0.03)],
                 0.04, mirror=False)
    parts.append(mirrored(cowl))
    arm_x = rear.axial + 0.03
    parts.append(mirrored(qhull_capsule((arm_x, rear.r, wb), (arm_x, rear.r + 0.06, wb - 0.3), 0.03, 10)))
    parts.append(wheel_x(C.rear_axle, 0.02, 2 * arm_x + 0.04))
    m0 = np.array([cw - 0.1, rear.r - 0.05, wb - 0.15])
    parts.append(mirrored(qhull_capsule(m0, m0 + [0.0, 0.02, u(0.2, 0.3)], u(0.04, 0.05), 12)))
    parts.append(qhull_rounded_box((0, under - 0.05, tail + 0.01), (0.1, 0.05, 0.04), 0.012))
    s0 = C.z_f1 + u(0.02, 0.08)
    if rng.random() < 0.7:  # bench seat
        s1 = tail - u(0.08, 0.16)
        sw = u(0.11, 0.14)
        parts.append(_blob([(sw - 0.02, ys - 0.02, s0 + 0.03), (sw, ys - 0.02, (s0 + s1) / 2),
                            (sw - 0.02, ys - 0.01, s1), (sw - 0.03, under + 0.01, s0), (sw - 0.02, under + 0.01, s1)],
                           0.03))
    else:  # solo saddle on springs, a rack behind it
        s1 = s0 + u(0.3, 0.38)
        parts.append(_blob([(0.06, ys - 0.02, s0), (0.13, ys - 0.01, s1 - 0.06), (0.11, ys - 0.06, s1),
                            (0.04, ys - 0.07, s0 + 0.02), (0.1, ys - 0.08, s1 - 0.04)], 0.025))
        parts.append(mirrored(cylinder_between((0.07, under, s1 - 0.06), (0.07, ys - 0.07, s1 - 0.06), 0.015)))
        parts.append(mirrored(qhull_tube([(0.09, under, s1 + 0.02), (0.1, under + 0.04, s1 + 0.06),
                                          (0.1, under + 0.04, tail - 0.02), (0.0, under + 0.04, tail)], 0.012)))
    return parts


def _classic_headset(rng: np.random.Generator, C: _Classic) -> list[Manifold]:
    """The handlebar casing with a round headlight on top, grips, optional mirrors, screen and top box."""
    u, h = rng.uniform, C.head
    hw = u(0.12, 0.17)
    casing = [(hw, h[1] + 0.02, h[2] - 0.03), (hw, h[1] + 0.02, h[2] + 0.06), (0.07, h[1] + 0.08, h[2] + 0.02),
              (0.06, h[1] - 0.06, h[2] - 0.02), (0.06, h[1] - 0.06, h[2] + 0.06)]
    parts = [_blob(casing, 0.03)]
    light_r = u(0.055, 0.075)
    lc = np.array([0.0, h[1] + 0.06, h[2] - 0.04])
    parts += [cylinder_between(lc + [0, 0, 0.05], lc - [0, 0, 0.02], light_r, segments=18),
              qhull_rounded_box(lc + [0, 0, 0.03], (2 * light_r, 2 * light_r, 0.08), 0.02)]
    w = u(0.3, 0.36)
    parts.append(_bar([(hw - 0.02, h[1] + 0.02, h[2] + 0.02), (w, h[1] + 0.03, h[2] + 0.05)], 0.013, 0.11))
    if rng.random() < 0.6:
        parts.append(_mirror_stalk((hw - 0.03, h[1] + 0.06, h[2] + 0.02), (hw + 0.08, h[1] + 0.24, h[2] - 0.01)))
    if rng.random() < 0.35:  # screen
        sh = u(0.25, 0.4)
        parts.append(_blob([(0.17, h[1] + 0.04, h[2] - 0.09), (0.15, h[1] + 0.04 + sh, h[2] - 0.05 + 0.3 * sh),
                            (0.19, h[1] + 0.08, h[2] - 0.06)], 0.01))
    if rng.random() < 0.3:  # top box on a rack
        tb = (u(0.3, 0.36), u(0.2, 0.26), u(0.28, 0.34))
        z = C.tail - 0.12
        parts.append(box((0, C.ys - 0.06, z), (0.24, 0.03, 0.26)))
        parts.append(qhull_rounded_box((0, C.ys - 0.05 + tb[1] / 2, z), tb, 0.05))
    return parts


def _classic_scooter(rng: np.random.Generator) -> list[Manifold]:
    """Tiny wheels, a deep front fender, a raked leg shield, a flat floor and bulbous side cowls."""
    layout = _classic_layout(rng)
    parts: list[Manifold] = []
    for section in (_classic_front, _classic_shield, _classic_rear, _classic_headset):
        parts += section(rng, layout)
    return parts
