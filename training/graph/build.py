"""Build a category graph (paper section 3.1) from canonical meshes.

1. Every ordered pair (c, i), c != i: the symmetric FFD fit of node c onto model i
   (``training.graph.fit``), giving ``pairwise_dp[c, i]`` and the two-sided mean surface distance
   before (``pairwise_error_initial``) and after (``pairwise_error``) the fit. Pairs are spread
   over worker processes by source node.
2. Edges (directed, c -> i, so that Omega_c is what c can blend with). The threshold is relative
   to the category: ``edge_threshold`` is the ``edge_quantile`` quantile of all fitted errors of
   the graph, and c -> i is an edge when ``pairwise_error[c, i] <= edge_threshold``. Whatever the
   threshold says, every node keeps its ``min_degree`` best fits and at most ``max_degree``, so
   the graph is sparse as in the paper and no node is isolated.
3. For each edge, the dense correspondence ``V_c^i``: c's FFD-fitted vertices projected onto i's
   surface (``fit.correspondence``).

Cost: K (K - 1) fits of ``iterations`` closest-point steps, each O(S log S) for S samples, plus
the K (K - 1) error evaluations (point-to-mesh distances, O(S log F)); independent of the vertex
count N but for B (N x 64) and the projection of the E edges' vertices. Quadratic in K.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from service.geometry.graph import CategoryGraph, GraphError, Node

from . import fit


@dataclass(frozen=True)
class GraphSettings:
    """Knobs of the graph builder."""

    fit: fit.FitSettings = field(default_factory=fit.FitSettings)
    edge_quantile: float = 0.3
    min_degree: int = 3
    max_degree: int = 10


@dataclass(frozen=True)
class InputMesh:
    """A canonical mesh to become a node: name, vertices (n, 3) float64, faces (f, 3) int64."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray


# Set in the parent before the workers fork; each worker reads it, never writes it.
_PREPARED: list[fit.Prepared] = []
_SETTINGS: fit.FitSettings | None = None


def _single_threaded_blas() -> None:
    # the solves are 64 x 64: BLAS threads only contend with the worker processes
    threadpool_limits(1)


def _fit_row(c: int) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """Fit node c onto every other model: (c, dP (K, 32, 3), error before (K,), error after (K,))."""
    assert _SETTINGS is not None
    K = len(_PREPARED)
    src = _PREPARED[c]
    rng = np.random.default_rng([_SETTINGS.seed, c])
    dps = np.zeros((K, 32, 3))
    before, after = np.zeros(K), np.zeros(K)
    for i in range(K):
        if i == c:
            continue
        dst = _PREPARED[i]
        before[i] = fit.surface_distance(src.vertices, src.faces, dst, rng, _SETTINGS.n_eval)
        dps[i] = fit.fit_pair(src, dst, _SETTINGS)
        after[i] = fit.surface_distance(fit.deformed_vertices(src, dps[i]), src.faces, dst, rng, _SETTINGS.n_eval)
    return c, dps, before, after


def select_edges(error: np.ndarray, settings: GraphSettings) -> tuple[list[np.ndarray], float]:
    """Omega_c for every node (best fit first) and the threshold used; error (K, K)."""
    K = len(error)
    off = error[~np.eye(K, dtype=bool)]
    threshold = float(np.quantile(off, settings.edge_quantile))
    neighbours = []
    for c in range(K):
        order = [i for i in np.argsort(error[c], kind="stable") if i != c]
        chosen = [i for i in order if error[c, i] <= threshold]
        if len(chosen) < settings.min_degree:
            chosen = order[: settings.min_degree]
        neighbours.append(np.array(chosen[: settings.max_degree], dtype=np.int64))
    return neighbours, threshold


def build_graph(category: str, meshes: list[InputMesh], settings: GraphSettings | None = None, *,
                workers: int | None = None,
                progress: Callable[[int, int], None] | None = None) -> CategoryGraph:
    """The category graph of ``meshes`` (already canonical and reduced).

    ``progress(done, total)`` is called after each source node's fits.
    """
    global _PREPARED, _SETTINGS
    settings = settings or GraphSettings()
    K = len(meshes)
    if K < 2:
        raise GraphError(f"a graph needs at least 2 meshes, got {K}")
    if settings.min_degree >= K:
        settings = GraphSettings(settings.fit, settings.edge_quantile, K - 1, max(settings.max_degree, K - 1))
    t0 = time.perf_counter()
    prepared = [fit.prepare(m.vertices, m.faces, settings.fit) for m in meshes]
    t_prepare = time.perf_counter() - t0
    dp = np.zeros((K, K, 32, 3))
    before, after = np.zeros((K, K)), np.zeros((K, K))
    workers = max(1, min(workers or os.cpu_count() or 1, K))
    _PREPARED, _SETTINGS = prepared, settings.fit
    try:
        with threadpool_limits(1):
            if workers == 1:
                rows = map(_fit_row, range(K))
                pool = None
            else:
                pool = mp.get_context("fork").Pool(workers, initializer=_single_threaded_blas)
                rows = pool.imap_unordered(_fit_row, range(K))
            for done, (c, dps, b, a) in enumerate(rows, start=1):
                dp[c], before[c], after[c] = dps, b, a
                if progress:
                    progress(done, K)
            if pool is not None:
                pool.close()
                pool.join()
    finally:
        _PREPARED, _SETTINGS = [], None
    t_fit = time.perf_counter() - t0 - t_prepare
    neighbours, threshold = select_edges(after, settings)
    correspondences = [
        np.stack([fit.correspondence(prepared[c], prepared[i], dp[c, i]) for i in nb]) if len(nb)
        else np.zeros((0, len(prepared[c].vertices), 3))
        for c, nb in enumerate(neighbours)]
    t_total = time.perf_counter() - t0
    nodes = [Node(m.name, p.vertices, p.faces, p.lattice) for m, p in zip(meshes, prepared, strict=True)]
    info = {"settings": asdict(settings), "workers": workers,
            "seconds": {"prepare": round(t_prepare, 3), "fit": round(t_fit, 3), "total": round(t_total, 3)}}
    graph = CategoryGraph(category=category, nodes=nodes, neighbors=neighbours, correspondences=correspondences,
                          pairwise_dp=dp, pairwise_error=after, pairwise_error_initial=before,
                          edge_threshold=threshold, build_info=info)
    graph.validate()
    return graph
