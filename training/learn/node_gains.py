"""Fit a bundle's node shrink gains (``service.geometry.blend.shrink_kappa``) on fresh samples.

For each node c, the gain s_c in [0, 1] by which the served kappa keeps the regressor's
deformation: ``bare(c) + s_c (kappa - bare(c))``. It is the least-squares shrinkage of the
regressed dP towards 0 over the fresh samples of node c that the bundle classifies correctly,

    s_c = clip(sum <dP_pred, dP_true> / sum <dP_pred, dP_pred>, 0, 1),

so a node whose samples are bare (the sampler could not deform them without leaving c's
territory) gets s_c near 0 and the template itself, and a node whose deformations the regressor
follows keeps s_c near 1. A node with fewer than ``MIN_SAMPLES`` correct draws keeps 1. The
same gain pulls alpha towards one-hot(c) (the sampler shrinks both together), though it is fitted
on dP alone; the blend gain, picked after it, then sets how far the neighbours still count.

The draws are made like the data set's own (``training.learn.blend_gain.fresh_draws``) under sample ids
from ``FIRST_ID``, beyond any set's count and apart from the blend-gain draws, so they are in
neither split of the data set: the gains are not fitted on what the evaluation measures. They go
through the service's path (ONNX files, mirror averaging as the bundle serves).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from service.geometry.blend import N_DP
from training.evaluation.evaluate import OnnxBundle
from training.learn.blend_gain import fresh_draws

#: sample ids of the node-gain draws start here (the blend-gain draws use 10**9 onwards, 100 of them)
FIRST_ID = 10**9 + 10**6
#: fresh draws a node, on average
SAMPLES_PER_NODE = 30
#: a node with fewer correctly classified draws than this keeps gain 1
MIN_SAMPLES = 5


def fit_gains(predicted: np.ndarray, truth: np.ndarray, dp_pred: np.ndarray, dp_true: np.ndarray,
              n_nodes: int, min_samples: int = MIN_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """(gains (K,), counts (K,)) from predicted and true nodes (n,) and dP (n, 96), predicted and true."""
    gains, counts = np.ones(n_nodes), np.zeros(n_nodes, np.int64)
    for c in range(n_nodes):
        rows = (predicted == c) & (truth == c)
        counts[c] = int(rows.sum())
        if counts[c] < min_samples:
            continue
        p, t = dp_pred[rows], dp_true[rows]
        gains[c] = float(np.clip((p * t).sum() / max(float((p * p).sum()), 1e-12), 0.0, 1.0))
    return gains, counts


def calibrate(bundle: Path, data_dir: Path, gt_graph: Path, *,
              samples_per_node: int = SAMPLES_PER_NODE) -> dict[str, Any]:
    """``{"node_gains", "calibration": {"samples", "first_id", "counts", "accuracy", "dp_mse"}}``;
    ``dp_mse``: the mean squared dP error on the fitting draws, as regressed and shrunk."""
    model = OnnxBundle(bundle)
    K = model.graph.n_nodes
    ids = FIRST_ID + np.arange(samples_per_node * K)
    _graph, drawn = fresh_draws(data_dir, gt_graph, ids)
    out = model.infer(np.stack([d[2] for d in drawn]))
    predicted = out["logits"].argmax(axis=1)
    truth = np.array([d[0] for d in drawn])
    # the regressed dP as served: clipped to the prior's bounds first (service.geometry.blend.project_kappa)
    dp_pred = np.clip(out["kappa"][:, :N_DP].astype(np.float64), *model.dp_bounds)
    dp_true = np.stack([d[1][:N_DP] for d in drawn]).astype(np.float64)
    gains, counts = fit_gains(predicted, truth, dp_pred, dp_true, K)
    ok = predicted == truth
    shrunk = dp_pred * gains[predicted][:, None]
    return {"node_gains": [round(float(g), 4) for g in gains],
            "calibration": {"samples": int(len(ids)), "first_id": FIRST_ID, "counts": counts.tolist(),
                            "accuracy": float(ok.mean()), "min_samples": MIN_SAMPLES,
                            "dp_mse": {"regressed": float(((dp_pred - dp_true)[ok] ** 2).mean()),
                                       "shrunk": float(((shrunk - dp_true)[ok] ** 2).mean())}}}
