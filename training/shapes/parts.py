"""Solid building blocks for the procedural CAD families, on top of manifold3d.

Every part is a closed, oriented 2-manifold (a ``manifold3d.Manifold``); a model is the boolean
union of its parts, so the final mesh is watertight with outward normals wherever the real object
is closed. Coordinates follow the canonical frame of DESIGN section 2: +Y up, the front towards
-Z, mirror symmetry across X = 0. Generators build in any convenient unit; ``to_canonical`` centres
and scales at the end.

Symmetry: build one side at x >= 0 and call ``mirrored`` (union with its mirror image), or build
parts centred on X = 0. Boolean union of mirror-symmetric inputs is mirror-symmetric as a surface.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

import manifold3d as m3d
import numpy as np
import trimesh

Manifold = m3d.Manifold
CrossSection = m3d.CrossSection

#: default number of segments around a circle; keeps a model at a few thousand vertices
SEGMENTS = 20


def box(center: Sequence[float], size: Sequence[float]) -> Manifold:
    """Axis-aligned box of ``size`` (3,) centred on ``center`` (3,)."""
    return Manifold.cube(tuple(float(s) for s in size), center=True).translate(tuple(float(c) for c in center))


def rounded_box(center: Sequence[float], size: Sequence[float], radius: float,
                segments: int = 8) -> Manifold:
    """Box with rounded edges: the hull of eight spheres of ``radius`` inside the box."""
    size = np.asarray(size, float)
    r = float(min(radius, 0.49 * size.min()))
    half = size / 2 - r
    spheres = [Manifold.sphere(r, segments).translate(tuple(np.asarray(center) + half * np.array(s)))
               for s in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)]
    return Manifold.batch_hull(spheres)


def sphere(center: Sequence[float], radius: float, segments: int = SEGMENTS) -> Manifold:
    return Manifold.sphere(float(radius), segments).translate(tuple(float(c) for c in center))


def ellipsoid(center: Sequence[float], radii: Sequence[float], segments: int = SEGMENTS) -> Manifold:
    return Manifold.sphere(1.0, segments).scale(tuple(float(r) for r in radii)).translate(
        tuple(float(c) for c in center))


def _frame_to(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking +Z onto the unit vector ``direction``."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def _affine(rot: np.ndarray, offset: np.ndarray) -> list[list[float]]:
    return np.hstack([rot, offset.reshape(3, 1)]).tolist()


def cylinder_between(p0: Sequence[float], p1: Sequence[float], radius: float,
                     radius_top: float | None = None, segments: int = SEGMENTS) -> Manifold:
    """Solid cylinder (or cone frustum) from point ``p0`` to point ``p1`` (3,)."""
    a, b = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(b - a))
    top = radius if radius_top is None else radius_top
    cyl = Manifold.cylinder(length, float(radius), float(top), segments)
    return cyl.transform(_affine(_frame_to(b - a), a))


def capsule_between(p0: Sequence[float], p1: Sequence[float], radius: float,
                    segments: int = 12) -> Manifold:
    """Rod with rounded ends: the hull of two spheres."""
    return Manifold.batch_hull([sphere(p0, radius, segments), sphere(p1, radius, segments)])


def tube_path(points: Sequence[Sequence[float]], radius: float, segments: int = 12) -> Manifold:
    """A bent rod through ``points`` (n, 3): union of capsules between consecutive points."""
    pts = np.asarray(points, float)
    return union(capsule_between(pts[i], pts[i + 1], radius, segments) for i in range(len(pts) - 1))


def torus_x(center: Sequence[float], major: float, minor: float, segments: int = SEGMENTS,
            tube_segments: int = 10) -> Manifold:
    """Torus whose axis is X (a wheel or tyre of a vehicle running along Z)."""
    circle = CrossSection.circle(float(minor), tube_segments).translate((float(major), 0.0))
    ring = Manifold.revolve(circle, segments)  # axis Z
    return ring.rotate((0.0, 90.0, 0.0)).translate(tuple(float(c) for c in center))


def wheel_x(center: Sequence[float], radius: float, width: float, segments: int = SEGMENTS) -> Manifold:
    """Solid disc wheel with axis X, ``width`` along X."""
    c = np.asarray(center, float)
    return cylinder_between(c - [width / 2, 0, 0], c + [width / 2, 0, 0], radius, segments=segments)


def extrude_profile_x(profile_zy: Sequence[Sequence[float]], width: float, center_x: float = 0.0) -> Manifold:
    """Extrude a side profile along X.

    ``profile_zy`` (n, 2): a simple polygon in the (z, y) side-view plane (z forward-backward,
    y up), any orientation. The solid spans ``center_x +- width / 2``.
    """
    poly = np.asarray(profile_zy, float)
    # manifold extrudes along +Z from the XY plane: draw the profile as (x=z, y=y) and rotate
    # so that the extrusion axis becomes X.
    cs = CrossSection([poly[:, [0, 1]].tolist()], m3d.FillRule.EvenOdd)
    solid = Manifold.extrude(cs, float(width))  # occupies z in [0, width], drawn-x is our z
    # map (x', y', z') -> (z' - width/2 + center_x, y', x')
    rot = np.array([[0.0, 0, 1], [0, 1, 0], [1, 0, 0]])
    if np.linalg.det(rot) < 0:
        solid = solid.mirror((1.0, 0.0, 0.0))  # keep outward orientation after a reflection
        rot = rot @ np.diag([-1.0, 1, 1])
    return solid.transform(_affine(rot, np.array([center_x - width / 2, 0.0, 0.0])))


def extrude_profile_y(profile_xz: Sequence[Sequence[float]], height: float, base_y: float = 0.0) -> Manifold:
    """Extrude a top-view polygon ``profile_xz`` (n, 2) upwards from ``base_y`` by ``height``."""
    poly = np.asarray(profile_xz, float)
    cs = CrossSection([poly.tolist()], m3d.FillRule.EvenOdd)
    solid = Manifold.extrude(cs, float(height))  # drawn (x', y') extruded along z'
    # (x', y', z') -> (x', z', y'): a reflection, so mirror first to keep the orientation
    solid = solid.mirror((0.0, 0.0, 1.0)).translate((0.0, 0.0, float(height)))
    rot = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    return solid.transform(_affine(rot, np.array([0.0, base_y + height, 0.0])))


def loft_x_sections(zs: Sequence[float], half_widths: Sequence[float], bottoms: Sequence[float],
                    tops: Sequence[float], segments: int = 16) -> Manifold:
    """A streamlined body along Z (fuselage, tank, seat): the convex hulls of elliptical
    cross-sections between consecutive stations.

    At station ``zs[i]`` the section is an ellipse of half-width ``half_widths[i]`` in X spanning
    y from ``bottoms[i]`` to ``tops[i]``. Consecutive stations are hulled pairwise, so the body
    may bend (non-convex overall) while each segment stays convex.
    """
    sections = []
    for z, hw, y0, y1 in zip(zs, half_widths, bottoms, tops, strict=True):
        ry = max((y1 - y0) / 2, 1e-4)
        disc = Manifold.cylinder(1e-3, 1.0, 1.0, segments, center=True).scale((max(hw, 1e-4), ry, 1.0))
        sections.append(disc.translate((0.0, (y0 + y1) / 2, float(z))))
    return union(Manifold.batch_hull([sections[i], sections[i + 1]]) for i in range(len(sections) - 1))


def hull(parts: Iterable[Manifold]) -> Manifold:
    return Manifold.batch_hull(list(parts))


def union(parts: Iterable[Manifold]) -> Manifold:
    parts = [p for p in parts if not p.is_empty()]
    return Manifold.batch_boolean(parts, m3d.OpType.Add) if len(parts) > 1 else parts[0]


def mirrored(part: Manifold) -> Manifold:
    """``part`` together with its mirror image across X = 0."""
    return union([part, part.mirror((1.0, 0.0, 0.0))])


def to_trimesh(solid: Manifold) -> trimesh.Trimesh:
    """The solid as a watertight ``trimesh.Trimesh`` (float64 vertices, outward normals)."""
    mesh = solid.to_mesh()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    # manifold's output is already indexed and manifold; trimesh's own merge (process=True) can
    # fuse two distinct vertices closer than its tolerance and break watertightness.
    return trimesh.Trimesh(verts, faces, process=False)


def to_canonical(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Centre on the bounding-box centre and scale to bounding-box diagonal 1 (DESIGN section 2)."""
    lo, hi = mesh.bounds
    out = mesh.copy()
    out.apply_translation(-(lo + hi) / 2)
    out.apply_scale(1.0 / float(np.linalg.norm(hi - lo)))
    return out
