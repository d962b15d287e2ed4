"""Step 4 of ingestion, the vertex budget: ``reduce_mesh``, quadric decimation that keeps a
symmetric mesh exactly mirror-symmetric (see the package docstring). Not thread-safe:
fast-simplification keeps its mesh in module state."""
from __future__ import annotations

import logging

import numpy as np
import trimesh

from service.geometry.frame import bounding_box_normalisation, mirror_x
from training.ingest.clean import compact, nondegenerate, row_keys, unique_faces, weld, weld_exact
from training.ingest.frame import symmetry_error
from training.ingest.tolerances import TOLERANCES, IngestTolerances

log = logging.getLogger("image2mesh.ingest")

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
    vertices, faces = compact(vertices, weld_exact(vertices)[faces])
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
    f = f[nondegenerate(v, f, 0.0)]
    return compact(v, f)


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
    f = weld(v, f, seam_distance)[f]
    f = f[nondegenerate(v, f, 0.0)]
    if len(f) == 0:
        raise ValueError("nothing of the mesh lies at x >= 0")
    return compact(v, f)


def _mirror_weld(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A half (x >= 0) and its mirror image, welded where they meet on X = 0."""
    n = len(vertices)
    both = np.concatenate([vertices, mirror_x(vertices)]) + 0.0  # + 0.0 turns -0.0 into 0.0
    f = np.concatenate([faces, faces[:, ::-1] + n])  # mirroring reverses orientation: flip winding
    f = weld_exact(both)[f]
    f = f[nondegenerate(both, f, 0.0)]
    f = f[unique_faces(f)]  # a face lying in X = 0 meets its own mirror image
    return compact(both, f)


def _seam_drifted(vertices: np.ndarray, faces: np.ndarray, tolerances: IngestTolerances) -> bool:
    """Whether a border vertex lies near X = 0 but not on it (the seam would open when mirrored)."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, first, count = np.unique(row_keys(edges), return_index=True, return_counts=True)
    border = np.unique(edges[first[count == 1]])
    x = np.abs(vertices[border, 0])
    return bool(((x > 0) & (x <= tolerances.seam_drift)).any())


