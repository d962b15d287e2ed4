"""Pick a bundle's blend gain (``service.geometry.blend``) on fresh synthetic samples.

The regressor's alphas are near their conditional mean, spread over all of Omega_c, so blending
by them in full can put thin parts between the positions of several neighbours. The gain g in
[0, 1] scales the neighbours' weights; export measures the mean dist_3D of the final mesh for
each g of ``GAINS`` and writes the best into ``manifest.blend``.

The samples are drawn like the data set's own (its manifest's settings, graph and displacement
prior) but under sample ids from ``FIRST_ID`` on, far beyond any set's count, so they are in
neither its training nor its test split: the gain is not fitted on what the evaluation measures,
nor on images the networks have seen. They go through the service's path: ONNX files,
``reconstruct(..., gain)``, ``training.evaluation.metrics.dist3d`` against the sample's ground truth.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from service.geometry.graph import CategoryGraph, load_graph
from service.geometry.reconstruct import reconstruct
from training.data.write import draw_samples, settings_from_manifest
from training.evaluation import metrics as M
from training.evaluation.evaluate import OnnxBundle

#: the gains compared (0: the FFD alone, 1: the paper's blend)
GAINS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: sample ids of the calibration draws start here
FIRST_ID = 10**9
SAMPLES = 100
N_POINTS = 5000


def fresh_draws(data_dir: Path, gt_graph: Path, ids: np.ndarray) -> tuple[CategoryGraph, list[tuple]]:
    """(the ground-truth graph, ``render_sample`` of each id) drawn like the data set's own samples
    (its manifest's settings, graph and displacement prior)."""
    manifest = json.loads((Path(data_dir) / "manifest.json").read_text())
    graph = load_graph(gt_graph)
    return graph, draw_samples(graph, settings_from_manifest(manifest), ids)


def calibrate(bundle: Path, data_dir: Path, gt_graph: Path, *, samples: int = SAMPLES,
              gains: tuple[float, ...] = GAINS) -> dict[str, Any]:
    """``{"gain", "gains", "dist3d", "samples", "first_id"}``: the gain with the lowest mean dist_3D
    over ``samples`` fresh draws (ties: the larger gain, nearer the paper), and each gain's mean.
    The bundle's node shrink gains (``training.learn.node_gains``), if it has them, apply throughout."""
    model = OnnxBundle(bundle)
    ids = FIRST_ID + np.arange(samples)
    graph, drawn = fresh_draws(data_dir, gt_graph, ids)
    out = model.infer(np.stack([d[2] for d in drawn]))
    predicted = out["logits"].argmax(axis=1)
    dist = np.zeros((samples, len(gains)))
    for r, (node, kappa, *_rest) in enumerate(drawn):
        rng = np.random.default_rng([int(ids[r]), 0xB1E])
        truth = reconstruct(graph, int(node), kappa)
        target = M.prepare_target(truth.final, truth.faces, n_points=N_POINTS, rng=rng, solid=False)
        c = int(predicted[r])
        for k, g in enumerate(gains):
            pred = reconstruct(model.graph, c, out["kappa"][r].astype(np.float64), g, model.shrink(c), model.dp_bounds)
            dist[r, k] = M.dist3d(pred.final, pred.faces, target, rng=np.random.default_rng([int(ids[r]), k]))
    means = dist.mean(axis=0)
    best = max(range(len(gains)), key=lambda k: (-round(float(means[k]), 7), gains[k]))
    return {"gain": float(gains[best]), "gains": [float(g) for g in gains],
            "dist3d": [float(m) for m in means], "samples": int(samples), "first_id": FIRST_ID,
            "accuracy": float(np.mean(predicted == np.array([d[0] for d in drawn])))}
