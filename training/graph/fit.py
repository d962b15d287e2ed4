"""Symmetric FFD fit of one mesh onto another, and the dense correspondence after it.

The fit (paper section 3.1, after Pontes et al.): find free displacements dP (32, 3) minimising

    E(dP) = mean_s |x_s(dP) - T(x_s)|^2 + w_b mean_t |t - X(t)|^2 + lambda |dP|^2

where ``x_s(dP) = B_s (P + Phi dP)`` are points sampled on the source surface carried by the FFD
(``B_s``: the barycentric blend of the Bernstein rows of the triangle's corners, so samples move
exactly like the surface), ``T(x)`` the nearest of the target's surface samples and ``X(t)`` the
nearest deformed source sample of a target sample t. With the closest points fixed, E is a
quadratic in dP; it separates per coordinate (X mirrored with a sign flip through ``phi_x``,
Y and Z copied through ``phi_yz``), so each closest-point iteration is three regularised 32 x 32
linear solves. The worst ``trim`` fraction of matches in each direction is ignored (robust to
parts that have no counterpart).

The error reported is the two-sided mean surface distance (DESIGN section 6's dist_3D, point to
surface) between the deformed source and the target, on ``n_eval`` samples each way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import point_cloud_utils as pcu
from scipy.spatial import cKDTree

from service.geometry import ffd
from service.geometry.surface import sample_barycentric, sample_points


@dataclass(frozen=True)
class FitSettings:
    """Every knob of the pairwise fit, in one place (distances in the diagonal-1 frame)."""

    iterations: int = 20
    n_source_samples: int = 3000
    n_target_samples: int = 3000
    n_eval: int = 3000
    backward_weight: float = 1.0
    regularisation: float = 1e-3
    trim: float = 0.1
    tolerance: float = 1e-5  # stop when the energy improves by less than this fraction
    seed: int = 0


@dataclass
class Prepared:
    """What the fit needs of one mesh, computed once per node."""

    vertices: np.ndarray  # (n, 3) float64
    faces: np.ndarray  # (f, 3) int64
    lattice: np.ndarray  # (64, 3) float64, P
    bernstein: np.ndarray  # (n, 64) float64, B
    sample_bernstein: np.ndarray  # (s, 64) float64, B_s of the surface samples
    samples: np.ndarray  # (s, 3) float64 = B_s @ P
    tree: cKDTree  # over samples (the undeformed surface, when this mesh is a target)
    eval_samples: np.ndarray  # (e, 3) float64, for the error
    mirror_map: np.ndarray | None  # (n,) int64: the vertex at the mirror position, None if asymmetric


def prepare(vertices: np.ndarray, faces: np.ndarray, settings: FitSettings) -> Prepared:
    """Lattice, B, surface samples and their B rows, and a KD-tree of one canonical mesh."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    rng = np.random.default_rng(settings.seed)
    lo, hi = ffd.lattice_box(v)
    P = ffd.control_points(lo, hi)
    B = ffd.bernstein_matrix(v, P)
    n_samples = max(settings.n_source_samples, settings.n_target_samples)
    fid, bary = sample_barycentric(v, f, n_samples, rng)
    Bs = np.einsum("sk,skm->sm", bary, B[f[fid]])
    samples = Bs @ P
    eval_samples = sample_points(v, f, settings.n_eval, rng)
    return Prepared(v, f, P, B, Bs, samples, cKDTree(samples), eval_samples, vertex_mirror_map(v))


def vertex_mirror_map(vertices: np.ndarray, tolerance: float = 1e-6) -> np.ndarray | None:
    """(n,) int64 index of each vertex's mirror image across X = 0, or None where some vertex has
    no partner within ``tolerance``."""
    d, idx = cKDTree(vertices).query(vertices * np.array([-1.0, 1.0, 1.0]))
    return idx.astype(np.int64) if float(d.max()) <= tolerance else None


def _trimmed(dist: np.ndarray, trim: float) -> np.ndarray:
    if trim <= 0 or len(dist) < 10:
        return np.ones(len(dist), bool)
    return dist <= np.quantile(dist, 1 - trim)


