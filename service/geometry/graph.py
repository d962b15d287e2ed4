"""The category graph and its file, ``graph.npz`` (DESIGN section 3): the one place that knows it.

``graph.npz`` arrays (K nodes, E directed edges c -> i, N_c vertices of node c); it loads with
``numpy.load(allow_pickle=False)``:

================================  =====================  ==============================================
name                              shape, dtype           meaning
================================  =====================  ==============================================
``format_version``                (), int64              1
``category``                      (), str
``names``                         (K,), str              the source model of each node
``vertex_offsets``                (K + 1,), int64        node c's vertices are rows
                                                         ``vertex_offsets[c]:vertex_offsets[c + 1]``
``vertices``                      (sum N_c, 3), float32  nodes' vertices, canonical frame
``face_offsets``                  (K + 1,), int64        likewise for faces
``faces``                         (sum F_c, 3), int32    node-local vertex indices
``lattice``                       (K, 64, 3), float64    undeformed FFD lattice P of each node
``neighbor_offsets``              (K + 1,), int64        Omega_c is ``neighbors[neighbor_offsets[c]:...]``
``neighbors``                     (E,), int32            best fit first
``correspondence_offsets``        (E + 1,), int64        edge e's ``V_c^i`` are rows ``o[e]:o[e + 1]``
``correspondences``               (sum_e N_c, 3), f32    ``V_c^i`` in c's vertex order, on i's surface
``pairwise_dp``                   (K, K, 32, 3), f32     dP fitting node c's FFD onto model i
``pairwise_error``                (K, K), float32        two-sided mean surface distance after the fit
``pairwise_error_initial``        (K, K), float32        the same before the fit (dP = 0)
``edge_threshold``                (), float64            the error below which c -> i is an edge
``build_info``                    (), str                JSON: builder parameters and timings
================================  =====================  ==============================================
"""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .ffd import N_CONTROL, N_FREE, bernstein_factors, bernstein_matrix
from .meshfiles import MeshFaces

FORMAT_VERSION = 1


class GraphError(ValueError):
    """A graph that cannot be built, loaded or used (re-exported by ``service.errors``)."""


_REQUIRED = ("format_version", "category", "names", "vertex_offsets", "vertices", "face_offsets", "faces",
             "lattice", "neighbor_offsets", "neighbors", "correspondence_offsets", "correspondences",
             "pairwise_dp", "pairwise_error")


