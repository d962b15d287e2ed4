"""A bundle's smoke inference: one batch of two images (a drawn box and a blank picture) through its
three networks on the CPU and its reconstruction; the serving side's last check before a bundle
is stored (``service.serving.validate_bundle``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from service.bundle.manifest import CLASSIFIER, ENCODER, GRAPH, LATENT, REGRESSOR, BundleManifest
from service.geometry.blend import N_DP
from service.geometry.graph import load_graph
from service.geometry.reconstruct import reconstruct
from service.imaging.preprocess import preprocess, to_network_input
from service.inference.sessions import SessionConfig, create_session


def smoke_image() -> np.ndarray:
    """(2, 1, 220, 220) float32: a drawn dark box on white and a blank white image."""
    drawn = np.full((192, 256), 255, np.uint8)
    drawn[50:150, 70:190] = 90
    blank = np.full((192, 256), 255, np.uint8)
    return to_network_input(np.stack([preprocess(drawn), preprocess(blank)]))


def smoke_inference(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of one batch-of-2 inference and reconstruction on the CPU."""
    K = manifest.n_nodes
    config = SessionConfig(cuda=False, intra_op_threads=1, inter_op_threads=1)
    try:
        x = smoke_image()
        z = create_session(folder / ENCODER, config).run(["latent"], {"image": x})[0]
        logits = create_session(folder / CLASSIFIER, config).run(["logits"], {"latent": z})[0]
        kappa = create_session(folder / REGRESSOR, config).run(["kappa"], {"latent": z})[0]
    except Exception as e:  # onnxruntime's errors have no common base worth naming
        return [f"smoke inference failed: {type(e).__name__}: {str(e)[:200]}"]
    problems = []
    for name, arr, shape in (("latent", z, (2, LATENT)), ("logits", logits, (2, K)), ("kappa", kappa, (2, N_DP + K))):
        if arr.shape != shape or arr.dtype != np.float32:
            problems.append(f"smoke inference: {name} is {arr.dtype} {arr.shape}, want float32 {shape}")
        elif not np.isfinite(arr).all():
            problems.append(f"smoke inference: {name} is not finite")
    if problems:
        return problems
    node = int(np.argmax(logits[0]))
    mesh = reconstruct(load_graph(folder / GRAPH), node, kappa[0], manifest.blend.gain, manifest.shrink.gain(node))
    if not np.isfinite(mesh.final).all():
        problems.append("smoke inference: the reconstructed mesh is not finite")
    return problems
