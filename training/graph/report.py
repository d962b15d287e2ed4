"""What a built graph looks like: a summary (JSON-ready) and a PNG of the nodes and their edges."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from service.geometry.graph import CategoryGraph


def graph_summary(graph: CategoryGraph) -> dict:
    """Nodes, edges, degrees and fit errors of ``graph`` as plain numbers."""
    K = graph.n_nodes
    off = ~np.eye(K, dtype=bool)
    degrees = np.array([len(nb) for nb in graph.neighbors])
    edge_err = np.concatenate([graph.pairwise_error[c, nb] for c, nb in enumerate(graph.neighbors)])
    before = graph.pairwise_error_initial
    return {
        "category": graph.category,
        "nodes": K,
        "edges": graph.n_edges,
        "density": round(graph.n_edges / (K * (K - 1)), 4),
        "degree": {"min": int(degrees.min()), "mean": round(float(degrees.mean()), 2), "max": int(degrees.max())},
        "vertices": {"min": min(len(n.vertices) for n in graph.nodes),
                     "max": max(len(n.vertices) for n in graph.nodes)},
        "edge_threshold": round(graph.edge_threshold, 5),
        "fit_error": {
            "all_pairs_median_before": None if before is None else round(float(np.median(before[off])), 5),
            "all_pairs_median_after": round(float(np.median(graph.pairwise_error[off])), 5),
            "edges_mean": round(float(edge_err.mean()), 5),
            "edges_max": round(float(edge_err.max()), 5),
        },
        "seconds": graph.build_info.get("seconds", {}),
    }


def format_summary(s: dict) -> str:
    e = s["fit_error"]
    return (f"{s['category']}: {s['nodes']} nodes, {s['edges']} edges (density {s['density']:.2f}), "
            f"degree {s['degree']['min']}-{s['degree']['max']} (mean {s['degree']['mean']}), "
            f"fit error median {e['all_pairs_median_before']} -> {e['all_pairs_median_after']}, "
            f"edges mean {e['edges_mean']} max {e['edges_max']} (threshold {s['edge_threshold']})")


def _layout(graph: CategoryGraph) -> np.ndarray:
    """(K, 2) positions on a circle, in spectral order of the symmetrised graph (nodes that fit
    each other well sit side by side), so every node stays visible."""
    import networkx as nx

    g = nx.Graph()
    g.add_nodes_from(range(graph.n_nodes))
    for c, nb in enumerate(graph.neighbors):
        for i in nb:
            g.add_edge(c, int(i), weight=1.0 / max(graph.pairwise_error[c, i], 1e-6))
    try:
        order = nx.spectral_ordering(g, weight="weight", seed=0) if nx.is_connected(g) else list(g.nodes)
    except Exception:  # spectral ordering needs scipy's eigen solvers to converge; the index order is fine
        order = list(range(graph.n_nodes))
    angle = {node: 2 * np.pi * k / graph.n_nodes for k, node in enumerate(order)}
    return np.array([[np.cos(angle[i]), np.sin(angle[i])] for i in range(graph.n_nodes)])


def plot_graph(graph: CategoryGraph, path: Path, thumb: int = 96) -> Path:
    """Write a PNG of the graph: each node a rendered thumbnail, sized by degree; edges shaded by
    fit error (darker is better). Written to a temporary file, then renamed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.offsetbox import AnnotationBbox, OffsetImage

    from service.imaging.preprocess import preprocess
    from training.render import View, render

    pos = _layout(graph)
    fig, ax = plt.subplots(figsize=(12, 12), dpi=100)
    err = graph.pairwise_error
    edge_err = [err[c, i] for c, nb in enumerate(graph.neighbors) for i in nb]
    lo, hi = (min(edge_err), max(edge_err)) if edge_err else (0.0, 1.0)
    for c, nb in enumerate(graph.neighbors):
        for i in nb:
            shade = 0.15 + 0.7 * (err[c, i] - lo) / max(hi - lo, 1e-9)
            ax.annotate("", xy=pos[i], xytext=pos[c],
                        arrowprops={"arrowstyle": "-|>", "color": str(shade), "lw": 0.8, "shrinkA": 14,
                                    "shrinkB": 14, "alpha": 0.7})
    degrees = np.array([len(nb) for nb in graph.neighbors])
    view = View(azimuth=35.0, elevation=20.0)
    for c, node in enumerate(graph.nodes):
        img = preprocess(render(node.vertices, node.faces, view, width=2 * thumb, height=int(1.5 * thumb)), size=thumb)
        zoom = 0.3 + 0.2 * degrees[c] / max(degrees.max(), 1)
        rgb = np.repeat(img[:, :, None], 3, axis=2)  # grey levels as they are, no colour map scaling
        box = AnnotationBbox(OffsetImage(rgb, zoom=zoom), pos[c],
                             frameon=True, pad=0.1, bboxprops={"edgecolor": "0.6"})
        ax.add_artist(box)
        ax.text(pos[c][0] * 1.12, pos[c][1] * 1.12, f"{c}", ha="center", va="center", fontsize=9)
    ax.set_xlim(-1.25, 1.25)
    ax.set_ylim(-1.25, 1.25)
    ax.set_aspect("equal")
    ax.set_axis_off()
    s = graph_summary(graph)
    ax.set_title(f"{graph.category}: {s['nodes']} nodes, {s['edges']} directed edges "
                 f"(degree {s['degree']['min']}-{s['degree']['max']}); darker edge = better fit")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".graph-", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, format="png", bbox_inches="tight")
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        Path(tmp).unlink(missing_ok=True)
    return path