def fit_pair(src: Prepared, dst: Prepared, settings: FitSettings) -> np.ndarray:
    """dP (32, 3) float64 of the symmetric FFD that brings ``src`` onto ``dst``."""
    phi_x, phi_yz = ffd.symmetry_columns()
    Bs = src.sample_bernstein[: settings.n_source_samples]
    base = Bs @ src.lattice  # undeformed source samples
    targets = dst.samples[: settings.n_target_samples]
    dP = np.zeros((ffd.N_FREE, 3))
    lam = settings.regularisation
    previous = np.inf
    for _ in range(settings.iterations):
        current = base + Bs @ ffd.expand_symmetric(dP)
        # forward: every source sample to its nearest target sample
        d_f, nn_f = dst.tree.query(current)
        keep_f = _trimmed(d_f, settings.trim)
        # backward: every target sample to its nearest deformed source sample
        d_b, nn_b = cKDTree(current).query(targets)
        keep_b = _trimmed(d_b, settings.trim)
        energy = np.mean(d_f[keep_f] ** 2) + settings.backward_weight * np.mean(d_b[keep_b] ** 2)
        if previous - energy < settings.tolerance * previous:
            break
        previous = energy
        A_f, y_f = Bs[keep_f], targets[nn_f[keep_f]] - base[keep_f]
        A_b, y_b = Bs[nn_b[keep_b]], targets[keep_b] - base[nn_b[keep_b]]
        w_f, w_b = 1.0 / len(A_f), settings.backward_weight / len(A_b)
        G = w_f * A_f.T @ A_f + w_b * A_b.T @ A_b  # (64, 64)
        h = w_f * A_f.T @ y_f + w_b * A_b.T @ y_b  # (64, 3)
        for axis, phi in ((0, phi_x), (1, phi_yz), (2, phi_yz)):
            lhs = phi.T @ G @ phi + lam * np.eye(ffd.N_FREE)
            dP[:, axis] = np.linalg.solve(lhs, phi.T @ h[:, axis])
    return dP


def deformed_vertices(src: Prepared, dP: np.ndarray) -> np.ndarray:
    """(n, 3) float64 source vertices after the FFD dP."""
    return ffd.deform(src.bernstein, src.lattice, dP)


def surface_distance(vertices: np.ndarray, faces: np.ndarray, dst: Prepared,
                     rng: np.random.Generator, n: int) -> float:
    """Two-sided mean point-to-surface distance between a mesh and a prepared target."""
    pts = sample_points(vertices, faces, n, rng)
    d_st, _, _ = pcu.closest_points_on_mesh(pts.astype(np.float64), dst.vertices, dst.faces)
    d_ts, _, _ = pcu.closest_points_on_mesh(dst.eval_samples, np.ascontiguousarray(vertices, np.float64),
                                            np.ascontiguousarray(faces))
    return float(np.mean(d_st) + np.mean(d_ts))


def project_onto(points: np.ndarray, dst: Prepared) -> np.ndarray:
    """(n, 3) float64: the closest points of ``dst``'s surface to ``points`` (n, 3)."""
    _, fid, bc = pcu.closest_points_on_mesh(np.ascontiguousarray(points, np.float64), dst.vertices, dst.faces)
    return pcu.interpolate_barycentric_coords(dst.faces, fid, bc, dst.vertices)


def correspondence(src: Prepared, dst: Prepared, dP: np.ndarray) -> np.ndarray:
    """``V_c^i`` (n, 3): the FFD-fitted source vertices, projected onto the target surface.

    The projection of a mirror-symmetric vertex set onto a mirror-symmetric surface is symmetric
    up to ties; the result is symmetrised explicitly through the source's vertex mirror map when
    the source has one, so blends stay symmetric.
    """
    out = project_onto(deformed_vertices(src, dP), dst)
    if src.mirror_map is not None:
        out = 0.5 * (out + out[src.mirror_map] * np.array([-1.0, 1.0, 1.0]))
    return out
