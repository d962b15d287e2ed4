"""Mesh ingestion: a folder of users' CAD files -> clean canonical meshes for the category graph.

One file goes through four steps, each a function of its own:

1. ``load_mesh`` reads OBJ / OFF / PLY / STL / GLB / glTF and merges a scene into one mesh
   (every node's transform applied, reflections keep their outward side). It refuses, with a
   ``MeshError`` naming the file and the reason, what cannot be used: a missing, unreadable,
   empty or too large file (the size is checked before anything is read), an unsupported
   extension, a parser failure, a file with no faces ("point cloud, no faces"), NaN or inf
   coordinates, a degenerate bounding box.
2. ``clean_mesh`` repairs what real CAD exports get wrong: vertices duplicated by polygon-soup
   exports are welded (within ``weld_distance`` of the bounding-box diagonal); degenerate faces
   (repeated corners, height under ``degenerate_height``), duplicate faces (the same three corners
   in either winding: two-sided sheets keep one side) and unreferenced vertices are removed; tiny
   debris parts may be dropped (see ``IngestTolerances.debris_area``); every other disconnected
   part is kept, because together they are the object. Winding is made consistent across every
   manifold edge of a part and each part is then turned so that its signed volume about its own
   area centroid is positive: for a closed part that is exactly "normals point out"; for an open
   part (a box without its top, a single sheet) it is a best effort, "normals point away from the
   part's centre", and a flat sheet keeps whichever side it had. Open surfaces are accepted.
3. ``canonicalise`` rotates into the canonical frame of DESIGN section 2 (+Y up, front towards
   -Z) from explicit ``up`` / ``front`` axis names, or with ``front="auto"`` (see
   ``auto_front``), then centres the bounding box and scales its diagonal to 1, so a model in
   metres and the same model in tens of units end identical.
4. ``reduce_mesh`` brings the mesh to a vertex budget by quadric decimation without losing its
   mirror symmetry: a symmetric mesh is cut at X = 0, its x >= 0 half decimated, the seam put
   back on X = 0 exactly, the half mirrored and welded to itself along the seam, so that the
   result's vertex set is exactly mirror-symmetric.

``ingest_folder`` runs the four over a folder and returns ``IngestedMesh`` records sorted by name.

Units: after step 3 every length, and every tolerance below, is in bounding-box-diagonal units.
Tolerances of steps 1-2 are relative to the input's own diagonal, so they do not depend on the
file's unit either. Every tolerance lives in ``IngestTolerances``.

Not thread-safe: fast-simplification keeps its mesh in module state, so run ingestion in
separate processes, never in threads of one process.
"""
from __future__ import annotations

import json
import logging
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from service.errors import MeshError
from service.geometry.frame import axis_rotation, bounding_box_normalisation, mirror_x, parse_axis
from service.geometry.surface import face_areas, sample_points

log = logging.getLogger("image2mesh.ingest")

#: file extensions ``load_mesh`` reads (lower case, with the dot)
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".glb", ".gltf", ".obj", ".off", ".ply", ".stl")

#: files larger than this are refused before they are read
DEFAULT_MAX_BYTES = 256 * 2**20

#: files a folder of meshes usually holds beside them (materials, textures, glTF buffers, notes);
#: ``ingest_folder`` passes over them silently
COMPANION_EXTENSIONS: frozenset[str] = frozenset({
    ".mtl", ".bin", ".png", ".jpg", ".jpeg", ".tga", ".bmp", ".tif", ".tiff", ".webp", ".ktx2",
    ".txt", ".md", ".json", ".csv", ".yaml", ".yml", ".log",
})


