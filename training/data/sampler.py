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

Nearest-node labels (``nearest_labels``, on by default): the paper's index selects "the closest
model" of the graph (section 3.4), but the built-in families hold several models of one sub-type
that differ in proportions, which is exactly what FFD changes, so even with the defaults above
22 % of the raw draws end up nearer to another node than to their own c: a label the picture
contradicts. ``sample_labelled`` therefore keeps a draw only if its mesh is nearer to c than to
every other undeformed node by a factor ``label_margin`` (two-sided mean surface distance of
``label_points`` samples, ``NodeDistances``); it redraws dP and alpha around the same c (c stays
uniform: redrawing c as well left car labels 77 to 316 samples a node out of 6,000) up to
``label_draws`` times, then
shrinks the last draw towards the bare node (dP and the neighbours' weights times
``label_shrink`` per step), which always ends in a valid sample (the node itself, at distance 0).
Why 0.75: car, 6,000 samples, one short schedule (CAE 5, classifier 10, regressor 5, joint 2
epochs), test accuracy of the index and the mean |dP| of the set: margin 0.9 54.9 % (|dP| 0.0045),
0.75 62.4 % (0.0032), 0.6 61.8 % (0.0008, 64 % of the samples shrunk to the bare node); first
draws 47.0 % (0.0052). Below 0.75 the data loses its deformations and gains nothing.

The check (``NodeDistances.is_nearest``) makes the same decisions as all K distances would, with
less work: it stops at the first node that breaks the margin, nearest nodes first, and skips the
nodes that a lower bound from the triangle inequality already keeps far enough.

Every sample draws from its own generator (``sample_rng(seed, sample_id)``), so a sample does not
depend on how the set is split into shards or workers.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import cKDTree
from sklearn.mixture import GaussianMixture

from service.geometry.blend import pack_kappa
from service.geometry.graph import CategoryGraph
from service.geometry.reconstruct import Reconstruction, reconstruct
from service.geometry.surface import face_areas, sample_points


@dataclass(frozen=True)
class SamplerSettings:
    gmm_components: int = 4
    gmm_reg_covar: float = 1e-5
    dp_scale: float = 0.35
    p_neighbour: float = 0.3
    node_concentration: float = 12.0
    neighbour_concentration: float = 1.0
    nearest_labels: bool = True
    label_margin: float = 0.75
    label_points: int = 500
    label_draws: int = 4
    label_shrink: float = 0.7

    def __post_init__(self) -> None:
        if not 0.0 < self.label_margin <= 1.0:
            raise ValueError(f"label_margin must be in (0, 1], got {self.label_margin}")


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
    return node, sample_kappa(graph, prior, settings, node, rng)


def sample_kappa(graph: CategoryGraph, prior: DisplacementPrior, settings: SamplerSettings, node: int,
                 rng: np.random.Generator) -> np.ndarray:
    """kappa (96 + K,) float64 of one draw around ``node``: its dP and its blend weights."""
    dP = prior.sample(rng, settings.dp_scale)
    return pack_kappa(dP, sample_alphas(graph, node, rng, settings))


def _tree(points: np.ndarray) -> cKDTree:
    """A k-d tree for exact nearest-point queries. Unbalanced (sliding midpoint): on 10,000 surface
    samples it builds in about two thirds of the time of a median-balanced one and answers 500
    queries in half the time, with the same distances."""
    return cKDTree(points, balanced_tree=False)


