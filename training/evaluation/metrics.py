"""The evaluation's measures (DESIGN section 6, paper section 4); NumPy, SciPy, point-cloud-utils.

- ``dist3d`` (paper eq. 5): ``n_points`` (10,000) points drawn uniformly (by area) on each
  surface; the mean distance of the predicted points to the ground-truth surface plus the mean
  distance of the ground-truth points to the predicted surface (point-cloud-utils
  ``closest_points_on_mesh``: exact point-to-triangle distances). Both meshes must already be in
  the ground truth's canonical frame (diagonal 1); nothing is aligned or rescaled here.
- ``occupancy`` / ``iou``: a solid on the 32^3 grid of cells of side 1/32 spanning
  [-0.5, 0.5]^3. The surface voxels are the cells holding a point of a dense sampling of every
  triangle (spacing at most a third of a cell, so a surface cannot slip between samples and
  leave a cell-sized gap), then ``scipy.ndimage.binary_fill_holes`` fills the cells that the
  outside cannot reach. On an open mesh the outside leaks in and the solid is the surface
  voxels alone (thin parts are nearly all surface at 32^3 anyway): never a crash. Parts outside
  the grid are cut off. IoU is ``|A and B| / |A or B|``, 1.0 when both solids are empty.
- ``classification_metrics``: accuracy, macro precision and macro recall (scikit-learn; the macro
  mean runs over the labels present in the truth or the prediction, and a label never predicted
  counts precision 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import point_cloud_utils as pcu
from scipy import ndimage

N_POINTS = 10_000
GRID = 32
BOUNDS = (-0.5, 0.5)
#: sampling step of the surface voxeliser, in cells
VOXEL_STEP = 1.0 / 3.0
#: at most this many points are made at once by the voxeliser (memory bound)
_CHUNK_POINTS = 2_000_000


def _as_mesh(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError("face indices out of range")
    return v, f


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f,) float64 triangle areas of a mesh: vertices (n, 3), faces (f, 3) int."""
    v, f = _as_mesh(vertices, faces)
    tri = v[f]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def sample_surface(vertices: np.ndarray, faces: np.ndarray, count: int = N_POINTS,
                   rng: np.random.Generator | None = None) -> np.ndarray:
    """(count, 3) float64 points uniform on the surface (faces drawn by area, then a uniform
    barycentric point). A mesh without area yields its vertices drawn uniformly instead."""
    v, f = _as_mesh(vertices, faces)
    rng = rng if rng is not None else np.random.default_rng(0)
    if len(v) == 0:
        raise ValueError("cannot sample a mesh without vertices")
    area = face_areas(v, f) if len(f) else np.zeros(0)
    total = float(area.sum())
    if not np.isfinite(total) or total <= 0:
        return v[rng.integers(0, len(v), count)]
    chosen = rng.choice(len(f), size=count, p=area / total)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)
    return np.einsum("nk,nkd->nd", w, v[f[chosen]])