@dataclass(frozen=True)
class IngestTolerances:
    """Every tolerance of ingestion. Lengths are fractions of the bounding-box diagonal."""

    #: vertices closer than this are one vertex (polygon soups, per-face-corner exports)
    weld_distance: float = 1e-6
    #: a face whose height (2 * area / longest edge) is under this is degenerate
    degenerate_height: float = 1e-9
    #: at least two bounding-box extents must exceed this, or the box is degenerate
    min_extent: float = 1e-9
    #: a vertex-connected part with less than this fraction of the total area is debris ...
    debris_area: float = 1e-4
    #: ... and debris is dropped, smallest first, until this fraction of the area is gone; so a
    #: mesh made of many small fragments (a soup that did not weld) loses at most this much
    debris_total: float = 1e-3
    #: surface points sampled to measure mirror symmetry, and their seed (deterministic)
    symmetry_samples: int = 4096
    symmetry_seed: int = 0
    #: symmetry_error under this: the mesh is treated as mirror-symmetric (snapped, reduced by halves)
    symmetric_below: float = 1e-2
    #: ``front="auto"`` leaves the given convention unless the other axis is better by this much
    auto_margin: float = 1e-4
    #: vertices whose mirror image has a partner this close are snapped to exact mirror pairs
    snap_distance: float = 1e-4
    #: |x| at or under this puts a vertex on the seam X = 0 (cut vertices land within ~1e-16)
    seam_distance: float = 1e-7
    #: a border vertex of the decimated half this close to X = 0 but off it has left the seam:
    #: the half is decimated again with its borders locked
    seam_drift: float = 1e-3
    #: decimation rounds tried to land under the vertex budget
    decimation_rounds: int = 6


TOLERANCES = IngestTolerances()


@dataclass(frozen=True)
class CleanReport:
    """What ``clean_mesh`` changed; counts of the input and of the result."""

    vertices_in: int
    faces_in: int
    vertices: int
    faces: int
    degenerate_faces: int
    duplicate_faces: int
    parts: int
    dropped_parts: int
    flipped_faces: int


@dataclass(frozen=True, eq=False)
class IngestedMesh:
    """One ingested file: a clean mesh in the canonical frame, within the vertex budget.

    ``symmetry_error`` is the mean distance of the mirrored surface (across X = 0) to the surface,
    diagonal-1 units, measured on the canonical mesh before snapping and reduction. ``symmetric``
    says the mesh was treated as symmetric (``symmetry_error < symmetric_below``): its vertex set
    is then exactly mirror-symmetric whenever it was reduced. ``up`` / ``front`` are the input
    axes used (``front`` resolved when ``"auto"`` was asked for); ``scale`` is the factor from the
    file's units to diagonal 1.
    """

    name: str
    source: Path
    mesh: trimesh.Trimesh
    symmetry_error: float
    symmetric: bool
    original_vertices: int
    original_faces: int
    up: str
    front: str
    scale: float
    parts: int
    dropped_parts: int


# ---------------------------------------------------------------------------------------------
# 1. loading


