"""Solid building blocks for the procedural CAD families, on top of manifold3d.

Every part is a closed, oriented 2-manifold (a ``manifold3d.Manifold``); a model is the boolean
union of its parts, so the final mesh is watertight with outward normals wherever the real object
is closed. Coordinates follow the canonical frame of DESIGN section 2: +Y up, the front towards
-Z, mirror symmetry across X = 0. Generators build in any convenient unit; ``to_canonical`` centres
and scales at the end.

Symmetry: build one side at x >= 0 and call ``mirrored`` (union with its mirror image), or build
parts centred on X = 0 (``with_mirrors`` lists both for one union). Boolean union of
mirror-symmetric inputs is mirror-symmetric as a surface.

Hulls: ``hull``, ``rounded_box``, ``capsule_between`` and ``tube_path`` use manifold3d's
``batch_hull``; the ``qhull_*`` variants use Qhull (see the note above them). Turning the final
solid into a mesh is ``training.shapes.mesh_tools``.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cache

import manifold3d as m3d
import numpy as np
import trimesh

Manifold = m3d.Manifold
CrossSection = m3d.CrossSection

#: default number of segments around a circle; keeps a model at a few thousand vertices
SEGMENTS = 20

#: segments around a road wheel (``tyre_x``, ``arch_pocket``); a multiple of 4 so a vertex
#: points straight down
WHEEL_SEGMENTS = 32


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
    solid = Manifold.extrude(section(poly[:, [0, 1]]), float(width))  # occupies z in [0, width], drawn-x is our z
    # map (x', y', z') -> (z' - width/2 + center_x, y', x')
    rot = np.array([[0.0, 0, 1], [0, 1, 0], [1, 0, 0]])
    if np.linalg.det(rot) < 0:
        solid = solid.mirror((1.0, 0.0, 0.0))  # keep outward orientation after a reflection
        rot = rot @ np.diag([-1.0, 1, 1])
    return solid.transform(_affine(rot, np.array([center_x - width / 2, 0.0, 0.0])))


def extrude_profile_y(profile_xz: Sequence[Sequence[float]], height: float, base_y: float = 0.0) -> Manifold:
    """Extrude a top-view polygon ``profile_xz`` (n, 2) upwards from ``base_y`` by ``height``."""
    poly = np.asarray(profile_xz, float)
    solid = Manifold.extrude(section(poly), float(height))  # drawn (x', y') extruded along z'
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


def with_mirrors(side: list[Manifold], centre: Sequence[Manifold] = ()) -> list[Manifold]:
    """The parts of a model, for one ``union``: ``side`` (built at x > 0), their mirror images
    across X = 0, then ``centre`` (parts already centred on X = 0), in that order."""
    return side + [p.mirror((1.0, 0.0, 0.0)) for p in side] + list(centre)


# --------------------------------------------------------------------------- prisms and wheels
# (the cars' and buses' body tools)

def section(points: Sequence[Sequence[float]]) -> CrossSection:
    """A simple polygon (n, 2), either orientation, as a CrossSection.

    manifold3d 4 fills contours by the positive winding rule only (3.x took a ``FillRule``; the
    families asked for even-odd), so a clockwise contour would come out empty: the contour is
    turned counter-clockwise first, which fills a simple polygon exactly as even-odd did.
    """
    poly = np.asarray(points, float)
    x, y = poly[:, 0], poly[:, 1]
    if np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) < 0:  # twice the signed area
        poly = poly[::-1]
    return CrossSection([poly.tolist()])


def rounded_outline(corners: Sequence[Sequence[float]], radii: Sequence[float], segments: int = 16) -> CrossSection:
    """Convex outline: the hull of circles of ``radii`` (n,) centred on ``corners`` (n, 2)."""
    circles = [CrossSection.circle(float(r), segments).translate((float(c[0]), float(c[1])))
               for c, r in zip(corners, radii, strict=True)]
    return CrossSection.batch_hull(circles)


def prism_x(cs: CrossSection, x0: float, x1: float) -> Manifold:
    """``cs`` drawn in the side-view (z, y) plane, extruded over x in [x0, x1]."""
    # extrude along +z', then turn -90 deg about Y: (x', y', z') -> (-z', y', x'), a rotation
    return Manifold.extrude(cs, float(x1 - x0)).rotate((0.0, -90.0, 0.0)).translate((float(x1), 0.0, 0.0))


def prism_y(cs: CrossSection, y0: float, y1: float) -> Manifold:
    """``cs`` drawn in the plan (x, z) plane, extruded over y in [y0, y1]."""
    # turn +90 deg about X: (x', y', z') -> (x', -z', y')
    return Manifold.extrude(cs, float(y1 - y0)).rotate((90.0, 0.0, 0.0)).translate((0.0, float(y1), 0.0))


def prism_z(cs: CrossSection, z0: float, z1: float) -> Manifold:
    """``cs`` drawn in the front-view (x, y) plane, extruded over z in [z0, z1]."""
    return Manifold.extrude(cs, float(z1 - z0)).translate((0.0, 0.0, float(z0)))


def recess(solid: Manifold, region: Manifold, depth: float, directions: Sequence[Sequence[float]]) -> Manifold:
    """Sink the faces of ``solid`` that look along any of ``directions`` (3,) by ``depth``, inside
    ``region``: windows, lights and panels that read as edges in a shaded render.

    A point is cut when moving it by ``depth`` along one of the directions leaves the solid. The
    cutter is ``region`` minus the solid's inward-shifted copies, so it reaches past the surface
    (a cutter flush with the surface would leave a zero-thickness membrane and a void).

    Parameters
    ----------
    solid, region : manifold3d.Manifold
    depth : float
    directions : (k, 3) float
        Unit vectors pointing out of the faces to sink (k >= 1).

    Returns
    -------
    solid : manifold3d.Manifold
    """
    cores = [solid.translate(tuple(-float(depth) * np.asarray(d, float))) for d in directions]
    core = cores[0] if len(cores) == 1 else Manifold.batch_boolean(cores, m3d.OpType.Intersect)
    return solid - (region - core)


def tyre_x(center: Sequence[float], radius: float, width: float, outward: float, rim: float = 0.65,
           spokes: int = 5, dish: float | None = None, segments: int = WHEEL_SEGMENTS) -> Manifold:
    """A road wheel with axis X: a tyre with rounded shoulders, the rim face on the ``outward``
    side (+1 or -1 along X) sunk by ``dish`` with a hub and ``spokes`` (0: a plain disc).

    Its lowest point is exactly ``center[1] - radius``: with ``segments`` a multiple of 4 a
    vertex points straight down, so the tyre stands on the ground plane.

    Parameters
    ----------
    center : (3,) float
    radius, width : float
        Outer radius; width along X.
    outward : float
        +1 or -1: the side of the rim face.
    rim : float
        Rim radius as a fraction of ``radius``.
    spokes : int
    dish : float, optional
        Depth of the rim face below the tyre wall; default 0.22 ``width``.
    segments : int

    Returns
    -------
    wheel : manifold3d.Manifold
    """
    c = np.asarray(center, float)
    shoulder = min(0.3 * width, 0.22 * radius)
    half = width / 2 - shoulder
    tori = [torus_x(c + [s * half, 0, 0], radius - shoulder, shoulder, segments, 6) for s in (-1, 1)]
    wheel = hull(tori)
    dish = 0.22 * width if dish is None else dish
    face = c[0] + outward * width / 2
    inner = face - outward * dish
    rim_r = rim * radius
    wheel = wheel - cylinder_between([inner, c[1], c[2]], [face + outward * 0.1 * width, c[1], c[2]], rim_r,
                                     segments=segments)
    hub_out = inner + outward * 0.7 * dish
    parts = [wheel, cylinder_between([inner - outward * 0.01, c[1], c[2]], [hub_out, c[1], c[2]],
                                     0.24 * rim_r, segments=12)]
    if spokes:
        t = max(0.2 * rim_r, 0.04)  # >= 0.8 % of a car's size: survives voxelisation
        lo, hi = sorted((inner - outward * 0.01 * width, inner + outward * 0.5 * dish))
        for k in range(spokes):
            spoke = box([(lo + hi) / 2, 0, 0.6 * rim_r], [hi - lo, t, 0.82 * rim_r])
            parts.append(spoke.rotate((360.0 * k / spokes, 0.0, 0.0)).translate((0.0, c[1], c[2])))
    return union(parts)


def arch_pocket(x_in: float, x_out: float, y: float, z: float, radius: float) -> Manifold:
    """Wheel-well pocket on the +X flank: a cylinder of ``radius`` over x in [x_in, x_out]."""
    return cylinder_between([x_in, y, z], [x_out, y, z], radius, segments=WHEEL_SEGMENTS)


# ------------------------------------------------------------------ convex hulls by Qhull
# ``hull``, ``rounded_box`` and ``capsule_between`` above use manifold3d's ``batch_hull``, which
# now and then drops a whole corner sphere or leaves zero-area faces on the many coplanar points
# of such hulls (about one rounded box in a hundred), breaking the mirror symmetry. They are kept
# as they are because the families built on them must not change; new code should prefer the
# Qhull versions below.

@cache
def _unit_sphere(segments: int) -> np.ndarray:
    """Vertices of manifold3d's unit sphere: (n, 3) float64, mirror-symmetric across X = 0."""
    return np.asarray(Manifold.sphere(1.0, segments).to_mesh64().vert_properties)[:, :3].copy()


