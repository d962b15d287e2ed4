"""The shape parameters kappa and the sparse linear combination of paper eq. 1.

kappa (96 + K,) float: ``kappa[:96]`` is dP (32, 3) row-major in the free-point order of
``service.geometry.ffd``; ``kappa[96:]`` is alpha over all K graph nodes, zero outside
``Omega_c + {c}``.

Blend. With node c's vertices ``V_c`` (n, 3), its FFD ``S_ffd = B (P + Phi dP)`` (n, 3) and the
correspondences ``V_c^i`` (n, 3) for ``i in Omega_c`` (c's vertex order, on model i's surface),

    a = alpha restricted to Omega_c + {c}, negatives set to 0, divided by its sum
                                                               (a >= 0, sum a = 1)
    V = S_ffd + sum_{i in Omega_c} a_i (V_c^i - V_c)
      = a_c S_ffd + sum_{i in Omega_c} a_i (V_c^i + B Phi dP)

so each correspondence is carried through the node's FFD displacement field, the faces are
``F_c``, and alpha = one-hot(c) gives exactly ``S_ffd``. The weights are projected onto the
simplex (clip at 0, then normalise) so the combination is convex, as the synthetic alphas are
(Dirichlet draws): every vertex stays inside the hull of its correspondences. A regressed alpha
vector that is small or mixed in sign would otherwise be divided by a small sum and extrapolate
far outside it (crumpled meshes). When the clipped alphas sum to almost nothing
(< ``MIN_ALPHA_SUM``) the blend falls back to one-hot(c).

Blend gain (beyond the paper; a bundle's ``manifest.blend.gain``, default 1). With g in [0, 1]
the neighbour weights become ``g a_i`` and the node's ``1 - g sum_i a_i``: g = 1 is the blend
above, g = 0 the FFD alone, and every g stays convex. The regressor is trained by MSE, so its
alphas are near the conditional mean: spread over all of Omega_c, where a real shape has a few
neighbours. Blending by them in full pulls thin parts (a bicycle's tubes) towards the average of
several neighbours, between positions none of them has. Export picks g per bundle on fresh
synthetic samples (``training.learn.export``): on 120 bicycle test samples g = 0.5 gave IoU 0.876
against 0.870 at g = 1 and 0.872 for the FFD alone.

Node shrink (beyond the paper; a bundle's ``manifest.shrink.node_gains``, default all 1). Before
the reconstruction, kappa moves towards node c's bare kappa (dP = 0, alpha = one-hot(c)) by c's
gain s_c in [0, 1]: ``bare + s_c (kappa - bare)`` (``shrink_kappa``); 1 keeps the regressor's
kappa, 0 gives the template itself. The data sampler shrinks a draw towards its bare node the
same way until its mesh is nearest to c (``training.data.sampler``), so for nodes whose family
is dense every deformation crosses into another node's territory and nearly all their samples
are bare: on the built-in bus set 37 % of the samples have dP = 0, all of them from 11 of the 30
nodes. A regressor trained by MSE still predicts some deformation for them, which moves the
template away from the ground truth. Export fits s_c per node on fresh samples
(``training.learn.node_gains``): on 250 further fresh bus samples IoU went from 0.9437 (template and
full method alike) to 0.9516, dist_3D from 0.00462 to 0.00411.

Projection onto the prior (``project_kappa``). The synthetic set draws dP per coordinate within
``dp_scale`` times the range of the graph's pairwise dPs (``training.data.sampler``) and alpha on the
simplex over c and its neighbours. A regressor that is shown an image unlike its training set
(a photo, a failed cut-out) can answer far outside that: a car photo gave alphas from -2.5 to 11.4
and dP of 0.36 of the bounding-box diagonal, a flattened wreck. ``project_kappa`` clips dP to the
prior's bounds and puts alpha on the simplex over c and Omega_c (negatives 0, then normalised;
one-hot(c) when they sum to almost nothing), so every served mesh is one the prior could have
drawn. A bundle stores the bounds in ``manifest.prior`` (export); for older bundles
``prior_dp_bounds`` derives them from the graph's pairwise dPs with the sampler's default
``DEFAULT_DP_SCALE``.
"""
from __future__ import annotations

import numpy as np

from .ffd import N_FREE

N_DP = N_FREE * 3  # 96
MIN_ALPHA_SUM = 1e-3
#: the synthetic sampler's default scale of the pairwise dPs (``training.data.sampler.SamplerSettings``)
DEFAULT_DP_SCALE = 0.35


