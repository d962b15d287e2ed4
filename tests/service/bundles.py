"""Tiny but real bundles (DESIGN section 3) for the service's tests, built in well under a second
each, without torch.

- ``encoder.onnx``: image [N,1,220,220] -> AveragePool 20x20 -> Flatten [N,121] -> MatMul -> Tanh
  -> latent [N,2048]
- ``classifier.onnx``: latent -> MatMul + Add -> logits [N,K]
- ``regressor.onnx``: latent -> MatMul + Add -> kappa [N,96+K]; small dP, alphas around 0.5
- ``graph.npz``: K nodes (ellipsoid / capsule / rounded box...) in the canonical frame, their
  lattices, a ring of neighbours, correspondences = the node's own vertices plus small noise
- ``manifest.json``: sha256 of every file; the metrics are FIXTURE VALUES, not measurements.

Random weights are drawn from (category, version), so two versions answer differently.
"""
from __future__ import annotations

import hashlib
import json
import zlib
from pathlib import Path

import numpy as np
import onnx
import trimesh
from onnx import TensorProto, helper, numpy_helper

from service.geometry.ffd import control_points, lattice_box
from service.geometry.frame import to_canonical
from service.geometry.graph import CategoryGraph, Node, save_graph

CATEGORIES = ("car", "bicycle", "motorbike", "aeroplane", "bus", "chair", "diningtable", "sofa")
OPSET, IR_VERSION = 17, 8
POOL = 20  # 220 / 20 = 11 -> 121 features


def _rng(*parts: object) -> np.random.Generator:
    return np.random.default_rng(zlib.crc32("/".join(map(str, parts)).encode()))


def _save(graph: onnx.GraphProto, path: Path) -> None:
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], ir_version=IR_VERSION)
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def _tensor(name: str, shape: list) -> onnx.ValueInfoProto:
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, shape)


def write_encoder(path: Path, rng: np.random.Generator) -> None:
    feats = (220 // POOL) ** 2
    w = numpy_helper.from_array(rng.normal(0, 2.0 / np.sqrt(feats), (feats, 2048)).astype(np.float32), "w")
    nodes = [
        helper.make_node("AveragePool", ["image"], ["pooled"], kernel_shape=[POOL, POOL], strides=[POOL, POOL]),
        helper.make_node("Flatten", ["pooled"], ["flat"], axis=1),
        helper.make_node("MatMul", ["flat", "w"], ["pre"]),
        helper.make_node("Tanh", ["pre"], ["latent"]),
    ]
    _save(helper.make_graph(nodes, "encoder", [_tensor("image", ["N", 1, 220, 220])],
                            [_tensor("latent", ["N", 2048])], [w]), path)


def write_head(path: Path, rng: np.random.Generator, out_name: str, weight: np.ndarray, bias: np.ndarray) -> None:
    w = numpy_helper.from_array(weight.astype(np.float32), "w")
    b = numpy_helper.from_array(bias.astype(np.float32), "b")
    nodes = [helper.make_node("MatMul", ["latent", "w"], ["pre"]), helper.make_node("Add", ["pre", "b"], [out_name])]
    _save(helper.make_graph(nodes, out_name, [_tensor("latent", ["N", 2048])],
                            [_tensor(out_name, ["N", weight.shape[1]])], [w, b]), path)


def _shape(i: int, rng: np.random.Generator) -> trimesh.Trimesh:
    kind = i % 3
    if kind == 0:
        m = trimesh.creation.icosphere(subdivisions=2)
    elif kind == 1:
        m = trimesh.creation.capsule(height=1.0, radius=0.4, count=[12, 12])
    else:
        m = trimesh.creation.box()
        for _ in range(3):
            m = m.subdivide()
    m.apply_scale(rng.uniform(0.6, 1.6, 3))
    return m


def make_graph(category: str, n_nodes: int = 3, seed: int = 0) -> CategoryGraph:
    """A valid CategoryGraph of ``n_nodes`` small closed meshes (a few hundred vertices each)."""
    rng = _rng("graph", category, seed)
    nodes = []
    for i in range(n_nodes):
        m = _shape(i, rng)
        v = to_canonical(m.vertices)
        nodes.append(Node(name=f"{category}_{i}", vertices=v, faces=np.asarray(m.faces, np.int64),
                          lattice=control_points(*lattice_box(v))))
    neighbors = [np.array(sorted({(c + 1) % n_nodes, (c + 2) % n_nodes} - {c}), np.int64) for c in range(n_nodes)]
    correspondences = [np.stack([nodes[c].vertices + rng.normal(0, 0.005, nodes[c].vertices.shape) for _ in nb])
                       for c, nb in enumerate(neighbors)]
    return CategoryGraph(category=category, nodes=nodes, neighbors=neighbors, correspondences=correspondences,
                         pairwise_dp=np.zeros((n_nodes, n_nodes, 32, 3)),
                         pairwise_error=rng.uniform(0.01, 0.1, (n_nodes, n_nodes)),
                         edge_threshold=0.05, build_info={"fixture": True})


FIXTURE_METRICS = {
    "note": "FIXTURE VALUES for tests, not measured on any data",
    "accuracy": 0.5, "precision": 0.5, "recall": 0.5, "cae_mse": 0.01, "kappa_mse": 0.01,
    "dist3d": 0.05, "iou": 0.5,
    "baselines": {"template": {"dist3d": 0.08, "iou": 0.4}, "template_ffd": {"dist3d": 0.06, "iou": 0.45}},
}


def write_manifest(folder: Path, category: str, version: str, n_nodes: int, **overrides: object) -> Path:
    """(Re)write ``manifest.json`` of ``folder`` with the sha256 of every other file in it."""
    files = {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
             for p in sorted(folder.iterdir()) if p.name != "manifest.json"}
    manifest = {
        "format_version": 1, "category": category, "version": version, "created_at": "2026-01-01T00:00:00+00:00",
        "input": {"height": 220, "width": 220, "channels": 1, "normalisation": "x / 127.5 - 1"},
        "graph": {"nodes": n_nodes, "ffd_grid": [4, 4, 4], "symmetric": True},
        "files": files, "metrics": FIXTURE_METRICS,
        "training": {"preset": "fixture", "seed": 0, "dataset_size": 0},
        "software": {"onnx": onnx.__version__, "numpy": np.__version__, "builder": "tests/service/bundles.py"},
    } | overrides
    path = folder / "manifest.json"
    path.write_text(json.dumps(manifest, indent=2))
    return path


def make_bundle(folder: Path, category: str = "car", version: str = "1", n_nodes: int = 3) -> Path:
    """Write a complete bundle into ``folder`` (created) and return it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = _rng("nets", category, version)
    write_encoder(folder / "encoder.onnx", rng)
    write_head(folder / "classifier.onnx", rng, "logits", rng.normal(0, 0.05, (2048, n_nodes)), np.zeros(n_nodes))
    alpha_bias = np.full(n_nodes, 0.5)
    write_head(folder / "regressor.onnx", rng, "kappa", rng.normal(0, 0.0005, (2048, 96 + n_nodes)),
               np.concatenate([np.zeros(96), alpha_bias]))
    save_graph(make_graph(category, n_nodes), folder / "graph.npz")
    write_manifest(folder, category, version, n_nodes)
    return folder


def make_models_dir(root: Path, categories: tuple[str, ...] = CATEGORIES, version: str = "1") -> Path:
    """A shipped-models folder ``root/<category>/<version>/`` with one bundle per category."""
    for c in categories:
        make_bundle(root / c / version, c, version)
    return root