def load_mesh(path: Path | str, *, max_bytes: int = DEFAULT_MAX_BYTES) -> trimesh.Trimesh:
    """Read one mesh file into a single triangle mesh, as parsed (no welding, no cleaning).

    Parameters
    ----------
    path : path of an OBJ, OFF, PLY, STL, GLB or glTF file (by its extension, any case)
    max_bytes : files larger than this are refused without being read (for glTF, the JSON and
        the local buffers and images it names, together)

    Returns
    -------
    trimesh.Trimesh, built with ``process=False``: ``vertices`` (n, 3) float64, ``faces`` (m, 3)
    int64, every scene node's geometry moved by its transform and concatenated.

    Raises
    ------
    MeshError
        naming the file and what is wrong with it.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if not path.exists():
        raise MeshError(path, "file not found")
    if not path.is_file():
        raise MeshError(path, "not a regular file")
    if ext not in SUPPORTED_EXTENSIONS:
        raise MeshError(path, f"unsupported extension {ext or '(none)'!r} "
                              f"(supported: {', '.join(SUPPORTED_EXTENSIONS)})")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(path, "empty file (0 bytes)")
    if size > max_bytes:
        raise MeshError(path, f"file is {_mib(size)}, larger than the {_mib(max_bytes)} limit")
    if ext == ".gltf":
        _check_gltf_size(path, size, max_bytes)

    kwargs: dict[str, Any] = {"skip_materials": True} if ext == ".obj" else {}
    try:
        scene = trimesh.load_scene(path, file_type=ext[1:], process=False, **kwargs)
    except OSError as exc:
        raise MeshError(path, f"cannot be read ({exc.strerror or exc})") from exc
    except Exception as exc:  # noqa: BLE001 -- every parser failure becomes a MeshError
        raise MeshError(path, f"cannot be parsed as {ext[1:].upper()}: {_parse_reason(exc)}") from exc

    vertices, faces, points = _merge_scene(scene)
    if len(faces) == 0:
        if len(vertices) + points == 0:
            raise MeshError(path, f"parses to nothing as {ext[1:].upper()} (no vertices, no faces)")
        raise MeshError(path, f"point cloud, no faces ({len(vertices) + points} points)")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(path, "faces refer to vertices that do not exist")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        count = int(bad.sum())
        raise MeshError(path, f"{count} {'vertex' if count == 1 else 'vertices'} with NaN or inf coordinates")
    used = vertices[np.unique(faces)]
    extents = used.max(axis=0) - used.min(axis=0)
    diagonal = float(np.linalg.norm(extents))
    if not np.isfinite(diagonal) or diagonal <= 0 or (extents > TOLERANCES.min_extent * diagonal).sum() < 2:
        raise MeshError(path, f"degenerate bounding box (extents {np.array2string(extents, precision=3)})")
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def _parse_reason(exc: Exception) -> str:
    # trimesh asks charset_normalizer to guess the encoding of a text format it cannot decode
    if isinstance(exc, (UnicodeDecodeError, ModuleNotFoundError)):
        return "not text in a known encoding (binary data in a text format?)"
    if isinstance(exc, KeyError):
        return f"missing element or property {exc.args[0]!r}" if exc.args else "missing element or property"
    text = str(exc).strip() or type(exc).__name__
    return text if len(text) <= 200 else text[:200] + "..."


def _check_gltf_size(path: Path, size: int, max_bytes: int) -> None:
    """Refuse a glTF whose local buffers and images together exceed ``max_bytes``."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MeshError(path, f"cannot be parsed as GLTF: not valid JSON ({exc})") from exc
    if not isinstance(doc, dict):
        raise MeshError(path, "cannot be parsed as GLTF: the JSON is not an object")
    total = size
    for entry in [*doc.get("buffers", []), *doc.get("images", [])]:
        uri = entry.get("uri", "") if isinstance(entry, dict) else ""
        if not uri or uri.startswith("data:"):
            continue
        if "://" in uri:
            raise MeshError(path, f"refers to a remote resource {uri!r} (nothing is downloaded)")
        part = path.parent / urllib.parse.unquote(uri)
        total += part.stat().st_size if part.is_file() else 0
    if total > max_bytes:
        raise MeshError(path, f"file and its buffers are {_mib(total)}, "
                              f"larger than the {_mib(max_bytes)} limit")


def _merge_scene(scene: trimesh.Scene) -> tuple[np.ndarray, np.ndarray, int]:
    """(vertices (n, 3) float64, faces (m, 3) int64, count of points without faces) of a scene."""
    vertices, faces, points, offset = [], [], 0, 0
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            points += len(getattr(geometry, "vertices", ()))
            continue
        v = trimesh.transform_points(np.asarray(geometry.vertices, dtype=np.float64), transform)
        f = np.asarray(geometry.faces, dtype=np.int64)
        if np.linalg.det(transform[:3, :3]) < 0:  # a reflection turns the surface inside out
            f = f[:, ::-1]
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    if not faces:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), points
    return np.concatenate(vertices), np.concatenate(faces), points


# ---------------------------------------------------------------------------------------------
# 2. cleaning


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

    faces = _weld(vertices, faces, tolerances.weld_distance * diagonal)[faces]
    keep = _nondegenerate(vertices, faces, tolerances.degenerate_height * diagonal)
    degenerate = int((~keep).sum())
    faces = faces[keep]
    if len(faces) == 0:
        raise ValueError(f"all {m_in} faces are degenerate (zero area)")
    unique = _unique_faces(faces)
    duplicate = len(faces) - len(unique)
    faces = faces[unique]
    vertices, faces = _compact(vertices, faces)

    keep, parts, dropped = _drop_debris(vertices, faces, tolerances)
    faces = faces[keep]
    vertices, faces = _compact(vertices, faces)
    oriented = _orient(vertices, faces)
    flipped = int((oriented != faces).any(axis=1).sum())

    report = CleanReport(vertices_in=n_in, faces_in=m_in, vertices=len(vertices), faces=len(oriented),
                         degenerate_faces=degenerate, duplicate_faces=duplicate, parts=parts,
                         dropped_parts=dropped, flipped_faces=flipped)
    return trimesh.Trimesh(vertices=vertices, faces=oriented, process=False), report


def _weld(vertices: np.ndarray, faces: np.ndarray, radius: float) -> np.ndarray:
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


def _weld_exact(vertices: np.ndarray) -> np.ndarray:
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


