"""Sport, touring and naked bikes: one layout (``_road_layout``), then chassis, engine, body and a
front of each kind."""
from __future__ import annotations

from dataclasses import dataclass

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
    wheel_x,
)

from .common import (
    _arc_fender,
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

# --------------------------------------------------------------------------- road bikes


@dataclass(frozen=True)
class _Road:
    """Layout of a sport, touring or naked bike: chassis, seat, engine block and tail."""

    kind: str
    ch: _Chassis
    pivot: np.ndarray  # swingarm pivot on X = 0
    pivot_x: float  # half width of the frame at the pivot
    ys: float  # seat top
    z_s0: float  # seat front
    z_s1: float  # seat rear
    engine: tuple[float, float, float, float, float]  # crankcase z0, z1, y0, y1 and width
    tail: tuple[float, float, float]  # tail tip height, tail tip z, tail half width
    half_faired: bool  # sport: upper fairing only, engine on show
    adventure: bool  # touring: tall, 21" wire front wheel, beak, small fairing
    boxer: bool  # touring: cylinders sticking out sideways


def _road_layout(rng: np.random.Generator, kind: str) -> _Road:
    u = rng.uniform
    half_faired = kind == "sport" and rng.random() < 0.35
    adventure = kind == "touring" and rng.random() < 0.45
    boxer = kind == "touring" and rng.random() < 0.5
    if kind == "sport":
        wb, rake, head_top = u(1.36, 1.46), u(22.5, 25.5), u(0.84, 0.92)
        front = _Tyre(u(0.295, 0.31), u(0.04, 0.046), u(0.055, 0.062))
        rear = _Tyre(u(0.3, 0.32), u(0.05, 0.058), u(0.088, 0.102))
    elif adventure:
        wb, rake, head_top = u(1.5, 1.6), u(26.0, 28.0), u(1.08, 1.18)
        front = _Tyre(u(0.34, 0.355), u(0.042, 0.048), u(0.045, 0.05))
        rear = _Tyre(u(0.32, 0.335), u(0.05, 0.056), u(0.07, 0.08))
    elif kind == "touring":
        wb, rake, head_top = u(1.5, 1.62), u(25.5, 28.0), u(0.92, 1.0)
        front = _Tyre(u(0.3, 0.315), u(0.042, 0.048), u(0.055, 0.062))
        rear = _Tyre(u(0.31, 0.325), u(0.05, 0.056), u(0.075, 0.09))
    else:
        wb, rake, head_top = u(1.38, 1.5), u(23.5, 26.5), u(0.94, 1.03)
        front = _Tyre(u(0.295, 0.31), u(0.04, 0.046), u(0.055, 0.062))
        rear = _Tyre(u(0.3, 0.32), u(0.048, 0.056), u(0.075, 0.095))
    ch = _Chassis(wb, front, rear, rake, head_top, u(0.15, 0.19),
                  front.axial + u(0.05, 0.065) + (0.01 if kind == "touring" else 0.0))
    pivot = np.array([0.0, u(0.4, 0.47) + (0.08 if adventure else 0.0), wb - u(0.55, 0.61)])
    ys = u(0.79, 0.86) + (0.06 if adventure else 0.0)
    engine = (front.r + u(0.07, 0.1), pivot[2] + 0.02, u(0.15, 0.2), pivot[1] + u(0.05, 0.1), u(0.28, 0.36))
    if kind == "sport":
        yt, tl = ys + u(0.09, 0.17), u(0.08, 0.18)
    elif kind == "naked":
        yt, tl = ys + u(0.03, 0.1), u(0.04, 0.14)
    else:
        yt, tl = ys + u(0.04, 0.07), u(0.1, 0.16)
    return _Road(kind, ch, pivot, u(0.12, 0.15), ys, ch.head_bottom[2] + u(0.42, 0.5), wb - u(0.2, 0.3), engine,
                 (yt, wb + tl, 0.17 if kind == "touring" else 0.12), half_faired, adventure, boxer)


def _road_chassis(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Wheels, brakes, fork, swingarm and frame: twin spars, or a tube trellis on naked bikes."""
    u, ch, pivot, px = rng.uniform, L.ch, L.pivot, L.pivot_x
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    style = "wire" if L.adventure else str(rng.choice(["cast", "split"] + (["wire"] if L.kind == "touring" else [])))
    spokes = int(rng.choice([3, 5, 6])) if style != "wire" else int(rng.integers(12, 17))
    parts = _wheel(ch.front_axle, ch.front, style, spokes, ch.fork_x - 0.03, u(0, np.pi))
    parts += _wheel(ch.rear_axle, ch.rear, style, spokes, ch.rear.axial + 0.02, u(0, np.pi))
    parts += _front_discs(ch, u(0.14, 0.16))
    parts += _fork(ch, u(0.027, 0.032), u(0.02, 0.023), upside_down=bool(rng.random() < 0.65))
    parts += _swingarm(ch, pivot, px)
    if L.kind == "naked" and rng.random() < 0.6:
        top = [(0.03, ht[1] - 0.03, ht[2] + 0.02), (0.11, L.ys - 0.11, pivot[2] - 0.16),
               (px, pivot[1] + 0.05, pivot[2])]
        low = [(0.03, hb[1] + 0.01, hb[2] + 0.02), (0.13, pivot[1] + 0.1, hb[2] + 0.3),
               (px, pivot[1] - 0.04, pivot[2] - 0.03)]
        rail_end = (0.09, L.ys - 0.09, wb - 0.12)
        tubes = [qhull_tube(top, 0.016), qhull_tube(low, 0.016), qhull_tube([top[1], low[1]], 0.014),
                 qhull_tube([top[0], low[1]], 0.014),
                 qhull_tube([top[1], rail_end], 0.013), qhull_tube([top[2], rail_end], 0.013)]
        parts.append(mirrored(union(tubes)))
    else:
        spar = _blob([(0.045, hb[1] + 0.02, hb[2] + 0.02, 0.04), (0.045, ht[1] - 0.02, ht[2], 0.04),
                      (0.13, L.ys - 0.13, pivot[2] - 0.1, 0.045), (px, pivot[1] + 0.05, pivot[2] + 0.01, 0.04),
                      (px, pivot[1] - 0.06, pivot[2], 0.04)], 0.04, mirror=False)
        parts.append(mirrored(spar))
    return parts


def _road_engine(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Crankcase, forward-tilted cylinder block (finned on some naked bikes), covers, radiator,
    boxer cylinders, and the exhaust: side, under-seat or belly muffler, or low touring pipes."""
    u, ch, pivot = rng.uniform, L.ch, L.pivot
    hb, wb = ch.head_bottom, ch.wheelbase
    ze0, ze1, ye0, ye1, ew = L.engine
    parts = [qhull_rounded_box((0, (ye0 + ye1) / 2, (ze0 + ze1) / 2), (ew, ye1 - ye0, ze1 - ze0), 0.04)]
    tilt = np.radians(u(18, 34))
    up = np.array([0.0, np.cos(tilt), -np.sin(tilt)])
    fwd = np.array([0.0, -np.sin(tilt), -np.cos(tilt)])
    base = np.array([0.0, ye1 - 0.03, ze0 + 0.14])
    block_len = (min(L.ys - 0.1, hb[1] - 0.02) - base[1]) / np.cos(tilt)
    finned = L.kind == "naked" and rng.random() < 0.5
    block = qhull_rounded_box((0, block_len / 2, 0), (0.85 * ew, block_len, 0.2), 0.03)
    if finned:
        block = union([block] + [box((0, block_len * f, 0), (0.85 * ew + 0.04, 0.022, 0.23))
                                 for f in np.linspace(0.2, 0.75, 5)])
    parts.append(block.rotate((-np.degrees(tilt), 0.0, 0.0)).translate(tuple(base)))
    parts.append(mirrored(ellipsoid((ew / 2, ye0 + 0.11, ze0 + 0.11), (0.03, 0.085, 0.085), 16)))
    if not finned and L.kind != "touring":
        rad = qhull_rounded_box((0, 0, 0), (ew * 1.05, hb[1] - ye1 + 0.06, 0.05), 0.015)
        rad_c = (0.0, (ye1 + hb[1]) / 2 + 0.02, ch.front.r + u(0.14, 0.18))
        parts.append(rad.rotate((ch.rake, 0.0, 0.0)).translate(rad_c))
    if L.boxer:
        cy = ye1 - 0.06
        parts.append(mirrored(union([cylinder_between((0.1, cy, ze0 + 0.14), (0.37, cy + 0.04, ze0 + 0.1), 0.065),
                                     qhull_rounded_box((0.38, cy + 0.04, ze0 + 0.1), (0.07, 0.15, 0.18), 0.03)])))

    pipes = []
    if not (L.kind == "sport" and not L.half_faired):  # headers behind a full fairing are left out
        port = base + 0.1 * up + 0.1 * fwd
        for x in (0.05 * ew / 0.3, 0.12 * ew / 0.3):
            pipes.append(qhull_tube([(x, port[1], port[2]), (x, ye0 + 0.07, ze0 - 0.03),
                                     (0.5 * x, ye0 - 0.01, ze0 + 0.14), (0.06, ye0 - 0.01, ze1 - 0.08)], 0.018))
    collector = (0.06, ye0 - 0.01, ze1 - 0.08)
    exhaust = {"sport": str(rng.choice(["side", "under", "belly"])), "touring": "low",
               "naked": str(rng.choice(["side", "under"]))}[L.kind]
    mx = ch.rear.axial + 0.12
    if exhaust == "side":
        m0 = np.array([mx, pivot[1] + 0.02, pivot[2] + 0.12])
        rise = np.radians(u(10, 25))
        m1 = m0 + u(0.38, 0.5) * np.array([0.0, np.sin(rise), np.cos(rise)])
        pipes += [qhull_tube([collector, (mx - 0.02, pivot[1] - 0.1, pivot[2] - 0.02), m0], 0.024),
                  cylinder_between(m0, m1, u(0.048, 0.06), segments=16), wheel_x(m0 * [0, 1, 1], 0.02, 2 * mx)]
    elif exhaust == "under":
        m0, m1 = np.array([0.07, L.ys - 0.14, wb - 0.3]), np.array([0.07, L.ys - 0.06, wb + 0.02])
        pipes += [qhull_tube([collector, (0.06, pivot[1] - 0.07, pivot[2] + 0.06), m0], 0.024),
                  qhull_capsule(m0, m1, 0.045, 12)]
    elif exhaust == "belly":
        pipes += [qhull_rounded_box((0.0, ye0 - 0.02, (ze0 + ze1) / 2 + 0.05), (0.24, 0.1, ze1 - ze0), 0.04),
                  cylinder_between((0.1, ye0 - 0.02, ze1), (0.13, ye0 + 0.02, ze1 + 0.12), 0.03)]
    else:
        m0, m1 = np.array([mx + 0.05, 0.3, wb - 0.45]), np.array([mx + 0.05, 0.36, wb + 0.08])
        pipes += [qhull_tube([collector, (mx, 0.22, pivot[2] - 0.05), m0], 0.024), qhull_capsule(m0, m1, 0.05, 14)]
    parts.append(mirrored(union(pipes)))
    return parts


def _road_body(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Tank, seat, tail with light and plate (or a pillion pad), fenders, optional hugger, pegs."""
    u, ch, pivot, ys = rng.uniform, L.ch, L.pivot, L.ys
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    touring = L.kind == "touring"
    y_tank = ch.head_top + (u(0.0, 0.05) if touring else u(-0.02, 0.04))
    tank_w = u(0.15, 0.18) if touring else u(0.12, 0.15)
    zm = (ht[2] + L.z_s0) / 2
    parts = [_blob([(0.07, y_tank - 0.04, ht[2] + 0.08), (0.1, hb[1] - 0.08, hb[2] + 0.1), (tank_w, y_tank - 0.03, zm),
                    (0.0, y_tank, zm), (tank_w, ys - 0.1, zm + 0.05), (0.1, ys + 0.04, L.z_s0 + 0.02),
                    (0.09, ys - 0.12, L.z_s0 - 0.02)], 0.035)]
    seat_w = 0.16 if touring else 0.12
    parts.append(_blob([(seat_w - 0.03, ys - 0.025, L.z_s0 + 0.02), (seat_w, ys - 0.025, L.z_s1),
                        (seat_w - 0.04, ys - 0.1, L.z_s0), (seat_w - 0.01, ys - 0.13, L.z_s1)], 0.025))
    yt, zt, tail_w = L.tail
    parts.append(_blob([(tail_w, ys - 0.03, L.z_s1 - 0.06), (tail_w, ys - 0.15, L.z_s1 - 0.1), (0.05, yt, zt - 0.06),
                        (0.03, yt - 0.03, zt), (0.03, yt - 0.1, zt - 0.03),
                        (tail_w - 0.03, yt - 0.02, (L.z_s1 + zt) / 2)], 0.025))
    parts.append(box((0, yt - 0.06, zt + 0.01), (0.12, 0.04, 0.04)))  # tail light
    if touring:  # raised pillion pad
        parts.append(_blob([(0.14, ys + 0.05, L.z_s1 + 0.02), (0.14, ys + 0.05, wb - 0.05), (0.14, ys - 0.05, L.z_s1),
                            (0.14, ys - 0.05, wb - 0.05)], 0.03))
    else:  # number-plate hanger
        plate = qhull_rounded_box((0, 0, 0), (0.19, 0.13, 0.02), 0.008).rotate((-20.0, 0.0, 0.0))
        parts += [plate.translate((0.0, yt - 0.25, zt - 0.02)),
                  cylinder_between((0, yt - 0.08, zt - 0.08), (0, yt - 0.2, zt - 0.03), 0.012, segments=10)]

    fender_r = ch.front.r + 0.02
    parts.append(_arc_fender(ch.front_axle, fender_r, 0.022, ch.front.axial + 0.012, 40, 165 if touring else 150))
    brace = ch.front_axle + (fender_r + 0.012) * ch.axis
    parts.append(qhull_capsule(_xyz(-ch.fork_x, brace), _xyz(ch.fork_x, brace), 0.014, 8))
    if L.kind == "sport" and rng.random() < 0.5:  # hugger over the rear tyre, braced to the arm
        arm_x = ch.rear.axial + 0.04
        parts.append(_arc_fender(ch.rear_axle, ch.rear.r + 0.015, 0.02, ch.rear.axial + 0.015, 60, 160))
        zb = wb - 0.21
        y_arm = pivot[1] + (ch.rear.r - pivot[1]) * (zb - pivot[2]) / (wb - pivot[2])
        top = ch.rear_axle + (ch.rear.r + 0.025) * np.array([0, np.sin(np.radians(125)), np.cos(np.radians(125))])
        parts.append(mirrored(qhull_capsule((arm_x, y_arm, zb), _xyz(ch.rear.axial, top), 0.012, 8)))
    peg_y, peg_z = (pivot[1], pivot[2]) if L.kind == "sport" else (pivot[1] - 0.06, pivot[2] - 0.1)
    parts.append(_pegs(L.pivot_x - 0.02, L.pivot_x + 0.12, peg_y, peg_z))
    return parts


def _sport_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Upper fairing with screen and one or two headlights, side panels, clip-ons, mirrors."""
    u, ch = rng.uniform, L.ch
    hb, ht = ch.head_bottom, ch.head_upper
    ze0, ze1, ye0, ye1, ew = L.engine
    chin_y = 2 * ch.front.r + 0.09
    zn, yn = hb[2] - u(0.22, 0.3), max(hb[1] - u(0.0, 0.05), chin_y + 0.07)
    parts = [_blob([(0.0, yn, zn), (0.09, yn + 0.015, zn + 0.06), (0.07, hb[1] + 0.1, zn + 0.12),
                    (0.19, hb[1] + 0.07, hb[2] + 0.1), (0.2, chin_y + 0.02, hb[2] + 0.06), (0.08, chin_y, zn + 0.12)],
                   0.03)]
    xs = ew / 2 + 0.03  # the side panels clear the crankcase
    lower = _blob([(0.19, chin_y + 0.04, hb[2] + 0.05), (0.19, hb[1] + 0.0, hb[2] + 0.22),
                   (xs, ye1 + 0.04, ze0 + u(0.2, 0.3)), (xs - 0.02, ye0 + 0.06, ze1 - 0.04),
                   (xs - 0.03, ye0 - 0.03, ze1 - 0.08), (xs - 0.03, ye0 - 0.05, ze0 + 0.12),
                   (0.0, ye0 - 0.09, (ze0 + ze1) / 2), (xs, (ye0 + ye1) / 2, ze0 + 0.01)], 0.025)
    if not L.half_faired:
        parts.append(lower)
    sh = u(0.09, 0.16)
    parts.append(_blob([(0.09, hb[1] + 0.1, zn + 0.11), (0.07, hb[1] + 0.1 + sh, zn + 0.11 + 1.4 * sh),
                        (0.13, hb[1] + 0.07, zn + 0.2)], 0.011))
    if rng.random() < 0.5:
        parts.append(mirrored(ellipsoid((0.055, yn + 0.01, zn + 0.035), (0.045, 0.028, 0.03), 12)))
    else:
        parts.append(ellipsoid((0.0, yn + 0.035, zn + 0.02), (0.075, 0.03, 0.03), 14))
        parts.append(box((0.0, yn - 0.045, zn + 0.04), (0.09, 0.05, 0.06)))  # ram-air intake
    p = ht - 0.05 * ch.axis
    parts.append(_bar([_xyz(ch.fork_x, p), (ch.fork_x + u(0.15, 0.2), p[1] - 0.03, p[2] + 0.08)], 0.013, 0.1))
    parts.append(_mirror_stalk((0.19, hb[1] + 0.08, hb[2] + 0.1), (0.27, hb[1] + 0.13, hb[2] + 0.08)))
    return parts


def _touring_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Wide fairing (or a small one with a beak on adventure bikes), tall screen, bars, panniers,
    optional top box and crash bars."""
    u, ch, ys = rng.uniform, L.ch, L.ys
    hb, ht, wb = ch.head_bottom, ch.head_upper, ch.wheelbase
    ze0, ze1, ye0, ye1, ew = L.engine
    chin_y = 2 * ch.front.r + 0.09
    zn, yn = hb[2] - u(0.3, 0.38), hb[1] + u(-0.02, 0.03)
    fw = u(0.22, 0.27) if L.adventure else u(0.36, 0.42)
    chin = max(chin_y, yn - 0.12)
    parts = [_blob([(0.0, yn, zn), (0.16, yn + 0.02, zn + 0.06), (0.2, hb[1] + 0.16, zn + 0.16),
                    (fw, hb[1] + 0.1, hb[2] + 0.18), (fw + 0.02, hb[1] - 0.22, hb[2] + 0.22),
                    (0.16, chin, zn + 0.12)], 0.035)]
    if L.adventure:  # beak under the headlights, running back into the fairing's chin; skid plate
        beak = [(zn - u(0.08, 0.14), chin - 0.07), (zn + 0.05, chin - 0.02), (zn + 0.16, chin)]
        parts.append(_band(beak, 0.024, 0.16))
        parts.append(qhull_rounded_box((0, ye0 - 0.02, (ze0 + ze1) / 2), (ew + 0.02, 0.03, ze1 - ze0 + 0.04), 0.01))
    elif not L.boxer:
        parts.append(_blob([(fw - 0.06, hb[1] - 0.2, hb[2] + 0.2), (0.28, ye1 + 0.04, ze0 + 0.02),
                            (0.26, ye0 + 0.05, ze0 + 0.05), (0.24, ye1 + 0.05, ze1 - 0.12),
                            (0.2, ye0 + 0.05, ze1 - 0.15)], 0.03))
    sh, lean = (u(0.2, 0.3), u(0.5, 0.8)) if L.adventure else (u(0.3, 0.45), u(0.4, 0.65))
    parts.append(_blob([(0.2, hb[1] + 0.15, zn + 0.16), (u(0.15, 0.21), hb[1] + 0.15 + sh, zn + 0.16 + lean * sh),
                        (0.25, hb[1] + 0.12, zn + 0.22)], 0.012))
    parts.append(mirrored(ellipsoid((0.1, yn + 0.02, zn + 0.04), (0.07, 0.035, 0.03), 12)))
    parts.append(mirrored(ellipsoid((fw + 0.04, hb[1] + 0.08, hb[2] + 0.14), (0.07, 0.045, 0.03), 12)))
    if L.adventure:
        bar = [(0.0, ht[1] + 0.07, ht[2]), (0.16, ht[1] + 0.09, ht[2] + 0.01),
               (u(0.38, 0.42), ht[1] + 0.12, ht[2] + 0.05)]
    else:  # higher and pulled back
        bar = [(0.0, ht[1] + 0.06, ht[2] + 0.04), (0.15, ht[1] + 0.09, ht[2] + 0.08),
               (u(0.3, 0.35), ht[1] + 0.12, ht[2] + 0.2)]
    parts += [_bar(bar, 0.013), cylinder_between(ht, ht + [0, 0.07, 0.04], 0.03)]

    pw, pl = u(0.15, 0.2), u(0.42, 0.52)
    p_bottom, p_top = u(0.3, 0.38) + (0.08 if L.adventure else 0.0), ys - 0.05
    pz = wb - u(0.0, 0.08)
    px = ch.rear.axial + 0.05 + pw / 2
    corner = 0.015 if L.adventure else 0.05  # aluminium cases or moulded bags
    tail_w = L.tail[2]
    parts.append(mirrored(qhull_rounded_box((px, (p_bottom + p_top) / 2, pz), (pw, p_top - p_bottom, pl), corner)))
    parts.append(mirrored(qhull_tube([(tail_w - 0.02, ys - 0.12, L.z_s1), (px - pw / 2 + 0.01, p_top - 0.04,
                                                                      pz - pl / 2 + 0.06)], 0.014)))
    if rng.random() < 0.7:
        tb = (u(0.36, 0.44), u(0.26, 0.32), u(0.32, 0.4))
        parts.append(qhull_rounded_box((0.0, ys + tb[1] / 2 - 0.02, wb + 0.08), tb, corner + 0.01))
        parts.append(box((0.0, ys - 0.04, wb + 0.02), (2 * tail_w - 0.04, 0.05, 0.3)))  # rack
    if rng.random() < (0.8 if L.adventure else 0.4):
        parts.append(mirrored(qhull_tube([(0.08, hb[1] - 0.05, hb[2] + 0.12), (0.3, 0.45, ze0 + 0.03),
                                     (0.28, 0.26, ze0 + 0.14), (0.13, 0.22, ze0 + 0.24)], 0.016)))
    return parts


def _naked_front(rng: np.random.Generator, L: _Road) -> list[Manifold]:
    """Round headlight on brackets, instruments, optional flyscreen, flat bar on risers, mirrors."""
    u, ch = rng.uniform, L.ch
    hb, ht = ch.head_bottom, ch.head_upper
    light_r = u(0.08, 0.1)
    lc = np.array([0.0, hb[1] - 0.05, hb[2] - 0.1 - light_r])
    parts = [cylinder_between(lc - [0, 0, 0.02], lc + [0, 0, 0.09], light_r, segments=20),
             ellipsoid(lc + [0, 0, 0.09], (light_r, light_r, 0.06), 16),
             mirrored(qhull_capsule(_xyz(ch.fork_x, hb - 0.06 * ch.axis), (light_r * 0.8, lc[1], lc[2] + 0.05),
                                    0.013, 8)),
             qhull_rounded_box(ht + [0, 0.04, -0.03], (0.2, 0.06, 0.12), 0.02)]  # instruments
    if rng.random() < 0.5:  # flyscreen
        parts.append(_blob([(0.08, lc[1] + 0.05, lc[2] - 0.02), (0.06, lc[1] + 0.2, lc[2] + 0.08)], 0.011))
    w = u(0.34, 0.4)
    parts.append(mirrored(cylinder_between(ht + [0.04, 0, 0], ht + [0.04, 0.07, 0.0], 0.014, segments=10)))
    parts.append(_bar([(0.0, ht[1] + 0.07, ht[2] + 0.02), (0.15, ht[1] + 0.08, ht[2] + 0.04),
                       (w, ht[1] + 0.11, ht[2] + 0.1)], 0.012))
    parts.append(_mirror_stalk((w - 0.1, ht[1] + 0.1, ht[2] + 0.08), (w - 0.05, ht[1] + 0.3, ht[2] + 0.02)))
    return parts


def _road(rng: np.random.Generator, kind: str) -> list[Manifold]:
    """Sport, touring and naked bikes: twin-spar or trellis frame, inline engine, swingarm."""
    layout = _road_layout(rng, kind)
    front = {"sport": _sport_front, "touring": _touring_front, "naked": _naked_front}[kind]
    return (_road_chassis(rng, layout) + _road_engine(rng, layout) + _road_body(rng, layout)
            + front(rng, layout))
