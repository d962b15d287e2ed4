"""Shape parameters of synthetic samples (paper section 3.2): node c, FFD dP, blend weights alpha.

- c: uniform over the K nodes.
- dP (32, 3): a Gaussian mixture fitted, per category, on all K (K - 1) pairwise dPs of the graph
  (the displacements that brought one model onto another, so they describe how shapes of this
  category differ). One mixture per category, not per node: a node has only K - 1 fits, too few
  for a 96-dimensional density, while the lattices of canonical models are alike enough to share
  displacements. Draws are clipped to the range of the fitted dPs, so the tails of the mixture
  cannot produce a deformation larger than any seen between two real models, and scaled by
  ``dp_scale`` (0.35): a whole pairwise dP turns node c into another model, which makes the index
  c invisible in the picture.
- alpha: the paper fits a normal to the alphas of real reconstructions on PASCAL3D+; there are no
  such reconstructions here, so the prior is a documented sparse Dirichlet instead of a fit:
  each neighbour in Omega_c is active with probability ``p_neighbour``; the weights over
  {c} + active neighbours are Dirichlet with concentration ``node_concentration`` for c and
  ``neighbour_concentration`` for each neighbour (convex: the blend stays between real shapes).
  Weights outside Omega_c + {c} are zero; they sum to 1.

Why these defaults: the index must stay recoverable from the picture. Measured on the built-in
car graph (K = 30, 80 samples each, nearest undeformed node by two-sided surface distance equal
to c): 21 % with (node 3, p 0.5, dp_scale 1.0), 56 % with (8, 0.3, 0.5), 78 % with
(12, 0.3, 0.35), the defaults; a first standard car model trained on the first setting reached
13 % index accuracy.

Every sample draws from its own generator (``sample_rng(seed, sample_id)``), so a sample does not
depend on how the set is split into shards or workers.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from sklearn.mixture import GaussianMixture

from service.geometry.blend import pack_kappa
from service.geometry.graph import CategoryGraph


@dataclass(frozen=True)
class SamplerSettings:
    gmm_components: int = 4
    gmm_reg_covar: float = 1e-5
    dp_scale: float = 0.35
    p_neighbour: float = 0.3
    node_concentration: float = 12.0
    neighbour_concentration: float = 1.0


@dataclass(frozen=True)
class DisplacementPrior:
    """A fitted Gaussian mixture over flattened dPs (96,), with Cholesky factors for sampling."""

    weights: np.ndarray  # (m,)
    means: np.ndarray  # (m, 96)
    cholesky: np.ndarray  # (m, 96, 96), lower
    low: np.ndarray  # (96,) the smallest fitted value of each coordinate
    high: np.ndarray  # (96,)

    def sample(self, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
        """(32, 3) float64: one dP."""
        k = rng.choice(len(self.weights), p=self.weights)
        x = self.means[k] + self.cholesky[k] @ rng.standard_normal(self.means.shape[1])
        return (np.clip(x, self.low, self.high) * scale).reshape(32, 3)


def fit_displacement_prior(graph: CategoryGraph, settings: SamplerSettings, seed: int = 0) -> DisplacementPrior:
    """The mixture over all off-diagonal ``graph.pairwise_dp``."""
    K = graph.n_nodes
    X = graph.pairwise_dp[~np.eye(K, dtype=bool)].reshape(-1, 96)
    m = max(1, min(settings.gmm_components, len(X) // 10))
    gmm = GaussianMixture(n_components=m, covariance_type="full", reg_covar=settings.gmm_reg_covar,
                          random_state=seed, max_iter=200).fit(X)
    chol = np.linalg.cholesky(gmm.covariances_)
    w = gmm.weights_ / gmm.weights_.sum()
    return DisplacementPrior(w, gmm.means_, chol, X.min(axis=0), X.max(axis=0))


def sample_rng(seed: int, sample_id: int) -> np.random.Generator:
    return np.random.default_rng([seed, sample_id, 0x1A2B])


def sample_alphas(graph: CategoryGraph, node: int, rng: np.random.Generator, settings: SamplerSettings) -> np.ndarray:
    """(K,) float64 blend weights over all nodes, supported on node + a random subset of Omega_c."""
    nb = graph.neighbors[node]
    active = nb[rng.random(len(nb)) < settings.p_neighbour]
    conc = np.concatenate([[settings.node_concentration], np.full(len(active), settings.neighbour_concentration)])
    w = rng.dirichlet(conc)
    alphas = np.zeros(graph.n_nodes)
    alphas[node] = w[0]
    alphas[active] = w[1:]
    return alphas


def sample_parameters(graph: CategoryGraph, prior: DisplacementPrior, settings: SamplerSettings,
                      rng: np.random.Generator) -> tuple[int, np.ndarray]:
    """One sample's (node c, kappa (96 + K,) float64)."""
    node = int(rng.integers(graph.n_nodes))
    dP = prior.sample(rng, settings.dp_scale)
    return node, pack_kappa(dP, sample_alphas(graph, node, rng, settings))


def describe(settings: SamplerSettings) -> dict:
    return {"kind": "gmm-dp + sparse-dirichlet-alpha", **asdict(settings)}