def _row_keys(rows: np.ndarray) -> np.ndarray:
    """(k,) keys equal exactly where rows (k, c) of non-negative ints are equal (packed when it fits)."""
    rows = np.asarray(rows, dtype=np.int64)
    base = int(rows.max()) + 1 if rows.size else 1
    if base ** rows.shape[1] < 2**62:
        keys = np.zeros(len(rows), dtype=np.int64)
        for column in rows.T:
            keys = keys * base + column
        return keys
    return np.unique(rows, axis=0, return_inverse=True)[1].ravel()


def _nondegenerate(vertices: np.ndarray, faces: np.ndarray, height: float) -> np.ndarray:
    """(m,) bool: faces with three distinct corners and a height above ``height``."""
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    tri = vertices[faces]
    double_area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    return distinct & (double_area > height * longest)


def _unique_faces(faces: np.ndarray) -> np.ndarray:
    """Sorted indices of the first face of each set of three corners (either winding)."""
    _, first = np.unique(_row_keys(np.sort(faces, axis=1)), return_index=True)
    return np.sort(first)


def _compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
    _, edge, count = np.unique(_row_keys(np.sort(directed, axis=1)), return_inverse=True, return_counts=True)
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


# ---------------------------------------------------------------------------------------------
# 3. canonical frame and symmetry


def symmetry_error(mesh: trimesh.Trimesh, *, axis: int = 0, centre: float | None = None,
                   tolerances: IngestTolerances = TOLERANCES) -> float:
    """Mean distance of the surface mirrored across an axis-aligned plane back to the surface.

    Parameters
    ----------
    mesh : vertices (n, 3), faces (m, 3)
    axis : 0, 1 or 2, the plane's normal
    centre : the plane's coordinate on ``axis``; default the bounding-box centre
    tolerances : ``symmetry_samples`` points, drawn with ``symmetry_seed``

    Returns
    -------
    float, in units of the bounding-box diagonal (0 for an exactly symmetric surface).
    """
    import point_cloud_utils as pcu

    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    plane = (lo[axis] + hi[axis]) / 2 if centre is None else float(centre)
    rng = np.random.default_rng(tolerances.symmetry_seed)
    points = sample_points(vertices, faces, tolerances.symmetry_samples, rng)
    points[:, axis] = 2 * plane - points[:, axis]
    distance, _, _ = pcu.closest_points_on_mesh(np.ascontiguousarray(points), vertices, faces)
    return float(np.mean(distance) / np.linalg.norm(hi - lo))


def auto_front(mesh: trimesh.Trimesh, *, up: str = "+y", tolerances: IngestTolerances = TOLERANCES) -> str:
    """The ``front`` axis name of ``front="auto"``: the one that puts the mirror plane at X = 0.

    What it does: of the two input axes perpendicular to ``up``, it measures (``symmetry_error``)
    how mirror-symmetric the mesh is about the plane through its bounding-box centre across each,
    and makes the better one the canonical X axis. The front is then the *negative* direction of
    the other horizontal axis: up along y, mirror across x -> front ``-z``, across z -> ``-x``;
    up along z, mirror across x -> ``-y``, across y -> ``-x``; up along x, mirror across y ->
    ``-z``, across z -> ``-y``. On a tie (within ``auto_margin``) the first of each pair wins, so
    files that follow the usual conventions come out as with explicit options.

    What it does not guess: ``up`` (always given), front from back (a mirror plane cannot tell
    them apart: half the sideways files come out facing +Z), and mirror planes that are not
    axis-aligned in the file. The ``symmetry_error`` of the result says how well it went.
    """
    u = parse_axis(up)
    horizontal = [k for k in range(3) if u[k] == 0]
    usual_front = 2 if 2 in horizontal else 1  # z, or y when up is along z
    usual_side = next(k for k in horizontal if k != usual_front)
    errors = {k: symmetry_error(mesh, axis=k, tolerances=tolerances) for k in horizontal}
    side = usual_front if errors[usual_front] + tolerances.auto_margin < errors[usual_side] else usual_side
    front = next(k for k in horizontal if k != side)
    log.debug("auto front: symmetry error %s -> mirror axis %s", errors, "xyz"[side])
    return "-" + "xyz"[front]


