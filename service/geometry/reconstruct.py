"""Mesh from (node c, kappa): the one reconstruction used for training targets and for serving.

``reconstruct(graph, c, kappa)`` selects node c, applies the symmetric FFD of ``kappa[:96]``
(``service.geometry.ffd``) and blends with c's neighbours by ``kappa[96:]``
(``service.geometry.blend``, whose docstring gives the formula). The data-set writer computes a
sample's ground-truth mesh with this function, so training targets and served meshes cannot drift.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blend import blend, blend_weights, project_kappa, shrink_kappa, unpack_kappa
from .ffd import deform_factored
from .graph import CategoryGraph, GraphError


@dataclass(frozen=True)
class Reconstruction:
    """The stages of one reconstruction (paper Figure 1); vertices (n, 3) float64, faces (f, 3)."""

    node: int
    faces: np.ndarray
    template: np.ndarray  # V_c, the selected node
    ffd: np.ndarray  # S_ffd
    final: np.ndarray  # after the blend
    weights: np.ndarray  # (k,) normalised neighbour weights, in the order of graph.neighbors[node]
    node_weight: float  # normalised a_c


def reconstruct(graph: CategoryGraph, node: int, kappa: np.ndarray, gain: float = 1.0,
                shrink: float = 1.0, dp_bounds: tuple[np.ndarray, np.ndarray] | None = None) -> Reconstruction:
    """Reconstruct from node index ``node`` and kappa (96 + K,); raises GraphError on a bad index.

    gain : the blend gain of ``service.geometry.blend`` (1: the paper's blend; training targets
    always use 1, a served bundle its manifest's ``blend.gain``). shrink : the node shrink gain of
    ``service.geometry.blend`` (``shrink_kappa``; 1: kappa as given, a served bundle its
    manifest's ``shrink.node_gains[node]``). dp_bounds : ``(low, high)`` (96,) each: project kappa
    onto the synthetic prior first (``service.geometry.blend.project_kappa``; a served bundle's
    ``manifest.prior``); None: kappa as given (training targets)."""
    if not 0 <= int(node) < graph.n_nodes:
        raise GraphError(f"node index {node} outside 0..{graph.n_nodes - 1}")
    node = int(node)
    if dp_bounds is not None:
        kappa = project_kappa(kappa, node, graph.neighbors[node], *dp_bounds)
    dP, alphas = unpack_kappa(shrink_kappa(kappa, node, shrink), graph.n_nodes)
    n = graph.nodes[node]
    s_ffd = deform_factored(graph.ffd_factors(node), n.lattice, dP)
    a_c, weights = blend_weights(alphas, node, graph.neighbors[node], gain)
    final = blend(s_ffd, n.vertices, graph.correspondences[node], weights)
    return Reconstruction(node=node, faces=n.faces, template=n.vertices, ffd=s_ffd, final=final,
                          weights=weights, node_weight=a_c)
