"""Scooters: small wheels, step-through floor, leg shield, bulbous rear body, handlebar cowl."""
from __future__ import annotations

from dataclasses import dataclass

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
    wheel_x,
)

from .common import _arc_fender, _bar, _blob, _Chassis, _mirror_stalk, _Tyre, _wheel

# --------------------------------------------------------------------------- scooter


@dataclass
class _Scooter:
    """A scooter as its sections lay it out, front to back: the chassis, then the floor and leg
    shield (``floor``), the rear body (``rear_body``) whose heights the cowl and top box use."""

    ch: _Chassis
    y_fl: float = 0.0  # floor top
    fl_w: float = 0.0  # floor half width
    z_f0: float = 0.0  # floor front
    z_f1: float = 0.0  # floor rear
    top_y: float = 0.0  # leg shield top
    top_z: float = 0.0
    nose_y: float = 0.0  # nose panel top
    nz: float = 0.0
    ys: float = 0.0  # seat top
    tail: float = 0.0  # tail tip z


def _scooter_wheels(rng: np.random.Generator) -> tuple[_Scooter, list[Manifold]]:
    """Small cast, disc or split-spoke wheels on a short chassis."""
    u = rng.uniform
    wb = u(1.22, 1.4)
    r = u(0.2, 0.27)
    front = _Tyre(r, u(0.042, 0.052), u(0.045, 0.058))
    rear = _Tyre(r * u(0.95, 1.05), u(0.045, 0.055), u(0.05, 0.062))
    ch = _Chassis(wb, front, rear, u(24.0, 30.0), u(0.88, 0.98), u(0.2, 0.26), front.axial + 0.035)
    style = str(rng.choice(["cast", "disc", "split"]))
    spokes = int(rng.choice([5, 6, 7]))
    parts = _wheel(ch.front_axle, front, style, spokes, ch.fork_x - 0.02, u(0, np.pi))
    parts += _wheel(ch.rear_axle, rear, style, spokes, rear.axial + 0.02, u(0, np.pi))
    return _Scooter(ch), parts


