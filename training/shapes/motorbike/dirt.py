"""Dirt bikes and supermotos: long-travel fork, knobby tyres, compact single, plastics, high pipe."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from training.shapes.parts import (
    Manifold,
    box,
    cylinder_between,
    ellipsoid,
    mirrored,
    qhull_capsule,
    qhull_rounded_box,
    qhull_tube,
    union,
)

from .common import (
    _band,
    _bar,
    _blob,
    _Chassis,
    _fork,
    _front_discs,
    _mirror_stalk,
    _pegs,
    _swingarm,
    _Tyre,
    _wheel,
    _xyz,
)

# --------------------------------------------------------------------------- dirt bike


@dataclass
class _Dirt:
    """A dirt bike as its sections lay it out: the chassis and swingarm pivot, the seat height,
    the engine block (``engine``) and the tail tip (``plastics``)."""

    ch: _Chassis
    supermoto: bool
    pivot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pivot_x: float = 0.12
    ys: float = 0.0  # seat top
    ze0: float = 0.0  # engine block front, rear, bottom, top
    ze1: float = 0.0
    ye0: float = 0.0
    ye1: float = 0.0
    tilt: float = 0.0  # cylinder tilt forward, degrees
    base: np.ndarray = field(default_factory=lambda: np.zeros(3))  # cylinder base
    tail: tuple[float, float] = (0.0, 0.0)  # tail tip (z, y)


def _dirt_chassis(rng: np.random.Generator) -> tuple[_Dirt, list[Manifold]]:
    """Knobby wire wheels (or a supermoto's cast ones), discs, an upside-down fork with optional
    guards, the swingarm."""
    u = rng.uniform
    wb = u(1.44, 1.52)
    supermoto = rng.random() < 0.3  # the same chassis on 17" cast wheels with road tyres
    if supermoto:
        front = _Tyre(u(0.295, 0.305), u(0.04, 0.045), u(0.055, 0.06))
        rear = _Tyre(u(0.305, 0.315), u(0.05, 0.055), u(0.072, 0.082))
    else:
        front = _Tyre(u(0.34, 0.36), u(0.042, 0.048), u(0.038, 0.045))
        rear = _Tyre(u(0.32, 0.345), u(0.05, 0.056), u(0.05, 0.06))
    ch = _Chassis(wb, front, rear, u(25.5, 28.5), u(1.06, 1.18) - (0.04 if supermoto else 0.0), u(0.17, 0.21),
                  front.axial + u(0.05, 0.065))
    if supermoto:
        style, spokes, knobs = str(rng.choice(["cast", "split"])), int(rng.choice([5, 6])), (0, 0)
    else:
        style, spokes = "wire", int(rng.integers(12, 16))
        knobs = (2 * int(rng.integers(10, 14)), 2 * int(rng.integers(10, 14)))
    parts = _wheel(ch.front_axle, front, style, spokes, ch.fork_x - 0.03, u(0, np.pi), knobs=knobs[0])
    parts += _wheel(ch.rear_axle, rear, style, spokes, rear.axial + 0.02, u(0, np.pi), knobs=knobs[1])
    parts += _front_discs(ch, u(0.14, 0.15) if supermoto else u(0.12, 0.135))
    parts += _fork(ch, u(0.03, 0.034), u(0.022, 0.025), upside_down=True, split=u(0.4, 0.5))
    if not supermoto and rng.random() < 0.6:  # fork guards
        guard = qhull_rounded_box(_xyz(ch.fork_x, ch.front_axle + 0.2 * ch.axis), (0.03, 0.25, 0.05), 0.01)
        parts.append(mirrored(guard.translate((0.0, 0.0, -0.02))))
    D = _Dirt(ch, supermoto, pivot=np.array([0.0, u(0.5, 0.56), wb - u(0.58, 0.63)]))
    parts += _swingarm(ch, D.pivot, D.pivot_x)
    D.ys = u(0.93, 1.0)
    return D, parts


def _dirt_engine(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """A compact single with a forward-tilted cylinder, a skid plate."""
    u, hb = rng.uniform, D.ch.head_bottom
    D.ze0, D.ze1 = D.ch.front.r + u(0.12, 0.17), D.pivot[2] + 0.02
    D.ye0, D.ye1 = u(0.32, 0.37), D.pivot[1] + 0.06
    ze0, ze1, ye0, ye1 = D.ze0, D.ze1, D.ye0, D.ye1
    parts = [qhull_rounded_box((0, (ye0 + ye1) / 2, (ze0 + ze1) / 2), (0.24, ye1 - ye0, ze1 - ze0), 0.04)]
    D.tilt = u(5.0, 20.0)
    D.base = np.array([0.0, ye1 - 0.03, ze0 + 0.12])
    cyl_len = hb[1] - 0.05 - D.base[1]
    parts.append(qhull_rounded_box((0, cyl_len / 2, 0), (0.14, cyl_len, 0.16), 0.03).rotate((-D.tilt, 0, 0))
                 .translate(tuple(D.base)))
    parts.append(qhull_rounded_box((0, ye0 - 0.02, (ze0 + ze1) / 2), (0.2, 0.03, ze1 - ze0 + 0.05), 0.01))
    return parts


def _dirt_frame(D: _Dirt) -> list[Manifold]:
    """A downtube to a cradle, spars to the pivot, the subframe; the mono-shock."""
    hb, ht, pivot, pivot_x, ys, wb = D.ch.head_bottom, D.ch.head_upper, D.pivot, D.pivot_x, D.ys, D.ch.wheelbase
    down = [hb + [0, 0.01, 0.03], (0.0, D.ye0 + 0.15, D.ze0 - 0.02), (0.06, D.ye0 - 0.02, D.ze0 + 0.04),
            (0.07, D.ye0 - 0.02, D.ze1 - 0.06), (pivot_x, pivot[1] - 0.04, pivot[2])]
    spar = [(0.03, ht[1] - 0.03, ht[2] + 0.03), (0.09, ys - 0.12, pivot[2] - 0.15),
            (pivot_x, pivot[1] + 0.05, pivot[2])]
    sub = [(0.09, ys - 0.12, pivot[2] - 0.15), (0.08, ys - 0.08, wb - 0.1)]
    return [mirrored(union([qhull_tube(down, 0.02), qhull_tube(spar, 0.022), qhull_tube(sub, 0.015),
                            qhull_tube([(pivot_x, pivot[1] + 0.05, pivot[2]), sub[1]], 0.013)])),
            cylinder_between((0, pivot[1] - 0.02, pivot[2] + 0.16), (0, ys - 0.1, pivot[2] - 0.04), 0.025),
            cylinder_between((0, pivot[1] + 0.05, pivot[2] + 0.13), (0, ys - 0.2, pivot[2] + 0.0), 0.04,
                             segments=14),
            box((0, pivot[1] - 0.02, pivot[2] + 0.14), (2 * pivot_x, 0.04, 0.05))]


def _dirt_plastics(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """A narrow tank, radiator shrouds, the long flat seat, side panels, the high fender, the tail."""
    u, ch, ys, wb = rng.uniform, D.ch, D.ys, D.ch.wheelbase
    hb, ht = ch.head_bottom, ch.head_upper
    z_s0 = hb[2] + u(0.3, 0.36)
    parts = [_blob([(0.06, ht[1] - 0.05, ht[2] + 0.07), (0.08, hb[1] - 0.12, hb[2] + 0.08),
                    (0.1, ys + 0.01, z_s0), (0.09, ys - 0.16, z_s0)], 0.03)]
    shroud = _blob([(0.1, ht[1] - 0.06, hb[2] + 0.16), (0.13, ht[1] - 0.1, hb[2] + 0.03),
                    (0.15, D.ye1 + 0.06, hb[2] + 0.05), (0.13, D.ye1 + 0.03, z_s0 - 0.05)], 0.018, mirror=False)
    parts.append(mirrored(shroud))
    z_s1 = wb - u(0.0, 0.08)
    parts.append(_blob([(0.1, ys, z_s0 + 0.02), (0.11, ys + 0.01, z_s1), (0.08, ys - 0.07, z_s0),
                        (0.09, ys - 0.06, z_s1)], 0.022))
    panel = _blob([(0.12, ys - 0.05, wb - 0.45), (0.13, ys - 0.06, wb - 0.12), (0.12, ys - 0.24, wb - 0.4),
                   (0.11, ys - 0.13, wb - 0.12)], 0.015, mirror=False)
    parts.append(mirrored(panel))
    lift = u(0.03, 0.12)
    D.tail = (wb + u(0.25, 0.33), ys + lift)
    parts.append(_band([(z_s1 - 0.15, ys - 0.05), (wb + 0.1, ys - 0.03 + lift / 3), D.tail], 0.024, u(0.17, 0.21)))
    hb_c = hb - 0.035 * ch.axis
    parts.append(_band([(hb_c[2] - u(0.3, 0.38), hb_c[1] - 0.08), (hb_c[2] - 0.12, hb_c[1] - 0.035),
                        (hb_c[2] + 0.05, hb_c[1] - 0.04), (hb_c[2] + u(0.18, 0.24), hb_c[1] - 0.11)],
                       0.024, 2 * ch.fork_x - 0.02))
    return parts


def _dirt_cockpit(rng: np.random.Generator, D: _Dirt) -> list[Manifold]:
    """The number plate (with a headlight and tail light on an enduro), bars with a crossbar pad,
    mirrors on an enduro, pegs."""
    u, ch, ht, tail = rng.uniform, D.ch, D.ch.head_upper, D.tail
    plate = qhull_rounded_box((0, 0, 0), (u(0.2, 0.25), u(0.22, 0.28), 0.03), 0.02).rotate((ch.rake, 0, 0))
    ahead = np.array([0.0, np.sin(np.radians(ch.rake)), -np.cos(np.radians(ch.rake))])
    pc = ch.head_bottom + 0.07 * ch.axis + 0.06 * ahead
    parts = [plate.translate(tuple(pc)), box(ch.head_bottom + 0.07 * ch.axis + 0.03 * ahead, (0.06, 0.06, 0.06))]
    enduro = rng.random() < 0.5  # road-legal: headlight, tail light, mirrors
    if enduro:
        parts.append(ellipsoid(pc + 0.015 * ahead, (0.06, 0.045, 0.03), 12))
        parts.append(qhull_rounded_box((0, tail[1] - 0.03, tail[0] - 0.06), (0.1, 0.05, 0.06), 0.015))
    rise = u(0.06, 0.11)
    w = u(0.38, 0.42)
    parts.append(mirrored(cylinder_between(ht + [0.04, 0, 0], ht + [0.04, rise, 0.0], 0.016, segments=10)))
    parts.append(_bar([(0.0, ht[1] + rise, ht[2]), (0.16, ht[1] + rise + 0.02, ht[2] + 0.01),
                       (w, ht[1] + rise + 0.05, ht[2] + 0.05)], 0.013))
    pad = np.array([0.12, ht[1] + rise + 0.07, ht[2] + 0.01])  # crossbar pad
    parts.append(qhull_capsule(pad * [-1, 1, 1], pad, 0.022, 10))
    parts.append(mirrored(cylinder_between((0.1, ht[1] + rise + 0.01, ht[2] + 0.01),
                                           (0.1, ht[1] + rise + 0.07, ht[2] + 0.01), 0.01, segments=8)))
    if enduro:
        parts.append(_mirror_stalk((w - 0.12, ht[1] + rise + 0.05, ht[2] + 0.05),
                                   (w - 0.06, ht[1] + rise + 0.25, ht[2])))
    parts.append(_pegs(0.06, 0.2, D.pivot[1] - 0.08, D.pivot[2] - 0.07))
    return parts


def _dirt_pipe(D: _Dirt) -> Manifold:
    """The high pipe from the cylinder's port, along the frame, to a muffler under the tail."""
    pivot = D.pivot
    port = D.base + 0.09 * np.array([0, np.cos(np.radians(D.tilt)), -np.sin(np.radians(D.tilt))]) + [0, -0.01, -0.08]
    m0 = np.array([0.15, pivot[1] + 0.1, pivot[2] + 0.12])
    m1 = np.array([0.15, D.ys - 0.08, D.ch.wheelbase - 0.02])
    pipe = [qhull_tube([_xyz(0.04, port), _xyz(0.11, port + [0, -0.08, -0.04]), (0.14, D.ye1 - 0.02, D.ze0 + 0.05),
                        (0.15, pivot[1] + 0.05, pivot[2] - 0.05), m0], 0.022),
            qhull_capsule(m0, m1, 0.045, 12)]
    return mirrored(union(pipe))


def _dirt(rng: np.random.Generator) -> list[Manifold]:
    """Tall and light: long-travel fork, knobby tyres, a compact single, plastics, high pipe."""
    layout, parts = _dirt_chassis(rng)
    parts += _dirt_engine(rng, layout) + _dirt_frame(layout) + _dirt_plastics(rng, layout)
    return parts + _dirt_cockpit(rng, layout) + [_dirt_pipe(layout)]