class NodeDistances:
    """Two-sided mean surface distance from a mesh to each undeformed node of a graph.

    ``d_j = mean_p dist(p, node j) + mean_q dist(q, mesh)`` over ``points`` area-uniform samples
    p of the mesh and q of node j, each distance to the nearest of ``dense`` samples of the other
    surface (k-d trees; the nodes' are built once, from ``seed``). Dense targets keep the sampling
    noise of a distance far below the gaps between the nodes of a family: with 1,000 samples on
    both sides a car node was 0.031 from itself and 0.033 from its nearest other node.
    """

    def __init__(self, graph: CategoryGraph, *, points: int = 500, dense: int = 10000, seed: int = 0) -> None:
        if points < 1 or dense < 1:
            raise ValueError(f"NodeDistances needs points and dense >= 1, got {points} and {dense}")
        rng = np.random.default_rng([seed, 0xD157])
        self.points, self.dense, self.n_nodes = points, dense, graph.n_nodes
        self.queries = np.concatenate([sample_points(n.vertices, n.faces, points, rng) for n in graph.nodes])
        self.trees = [_tree(sample_points(n.vertices, n.faces, dense, rng)) for n in graph.nodes]
        K = self.n_nodes
        #: (K, dense, K) float32: each dense sample of node c, its distance to each node j's; by
        #: the triangle inequality dist(p, node j) >= dist(y, node j) - |p - y| for p's nearest
        #: sample y of node c, which bounds a draw's distance to j from below without a query
        self.dense_to_node = np.stack([np.stack([self.trees[j].query(self.trees[c].data)[0] if j != c else
                                                 np.zeros(dense) for j in range(K)], axis=1)
                                       for c in range(K)]).astype(np.float32)
        self._slack = 1e-6 * float(self.dense_to_node.max(initial=0.0))  # float32 rounding, kept on the safe side
        between = self.dense_to_node.mean(axis=1, dtype=np.float64)
        between = between + between.T
        #: per node, the other nodes nearest first: the ones most likely to be nearer to a draw of it
        self.order = [[int(j) for j in np.argsort(between[i], kind="stable") if j != i] for i in range(K)]

    def _sides(self, vertices: np.ndarray, faces: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, cKDTree]:
        area = face_areas(vertices, faces)
        p = sample_points(vertices, faces, self.points, rng, area)
        return p, _tree(sample_points(vertices, faces, self.dense, rng, area))

    def _own(self, j: int) -> np.ndarray:
        return self.queries[j * self.points:(j + 1) * self.points]

    def _one(self, p: np.ndarray, tree: cKDTree, j: int) -> float:
        return float(self.trees[j].query(p)[0].mean() + tree.query(self._own(j))[0].mean())

    def __call__(self, vertices: np.ndarray, faces: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """(K,) float64 distances of the mesh (vertices, faces) to every node."""
        p, tree = self._sides(vertices, faces, rng)
        return np.array([self._one(p, tree, j) for j in range(self.n_nodes)])

    def is_nearest(self, vertices: np.ndarray, faces: np.ndarray, node: int, margin: float,
                   rng: np.random.Generator) -> bool:
        """``is_nearest(self(vertices, faces, rng), node, margin)``, drawing the same points, with
        less work: it stops at the first node that breaks the margin, trying the nodes nearest to
        ``node`` first, and it skips a node whose lower bound (``dense_to_node``; plus the exact
        node-to-mesh half, which costs one query) already keeps the margin. At margin 0.75 an
        accepted bus draw took 16 queries instead of 58, an aeroplane draw 9."""
        p, tree = self._sides(vertices, faces, rng)
        to_node, nearest = self.trees[node].query(p)
        d = float(to_node.mean() + tree.query(self._own(node))[0].mean())
        bound = np.clip(self.dense_to_node[node][nearest] - to_node[:, None] - self._slack, 0.0, None).mean(axis=0)
        for j in self.order[node]:
            if d <= margin * bound[j]:
                continue
            from_node = tree.query(self._own(j))[0].mean()
            if d <= margin * (bound[j] + from_node):
                continue
            if d > margin * float(self.trees[j].query(p)[0].mean() + from_node):
                return False
        return True


def is_nearest(distances: np.ndarray, node: int, margin: float) -> bool:
    """Whether ``node`` is nearer than every other node by the factor ``margin`` (<= 1)."""
    others = np.delete(distances, node)
    return bool(distances[node] <= margin * others.min()) if len(others) else True


def sample_labelled(graph: CategoryGraph, prior: DisplacementPrior, settings: SamplerSettings, rng: np.random.Generator,
                    distances: NodeDistances | None) -> tuple[int, np.ndarray, Reconstruction]:
    """(node c, kappa (96 + K,), its reconstruction) of one sample whose mesh is nearest to c
    (module docstring); ``distances`` None (or ``nearest_labels`` off) keeps the first draw."""
    node, kappa = sample_parameters(graph, prior, settings, rng)
    rec = reconstruct(graph, node, kappa)
    if distances is None or not settings.nearest_labels:
        return node, kappa, rec
    for _ in range(settings.label_draws - 1):
        if distances.is_nearest(rec.final, rec.faces, node, settings.label_margin, rng):
            return node, kappa, rec
        kappa = sample_kappa(graph, prior, settings, node, rng)  # the same node: c stays uniform
        rec = reconstruct(graph, node, kappa)
    bare = np.zeros_like(kappa)
    bare[96 + node] = 1.0
    while not distances.is_nearest(rec.final, rec.faces, node, settings.label_margin, rng):
        if np.abs(kappa - bare).max() < 1e-3:
            # the node itself: even a nearly bare draw is not nearer to c by the margin, so c has a
            # near-duplicate at the resolution of label_points (11 of the 30 built-in bus nodes: 37 % of
            # that set's samples end here, which is what training.learn.node_gains answers)
            kappa = bare
            rec = reconstruct(graph, node, kappa)
            break
        kappa = bare + settings.label_shrink * (kappa - bare)
        rec = reconstruct(graph, node, kappa)
    return node, kappa, rec


def describe(settings: SamplerSettings) -> dict:
    kind = "gmm-dp + sparse-dirichlet-alpha" + (" + nearest-node labels" if settings.nearest_labels else "")
    return {"kind": kind, **asdict(settings)}
