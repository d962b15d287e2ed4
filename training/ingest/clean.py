"""Step 2 of ingestion, cleaning: ``clean_mesh`` welds, drops degenerate and duplicate faces and
debris, and makes the winding consistent with normals pointing out (see the package docstring)."""
from __future__ import annotations

import numpy as np
import trimesh
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from service.geometry.surface import face_areas
from training.ingest.tolerances import TOLERANCES, CleanReport, IngestTolerances


def clean_mesh(mesh: trimesh.Trimesh, *, tolerances: IngestTolerances = TOLERANCES
               ) -> tuple[trimesh.Trimesh, CleanReport]:
    """Weld, drop degenerate / duplicate faces and debris, orient every part (module docstring).

    Parameters
    ----------
    mesh : vertices (n, 3) float, faces (m, 3) int, all finite
    tolerances : ``weld_distance``, ``degenerate_height``, ``debris_area``, ``debris_total``

    Returns
    -------
    (trimesh.Trimesh, CleanReport): a new mesh (``process=False``; vertices keep the order of
    their first occurrence) and what was changed. Raises ``ValueError`` when no face survives.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    n_in, m_in = len(vertices), len(faces)
    used = vertices[np.unique(faces)]
    diagonal = float(np.linalg.norm(used.max(axis=0) - used.min(axis=0)))

    faces = weld(vertices, faces, tolerances.weld_distance * diagonal)[faces]
    keep = nondegenerate(vertices, faces, tolerances.degenerate_height * diagonal)
    degenerate = int((~keep).sum())
    faces = faces[keep]
    if len(faces) == 0:
        raise ValueError(f"all {m_in} faces are degenerate (zero area)")
    unique = unique_faces(faces)
    duplicate = len(faces) - len(unique)
    faces = faces[unique]
    vertices, faces = compact(vertices, faces)

    keep, parts, dropped = _drop_debris(vertices, faces, tolerances)
    faces = faces[keep]
    vertices, faces = compact(vertices, faces)
    oriented = _orient(vertices, faces)
    flipped = int((oriented != faces).any(axis=1).sum())

    report = CleanReport(vertices_in=n_in, faces_in=m_in, vertices=len(vertices), faces=len(oriented),
                         degenerate_faces=degenerate, duplicate_faces=duplicate, parts=parts,
                         dropped_parts=dropped, flipped_faces=flipped)
    return trimesh.Trimesh(vertices=vertices, faces=oriented, process=False), report


def weld(vertices: np.ndarray, faces: np.ndarray, radius: float) -> np.ndarray:
    """(n,) int64: for each vertex, the first vertex of its cluster (points chained within radius)."""
    n = len(vertices)
    pairs = cKDTree(vertices).query_pairs(radius, output_type="ndarray")
    if len(pairs) == 0:
        return np.arange(n)
    graph = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = csgraph.connected_components(graph, directed=False)
    first = np.full(labels.max() + 1, n, dtype=np.int64)
    np.minimum.at(first, labels, np.arange(n))
    return first[labels]


def weld_exact(vertices: np.ndarray) -> np.ndarray:
    """(n,) int64: for each vertex, the first vertex with exactly the same coordinates."""
    n = len(vertices)
    v = vertices + 0.0  # -0.0 becomes 0.0
    order = np.lexsort(v.T[::-1])
    ordered = v[order]
    new = np.ones(n, dtype=bool)
    new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    first = np.full(group[-1] + 1 if n else 0, n, dtype=np.int64)
    np.minimum.at(first, group, order)
    out = np.empty(n, dtype=np.int64)
    out[order] = first[group]
    return out


def row_keys(rows: np.ndarray) -> np.ndarray:
    """(k,) keys equal exactly where rows (k, c) of non-negative ints are equal (packed when it fits)."""
    rows = np.asarray(rows, dtype=np.int64)
    base = int(rows.max()) + 1 if rows.size else 1
    if base ** rows.shape[1] < 2**62:
        keys = np.zeros(len(rows), dtype=np.int64)
        for column in rows.T:
            keys = keys * base + column
        return keys
    return np.unique(rows, axis=0, return_inverse=True)[1].ravel()


def nondegenerate(vertices: np.ndarray, faces: np.ndarray, height: float) -> np.ndarray:
    """(m,) bool: faces with three distinct corners and a height above ``height``."""
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    tri = vertices[faces]
    double_area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    return distinct & (double_area > height * longest)


def unique_faces(faces: np.ndarray) -> np.ndarray:
    """Sorted indices of the first face of each set of three corners (either winding)."""
    _, first = np.unique(row_keys(np.sort(faces, axis=1)), return_index=True)
    return np.sort(first)


def compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop unreferenced vertices, keeping the order of the others."""
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces]


