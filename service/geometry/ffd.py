"""Free-form deformation on a symmetric 4 x 4 x 4 lattice (paper eq. 2, DESIGN section 2).

Lattice. Control point ``m = 16 i + 4 j + k`` (i along X, j along Y, k along Z, each 0..3) sits
at ``lo + (i, j, k) / 3 * (hi - lo)``, where ``lo, hi`` (3,) is the node's bounding box, widened
to be symmetric in X (``lo_x = -hi_x``) and padded by a small margin. A vertex with local
coordinates ``(s, t, u) = (v - lo) / (hi - lo)`` has weights
``B[m] = b_i(s) b_j(t) b_k(u)`` with the cubic Bernstein polynomials
``b_a(x) = C(3, a) x^a (1 - x)^(3 - a)``. Bernstein polynomials reproduce linear functions, so
``B @ P == V`` exactly (up to rounding), and every row of B sums to 1.

Symmetry. The mirror of control point (i, j, k) across X = 0 is (3 - i, j, k). The 32 free
control points are those with i in {2, 3} (x > 0), in increasing ``m``: free point
``f = 16 (i - 2) + 4 j + k``. Phi expands free displacements ``dP`` (32, 3) to all 64:
a free point keeps its displacement, its mirror gets the displacement with X negated.
So ``S_ffd = B @ (P + Phi(dP))`` is mirror-symmetric whenever the undeformed mesh is.
"""
from __future__ import annotations

from math import comb

import numpy as np

GRID = (4, 4, 4)
N_CONTROL = 64
N_FREE = 32
#: the lattice box is padded by this fraction of its extent on every side
LATTICE_PAD = 0.02

_I, _J, _K = np.meshgrid(np.arange(4), np.arange(4), np.arange(4), indexing="ij")
#: (64, 3) int: the (i, j, k) of control point m
LATTICE_IJK = np.stack([_I.ravel(), _J.ravel(), _K.ravel()], axis=1)
#: (32,) int: the control point index of each free control point
FREE_POINTS = np.flatnonzero(LATTICE_IJK[:, 0] >= 2)
#: (64,) int: the mirror partner of each control point
MIRROR_POINTS = 16 * (3 - LATTICE_IJK[:, 0]) + 4 * LATTICE_IJK[:, 1] + LATTICE_IJK[:, 2]


def lattice_box(vertices: np.ndarray, pad: float = LATTICE_PAD) -> tuple[np.ndarray, np.ndarray]:
    """The lattice's box ``(lo, hi)``, each (3,) float64, around ``vertices`` (n, 3).

    Symmetric in X (so that mirrored control points are exact mirrors), padded by ``pad`` of the
    extent on every side, and never thinner than 1e-6 along any axis.
    """
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    half_x = max(abs(lo[0]), abs(hi[0]))
    lo[0], hi[0] = -half_x, half_x
    margin = np.maximum((hi - lo) * pad, 1e-6)
    return lo - margin, hi + margin