def qhull_points(points: np.ndarray) -> Manifold:
    """Convex hull of ``points`` by Qhull, as a closed, outward-oriented solid.

    Parameters
    ----------
    points : (n, 3) float64

    Returns
    -------
    solid : manifold3d.Manifold
        Qhull's triangulated hull (option ``Qt``), only the points on it as vertices.
    """
    from scipy.spatial import ConvexHull

    pts = np.asarray(points, dtype=np.float64)
    ch = ConvexHull(pts, qhull_options="Qt")
    used, tris = np.unique(ch.simplices, return_inverse=True)
    tris = tris.reshape(-1, 3)
    v = pts[used]
    normal = np.cross(v[tris[:, 1]] - v[tris[:, 0]], v[tris[:, 2]] - v[tris[:, 0]])
    flip = np.einsum("ij,ij->i", normal, ch.equations[:, :3]) < 0
    tris[flip] = tris[flip][:, ::-1]
    return Manifold(m3d.Mesh64(vert_properties=np.ascontiguousarray(v),
                               tri_verts=np.ascontiguousarray(tris, dtype=np.uint64)))


def qhull(parts: Sequence[Manifold]) -> Manifold:
    """Convex hull (by Qhull) of the vertices of all ``parts``."""
    return qhull_points(np.vstack([np.asarray(p.to_mesh64().vert_properties)[:, :3] for p in parts]))


