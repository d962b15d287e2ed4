"""Step 3 of ingestion, the canonical frame and symmetry: ``canonicalise`` (DESIGN section 2:
+Y up, front towards -Z, diagonal 1), ``auto_front``, ``symmetry_error`` and
``snap_mirror_pairs``."""
from __future__ import annotations

import logging

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from service.geometry.frame import axis_rotation, bounding_box_normalisation, mirror_x, parse_axis
from service.geometry.surface import sample_points
from training.ingest.tolerances import TOLERANCES, IngestTolerances

log = logging.getLogger("image2mesh.ingest")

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