def _drop_debris(vertices: np.ndarray, faces: np.ndarray, tolerances: IngestTolerances
                 ) -> tuple[np.ndarray, int, int]:
    """(mask of faces kept (m,) bool, number of parts, parts dropped); parts share a vertex."""
    n = len(vertices)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]]])
    graph = sparse.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, vertex_part = csgraph.connected_components(graph, directed=False)
    part = vertex_part[faces[:, 0]]
    labels, part = np.unique(part, return_inverse=True)
    area = np.bincount(part, weights=face_areas(vertices, faces))
    small = np.flatnonzero(area < tolerances.debris_area * area.sum())
    small = small[np.argsort(area[small], kind="stable")]
    drop = small[np.cumsum(area[small]) <= tolerances.debris_total * area.sum()]
    return ~np.isin(part, drop), len(labels), len(drop)


def _orient(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) faces with consistent winding per part and positive signed volume per part.

    Winding: a breadth-first tree over the faces, adjacent across manifold edges (edges of exactly
    two faces), from one root face per part; a face is flipped when the parity of "same edge
    direction" along its tree path is odd (computed by pointer jumping, no Python loop). Then each
    edge-connected part's signed volume about its area centroid is made positive (module
    docstring). trimesh.repair.fix_normals does the same first step with networkx in ~2 s for
    40k faces; this takes milliseconds.
    """
    m = len(faces)
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(m), 3)
    forward = directed[:, 0] < directed[:, 1]
    _, edge, count = np.unique(row_keys(np.sort(directed, axis=1)), return_inverse=True, return_counts=True)
    manifold = np.flatnonzero(count[edge] == 2)
    manifold = manifold[np.argsort(edge[manifold], kind="stable")]
    a, b = owner[manifold[0::2]], owner[manifold[1::2]]
    same = forward[manifold[0::2]] == forward[manifold[1::2]]  # same direction: one must flip

    adjacency = sparse.coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
    _, part = csgraph.connected_components(adjacency, directed=False)
    flip = np.zeros(m, dtype=bool)
    if same.any():
        flip = _flip_parity(a, b, same, part, m)
    faces = np.where(flip[:, None], faces[:, ::-1], faces)

    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # 2 * area * normal
    area = 0.5 * np.linalg.norm(cross, axis=1)
    centre = tri.mean(axis=1)
    total = np.bincount(part, weights=area)
    weighted = np.stack([np.bincount(part, weights=area * centre[:, k]) for k in range(3)], axis=1)
    part_centre = weighted / np.maximum(total, np.finfo(float).tiny)[:, None]
    volume = np.bincount(part, weights=np.einsum("ij,ij->i", cross, centre - part_centre[part]))
    size = np.sqrt(total) ** 3  # a part's volume scale, to tell "flat" from "inverted"
    inverted = volume < -1e-9 * size
    return np.where(inverted[part][:, None], faces[:, ::-1], faces)


def _flip_parity(a: np.ndarray, b: np.ndarray, same: np.ndarray, part: np.ndarray, m: int) -> np.ndarray:
    """(m,) bool: faces to flip so that every tree edge of a BFS forest joins consistent faces."""
    root = m  # a virtual node tied to the first face of every part, so one traversal covers all
    _, firsts = np.unique(part, return_index=True)
    rows = np.concatenate([a, b, np.full(len(firsts), root), firsts])
    cols = np.concatenate([b, a, firsts, np.full(len(firsts), root)])
    value = np.concatenate([same, same, np.zeros(2 * len(firsts), dtype=bool)]).astype(np.float64) + 1.0
    graph = sparse.csr_matrix((value, (rows, cols)), shape=(m + 1, m + 1))
    graph.sum_duplicates()
    graph.data = np.minimum(graph.data, 2.0)  # two faces sharing two edges: keep one relation
    _, parent = csgraph.breadth_first_order(graph, root, directed=True, return_predecessors=True)
    parent[root] = root
    parent = np.where(parent < 0, root, parent)
    parity = np.asarray(graph[parent, np.arange(m + 1)]).ravel() == 2.0
    parity[root] = False
    while True:  # pointer jumping: parity becomes the XOR along the whole path to the root
        parity = parity ^ parity[parent]
        parent = parent[parent]
        if (parent == root).all():
            return parity[:m]


