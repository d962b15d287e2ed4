"""Evaluate a bundle on its data set's 30 % test split, the way the service runs it.

A data set written with evaluation splits (``training.data.write``, ``eval_count``) is evaluated
on both (``evaluate_splits``): ``clean``, the paper's kind of test image, gives the headline
metrics, and ``photo``, the same test shapes rendered photo-like and cut out by the service's
GrabCut, lands in ``metrics["splits"]["photo"]``; the report shows Table 1 on both and draws its
figure from the photo-like split. Sets without them are evaluated on their test split, as before.

Inference goes through the bundle's ONNX files in onnxruntime and the NumPy
``service.geometry.reconstruct`` (no torch, no training code): node ``c = argmax(logits)`` (or,
for the photo path of a bundle that decides by expected distance, ``service.inference.decision``'s
choice; ``metrics["decision"]`` then holds the arg max's accuracy beside it), then
``reconstruct(graph, c, kappa, blend gain, node c's shrink gain)`` whose three stages are
the three methods compared (with node shrink gains, ``service.geometry.blend``, both deforming
stages start from the shrunk kappa),

- ``template``: node c undeformed (the paper's "selected model"),
- ``template_ffd``: node c with the predicted symmetric FFD (alphas one-hot),
- ``full``: the FFD then the blend with c's neighbours (paper eq. 1),

each against the ground truth ``reconstruct(gt_graph, c_true, kappa_true).final`` with the
measures of ``training.evaluation.metrics``. ``gt_graph`` is the graph the data set was made from (its
sha256 is in the data set's manifest): the bundle's own unless that one was stored in float16.

Index: accuracy, macro precision and recall. Parameters: MSE of kappa (all 96 + K values; dP
and alpha apart too). CAE: the MSE of ``decoder.onnx``'s reconstruction of the test images
(network scale [-1, 1]); a bundle without a decoder falls back to the training log's last test
loss, and ``metrics.cae_mse_source`` says which.

The report of an evaluation is ``training.evaluation.report``'s, its pictures
``training.evaluation.figures``'.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from service.bundle import BlendSpec, InferenceSpec, PriorSpec, ShrinkSpec
from service.bundle.digest import sha256_file
from service.errors import Image2MeshError
from service.geometry.graph import CategoryGraph, load_graph
from service.geometry.reconstruct import reconstruct
from service.imaging.preprocess import encoder_input, to_network_input
from service.inference.decision import choose, distance_matrix
from service.inference.model import merge_mirrors, with_mirrors
from service.inference.novelty import raw_errors
from training.data.dataset import Dataset, eval_splits, load_dataset
from training.evaluation import metrics as M

METHODS = ("template", "template_ffd", "full")


class EvaluationError(Image2MeshError):
    """A bundle or data set that cannot be evaluated."""


@dataclass(frozen=True)
class EvalSettings:
    """Knobs of the evaluation; ``geometry_limit`` (None: all) caps the test samples whose meshes
    are measured (a seeded random subset); the other metrics always use the whole test split."""

    n_points: int = M.N_POINTS
    grid: int = M.GRID
    geometry_limit: int | None = None
    workers: int = 1
    batch_size: int = 64
    seed: int = 0
    calibration_samples: int = 100  # fresh draws that export picks the blend gain on (training.learn.blend_gain)
    #: fresh draws a node that export fits the node shrink gains on (training.learn.node_gains)
    node_gain_draws: int = 30
    #: fresh draws that export fits the softmax temperature on and checks it on, half each
    #: (training.learn.calibration); None: 4 x calibration_samples
    confidence_samples: int | None = None

    @property
    def confidence_draws(self) -> int:
        return 4 * self.calibration_samples if self.confidence_samples is None else self.confidence_samples


class OnnxBundle:
    """The ONNX sessions and the graph of a bundle folder (as the service loads them)."""

    def __init__(self, folder: Path, threads: int | None = None) -> None:
        import onnxruntime as ort

        self.folder = Path(folder)
        self.manifest = json.loads((self.folder / "manifest.json").read_text())
        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        self.sessions = {name: ort.InferenceSession(str(self.folder / f"{name}.onnx"), options,
                                                    providers=["CPUExecutionProvider"])
                         for name in ("encoder", "classifier", "regressor", "decoder", "photo_encoder")
                         if (self.folder / f"{name}.onnx").is_file()}
        for name in ("encoder", "classifier", "regressor"):
            if name not in self.sessions:
                raise EvaluationError(f"{self.folder}: no {name}.onnx")
        self.graph: CategoryGraph = load_graph(self.folder / "graph.npz")
        # the serving options, read by the service's own manifest models (the whole manifest is not
        # complete yet while export calibrates through this class)
        try:
            blend = BlendSpec.model_validate(self.manifest.get("blend") or {})
            inference = InferenceSpec.model_validate(self.manifest.get("inference") or {})
            shrink = ShrinkSpec.model_validate(self.manifest.get("shrink") or {})
            prior = PriorSpec.model_validate(self.manifest.get("prior") or {})
        except ValidationError as e:
            raise EvaluationError(f"{self.folder}/manifest.json: {e}") from e
        K = self.graph.n_nodes
        if shrink.node_gains is not None and len(shrink.node_gains) != K:
            raise EvaluationError(f"{self.folder}: shrink.node_gains has {len(shrink.node_gains)} values for {K} nodes")
        self.blend_gain = blend.gain  # service.geometry.blend
        #: the node shrink gains (``service.geometry.blend.shrink_kappa``), all 1 when the bundle has none
        self.node_gains = np.array([shrink.gain(c) for c in range(K)])
        #: mirror averaging (``service.inference.model``), as the service runs the bundle
        self.mirror = inference.mirror
        #: what the photo encoder reads (``manifest.inference.photo.input``)
        self.photo_input = inference.encoder_reads(photo=True)
        #: the dP bounds kappa is projected onto (``service.geometry.blend.project_kappa``), as served
        self.dp_bounds = prior.dp_bounds(self.graph.pairwise_dp)
        #: the photo path's decision rule and temperature (``service.inference.decision``)
        self.photo_decision = inference.photo.decision if inference.photo else "argmax"
        self.photo_temperature = inference.photo.temperature if inference.photo else 1.0
        self.photo_candidates = inference.photo.decision_candidates if inference.photo else None
        self.photo_index_weight = inference.photo.decision_index_weight if inference.photo else 0.0
        self.photo_distances = distance_matrix(self.graph) if self.photo_decision == "expected_distance" else None

    def choose(self, logits: np.ndarray, photo: np.ndarray | None = None) -> np.ndarray:
        """(N,) int64: the node the service answers with for each row of ``logits`` (N, K): the arg
        max, or on the photo path's rows (``photo``, where the bundle has one) its decision rule."""
        chosen = logits.argmax(axis=1).astype(np.int64)
        if self.photo_distances is not None and self.has_photo_path and photo is not None and photo.any():
            chosen[photo] = choose(logits[photo], self.photo_temperature, self.photo_distances, self.photo_candidates,
                                   self.photo_index_weight)
        return chosen

    def shrink(self, node: int) -> float:
        """The node shrink gain of node ``node``."""
        return float(self.node_gains[int(node)])

    @property
    def has_photo_path(self) -> bool:
        """Whether the bundle ships a photo encoder (``manifest.inference.photo``)."""
        return "photo_encoder" in self.sessions

    def infer(self, images: np.ndarray, batch_size: int = 64, photo: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """logits (N, K), kappa (N, 96 + K) and, with a decoder, cae_se (N,) (per-image MSE) and
        silhouette_error (N,) (``service.inference.novelty``) of uint8 images (N, 220, 220).

        photo : (N,) bool, the images the service would send through the photo encoder (those cut
        out from a background, ``service.bundle.CLEAN_METHODS``); they go through it where the
        bundle has one, as served."""
        photo = np.zeros(len(images), bool) if photo is None or not self.has_photo_path else np.asarray(photo, bool)
        out: dict[str, list[np.ndarray]] = {"logits": [], "kappa": [], "cae_se": [], "silhouette_error": []}
        groups = [(np.flatnonzero(~photo), "encoder"), (np.flatnonzero(photo), "photo_encoder")]
        for group, name in groups:
            reads = self.photo_input if name == "photo_encoder" else "grey"
            for start in range(0, len(group), batch_size):
                x = to_network_input(encoder_input(images[group[start:start + batch_size]], reads))
                z = self.sessions[name].run(["latent"], {"image": with_mirrors(x) if self.mirror else x})[0]
                out["logits"].append(merge_mirrors(self.sessions["classifier"].run(["logits"], {"latent": z})[0],
                                                   self.mirror))
                out["kappa"].append(merge_mirrors(self.sessions["regressor"].run(["kappa"], {"latent": z})[0],
                                                  self.mirror))
                if "decoder" in self.sessions:  # the CAE's own error, of the image itself
                    rec = self.sessions["decoder"].run(["reconstruction"], {"latent": z[:len(x)]})[0]
                    out["cae_se"].append(raw_errors("pixels", x, rec))
                    out["silhouette_error"].append(raw_errors("silhouette", x, rec))
        back = np.argsort(np.concatenate([g for g, _ in groups]), kind="stable")  # to the images' order
        return {k: np.concatenate(v)[back] for k, v in out.items() if v}


@dataclass
class Evaluation:
    """The metrics (DESIGN section 6) and per-sample results of one evaluation."""

    metrics: dict[str, Any]
    samples: dict[str, np.ndarray]
    manifest: dict[str, Any]
    bundle: Path
    data_dir: Path
    gt_graph: Path
    settings: EvalSettings
    test: Dataset | None = field(default=None, repr=False)
    split: str = "test"  # the data set's test split, or one of its evaluation splits
    #: the same bundle on the data set's other evaluation splits (``evaluate_splits``)
    others: dict[str, Evaluation] = field(default_factory=dict, repr=False)


def ground_truth_graph(bundle: Path, data_manifest: dict[str, Any], gt_graph: Path | None = None) -> Path:
    """The graph.npz whose sha256 is the data set's: ``gt_graph``, the data set's recorded graph
    or the bundle's own, the first that matches."""
    want = data_manifest.get("graph_sha256")
    for candidate in (gt_graph, data_manifest.get("graph_path"), Path(bundle) / "graph.npz"):
        if candidate and Path(candidate).is_file() and sha256_file(Path(candidate)) == want:
            return Path(candidate)
    raise EvaluationError(f"no graph.npz matching the data set's graph_sha256 {str(want)[:12]}...; pass --graph")


# Set in the parent before the workers fork; read-only in the workers.
_GEOMETRY: dict[str, Any] = {}


def _measure(j: int) -> np.ndarray:
    """(dist3d of the 3 methods, IoU of the 3 methods) of test sample j: (6,) float64."""
    g = _GEOMETRY
    s: EvalSettings = g["settings"]
    rng = np.random.default_rng([s.seed, int(g["sample_id"][j])])
    truth = reconstruct(g["gt_graph"], int(g["index"][j]), g["kappa"][j])
    target = M.prepare_target(truth.final, truth.faces, n_points=s.n_points, grid=s.grid, rng=rng)
    c = int(g["predicted"][j])
    pred = reconstruct(g["graph"], c, g["kappa_pred"][j], g["gain"], float(g["node_gains"][c]), g["dp_bounds"])
    out = [M.compare(v, pred.faces, target, rng=rng) for v in (pred.template, pred.ffd, pred.final)]
    return np.array([d for d, _ in out] + [i for _, i in out])


def _measure_all(chosen: np.ndarray, workers: int, progress: bool) -> np.ndarray:
    from tqdm import tqdm

    results = np.full((len(chosen), 6), np.nan)
    with tqdm(total=len(chosen), desc="meshes", unit="sample", file=sys.stderr, disable=not progress,
              dynamic_ncols=True, leave=False) as bar:
        if workers <= 1 or len(chosen) < 2:
            for row, j in enumerate(chosen):
                results[row] = _measure(int(j))
                bar.update(1)
        else:
            with mp.get_context("fork").Pool(workers) as pool:
                for row, r in enumerate(pool.imap(_measure, [int(j) for j in chosen], chunksize=4)):
                    results[row] = r
                    bar.update(1)
    return results


def _cae_from_log(manifest: dict[str, Any], bundle: Path) -> float | None:
    path = bundle / "training.json"
    if not path.is_file():
        return None
    epochs = json.loads(path.read_text())["log"]["stages"]["cae"]["epochs"]
    return float(epochs[-1]["test_loss"]) if epochs else None


def _summarise(test: Dataset, out: dict[str, np.ndarray], predicted: np.ndarray, kappa_pred: np.ndarray,
               measured: np.ndarray, settings: EvalSettings) -> dict[str, Any]:
    """The metrics dict (DESIGN section 6 and a few more) of one evaluation; measured (m, 6) holds
    the dist_3D then the IoU of the three methods on the measured samples."""
    metrics: dict[str, Any] = M.classification_metrics(test.index, predicted)
    if "cae_se" in out:
        metrics["cae_mse"], metrics["cae_mse_source"] = float(out["cae_se"].mean()), "decoder.onnx"
        # the novelty score's references (service.inference.novelty): each raw error's mean, and
        # the score (error over mean) that 99 % of these images stay under
        for kind, errors in (("pixels", out["cae_se"]), ("silhouette", out["silhouette_error"])):
            mean = float(errors.mean())
            metrics.setdefault("novelty", {})[kind] = {
                "mean": mean, "score_p99": float(np.percentile(errors, 99) / mean) if mean > 0 else None}
    kappa_true = test.kappa.astype(np.float64)
    mean, median = measured.mean(axis=0), np.median(measured, axis=0)
    metrics |= {"kappa_mse": float(np.mean((kappa_pred - kappa_true) ** 2)),
                "dp_mse": float(np.mean((kappa_pred[:, :96] - kappa_true[:, :96]) ** 2)),
                "alpha_mse": float(np.mean((kappa_pred[:, 96:] - kappa_true[:, 96:]) ** 2)),
                "dist3d": float(mean[2]), "iou": float(mean[5]),
                "baselines": {m: {"dist3d": float(mean[i]), "iou": float(mean[3 + i])}
                              for i, m in enumerate(METHODS[:2])},
                "median": {m: {"dist3d": float(median[i]), "iou": float(median[3 + i])}
                           for i, m in enumerate(METHODS)},
                "n_test": len(test), "n_geometry": len(measured), "n_points": settings.n_points, "grid": settings.grid}
    metrics["full_beats_baselines"] = {
        "dist3d": bool(all(metrics["dist3d"] < b["dist3d"] for b in metrics["baselines"].values())),
        "iou": bool(all(metrics["iou"] > b["iou"] for b in metrics["baselines"].values()))}
    return metrics


def _on_kept(test: Dataset, predicted: np.ndarray, kept: np.ndarray, measured: np.ndarray, dist: np.ndarray,
             ious: np.ndarray) -> dict[str, Any]:
    """Accuracy, dist_3D and IoU (the full method) on the pictures whose cut-out was kept: what
    the path does when the background removal works (a client's box or mask, say)."""
    mesh = kept & measured
    return {"n": int(kept.sum()), "accuracy": float(np.mean(predicted[kept] == test.index[kept])),
            "n_geometry": int(mesh.sum()), "dist3d": float(dist[mesh, 2].mean()) if mesh.any() else None,
            "iou": float(ious[mesh, 2].mean()) if mesh.any() else None}


def evaluate_splits(bundle: Path, data: Path | None = None, *, gt_graph: Path | None = None,
                    settings: EvalSettings | None = None, progress: bool = True) -> Evaluation:
    """The bundle on every evaluation split of ``data`` (module docstring): the ``clean`` split's
    evaluation with the others in ``.others`` and their metrics in ``metrics["splits"]``; on the
    test split alone when the set has no evaluation splits."""
    bundle = Path(bundle)
    data_dir = _data_dir(bundle, data)
    splits = eval_splits(json.loads((data_dir / "manifest.json").read_text()))
    if not splits:
        return evaluate_bundle(bundle, data_dir, gt_graph=gt_graph, settings=settings, progress=progress)
    first, *rest = splits
    main = evaluate_bundle(bundle, data_dir, split=first, gt_graph=gt_graph, settings=settings, progress=progress)
    for name in rest:
        main.others[name] = evaluate_bundle(bundle, data_dir, split=name, gt_graph=gt_graph, settings=settings,
                                            progress=progress)
    main.metrics["splits"] = {name: ev.metrics for name, ev in main.others.items()}
    return main


def _data_dir(bundle: Path, data: Path | None) -> Path:
    """``data``, or the data set the bundle's manifest recorded; EvaluationError if there is none."""
    manifest_path = Path(bundle) / "manifest.json"
    recorded = json.loads(manifest_path.read_text()).get("training", {}).get("data_path") if (
        data is None and manifest_path.is_file()) else None
    data_dir = Path(data or recorded or "")
    if not (data_dir / "manifest.json").is_file():
        raise EvaluationError(f"no data set at {data_dir}; pass --data")
    return data_dir


def evaluate_bundle(bundle: Path, data: Path | None = None, *, split: str | None = None,
                    gt_graph: Path | None = None, settings: EvalSettings | None = None,
                    progress: bool = True) -> Evaluation:
    """Evaluate the bundle folder on the test split of ``data`` (default: the data set it was
    trained on, from its manifest), or on its evaluation split ``split``."""
    settings = settings or EvalSettings()
    if settings.geometry_limit is not None and settings.geometry_limit < 1:
        raise EvaluationError(f"geometry_limit must be at least 1 (or None for all), got {settings.geometry_limit}")
    bundle = Path(bundle)
    model = OnnxBundle(bundle)
    manifest = model.manifest
    data_dir = _data_dir(bundle, data)
    dataset = load_dataset(data_dir, split)
    K = model.graph.n_nodes
    if int(dataset.manifest["nodes"]) != K or manifest.get("graph", {}).get("nodes") != K:
        raise EvaluationError(f"the data set has {dataset.manifest['nodes']} nodes, the bundle {K}")
    graph_path = ground_truth_graph(bundle, dataset.manifest, gt_graph)
    test = dataset.test()
    if len(test) == 0:
        raise EvaluationError(f"{data_dir}: the {split or 'test'} split is empty")
    out = model.infer(test.images, settings.batch_size, photo=test.background != 0)
    predicted = model.choose(out["logits"], test.background != 0)
    argmax = out["logits"].argmax(axis=1)
    kappa_pred = out["kappa"].astype(np.float64)
    n = len(test)
    chosen = np.arange(n)
    if settings.geometry_limit is not None and settings.geometry_limit < n:
        rng = np.random.default_rng([settings.seed, 0xE7A1])
        chosen = np.sort(rng.choice(n, settings.geometry_limit, replace=False))
    _GEOMETRY.update(settings=settings, sample_id=test.sample_id, index=test.index, kappa=test.kappa.astype(np.float64),
                     predicted=predicted, kappa_pred=kappa_pred, graph=model.graph, gain=model.blend_gain,
                     node_gains=model.node_gains, dp_bounds=model.dp_bounds,
                     gt_graph=model.graph if graph_path == bundle / "graph.npz" else load_graph(graph_path))
    try:
        measured = _measure_all(chosen, settings.workers, progress)
    finally:
        _GEOMETRY.clear()
    dist = np.full((n, 3), np.nan)
    ious = np.full((n, 3), np.nan)
    dist[chosen], ious[chosen] = measured[:, :3], measured[:, 3:]

    metrics = _summarise(test, out, predicted, kappa_pred, measured, settings)
    is_measured = np.isin(np.arange(n), chosen)
    if (lost := test.background == 4).any():  # photo-like pictures whose GrabCut cut-out was lost
        metrics["cutouts_kept"] = _on_kept(test, predicted, ~lost, is_measured, dist, ious)
    metrics["split"] = split or "test"
    if model.photo_decision != "argmax" and (test.background != 0).any():
        metrics["decision"] = {"rule": model.photo_decision, "candidates": model.photo_candidates,
                               "index_weight": model.photo_index_weight,
                               "argmax_accuracy": float(np.mean(argmax == test.index)),
                               "changed": float(np.mean(argmax != predicted))}
    metrics["blend_gain"] = model.blend_gain
    metrics["mirror"] = model.mirror
    if "cae_se" not in out:
        metrics["cae_mse"], metrics["cae_mse_source"] = _cae_from_log(manifest, bundle), "training log"
    samples = {"sample_id": test.sample_id, "index": test.index, "predicted": predicted,
               "measured": is_measured}
    for i, m in enumerate(METHODS):
        samples[f"dist3d_{m}"], samples[f"iou_{m}"] = dist[:, i], ious[:, i]
    return Evaluation(metrics=metrics, samples=samples, manifest=manifest, bundle=bundle, data_dir=data_dir,
                      gt_graph=graph_path, settings=settings, test=test, split=split or "test")


# -- the report ---------------------------------------------------------------------------------
