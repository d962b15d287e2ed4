"""The canonical frame (DESIGN section 2) and the axis conventions of input meshes.

Canonical: +Y up, the object's front towards -Z, mirror symmetry across X = 0, centred on the
bounding-box centre, bounding-box diagonal 1. Right-handed throughout, so a change of convention
is a rotation (never a reflection, which would turn the surface inside out).
"""
from __future__ import annotations

import numpy as np

_AXES = {"x": 0, "y": 1, "z": 2}


def parse_axis(name: str) -> np.ndarray:
    """Unit vector (3,) float64 of a signed axis name: ``+y``, ``-z``, ``x`` (= ``+x``)."""
    text = name.strip().lower()
    sign = -1.0 if text.startswith("-") else 1.0
    letter = text.lstrip("+-")
    if letter not in _AXES or len(letter) != 1:
        raise ValueError(f"axis {name!r} is not one of +x, -x, +y, -y, +z, -z")
    v = np.zeros(3)
    v[_AXES[letter]] = sign
    return v


def axis_rotation(up: str = "+y", front: str = "-z") -> np.ndarray:
    """(3, 3) rotation R with ``R @ up == +Y`` and ``R @ front == -Z``.

    ``up`` and ``front`` name the input's axes (``up="+z", front="-y"`` for a z-up file whose
    objects face -Y). Apply as ``vertices @ R.T``.
    """
    u, f = parse_axis(up), parse_axis(front)
    if abs(float(u @ f)) > 0.5:
        raise ValueError(f"up {up!r} and front {front!r} must be different axes")
    side = np.cross(u, -f)  # the input axis that becomes +X: X = Y x Z with Z = -front
    src = np.stack([side, u, -f])  # rows: input directions of +X, +Y, +Z
    return src  # orthonormal, det +1, maps input -> canonical


def bounding_box_normalisation(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (3,) and scale of the canonical normalisation: ``(v - centre) * scale``.

    vertices : (n, 3) float
    The scale makes the bounding-box diagonal 1; it raises ``ValueError`` on a degenerate box.
    """
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    diagonal = float(np.linalg.norm(hi - lo))
    if not np.isfinite(diagonal) or diagonal <= 0:
        raise ValueError("the mesh has a degenerate (zero or non-finite) bounding box")
    return (lo + hi) / 2, 1.0 / diagonal


def to_canonical(vertices: np.ndarray, up: str = "+y", front: str = "-z") -> np.ndarray:
    """(n, 3) float64: ``vertices`` rotated to +Y up / front -Z, centred, diagonal 1."""
    rotated = np.asarray(vertices, dtype=np.float64) @ axis_rotation(up, front).T
    centre, scale = bounding_box_normalisation(rotated)
    return (rotated - centre) * scale


def mirror_x(vertices: np.ndarray) -> np.ndarray:
    """(n, 3): the mirror image across X = 0."""
    out = np.array(vertices, dtype=np.float64, copy=True)
    out[:, 0] *= -1
    return out
