"""Turning a model's solid into its final mesh: clean-ups for what booleans leave behind.

Booleans of nearly coincident surfaces leave specks (tiny closed shells), crumbs (tiny
triangles), needles (a nanometre edge) and caps (the apex on the longest edge); a free-form
deformation needs enough vertices on flat panels. Each family picks one finishing routine:

- ``crumb_free_mesh``: simplify, drop specks, collapse crumbs (cars, buses);
- ``sliver_free_mesh``: simplify at rising tolerances until no sliver is left, optionally
  splitting long edges (chairs, motorbikes);
- ``needle_free_mesh``: simplify at rising tolerances, else collapse short edges (aeroplanes,
  bicycles);
- ``refined_mesh``: flip caps, then split long edges up to a vertex count (dining tables, sofas).

All of them keep a closed, outward-oriented mesh closed and oriented and leave the surface where
it is (to far below anything visible). Meshes are built with ``process=False`` so that vertex order
is kept.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import trimesh

from .parts import Manifold, to_trimesh, union

#: metres; ``crumb_free_mesh`` simplifies at this tolerance, which collapses the sub-millimetre
#: slivers that booleans leave where surfaces meet edge-on, without moving anything visibly
SIMPLIFY_TOL = 3e-5

#: metres; triangles smaller than this all round are collapsed by ``crumb_free_mesh``
CRUMB = 1e-4

#: closed shells smaller than this fraction of the model's volume (``crumb_free_mesh``: of the
#: total, ``sliver_free_mesh``: of the biggest shell) are boolean specks, not parts
SPECK_FRACTION = 1e-6

#: metres; ``sliver_free_mesh`` simplifies the union at the first of these tolerances that leaves
#: no degenerate triangle (after ``_clean_slivers``): simplifying collapses most of the nanometre
#: needles that booleans leave where two surfaces nearly touch; the first is almost always enough
SLIVER_TOLS = (1e-7, 1e-6, 1e-5)

#: fractions of the model's bounding-box diagonal tried in turn by ``needle_free_mesh``
NEEDLE_TOLS = (0.0, 1e-6, 3e-6, 1e-5, 3e-5)


# ------------------------------------------------------------------------ simplify and despeck

def crumb_free_mesh(solid: Manifold) -> trimesh.Trimesh:
    """The union of a model's parts as its final mesh (cars, buses).

    Three clean-ups for what booleans of nearly coincident surfaces leave behind: the solid is
    simplified at ``SIMPLIFY_TOL``, closed specks (``SPECK_FRACTION`` of the total volume) are
    dropped, and crumbs (triangles whose longest edge is under ``CRUMB``, typically where three
    parts meet) are collapsed to points, provided the result is still closed and consistently
    wound.

    Parameters
    ----------
    solid : manifold3d.Manifold
        The whole model, in metres.

    Returns
    -------
    mesh : trimesh.Trimesh
        float64 vertices, int64 faces, not processed.
    """
    solid = solid.simplify(SIMPLIFY_TOL)
    shells = solid.decompose()
    if len(shells) > 1:
        total = sum(max(p.volume(), 0.0) for p in shells)
        # disjoint shells: their union is their composition (manifold3d 4 has no compose)
        solid = union([p for p in shells if p.volume() > SPECK_FRACTION * total])
    return _collapse_crumbs(to_trimesh(solid))


def _collapse_crumbs(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with every triangle whose longest edge is under ``CRUMB`` collapsed to a point
    (the centroid of its connected group), if the result is still closed, wound and positive."""
    verts, faces = mesh.vertices, mesh.faces
    tri = verts[faces]
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    crumbs = faces[longest < CRUMB]
    if not len(crumbs):
        return mesh
    parent = np.arange(len(verts))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b, c in crumbs:
        ra, rb, rc = root(a), root(b), root(c)
        parent[rb] = ra
        parent[rc] = ra
    groups = np.array([root(i) for i in range(len(verts))])
    # each group moves to its centroid: mirror-image crumbs collapse to mirror-image points
    sums = np.zeros_like(verts)
    np.add.at(sums, groups, verts)
    counts = np.bincount(groups, minlength=len(verts))[:, None]
    new_verts = np.where(counts > 0, sums / np.maximum(counts, 1), verts)[groups]
    new_faces = groups[faces]
    ordered = np.sort(new_faces, axis=1)
    keep = (ordered[:, 0] != ordered[:, 1]) & (ordered[:, 1] != ordered[:, 2])
    out = trimesh.Trimesh(new_verts, new_faces[keep], process=False)
    out.remove_unreferenced_vertices()
    unique = len(np.unique(np.sort(out.faces, axis=1), axis=0)) == len(out.faces)
    return out if unique and out.is_watertight and out.is_winding_consistent and out.volume > 0 else mesh