def pack_kappa(dP: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """(96 + K,) float64 kappa from dP (32, 3) and alphas (K,)."""
    return np.concatenate([np.asarray(dP, np.float64).reshape(N_DP), np.asarray(alphas, np.float64).ravel()])


def unpack_kappa(kappa: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """(dP (32, 3), alphas (K,)) from kappa (96 + K,); raises ValueError on a wrong length."""
    kappa = np.asarray(kappa, np.float64).ravel()
    if kappa.shape != (N_DP + n_nodes,):
        raise ValueError(f"kappa has {kappa.size} values, want 96 + K = {N_DP + n_nodes}")
    return kappa[:N_DP].reshape(N_FREE, 3), kappa[N_DP:]


def shrink_kappa(kappa: np.ndarray, node: int, shrink: float) -> np.ndarray:
    """(96 + K,) float64 ``bare + shrink (kappa - bare)``, bare = (dP 0, alpha one-hot(node));
    shrink in [0, 1] (module docstring)."""
    if not 0.0 <= shrink <= 1.0:
        raise ValueError(f"node shrink gain must be in [0, 1], got {shrink}")
    kappa = np.asarray(kappa, np.float64).ravel()
    if not 0 <= int(node) < kappa.size - N_DP:
        raise ValueError(f"kappa has {kappa.size} values, too few for 96 + K with node {node}")
    if shrink == 1.0:
        return kappa
    bare = np.zeros_like(kappa)
    bare[N_DP + int(node)] = 1.0
    return bare + shrink * (kappa - bare)


def prior_dp_bounds(pairwise_dp: np.ndarray, scale: float = DEFAULT_DP_SCALE) -> tuple[np.ndarray, np.ndarray]:
    """((96,), (96,)) float64 per-coordinate bounds of the dPs the sampler draws: ``scale`` times the
    range of the off-diagonal ``pairwise_dp`` (K, K, 32, 3), widened to hold 0 (the bare node)."""
    pairwise_dp = np.asarray(pairwise_dp, np.float64)
    K = pairwise_dp.shape[0]
    x = pairwise_dp[~np.eye(K, dtype=bool)].reshape(-1, N_DP) if K > 1 else np.zeros((1, N_DP))
    return np.minimum(x.min(axis=0) * scale, 0.0), np.maximum(x.max(axis=0) * scale, 0.0)


def project_kappa(kappa: np.ndarray, node: int, neighbours: np.ndarray, dp_low: np.ndarray,
                  dp_high: np.ndarray) -> np.ndarray:
    """(96 + K,) float64: kappa on the support of the synthetic prior (module docstring).

    neighbours : (k,) int, Omega_c; dp_low, dp_high : (96,) bounds of dP (``prior_dp_bounds``).
    """
    kappa = np.asarray(kappa, np.float64).ravel()
    node = int(node)
    out = np.zeros_like(kappa)
    out[:N_DP] = np.clip(kappa[:N_DP], np.asarray(dp_low, np.float64), np.asarray(dp_high, np.float64))
    support = np.concatenate([[node], np.asarray(neighbours, np.int64)])
    a = np.clip(kappa[N_DP + support], 0.0, None)
    if a.sum() < MIN_ALPHA_SUM:
        a = np.zeros_like(a)
        a[0] = 1.0
    out[N_DP + support] = a / a.sum()
    return out


def blend_weights(alphas: np.ndarray, node: int, neighbours: np.ndarray,
                  gain: float = 1.0) -> tuple[float, np.ndarray]:
    """Convex ``(a_c, a_neighbours)`` from alphas (K,) over all nodes.

    neighbours : (k,) int, Omega_c; gain : the blend gain g in [0, 1] (module docstring).
    Returns a_c and (k,) float64, all >= 0, with ``a_c + sum = 1``.
    """
    if not 0.0 <= gain <= 1.0:
        raise ValueError(f"blend gain must be in [0, 1], got {gain}")
    a_c = max(float(alphas[node]), 0.0)
    a_n = np.clip(np.asarray(alphas, np.float64)[np.asarray(neighbours, np.int64)], 0.0, None)
    total = a_c + float(a_n.sum())
    if total < MIN_ALPHA_SUM:
        return 1.0, np.zeros_like(a_n)
    a_n = gain * a_n / total
    return max(1.0 - float(a_n.sum()), 0.0), a_n  # max: the sum may round to just above 1


def blend(S_ffd: np.ndarray, V_c: np.ndarray, correspondences: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(n, 3) float64 ``S_ffd + sum_i w_i (V_c^i - V_c)``.

    S_ffd, V_c : (n, 3); correspondences : (k, n, 3), the ``V_c^i``; weights : (k,), the
    normalised neighbour weights of ``blend_weights``.
    """
    if len(weights) == 0:
        return np.asarray(S_ffd, np.float64)
    offsets = np.asarray(correspondences, np.float64) - np.asarray(V_c, np.float64)[None]
    return np.asarray(S_ffd, np.float64) + np.tensordot(np.asarray(weights, np.float64), offsets, axes=1)