@dataclass(frozen=True)
class Node:
    """One graph node: vertices (n, 3) float64, faces (f, 3) int64, lattice P (64, 3) float64."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    lattice: np.ndarray


@dataclass
class CategoryGraph:
    """A category graph in memory (arrays as in the module docstring, split per node)."""

    category: str
    nodes: list[Node]
    neighbors: list[np.ndarray]  # Omega_c, (k_c,) int64 each
    correspondences: list[np.ndarray]  # (k_c, N_c, 3) each (float32 as loaded), in the order of neighbors[c]
    pairwise_dp: np.ndarray  # (K, K, 32, 3)
    pairwise_error: np.ndarray  # (K, K)
    pairwise_error_initial: np.ndarray | None = None  # (K, K)
    edge_threshold: float = float("nan")
    build_info: dict = field(default_factory=dict)
    _bernstein: dict[int, np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    _mesh_faces: dict[int, MeshFaces] = field(default_factory=dict, repr=False, compare=False)
    _ffd_factors: dict[int, np.ndarray] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_edges(self) -> int:
        return int(sum(len(n) for n in self.neighbors))

    def bernstein(self, node: int) -> np.ndarray:
        """(N_c, 64) float64 B of node c, computed once per graph object."""
        if node not in self._bernstein:
            n = self.nodes[node]
            self._bernstein[node] = bernstein_matrix(n.vertices, n.lattice)
        return self._bernstein[node]

    def ffd_factors(self, node: int) -> np.ndarray:
        """(3, N_c, 4) ``bernstein_factors`` of node c, computed once per graph object: what
        ``reconstruct`` deforms with (0.1 MB a node of 2,500 vertices where B takes 1.3 MB)."""
        if node not in self._ffd_factors:
            n = self.nodes[node]
            self._ffd_factors[node] = bernstein_factors(n.vertices, n.lattice)
        return self._ffd_factors[node]

    def mesh_faces(self, node: int) -> MeshFaces:
        """Node c's faces encoded for the served files (``service.geometry.meshfiles``), once per
        graph object."""
        if node not in self._mesh_faces:
            self._mesh_faces[node] = MeshFaces.of(self.nodes[node].faces)
        return self._mesh_faces[node]

    def validate(self) -> None:
        """Raise GraphError if the arrays disagree with each other."""
        K = self.n_nodes
        if K < 2:
            raise GraphError(f"a graph needs at least 2 nodes, this one has {K}")
        if self.pairwise_dp.shape != (K, K, N_FREE, 3) or self.pairwise_error.shape != (K, K):
            raise GraphError("pairwise arrays do not match the number of nodes")
        for c, node in enumerate(self.nodes):
            if node.lattice.shape != (N_CONTROL, 3):
                raise GraphError(f"node {c}: lattice {node.lattice.shape}, want (64, 3)")
            if node.faces.size and (node.faces.min() < 0 or node.faces.max() >= len(node.vertices)):
                raise GraphError(f"node {c}: face indices out of range")
            nb = self.neighbors[c]
            if nb.size and (nb.min() < 0 or nb.max() >= K or np.any(nb == c)):
                raise GraphError(f"node {c}: neighbour indices out of range or a self loop")
            if self.correspondences[c].shape != (len(nb), len(node.vertices), 3):
                raise GraphError(f"node {c}: correspondences {self.correspondences[c].shape} do not match")


def _offsets(sizes: list[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)


def save_graph(graph: CategoryGraph, path: Path) -> Path:
    """Write ``graph`` to ``path`` (graph.npz) atomically: a temporary file, then a rename."""
    graph.validate()
    arrays: dict[str, np.ndarray | np.generic] = {
        "format_version": np.int64(FORMAT_VERSION),
        "category": np.str_(graph.category),
        "names": np.array([n.name for n in graph.nodes], dtype=np.str_),
        "vertex_offsets": _offsets([len(n.vertices) for n in graph.nodes]),
        "vertices": np.concatenate([n.vertices for n in graph.nodes]).astype(np.float32),
        "face_offsets": _offsets([len(n.faces) for n in graph.nodes]),
        "faces": np.concatenate([n.faces for n in graph.nodes]).astype(np.int32),
        "lattice": np.stack([n.lattice for n in graph.nodes]).astype(np.float64),
        "neighbor_offsets": _offsets([len(nb) for nb in graph.neighbors]),
        "neighbors": np.concatenate(graph.neighbors).astype(np.int32),
        "correspondence_offsets": _offsets([len(n.vertices) for n, nb in zip(graph.nodes, graph.neighbors, strict=True)
                                            for _ in nb]),
        "correspondences": np.concatenate([c.reshape(-1, 3) for c in graph.correspondences]).astype(np.float32),
        "pairwise_dp": graph.pairwise_dp.astype(np.float32),
        "pairwise_error": graph.pairwise_error.astype(np.float32),
        "pairwise_error_initial": (graph.pairwise_error_initial if graph.pairwise_error_initial is not None
                                   else np.full_like(graph.pairwise_error, np.nan)).astype(np.float32),
        "edge_threshold": np.float64(graph.edge_threshold),
        "build_info": np.str_(json.dumps(graph.build_info, sort_keys=True)),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".graph-", suffix=".npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a graph is for every reader
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_graph(path: Path) -> CategoryGraph:
    """Read a graph.npz (without pickle); raises GraphError naming what is wrong."""
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _REQUIRED if k not in z.files]
            if missing:
                raise GraphError(f"{path}: graph.npz lacks {', '.join(missing)}")
            a = {k: z[k] for k in z.files}
    except GraphError:
        raise
    except Exception as e:  # a damaged or foreign file: name it, don't crash
        raise GraphError(f"{path}: not a readable graph.npz ({type(e).__name__}: {e})") from e
    if int(a["format_version"]) != FORMAT_VERSION:
        raise GraphError(f"{path}: format_version {int(a['format_version'])}, want {FORMAT_VERSION}")
    vo, fo, no, co = a["vertex_offsets"], a["face_offsets"], a["neighbor_offsets"], a["correspondence_offsets"]
    K = len(a["names"])
    nodes = [Node(name=str(a["names"][c]),
                  vertices=a["vertices"][vo[c]:vo[c + 1]].astype(np.float64),
                  faces=a["faces"][fo[c]:fo[c + 1]].astype(np.int64),
                  lattice=a["lattice"][c].astype(np.float64)) for c in range(K)]
    neighbors = [a["neighbors"][no[c]:no[c + 1]].astype(np.int64) for c in range(K)]
    correspondences = []
    corr_dtype = np.float32 if a["correspondences"].dtype.itemsize <= 4 else np.float64
    for c in range(K):
        edges = range(no[c], no[c + 1])
        # held as float32, as the file stores them (float16 in a size-optimised bundle): the same
        # values in half the memory of float64 (46 MB over the eight shipped bundles); the blend
        # computes in float64
        rows = [a["correspondences"][co[e]:co[e + 1]].astype(corr_dtype) for e in edges]
        correspondences.append(np.stack(rows) if rows else np.zeros((0, len(nodes[c].vertices), 3)))
    graph = CategoryGraph(
        category=str(a["category"]), nodes=nodes, neighbors=neighbors, correspondences=correspondences,
        pairwise_dp=a["pairwise_dp"].astype(np.float64), pairwise_error=a["pairwise_error"].astype(np.float64),
        pairwise_error_initial=(a["pairwise_error_initial"].astype(np.float64)
                                if "pairwise_error_initial" in a else None),
        edge_threshold=float(a.get("edge_threshold", np.nan)),
        build_info=json.loads(str(a["build_info"])) if "build_info" in a else {},
    )
    try:
        graph.validate()
    except GraphError as e:
        raise GraphError(f"{path}: {e}") from e
    return graph