def _scooter_fork(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """A short fork to a crown above the fender, then a steering column up into the cowl."""
    ch, front = S.ch, S.ch.front
    crown = ch.front_axle + (front.r + 0.08) / ch.axis[1] * ch.axis
    fx = np.array([ch.fork_x, 0, 0])
    return [mirrored(cylinder_between(ch.front_axle - 0.03 * ch.axis + fx, crown + fx, 0.024)),
            wheel_x(ch.front_axle, 0.016, 2 * ch.fork_x + 0.04),
            qhull([cylinder_between(crown + s * fx - 0.025 * ch.axis, crown + s * fx + 0.025 * ch.axis, 0.03,
                                    segments=12) for s in (-1, 1)]),
            cylinder_between(crown, ch.head_upper + 0.05 * ch.axis, 0.03),
            _arc_fender(ch.front_axle, front.r + 0.02, 0.022, front.axial + 0.015, rng.uniform(20, 40),
                        rng.uniform(150, 170)),
            box(crown - [0, 0.03, 0], (2 * ch.fork_x, 0.04, 0.08))]


def _scooter_floor(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The floor, the leg shield with its nose panel, an optional centre tunnel."""
    u, ch, ht = rng.uniform, S.ch, S.ch.head_upper
    S.y_fl = u(0.26, 0.33)
    S.fl_w = u(0.16, 0.21)
    S.z_f0 = ch.front.r * u(1.2, 1.35) + 0.03
    S.z_f1 = ch.wheelbase - ch.rear.r - u(0.25, 0.38)
    y_fl, fl_w, z_f0, z_f1 = S.y_fl, S.fl_w, S.z_f0, S.z_f1
    parts = [qhull_rounded_box((0, y_fl - 0.05, (z_f0 + z_f1) / 2), (2 * fl_w, 0.1, z_f1 - z_f0 + 0.1), 0.03)]
    S.top_y = ht[1] - u(0.06, 0.12)
    S.top_z = ht[2] + u(0.0, 0.06)
    top_y, top_z = S.top_y, S.top_z
    sw_b, sw_t = fl_w + u(0.04, 0.08), u(0.15, 0.21)
    bulge = u(0.03, 0.08)  # the shield curves forward between floor and cowl
    parts.append(_blob([(sw_b, y_fl - 0.05, z_f0 - 0.03), (sw_b, y_fl - 0.05, z_f0 + 0.05),
                        (sw_t, top_y, top_z - 0.03), (sw_t, top_y, top_z + 0.03), (0.0, top_y + 0.04, top_z),
                        (0.0, (y_fl + top_y) / 2, (z_f0 + top_z) / 2 - 0.02 - bulge)], 0.025))
    S.nose_y = 2 * ch.front.r + u(0.07, 0.11)
    S.nz = ch.front_axle[2] + (S.nose_y - ch.front.r) * np.tan(np.radians(ch.rake))
    nose = [(0.07, S.nose_y, S.nz - 0.07), (0.07, S.nose_y, S.nz + 0.06), (0.11, top_y - 0.03, top_z - 0.08),
            (0.11, top_y - 0.03, top_z), (sw_b - 0.04, y_fl + 0.02, z_f0 + 0.02)]
    parts.append(_blob(nose, 0.025))
    if rng.random() < 0.35:
        parts.append(_blob([(0.07, y_fl, z_f0 + 0.05), (0.06, y_fl + u(0.1, 0.18), (z_f0 + z_f1) / 2),
                            (0.09, y_fl, z_f1 + 0.05)], 0.03))
    return parts


def _scooter_rear(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The rear body over the engine and the top of the rear wheel, the seat, the tail light; the
    swing unit and the muffler beside the rear wheel."""
    u, rear, wb = rng.uniform, S.ch.rear, S.ch.wheelbase
    S.ys = ys = u(0.74, 0.82)
    bw = u(0.17, 0.21)
    S.tail = tail = wb + u(0.15, 0.28)
    body_low = u(rear.r + 0.05, 2 * rear.r - 0.02)
    top = ys - 0.09
    z_front = S.z_f1 + u(0.14, 0.26)
    parts = [_blob([(S.fl_w - 0.04, S.y_fl - 0.06, S.z_f1), (0.1, top, z_front),
                    (0.75 * bw, S.y_fl - 0.02, S.z_f1 + 0.12), (bw, top - 0.06, wb - 0.28),
                    (0.8 * bw, body_low + 0.03, wb - 0.3), (bw - 0.02, top - 0.05, wb - 0.02),
                    (0.7 * bw, body_low, wb + 0.02), (0.06, top + 0.01, tail), (0.05, top - 0.1, tail - 0.03)], 0.05)]
    seat_hump = u(0.0, 0.04)
    parts.append(_blob([(0.11, ys - 0.03, z_front + 0.02), (0.14, ys - 0.03, wb - 0.2),
                        (0.11, ys - 0.03 + seat_hump, wb - 0.05), (0.09, ys - 0.04 + seat_hump, tail - 0.12),
                        (0.11, top - 0.01, z_front), (0.1, top, tail - 0.1)], 0.035))
    parts.append(qhull_rounded_box((0, ys - 0.14, tail + 0.02), (0.14, 0.05, 0.04), 0.012))
    arm_x = rear.axial + 0.04
    parts.append(qhull_rounded_box((0, 0.26, wb - rear.r - 0.14), (0.24, 0.22, 0.26), 0.04))
    arm = qhull([box((arm_x, 0.25, wb - rear.r - 0.1), (0.05, 0.14, 0.1)),
                 box((arm_x, rear.r, wb), (0.05, 0.08, 0.08))])
    muffler = qhull_capsule((arm_x + 0.07, rear.r - 0.02, wb - 0.32), (arm_x + 0.08, rear.r + 0.06, wb + 0.12),
                            0.045, 12)
    bracket = cylinder_between((arm_x, rear.r, wb - 0.2), (arm_x + 0.08, rear.r + 0.02, wb - 0.2), 0.02)
    parts.append(mirrored(union([arm, muffler, bracket])))
    parts.append(wheel_x(S.ch.rear_axle, 0.02, 2 * arm_x + 0.04))
    return parts


def _scooter_cowl(rng: np.random.Generator, S: _Scooter) -> list[Manifold]:
    """The handlebar cowl with its headlight, bars, mirrors, optional screen and top box."""
    u, ht, ys, tail, wb = rng.uniform, S.ch.head_upper, S.ys, S.tail, S.ch.wheelbase
    cowl_w = u(0.14, 0.2)
    cowl = [(cowl_w, ht[1] + 0.04, ht[2] - 0.04), (cowl_w, ht[1] + 0.04, ht[2] + 0.06), (0.06, ht[1] + 0.1, ht[2]),
            (0.08, ht[1] - 0.06, ht[2] - 0.06), (0.08, ht[1] - 0.06, ht[2] + 0.06)]
    parts = [_blob(cowl, 0.03)]
    if rng.random() < 0.5:
        parts.append(ellipsoid((0, ht[1] + 0.04, ht[2] - 0.08), (0.07, 0.05, 0.04), 14))
    else:
        parts.append(ellipsoid((0, (S.nose_y + S.top_y) / 2, (S.nz + S.top_z) / 2 - 0.1), (0.08, 0.055, 0.04), 14))
    w = u(0.3, 0.36)
    parts.append(_bar([(cowl_w, ht[1] + 0.04, ht[2] + 0.02), (w, ht[1] + 0.05, ht[2] + 0.06)], 0.013, 0.11))
    parts.append(_mirror_stalk((cowl_w - 0.02, ht[1] + 0.07, ht[2] + 0.02),
                               (cowl_w + 0.08, ht[1] + 0.25, ht[2] - 0.02)))
    if rng.random() < 0.4:
        sh = u(0.25, 0.4)
        parts.append(_blob([(0.15, ht[1] + 0.06, ht[2] - 0.06), (0.14, ht[1] + 0.06 + sh, ht[2] - 0.04 + 0.35 * sh),
                            (0.17, ht[1] + 0.1, ht[2] - 0.02)], 0.011))
    if rng.random() < 0.45:
        tb = (u(0.3, 0.38), u(0.22, 0.28), u(0.3, 0.36))
        parts.append(box((0, ys - 0.03, tail - 0.1), (0.26, 0.04, 0.28)))
        parts.append(qhull_rounded_box((0, ys + tb[1] / 2 - 0.02, tail - 0.1), tb, 0.05))
    else:
        parts.append(mirrored(qhull_tube([(0.1, ys - 0.04, wb - 0.15), (0.13, ys + 0.02, wb - 0.05),
                                          (0.08, ys + 0.02, tail - 0.04), (0.0, ys + 0.02, tail - 0.02)], 0.014)))
    return parts


def _scooter(rng: np.random.Generator) -> list[Manifold]:
    """Small wheels, a step-through floor behind a leg shield, a bulbous rear body, a cowl."""
    layout, parts = _scooter_wheels(rng)
    for section in (_scooter_fork, _scooter_floor, _scooter_rear, _scooter_cowl):
        parts += section(rng, layout)
    return parts
