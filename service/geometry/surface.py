"""Area-uniform sampling of triangle surfaces (NumPy only)."""
from __future__ import annotations

import numpy as np


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f,) float64 triangle areas; vertices (n, 3), faces (f, 3) int."""
    tri = np.asarray(vertices, np.float64)[faces]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def sample_barycentric(vertices: np.ndarray, faces: np.ndarray, count: int, rng: np.random.Generator,
                       area: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``count`` area-uniform samples as (face index (count,) int64, barycentric (count, 3) float64).

    A mesh of zero area is sampled uniformly over its faces. ``area``: its ``face_areas``, where
    the caller samples one mesh several times.
    """
    area = face_areas(vertices, faces) if area is None else area
    total = float(area.sum())
    if total > 0:
        fid = np.searchsorted(np.cumsum(area), rng.random(count) * total).clip(0, len(faces) - 1)
    else:
        fid = rng.integers(len(faces), size=count)
    r1, r2 = np.sqrt(rng.random(count)), rng.random(count)
    return fid.astype(np.int64), np.stack([1 - r1, r1 * (1 - r2), r1 * r2], axis=1)


def sample_points(vertices: np.ndarray, faces: np.ndarray, count: int, rng: np.random.Generator,
                  area: np.ndarray | None = None) -> np.ndarray:
    """(count, 3) float64 points uniform on the surface (``area``: as ``sample_barycentric``)."""
    fid, bary = sample_barycentric(vertices, faces, count, rng, area)
    return np.einsum("sk,skd->sd", bary, np.asarray(vertices, np.float64)[np.asarray(faces)[fid]])