# --------------------------------------------------------------------------- slivers

def _sliver_mask(vertices: np.ndarray, faces: np.ndarray, diag: float) -> np.ndarray:
    """(m,) bool: triangles with an area below 1e-12 diag**2 or a height below 1e-8 diag."""
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    return (area <= 1e-12 * diag**2) | (2 * area <= 1e-8 * diag * longest)


def _is_clean(mesh: trimesh.Trimesh) -> bool:
    """No degenerate triangle, by trimesh's test and by area, at the scale of the canonical frame."""
    diag = float(np.linalg.norm(mesh.extents))
    return bool(mesh.nondegenerate_faces(height=1e-8 * diag).all() and (mesh.area_faces > 1e-12 * diag**2).all())


def _clean_slivers(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` without degenerate triangles, still closed and oriented.

    Booleans (and edge splitting after them) leave a few slivers where two surfaces nearly touch:
    needles, with an edge of a few nanometres, whose edge is collapsed (where the two ends share
    exactly the two apexes, so the mesh stays manifold), and caps, with the apex on the longest
    edge, which is flipped with the neighbouring triangle. The surface moves by a sliver's height
    at most.
    """
    if _is_clean(mesh):
        return mesh
    v, faces = mesh.vertices, mesh.faces.copy()
    diag = float(np.linalg.norm(mesh.extents))
    alive = np.ones(len(faces), bool)
    for _ in range(8):
        bad = np.flatnonzero(alive & _sliver_mask(v, faces, diag))
        if not len(bad):
            break
        live = np.flatnonzero(alive)
        edge_face = {(int(faces[f, i]), int(faces[f, (i + 1) % 3])): int(f) for f in live for i in range(3)}
        neighbours: dict[int, set[int]] = {}
        for (p, q) in edge_face:
            neighbours.setdefault(p, set()).add(q)
            neighbours.setdefault(q, set()).add(p)
        touched: set[int] = set()
        for f in bad:
            tri = [int(x) for x in faces[f]]
            if touched.intersection(tri):
                continue  # its neighbourhood changed in this pass: look again in the next one
            lengths = [np.linalg.norm(v[tri[(i + 1) % 3]] - v[tri[i]]) for i in range(3)]
            k = int(np.argmin(lengths))
            if lengths[k] < 1e-6 * diag:  # needle: collapse its short edge (a, b)
                a, b, c = (tri[(k + j) % 3] for j in range(3))
                g = edge_face.get((b, a))
                d = None if g is None else next(int(x) for x in faces[g] if x not in (a, b))
                if d is None or neighbours[a] & neighbours[b] != {c, d}:
                    continue
                alive[[f, g]] = False
                for h in np.flatnonzero(alive & (faces == b).any(axis=1)):
                    faces[h][faces[h] == b] = a
                touched.update(neighbours[a] | neighbours[b] | {a, b})
                continue
            k = int(np.argmax(lengths))  # cap: flip its longest edge (a, b) with the neighbour
            a, b, c = (tri[(k + j) % 3] for j in range(3))
            g = edge_face.get((b, a))
            if g is None:
                continue
            d = next(int(x) for x in faces[g] if x not in (a, b))
            new = np.array([[a, d, c], [d, b, c]])
            if d in neighbours[c] or _sliver_mask(v, new, diag).any():
                continue
            faces[f], faces[g] = new
            touched.update((a, b, c, d))
    out = trimesh.Trimesh(v, faces[alive], process=False)
    out.remove_unreferenced_vertices()
    return out


def sliver_free_mesh(parts: list[Manifold], max_edge: float | None = None) -> trimesh.Trimesh:
    """The union of ``parts`` as one mesh, cleaned of what the booleans leave behind.

    Hulls, tubes and blocks can close off small pockets of air; each would be an inward-facing
    shell that no camera ever sees, so it is dropped, as are specks (``SPECK_FRACTION`` of the
    biggest shell). Simplifying at a ``SLIVER_TOLS`` tolerance collapses most degenerate slivers
    where surfaces nearly touch; ``_clean_slivers`` removes the rest.

    Parameters
    ----------
    parts : list of manifold3d.Manifold
        The model's parts, in metres.
    max_edge : float, optional
        Metres. When given, edges longer than this are split before the clean-up (the surface does
        not move): a leg or a panel that is one long facet could not bend under the free-form
        deformation, which moves vertices only.

    Returns
    -------
    mesh : trimesh.Trimesh
        Closed and oriented, float64 vertices, int64 faces, not processed.
    """
    whole = union(parts)
    for tol in SLIVER_TOLS:
        shells = whole.simplify(tol).decompose()
        biggest = max(s.volume() for s in shells)
        shells = [s for s in shells if s.volume() > SPECK_FRACTION * biggest]
        solid = Manifold.compose(shells) if len(shells) > 1 else shells[0]
        if max_edge is not None:
            solid = solid.refine_to_length(max_edge)
        mesh = _clean_slivers(to_trimesh(solid))
        if _is_clean(mesh):
            break
    return mesh


# --------------------------------------------------------------------------- needles

def needle_free_mesh(solid: Manifold) -> trimesh.Trimesh:
    """The solid as a mesh without needle or cap triangles (aeroplanes, bicycles).

    Where two curved surfaces cross right next to a vertex, the union can leave a triangle only
    ~1e-8 of the model's size high (a few models in a hundred). Manifold's ``simplify`` collapses
    them, though not at every tolerance: take the first of ``NEEDLE_TOLS`` (at most 3e-5 of the
    size, far below anything visible) whose mesh has none; failing that (about one model in a
    thousand), collapse the needles' short edges directly.

    Parameters
    ----------
    solid : manifold3d.Manifold
        The whole model.

    Returns
    -------
    mesh : trimesh.Trimesh
        float64 vertices, int64 faces, not processed.
    """
    box = np.asarray(solid.bounding_box(), float)
    size = float(np.linalg.norm(box[3:] - box[:3]))
    for tol in NEEDLE_TOLS:
        mesh = to_trimesh(solid.as_original().simplify(tol * size) if tol else solid)
        thin = ~trimesh.triangles.nondegenerate(mesh.triangles / size) | (mesh.area_faces < 1e-12 * size**2)
        if not thin.any():
            return mesh
    return _collapse_short_edges(to_trimesh(solid), 1e-6 * size)


def _collapse_short_edges(mesh: trimesh.Trimesh, length: float) -> trimesh.Trimesh:
    """``mesh`` with every edge shorter than ``length`` collapsed, if it stays closed and wound."""
    parent = np.arange(len(mesh.vertices))
    for a, b in mesh.edges_unique[mesh.edges_unique_length < length]:
        ra, rb = a, b
        while parent[ra] != ra:
            ra = parent[ra]
        while parent[rb] != rb:
            rb = parent[rb]
        parent[max(ra, rb)] = min(ra, rb)
    for v in range(len(parent)):
        parent[v] = parent[parent[v]]
    faces = parent[mesh.faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    out = trimesh.Trimesh(mesh.vertices, faces[keep], process=False)
    out.remove_unreferenced_vertices()
    return out if out.is_watertight and out.is_winding_consistent else mesh


# ------------------------------------------------------------------ caps and long edges

def refined_mesh(solid: Manifold, min_vertices: int) -> trimesh.Trimesh:
    """The model as a mesh without caps, its long edges split until it has ``min_vertices``.

    Caps go before the splitting: flipping among the thin children of a near-cap makes new caps.

    Parameters
    ----------
    solid : manifold3d.Manifold
        The whole model.
    min_vertices : int
        Long edges are split (shorter and shorter) until the mesh has at least this many vertices,
        so that an FFD bends flat tops, panels and legs.

    Returns
    -------
    mesh : trimesh.Trimesh
        Closed and oriented, float64 vertices, int64 faces, not processed.
    """
    mesh = to_trimesh(solid)
    diag = float(np.linalg.norm(mesh.extents))
    v, f = mesh.vertices, flip_caps(mesh.vertices, mesh.faces, 1e-6 * diag)
    length = 0.25 * diag
    while len(v) < min_vertices:
        v, f = split_long_edges(v, f, length)
        length *= 0.85
    return trimesh.Trimesh(v, f, process=False)


def split_long_edges(vertices: np.ndarray, faces: np.ndarray,
                     max_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Bisect every edge longer than ``max_length`` until none is, keeping the mesh conforming.

    An edge is split (at its midpoint) or not for both faces that share it, so a watertight mesh
    stays watertight; every new triangle lies inside an old one, so the surface does not move.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64, counter-clockwise from outside

    Returns
    -------
    vertices : (n', 3) float64, the first n unchanged
    faces : (m', 3) int64, with the orientation of their parents
    """
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    roll = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])
    for _ in range(12):
        edges = np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        key, inv = np.unique(edges[:, 0] * len(v) + edges[:, 1], return_inverse=True)
        uniq = np.c_[key // len(v), key % len(v)]
        long = np.linalg.norm(v[uniq[:, 0]] - v[uniq[:, 1]], axis=1) > max_length
        if not long.any():
            break
        mid = np.full(len(uniq), -1)
        mid[long] = len(v) + np.arange(long.sum())
        v = np.vstack([v, (v[uniq[long, 0]] + v[uniq[long, 1]]) / 2])
        m = mid[inv.reshape(-1)].reshape(-1, 3)  # midpoint of edge (0,1), (1,2), (2,0) or -1
        split = m >= 0
        count = split.sum(axis=1)
        # rotate each face so that edge 0 is the split one (1 split) or edge 2 the whole one (2 splits)
        r = np.where(count == 1, np.argmax(split, axis=1), (np.argmin(split, axis=1) + 1) % 3)
        r[count != 1] = np.where(count[count != 1] == 2, r[count != 1], 0)
        idx = roll[r]
        fa = np.take_along_axis(f, idx, axis=1)
        ma = np.take_along_axis(m, idx, axis=1)
        a, b, c = fa.T
        m0, m1, m2 = ma.T
        out = [f[count == 0]]
        one = count == 1
        out += [np.c_[a, m0, c][one], np.c_[m0, b, c][one]]
        two = count == 2
        short = np.linalg.norm(v[a] - v[m1], axis=1) < np.linalg.norm(v[m0] - v[c], axis=1)
        out += [np.c_[m0, b, m1][two], np.c_[a, m0, m1][two & short], np.c_[a, m1, c][two & short],
                np.c_[a, m0, c][two & ~short], np.c_[m0, m1, c][two & ~short]]
        three = count == 3
        out += [np.c_[a, m0, m2][three], np.c_[m0, b, m1][three], np.c_[m2, m1, c][three],
                np.c_[m0, m1, m2][three]]
        f = np.vstack(out)
    return v, f


def flip_caps(vertices: np.ndarray, faces: np.ndarray, min_height: float) -> np.ndarray:
    """Remove "caps", triangles whose third vertex lies on their longest edge (booleans leave them
    where features of two parts line up), by flipping that edge into the neighbouring triangle.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64 of a closed, oriented mesh
    min_height : float
        A triangle whose height over its longest edge is below this is a cap.

    Returns
    -------
    faces : (m, 3) int64, still closed and oriented; the surface moves by less than ``min_height``.
    """
    f = np.array(faces, np.int64)
    for _ in range(4):
        tri = vertices[f]
        edges = tri[:, [1, 2, 0]] - tri  # edge i runs from vertex i to vertex i + 1
        lengths = np.linalg.norm(edges, axis=2)
        k = np.argmax(lengths, axis=1)
        height = np.linalg.norm(np.cross(edges[:, 0], edges[:, 1]), axis=1) / lengths[np.arange(len(f)), k]
        bad = np.flatnonzero(height < min_height)
        if not len(bad):
            break
        done: set[int] = set()
        for t in bad:
            p, q, r = f[t, k[t]], f[t, (k[t] + 1) % 3], f[t, (k[t] + 2) % 3]
            n = np.flatnonzero(((f == q) & (np.roll(f, -1, axis=1) == p)).any(axis=1))
            if t in done or len(n) != 1 or int(n[0]) in done:
                continue
            s = next(x for x in f[n[0]] if x != p and x != q)
            if s == r or min(_tri_height(vertices[[q, r, s]]), _tri_height(vertices[[r, p, s]])) < min_height:
                continue
            f[t], f[n[0]] = (q, r, s), (r, p, s)  # n = (q, p, s) split at r, which lies on qp
            done |= {int(t), int(n[0])}
    return f if _is_closed(f) else np.asarray(faces, np.int64)


def _tri_height(tri: np.ndarray) -> float:
    """Height of the triangle (3, 3) over its longest edge."""
    edges = tri[[1, 2, 0]] - tri
    longest = max(float(np.linalg.norm(edges, axis=1).max()), 1e-300)
    return float(np.linalg.norm(np.cross(edges[0], edges[1]))) / longest


def _is_closed(faces: np.ndarray) -> bool:
    """Every directed edge once, each with its reverse, and no repeated vertex in a face."""
    e = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    n = int(faces.max()) + 1
    fwd, rev = e[:, 0] * n + e[:, 1], e[:, 1] * n + e[:, 0]
    return bool((e[:, 0] != e[:, 1]).all() and len(np.unique(fwd)) == len(fwd)
                and np.array_equal(np.sort(fwd), np.sort(rev)))


def refined_variant(makers: Mapping[str, Callable[[np.random.Generator], Manifold]], category: str, variant: str,
                    rng: np.random.Generator, min_vertices: int) -> trimesh.Trimesh:
    """The ``refined_mesh`` of the solid that ``makers[variant]`` builds; ``ValueError`` naming the
    known variants for any other."""
    if variant not in makers:
        raise ValueError(f"unknown {category} variant {variant!r}; expected one of {', '.join(makers)}")
    return refined_mesh(makers[variant](rng), min_vertices)