def canonicalise(mesh: trimesh.Trimesh, *, up: str = "+y", front: str = "-z",
                 tolerances: IngestTolerances = TOLERANCES) -> tuple[trimesh.Trimesh, str, float]:
    """Rotate to +Y up / front -Z, centre the bounding box, scale its diagonal to 1.

    Parameters
    ----------
    mesh : vertices (n, 3), faces (m, 3), in the file's axes and units
    up, front : signed input axis names (``"+z"``, ``"-y"``), see ``frame.axis_rotation``;
        ``front="auto"`` picks it with ``auto_front``
    tolerances : used by ``auto_front``

    Returns
    -------
    (trimesh.Trimesh, front, scale): the canonical mesh (same faces, a rotation so no face flips),
    the front axis name used, and the scale applied (diagonal-1 units per file unit).
    """
    if front == "auto":
        front = auto_front(mesh, up=up, tolerances=tolerances)
    rotated = np.asarray(mesh.vertices, dtype=np.float64) @ axis_rotation(up, front).T
    centre, scale = bounding_box_normalisation(rotated)
    vertices = (rotated - centre) * scale
    return trimesh.Trimesh(vertices=vertices, faces=np.array(mesh.faces), process=False), front, scale


def snap_mirror_pairs(vertices: np.ndarray, *, distance: float = TOLERANCES.snap_distance) -> np.ndarray:
    """(n, 3) float64: vertices whose mirror images pair up within ``distance`` made exact pairs.

    Vertex i and j pair when each is the other's nearest mirror image within ``distance``; both
    move to the average of one and the other's mirror image (at most ``distance / 2``), and a
    vertex that pairs with itself goes to X = 0. Vertices without a partner are left alone, so a
    surface that is symmetric but tessellated differently on its two sides changes little.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    n = len(vertices)
    gap, partner = cKDTree(vertices).query(mirror_x(vertices), distance_upper_bound=distance)
    found = np.isfinite(gap)
    partner = np.where(found, partner, np.arange(n))
    mutual = found & (partner[partner] == np.arange(n))
    i, j = np.flatnonzero(mutual), partner[mutual]
    out = vertices.copy()
    mirrored = mirror_x(vertices[j])
    out[i] = (vertices[i] + mirrored) / 2  # exact pairs: a - b == -(b - a) in IEEE arithmetic
    return out


# ---------------------------------------------------------------------------------------------
# 4. vertex budget


def reduce_mesh(mesh: trimesh.Trimesh, budget: int = 2500, *, symmetric: bool | None = None,
                tolerances: IngestTolerances = TOLERANCES) -> trimesh.Trimesh:
    """At most ~``budget`` vertices by quadric decimation, keeping mirror symmetry across X = 0.

    Parameters
    ----------
    mesh : a canonical mesh (mirror plane X = 0, diagonal 1), vertices (n, 3), faces (m, 3)
    budget : vertex budget; a mesh with no more vertices is returned welded but otherwise as is
    symmetric : take the symmetric path (cut, decimate the x >= 0 half, mirror, weld); default:
        when ``symmetry_error(mesh, centre=0) < symmetric_below``. A nearly symmetric mesh comes
        out exactly symmetric: its x < 0 side is replaced by the mirror image of its x >= 0 side.
    tolerances : ``seam_distance``, ``seam_drift``, ``decimation_rounds``, ``symmetric_below``

    Returns
    -------
    trimesh.Trimesh (``process=False``) with at most ``budget`` vertices (more only if the
    decimation cannot get there: a warning is logged), re-centred to diagonal 1 after decimation.
    On the symmetric path every vertex has its mirror image among the vertices (exactly, seam
    vertices being their own), and a watertight input stays watertight.
    """
    import fast_simplification  # noqa: F401 -- fail here, not in the middle, when it is missing

    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    vertices, faces = _compact(vertices, _weld_exact(vertices)[faces])
    if len(vertices) <= budget:
        return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    if symmetric is None:
        error = symmetry_error(mesh, axis=0, centre=0.0, tolerances=tolerances)
        symmetric = error < tolerances.symmetric_below
    if symmetric:
        vertices, faces = _reduce_symmetric(vertices, faces, budget, tolerances)
    else:
        vertices, faces = _decimate(vertices, faces, budget, tolerances.decimation_rounds)
    centre, scale = bounding_box_normalisation(vertices)
    if symmetric:
        centre[0] = 0.0  # already exactly 0 for a symmetric vertex set; keep it so
    return trimesh.Trimesh(vertices=(vertices - centre) * scale, faces=faces, process=False)


def _simplify(vertices: np.ndarray, faces: np.ndarray, face_count: int, preserve_border: bool
              ) -> tuple[np.ndarray, np.ndarray]:
    from fast_simplification import simplify

    if face_count >= len(faces):
        return vertices, faces
    v, f = simplify(vertices, faces, target_count=max(int(face_count), 4), preserve_border=preserve_border)
    v, f = np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64)
    f = f[_nondegenerate(v, f, 0.0)]
    return _compact(v, f)


def _decimate(vertices: np.ndarray, faces: np.ndarray, budget: int, rounds: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """Whole-mesh decimation to at most ``budget`` vertices (face target corrected each round)."""
    face_count = len(faces) * budget / len(vertices)
    v, f = vertices, faces
    for _ in range(rounds):
        v, f = _simplify(vertices, faces, int(face_count), preserve_border=False)
        if len(v) <= budget:
            return v, f
        face_count *= 0.98 * budget / len(v)
    log.warning("decimation stopped at %d vertices (budget %d)", len(v), budget)
    return v, f


def _reduce_symmetric(vertices: np.ndarray, faces: np.ndarray, budget: int, tolerances: IngestTolerances
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Cut at X = 0, decimate the x >= 0 half, mirror it and weld the seam."""
    half_v, half_f = _cut_half(vertices, faces, tolerances.seam_distance)
    seam = int((half_v[:, 0] == 0).sum())
    whole_v, whole_f = half_v, half_f
    for preserve_border in (False, True):
        face_count = len(half_f) * (budget + seam) / 2 / len(half_v)
        for _ in range(tolerances.decimation_rounds):
            v, f = _simplify(half_v, half_f, int(face_count), preserve_border)
            v[np.abs(v[:, 0]) <= tolerances.seam_distance, 0] = 0.0
            if not preserve_border and _seam_drifted(v, f, tolerances):
                log.debug("seam moved during decimation; decimating again with borders locked")
                break
            whole_v, whole_f = _mirror_weld(v, f)
            if len(whole_v) <= budget:
                return whole_v, whole_f
            face_count *= 0.98 * budget / len(whole_v)
        else:
            break
    log.warning("symmetric decimation stopped at %d vertices (budget %d)", len(whole_v), budget)
    return whole_v, whole_f