def control_points(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(64, 3) float64: the undeformed lattice P of the box ``lo, hi`` (3,)."""
    return np.asarray(lo, np.float64) + LATTICE_IJK / 3.0 * (np.asarray(hi, np.float64) - lo)


def box_of_lattice(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box ``(lo, hi)`` of an undeformed lattice P (64, 3): its first and last points."""
    return np.asarray(P[0], np.float64), np.asarray(P[N_CONTROL - 1], np.float64)


def _bernstein(x: np.ndarray) -> np.ndarray:
    """(n, 4): the four cubic Bernstein polynomials at x (n,)."""
    return np.stack([comb(3, a) * x**a * (1 - x) ** (3 - a) for a in range(4)], axis=1)


def bernstein_matrix(points: np.ndarray, P: np.ndarray) -> np.ndarray:
    """(n, 64) float64 deformation matrix B of ``points`` (n, 3) in the lattice P (64, 3)."""
    lo, hi = box_of_lattice(P)
    stu = (np.asarray(points, np.float64) - lo) / (hi - lo)
    bs, bt, bu = _bernstein(stu[:, 0]), _bernstein(stu[:, 1]), _bernstein(stu[:, 2])
    return (bs[:, :, None, None] * bt[:, None, :, None] * bu[:, None, None, :]).reshape(len(stu), N_CONTROL)


def symmetry_columns() -> tuple[np.ndarray, np.ndarray]:
    """Phi per coordinate: ``(phi_x, phi_yz)``, each (64, 32) float64.

    ``Phi(dP)[:, 0] = phi_x @ dP[:, 0]`` and ``Phi(dP)[:, 1:] = phi_yz @ dP[:, 1:]``: entries +1
    for a free point and its mirror, except -1 in ``phi_x`` for the mirror.
    """
    phi_yz = np.zeros((N_CONTROL, N_FREE))
    phi_yz[FREE_POINTS, np.arange(N_FREE)] = 1.0
    phi_yz[MIRROR_POINTS[FREE_POINTS], np.arange(N_FREE)] = 1.0
    phi_x = phi_yz.copy()
    phi_x[MIRROR_POINTS[FREE_POINTS], np.arange(N_FREE)] = -1.0
    return phi_x, phi_yz


def symmetry_matrix() -> np.ndarray:
    """Phi as one (192, 96) float64 matrix on row-major flattenings: ``Phi @ dP.ravel()``."""
    phi_x, phi_yz = symmetry_columns()
    out = np.zeros((N_CONTROL, 3, N_FREE, 3))
    out[:, 0, :, 0] = phi_x
    out[:, 1, :, 1] = phi_yz
    out[:, 2, :, 2] = phi_yz
    return out.reshape(N_CONTROL * 3, N_FREE * 3)


def expand_symmetric(dP: np.ndarray) -> np.ndarray:
    """(64, 3) full displacements ``Phi(dP)`` from the free ones ``dP`` (32, 3)."""
    dP = np.asarray(dP, np.float64).reshape(N_FREE, 3)
    full = np.empty((N_CONTROL, 3))
    full[FREE_POINTS] = dP
    full[MIRROR_POINTS[FREE_POINTS]] = dP * np.array([-1.0, 1.0, 1.0])
    return full


def deform(B: np.ndarray, P: np.ndarray, dP: np.ndarray) -> np.ndarray:
    """(n, 3) float64 ``S_ffd = B @ (P + Phi(dP))``; B (n, 64), P (64, 3), dP (32, 3)."""
    return B @ (np.asarray(P, np.float64) + expand_symmetric(dP))


def bernstein_factors(points: np.ndarray, P: np.ndarray) -> np.ndarray:
    """(3, n, 4) float64: the three factors of ``bernstein_matrix`` (B[i, 16a + 4b + c] is
    ``f[0, i, a] * f[1, i, b] * f[2, i, c]``), a sixteenth of its size."""
    lo, hi = box_of_lattice(P)
    stu = (np.asarray(points, np.float64) - lo) / (hi - lo)
    return np.stack([_bernstein(stu[:, 0]), _bernstein(stu[:, 1]), _bernstein(stu[:, 2])])


def deform_factored(factors: np.ndarray, P: np.ndarray, dP: np.ndarray) -> np.ndarray:
    """``deform`` from the ``bernstein_factors`` of the points (the same (n, 3) to rounding): the
    trivariate sum taken one axis at a time."""
    bs, bt, bu = factors
    n = len(bs)
    q = (np.asarray(P, np.float64) + expand_symmetric(dP)).reshape(4, 48)  # [a, (b, c, xyz)]
    t = np.einsum("ib,ibk->ik", bt, (bs @ q).reshape(n, 4, 12)).reshape(n, 4, 3)
    return np.einsum("ic,icd->id", bu, t)