def point_to_surface(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(p,) float64 distance of each point (p, 3) to the nearest point of the mesh's triangles."""
    v, f = _as_mesh(vertices, faces)
    p = np.ascontiguousarray(points, dtype=np.float64)
    if len(f) == 0:  # no triangles: distance to the vertices
        from scipy.spatial import cKDTree

        return cKDTree(v).query(p)[0]
    d, _, _ = pcu.closest_points_on_mesh(p, v, f)
    return np.asarray(d, np.float64)


@dataclass(frozen=True)
class Target:
    """A ground-truth mesh prepared once for comparing many predictions against it.

    vertices (n, 3) float64, faces (f, 3) int64, points (n_points, 3) float64 on its surface,
    solid (GRID, GRID, GRID) bool.
    """

    vertices: np.ndarray
    faces: np.ndarray
    points: np.ndarray
    solid: np.ndarray


def prepare_target(vertices: np.ndarray, faces: np.ndarray, *, n_points: int = N_POINTS, grid: int = GRID,
                   rng: np.random.Generator | None = None, solid: bool = True) -> Target:
    """The ground truth prepared for ``compare`` (``solid=False``: for ``dist3d`` alone, without
    the occupancy grid, whose voxelisation is the costly part)."""
    v, f = _as_mesh(vertices, faces)
    grid_cells = occupancy(v, f, grid) if solid else np.zeros((0, 0, 0), bool)
    return Target(v, f, sample_surface(v, f, n_points, rng), grid_cells)


def dist3d(pred_vertices: np.ndarray, pred_faces: np.ndarray, target: Target, *,
           rng: np.random.Generator | None = None) -> float:
    """Paper eq. 5 between a predicted mesh and a prepared ground truth (same canonical frame)."""
    pred_points = sample_surface(pred_vertices, pred_faces, len(target.points), rng)
    to_gt = point_to_surface(pred_points, target.vertices, target.faces)
    to_pred = point_to_surface(target.points, pred_vertices, pred_faces)
    return float(to_gt.mean() + to_pred.mean())


def mesh_dist3d(pred_vertices: np.ndarray, pred_faces: np.ndarray, gt_vertices: np.ndarray, gt_faces: np.ndarray,
                *, n_points: int = N_POINTS, seed: int = 0) -> float:
    """``dist3d`` of two meshes given as arrays (see the module docstring)."""
    rng = np.random.default_rng(seed)
    target = prepare_target(gt_vertices, gt_faces, n_points=n_points, rng=rng, solid=False)
    return dist3d(pred_vertices, pred_faces, target, rng=rng)


def _lattice_weights(n: int) -> np.ndarray:
    """(P, 3) barycentric weights of the points (i/n, j/n, 1 - i/n - j/n), i + j <= n."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = (i + j) <= n
    a, b = i[keep] / n, j[keep] / n
    return np.stack([a, b, 1 - a - b], axis=1)


def surface_voxels(vertices: np.ndarray, faces: np.ndarray, grid: int = GRID) -> np.ndarray:
    """(grid, grid, grid) bool: the cells of [-0.5, 0.5]^3 that the mesh's surface passes through.

    Each triangle is sampled on a barycentric lattice whose spacing along every edge is at most
    ``VOXEL_STEP`` of a cell; index order is (x, y, z).
    """
    v, f = _as_mesh(vertices, faces)
    lo, hi = BOUNDS
    pitch = (hi - lo) / grid
    occupied = np.zeros((grid, grid, grid), bool)
    chunks: list[np.ndarray] = [v]
    if len(f):
        tri = v[f]
        edge = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
        edge = np.where(np.isfinite(edge), edge, 0.0)
        n_sub = np.clip(np.ceil(edge / (VOXEL_STEP * pitch)), 1, 4 * grid).astype(np.int64)
        for n in np.unique(n_sub):
            w = _lattice_weights(int(n))
            group = tri[n_sub == n]
            step = max(1, _CHUNK_POINTS // len(w))
            for start in range(0, len(group), step):
                chunks.append(np.einsum("pk,fkd->fpd", w, group[start:start + step]).reshape(-1, 3))
    for pts in chunks:
        cells = np.floor((pts - lo) / pitch).astype(np.int64)
        inside = np.all((cells >= 0) & (cells < grid), axis=1) & np.all(np.isfinite(pts), axis=1)
        cells = cells[inside]
        occupied[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    return occupied


def occupancy(vertices: np.ndarray, faces: np.ndarray, grid: int = GRID) -> np.ndarray:
    """(grid, grid, grid) bool solid: surface voxels, then the cells the outside cannot reach."""
    return ndimage.binary_fill_holes(surface_voxels(vertices, faces, grid))


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean grids of one shape (1.0 when both are empty)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    if a.shape != b.shape:
        raise ValueError(f"grids differ: {a.shape} and {b.shape}")
    union = int(np.count_nonzero(a | b))
    return 1.0 if union == 0 else int(np.count_nonzero(a & b)) / union


def mesh_iou(pred_vertices: np.ndarray, pred_faces: np.ndarray, gt_vertices: np.ndarray, gt_faces: np.ndarray,
             grid: int = GRID) -> float:
    """IoU of two meshes' 32^3 solids (see the module docstring)."""
    return iou(occupancy(pred_vertices, pred_faces, grid), occupancy(gt_vertices, gt_faces, grid))


def compare(pred_vertices: np.ndarray, pred_faces: np.ndarray, target: Target, *,
            rng: np.random.Generator | None = None) -> tuple[float, float]:
    """(dist3d, IoU) of a predicted mesh against a prepared ground truth."""
    d = dist3d(pred_vertices, pred_faces, target, rng=rng)
    return d, iou(occupancy(pred_vertices, pred_faces, target.solid.shape[0]), target.solid)


def classification_metrics(truth: np.ndarray, predicted: np.ndarray) -> dict[str, float]:
    """``{"accuracy", "precision", "recall"}`` as fractions; truth, predicted (n,) int labels."""
    from sklearn.metrics import accuracy_score, precision_score, recall_score

    t, p = np.asarray(truth, np.int64), np.asarray(predicted, np.int64)
    if t.shape != p.shape or t.ndim != 1 or len(t) == 0:
        raise ValueError(f"labels must be two equal non-empty 1-D arrays, got {t.shape} and {p.shape}")
    return {"accuracy": float(accuracy_score(t, p)),
            "precision": float(precision_score(t, p, average="macro", zero_division=0)),
            "recall": float(recall_score(t, p, average="macro", zero_division=0))}