def _cut_half(vertices: np.ndarray, faces: np.ndarray, seam_distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The x >= 0 side of the mesh, faces crossing X = 0 split, seam vertices put at x = 0 exactly."""
    v, f, _ = trimesh.intersections.slice_faces_plane(vertices, faces, np.array([1.0, 0.0, 0.0]), np.zeros(3))
    v = np.array(v, dtype=np.float64)
    f = np.asarray(f, dtype=np.int64)
    v[np.abs(v[:, 0]) <= seam_distance, 0] = 0.0
    # the two faces beside a cut edge compute its cut point in opposite directions: weld them
    f = _weld(v, f, seam_distance)[f]
    f = f[_nondegenerate(v, f, 0.0)]
    if len(f) == 0:
        raise ValueError("nothing of the mesh lies at x >= 0")
    return _compact(v, f)


def _mirror_weld(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A half (x >= 0) and its mirror image, welded where they meet on X = 0."""
    n = len(vertices)
    both = np.concatenate([vertices, mirror_x(vertices)]) + 0.0  # + 0.0 turns -0.0 into 0.0
    f = np.concatenate([faces, faces[:, ::-1] + n])  # mirroring reverses orientation: flip winding
    f = _weld_exact(both)[f]
    f = f[_nondegenerate(both, f, 0.0)]
    f = f[_unique_faces(f)]  # a face lying in X = 0 meets its own mirror image
    return _compact(both, f)


def _seam_drifted(vertices: np.ndarray, faces: np.ndarray, tolerances: IngestTolerances) -> bool:
    """Whether a border vertex lies near X = 0 but not on it (the seam would open when mirrored)."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, first, count = np.unique(_row_keys(edges), return_index=True, return_counts=True)
    border = np.unique(edges[first[count == 1]])
    x = np.abs(vertices[border, 0])
    return bool(((x > 0) & (x <= tolerances.seam_drift)).any())


# ---------------------------------------------------------------------------------------------
# the whole of it


def ingest_mesh(path: Path | str, *, up: str = "+y", front: str = "-z", budget: int = 2500,
                max_bytes: int = DEFAULT_MAX_BYTES, snap: bool = True,
                tolerances: IngestTolerances = TOLERANCES) -> IngestedMesh:
    """Load, clean, canonicalise and reduce one file (module docstring).

    ``snap``: when the canonical mesh is symmetric (``symmetry_error < symmetric_below``), make
    near mirror pairs of vertices exact pairs first (``snap_mirror_pairs``).

    Raises ``MeshError`` for a file that cannot be used, ``ValueError`` for bad ``up``/``front``.
    """
    path = Path(path)
    _check_axes(up, front)
    start = time.perf_counter()
    raw = load_mesh(path, max_bytes=max_bytes)
    try:
        clean, report = clean_mesh(raw, tolerances=tolerances)
        canonical, front_used, scale = canonicalise(clean, up=up, front=front, tolerances=tolerances)
        error = symmetry_error(canonical, axis=0, centre=0.0, tolerances=tolerances)
        symmetric = error < tolerances.symmetric_below
        if symmetric and snap:
            vertices = snap_mirror_pairs(canonical.vertices, distance=tolerances.snap_distance)
            canonical = trimesh.Trimesh(vertices=vertices, faces=canonical.faces, process=False)
        reduced = reduce_mesh(canonical, budget, symmetric=symmetric, tolerances=tolerances)
    except ValueError as exc:
        raise MeshError(path, str(exc)) from exc
    log.info("%s: %d -> %d vertices, %d parts (%d dropped), symmetry error %.2e, %.2f s",
             path.name, len(raw.vertices), len(reduced.vertices), report.parts, report.dropped_parts,
             error, time.perf_counter() - start)
    return IngestedMesh(name=path.stem, source=path, mesh=reduced, symmetry_error=error, symmetric=symmetric,
                        original_vertices=len(raw.vertices), original_faces=len(raw.faces), up=up,
                        front=front_used, scale=scale, parts=report.parts - report.dropped_parts,
                        dropped_parts=report.dropped_parts)


def ingest_folder(folder: Path | str, *, up: str = "+y", front: str = "-z", budget: int = 2500,
                  skip_bad: bool = False, max_bytes: int = DEFAULT_MAX_BYTES, snap: bool = True,
                  tolerances: IngestTolerances = TOLERANCES) -> list[IngestedMesh]:
    """Ingest every mesh file directly inside ``folder`` (not its sub-folders), sorted by name.

    Every regular, non-hidden file is a candidate except companions (``COMPANION_EXTENSIONS``:
    materials, textures, glTF buffers, notes), which are passed over. A candidate that cannot be
    used (including an unsupported extension, or a second file with the same stem) raises its
    ``MeshError``; with ``skip_bad=True`` it is logged as a warning on ``image2mesh.ingest``,
    naming the file and the reason, and skipped.

    Returns
    -------
    list of IngestedMesh, sorted by ``name`` (the file stem). Raises ``MeshError`` on the folder
    when it is not a folder, holds no candidate, or no candidate could be used.
    """
    folder = Path(folder)
    _check_axes(up, front)
    if not folder.is_dir():
        raise MeshError(folder, "not a folder")
    candidates = sorted(p for p in folder.iterdir()
                        if p.is_file() and not p.name.startswith(".")
                        and p.suffix.lower() not in COMPANION_EXTENSIONS)
    if not candidates:
        raise MeshError(folder, f"no mesh files in the folder ({', '.join(SUPPORTED_EXTENSIONS)})")
    meshes: dict[str, IngestedMesh] = {}
    for path in candidates:
        try:
            if path.stem in meshes:
                raise MeshError(path, f"same name as {meshes[path.stem].source.name}")
            meshes[path.stem] = ingest_mesh(path, up=up, front=front, budget=budget, max_bytes=max_bytes,
                                            snap=snap, tolerances=tolerances)
        except MeshError as exc:
            if not skip_bad:
                raise
            log.warning("skipping %s: %s", exc.path, exc.reason)
    if not meshes:
        raise MeshError(folder, f"no usable mesh (all {len(candidates)} files refused)")
    return [meshes[name] for name in sorted(meshes)]


def _check_axes(up: str, front: str) -> None:
    if up == "auto":
        raise ValueError("up must be given (+x, -x, +y, -y, +z, -z); only front can be 'auto'")
    axis_rotation(up, front if front != "auto" else ("-z" if parse_axis(up)[2] == 0 else "-y"))