def sphere_cloud(centers: Sequence[Sequence[float]], radii: Sequence[float], segments: int) -> np.ndarray:
    """Vertices of manifold3d spheres of ``segments``, one per centre.

    Parameters
    ----------
    centers : (k, 3) float
    radii : (k,) float
    segments : int

    Returns
    -------
    points : (k * n, 3) float64
        The points to hull into a rounded body, sphere after sphere.
    """
    unit = _unit_sphere(segments)
    return np.vstack([np.asarray(c, float) + r * unit for c, r in zip(centers, radii, strict=True)])


def qhull_rounded_box(center: Sequence[float], size: Sequence[float], radius: float,
                      segments: int = 8) -> Manifold:
    """Box of ``size`` (3,) centred on ``center`` (3,) with edges rounded to ``radius`` (Qhull)."""
    size = np.asarray(size, float)
    r = float(min(radius, 0.49 * size.min()))
    corners = np.asarray(center, float) + (size / 2 - r) * np.array(
        [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return qhull_points(sphere_cloud(corners, [r] * 8, segments))


def qhull_capsule(p0: Sequence[float], p1: Sequence[float], radius: float, segments: int = 12) -> Manifold:
    """Rod with rounded ends from ``p0`` to ``p1`` (3,): the Qhull hull of two spheres."""
    return qhull_points(sphere_cloud([p0, p1], [radius, radius], segments))


def qhull_tube(points: Sequence[Sequence[float]], radius: float, segments: int = 12) -> Manifold:
    """A bent rod through ``points`` (n, 3): union of ``qhull_capsule`` between consecutive points."""
    return union([qhull_capsule(points[i], points[i + 1], radius, segments) for i in range(len(points) - 1)])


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
