"""An honest confidence: the classifier's softmax temperature, fitted on fresh synthetic samples.

A classifier trained to a low loss is over-confident: on 40 images from outside the project the
shipped bundles answered a template probability of 1.00 (to two decimals) 26 times, wrong templates
included. Temperature scaling (one scalar T, ``softmax(logits / T)``, fitted by minimising the
negative log-likelihood of the true nodes) keeps every arg max, so accuracy and every mesh stay the
same, and turns the probability into one that matches how often the node is right.

``calibrate_bundle`` draws fresh samples exactly like the bundle's data set (its sampler, render size
and the bundle's own graph; sample ids from ``FIRST_ID``, outside every split and the other
calibrations), runs the bundle as the service does, and returns the temperature with the expected
calibration error (ECE, ``ECE_BINS`` equal-width bins of confidence) and the NLL before and after,
on a second half of the draws that the temperature was not fitted on. It also measures the full
method's dist_3D and IoU on the same draws with and without the projection of kappa onto the prior
(``service.geometry.blend.project_kappa``), for the report.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from service.geometry.graph import CategoryGraph
from service.geometry.reconstruct import reconstruct
from service.inference.decision import softmax
from training.data.write import DataSettings, draw_samples
from training.evaluation import metrics as M
from training.evaluation.evaluate import OnnxBundle

#: sample ids of the confidence calibration start here (the blend-gain draws use 10**9 onwards)
FIRST_ID = 2 * 10**9
SAMPLES = 600
ECE_BINS = 15
T_RANGE = (0.05, 50.0)


def nll(logits: np.ndarray, labels: np.ndarray, temperature: float = 1.0) -> float:
    """Mean negative log-likelihood of ``labels`` (N,) under ``softmax(logits / T)``."""
    z = np.asarray(logits, np.float64) / float(temperature)
    z = z - z.max(axis=1, keepdims=True)
    log_p = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
    return float(-log_p[np.arange(len(labels)), np.asarray(labels, np.int64)].mean())


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, bins: int = ECE_BINS) -> float:
    """ECE of probabilities (N, K): the mean over equal-width confidence bins of |accuracy -
    confidence|, weighted by the share of samples in each bin."""
    conf = probs.max(axis=1)
    right = probs.argmax(axis=1) == np.asarray(labels)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(conf, edges[1:-1], right=True), 0, bins - 1)
    total = 0.0
    for b in range(bins):
        sel = which == b
        if sel.any():
            total += sel.mean() * abs(float(right[sel].mean()) - float(conf[sel].mean()))
    return float(total)


def fit_temperature(logits: np.ndarray, labels: np.ndarray) -> float:
    """The T in ``T_RANGE`` that minimises ``nll(logits, labels, T)`` (searched on log T)."""
    lo, hi = np.log(T_RANGE[0]), np.log(T_RANGE[1])
    res = minimize_scalar(lambda t: nll(logits, labels, float(np.exp(t))), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-4})
    return float(np.exp(res.x))


def calibrate_bundle(bundle: Path, settings: DataSettings, graph: CategoryGraph | None = None, *,
                     samples: int = SAMPLES, geometry: int = 100, seed: int = 0) -> dict[str, Any]:
    """``manifest.calibration`` of ``bundle`` (module docstring): ``temperature``, ``ece`` and
    ``nll`` before/after on the held-out half, ``samples``, ``first_id``, and ``projection``
    (the full method's mean dist_3D and IoU on ``geometry`` of the draws with and without it)."""
    model = OnnxBundle(bundle)
    graph = model.graph if graph is None else graph
    ids = FIRST_ID + np.arange(samples)
    drawn = draw_samples(graph, settings, ids)
    out = model.infer(np.stack([d[2] for d in drawn]))
    logits, labels = out["logits"].astype(np.float64), np.array([d[0] for d in drawn])
    fit, held = np.arange(samples) % 2 == 0, np.arange(samples) % 2 == 1
    temperature = fit_temperature(logits[fit], labels[fit])
    before, after = softmax(logits[held]), softmax(logits[held], temperature)
    result: dict[str, Any] = {
        "temperature": round(temperature, 5),
        "ece": {"before": round(expected_calibration_error(before, labels[held]), 5),
                "after": round(expected_calibration_error(after, labels[held]), 5)},
        "nll": {"before": round(nll(logits[held], labels[held]), 5),
                "after": round(nll(logits[held], labels[held], temperature), 5)},
        "accuracy": round(float((logits[held].argmax(axis=1) == labels[held]).mean()), 5),
        "samples": int(samples), "held_out": int(held.sum()), "first_id": FIRST_ID, "bins": ECE_BINS,
    }
    result["projection"] = compare_projection(model, graph, drawn[:geometry], out["kappa"][:geometry],
                                              logits[:geometry].argmax(axis=1), seed=seed)
    return result


def compare_projection(model: OnnxBundle, graph: CategoryGraph, drawn: list[tuple], kappa: np.ndarray,
                       predicted: np.ndarray, *, seed: int = 0) -> dict[str, Any]:
    """Mean dist_3D and IoU of the full method with and without the projection onto the prior."""
    rows = []
    for r, (node, true_kappa, *_rest) in enumerate(drawn):
        rng = np.random.default_rng([seed, r, 0xCA1])
        truth = reconstruct(graph, int(node), true_kappa)
        target = M.prepare_target(truth.final, truth.faces, n_points=5000, rng=rng)
        c = int(predicted[r])
        k = np.asarray(kappa[r], np.float64)
        row = []
        for bounds in (None, model.dp_bounds):
            pred = reconstruct(model.graph, c, k, model.blend_gain, model.shrink(c), bounds)
            row.extend(M.compare(pred.final, pred.faces, target, rng=np.random.default_rng([seed, r])))
        rows.append(row)
    a = np.array(rows)
    return {"samples": len(rows),
            "without": {"dist3d": round(float(a[:, 0].mean()), 6), "iou": round(float(a[:, 1].mean()), 5)},
            "with": {"dist3d": round(float(a[:, 2].mean()), 6), "iou": round(float(a[:, 3].mean()), 5)}}


def recalibrate(bundle: Path, out_root: Path, version: str, settings: DataSettings, *,
                samples: int = SAMPLES) -> Path:
    """A new version of ``bundle`` under ``out_root/<category>/<version>``: the same files, and a
    manifest that adds ``calibration`` (``calibrate_bundle``) and ``prior`` (the sampler's dP
    bounds on the bundle's graph). Written to a temporary folder, then renamed."""
    import json
    import time

    from service.bundle import read_manifest
    from training.files import new_version
    from training.learn.export import prior_section

    with new_version(bundle, out_root, version) as (staging, manifest):
        manifest["prior"] = prior_section(staging / "graph.npz", manifest["training"].get("data_sampler"))
        (staging / "manifest.json").write_text(json.dumps(manifest))
        calibration = calibrate_bundle(staging, settings, samples=samples)
        manifest.update(version=version, calibration=calibration,
                        created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest["training"]["source"] = {"kind": "recalibrated", "from": manifest["training"].get("source"),
                                          "bundle_version": read_manifest(bundle).version,
                                          "render_scale": settings.render_scale}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        read_manifest(staging)
    return Path(out_root) / manifest["category"] / version
