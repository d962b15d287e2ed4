"""Evaluate a bundle on its data set's 30 % test split, the way the service runs it.

A data set written with evaluation splits (``training.data.write``, ``eval_count``) is evaluated
on both (``evaluate_splits``): ``clean``, the paper's kind of test image, gives the headline
metrics, and ``photo``, the same test shapes rendered photo-like and cut out by the service's
GrabCut, lands in ``metrics["splits"]["photo"]``; the report shows Table 1 on both and draws its
figure from the photo-like split. Sets without them are evaluated on their test split, as before.

Inference goes through the bundle's ONNX files in onnxruntime and the NumPy
``service.geometry.reconstruct`` (no torch, no training code): node ``c = argmax(logits)``,
then ``reconstruct(graph, c, kappa, blend gain, node c's shrink gain)`` whose three stages are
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

``write_report`` writes ``metrics.json``, ``per_sample.csv``, ``report.md`` (laid out like the
paper's Table 1, the paper's numbers beside ours), ``curves.png`` (the training log) and
``figure.png`` (like the paper's Figure 3: input | selected | FFD | final | ground truth).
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
from service.imaging.preprocess import to_network_input
from service.inference.model import merge_mirrors, with_mirrors
from service.inference.novelty import raw_errors
from training.data.dataset import Dataset, eval_splits, load_dataset
from training.evaluation import metrics as M
from training.files import write_json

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
                         for name in ("encoder", "classifier", "regressor", "decoder")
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
        #: the dP bounds kappa is projected onto (``service.geometry.blend.project_kappa``), as served
        self.dp_bounds = prior.dp_bounds(self.graph.pairwise_dp)

    def shrink(self, node: int) -> float:
        """The node shrink gain of node ``node``."""
        return float(self.node_gains[int(node)])

    def infer(self, images: np.ndarray, batch_size: int = 64) -> dict[str, np.ndarray]:
        """logits (N, K), kappa (N, 96 + K) and, with a decoder, cae_se (N,) (per-image MSE) and
        silhouette_error (N,) (``service.inference.novelty``) of uint8 images (N, 220, 220)."""
        out: dict[str, list[np.ndarray]] = {"logits": [], "kappa": [], "cae_se": [], "silhouette_error": []}
        for start in range(0, len(images), batch_size):
            x = to_network_input(images[start:start + batch_size])
            z = self.sessions["encoder"].run(["latent"], {"image": with_mirrors(x) if self.mirror else x})[0]
            out["logits"].append(merge_mirrors(self.sessions["classifier"].run(["logits"], {"latent": z})[0],
                                               self.mirror))
            out["kappa"].append(merge_mirrors(self.sessions["regressor"].run(["kappa"], {"latent": z})[0],
                                              self.mirror))
            if "decoder" in self.sessions:  # the CAE's own error, of the image itself
                rec = self.sessions["decoder"].run(["reconstruction"], {"latent": z[:len(x)]})[0]
                out["cae_se"].append(raw_errors("pixels", x, rec))
                out["silhouette_error"].append(raw_errors("silhouette", x, rec))
        return {k: np.concatenate(v) for k, v in out.items() if v}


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
    out = model.infer(test.images, settings.batch_size)
    predicted = out["logits"].argmax(axis=1).astype(np.int64)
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
    metrics["split"] = split or "test"
    metrics["blend_gain"] = model.blend_gain
    metrics["mirror"] = model.mirror
    if "cae_se" not in out:
        metrics["cae_mse"], metrics["cae_mse_source"] = _cae_from_log(manifest, bundle), "training log"
    samples = {"sample_id": test.sample_id, "index": test.index, "predicted": predicted,
               "measured": np.isin(np.arange(n), chosen)}
    for i, m in enumerate(METHODS):
        samples[f"dist3d_{m}"], samples[f"iou_{m}"] = dist[:, i], ious[:, i]
    return Evaluation(metrics=metrics, samples=samples, manifest=manifest, bundle=bundle, data_dir=data_dir,
                      gt_graph=graph_path, settings=settings, test=test, split=split or "test")


# -- the report ---------------------------------------------------------------------------------

#: the paper's Table 1 (synthetic test sets): CAE MSE, t; Acc, Prec, Rec (%), t; params MSE, t;
#: dist_3D, IoU. Times in minutes on a Tesla M40.
PAPER_TABLE1: dict[str, tuple[float, ...]] = {
    "car": (0.0012, 30, 92.13, 92.11, 93.33, 76, 0.0176, 197, 0.006, 0.664),
    "bicycle": (0.0068, 25, 92.07, 92.00, 92.18, 73, 0.0102, 208, 0.025, 0.795),
    "motorbike": (0.0045, 21, 97.80, 97.87, 97.72, 74, 0.0150, 322, 0.007, 0.679),
    "aeroplane": (0.0017, 24, 77.33, 76.90, 78.09, 96, 0.0108, 209, 0.023, 0.551),
    "bus": (0.0013, 35, 90.20, 90.05, 92.14, 74, 0.0329, 156, 0.003, 0.776),
    "chair": (0.0022, 21, 87.33, 86.97, 88.74, 75, 0.0090, 158, 0.034, 0.403),
    "diningtable": (0.0020, 22, 73.60, 73.60, 74.98, 75, 0.0119, 158, 0.165, 0.332),
    "sofa": (0.0013, 21, 76.20, 76.47, 77.69, 74, 0.0119, 156, 0.063, 0.402),
    "mean": (0.0024, 25, 85.86, 85.75, 86.86, 77, 0.0144, 195, 0.041, 0.575),
}
_HEADER = ("| | CAE MSE | ~t (min) | Acc (%) | Prec (%) | Rec (%) | ~t (min) | Params MSE | ~t (min) "
           "| dist_3D | IoU |\n|---|---|---|---|---|---|---|---|---|---|---|")
_FORMATS = ("{:.4f}", "{:.1f}", "{:.2f}", "{:.2f}", "{:.2f}", "{:.1f}", "{:.4f}", "{:.1f}", "{:.3f}", "{:.3f}")


def _row(name: str, values: tuple) -> str:
    cells = ["-" if v is None else f.format(v) for f, v in zip(_FORMATS, values, strict=True)]
    return f"| {name} | " + " | ".join(cells) + " |"


def _training(bundle: Path) -> dict[str, Any]:
    path = bundle / "training.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _minutes(log: dict[str, Any], stage: str) -> float | None:
    seconds = log.get("stages", {}).get(stage, {}).get("seconds")
    return None if seconds is None else seconds / 60


def plot_curves(log: dict[str, Any], path: Path) -> Path | None:
    """Losses per epoch of each stage that ran (and the test accuracy of the classifier and of the
    joint stage) as a PNG."""
    stages = log.get("stages", {})
    shown = [s for s in ("cae", "classifier", "regressor", "finetune") if stages.get(s, {}).get("epochs")]
    if not shown:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(shown), figsize=(4.4 * len(shown), 3.6), squeeze=False)
    titles = {"cae": "autoencoder (MSE)", "classifier": "classifier (soft margin)", "regressor": "regressor (MSE)",
              "finetune": "joint fine-tuning (weighted sum)"}
    for ax, stage in zip(axes[0], shown, strict=True):
        epochs = stages[stage]["epochs"]
        x = [e["epoch"] for e in epochs]
        ax.plot(x, [e["train_loss"] for e in epochs], label="train")
        ax.plot(x, [e["test_loss"] for e in epochs], label="test")
        ax.set_yscale("log")
        later = [v for e in epochs[1:] for v in (e["train_loss"], e["test_loss"]) if np.isfinite(v) and v > 0]
        if later:  # the first epoch's loss (from the initial weights) would squash the rest
            ax.set_ylim(min(later) / 1.2, max(later) * 1.5)
        ax.set_xlabel("epoch")
        ax.set_title(titles[stage])
        if epochs and "test_accuracy" in epochs[0]:
            acc = ax.twinx()
            acc.plot(x, [100 * e["test_accuracy"] for e in epochs], color="tab:green", label="test accuracy")
            acc.set_ylabel("test accuracy (%)", color="tab:green")
            acc.set_ylim(0, 100)
        ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def pick_rows(samples: dict[str, np.ndarray], rows: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows,) test positions for the figure and (rows,) bool failure flags: successes (correctly
    classified, spread evenly over their dist_3D) and, a third of the rows, failures (the worst
    misclassified samples, else the worst reconstructions). Every misclassified row is flagged."""
    measured = np.flatnonzero(samples["measured"])
    rows = min(rows, len(measured))
    dist = samples["dist3d_full"]
    right = samples["predicted"] == samples["index"]
    wrong, correct = measured[~right[measured]], measured[right[measured]]
    n_fail = min(max(1, rows // 3), rows)
    fails = list(wrong[np.argsort(-dist[wrong], kind="stable")][:n_fail])
    correct = correct[np.argsort(dist[correct], kind="stable")]
    while len(fails) < n_fail and len(correct):
        fails, correct = [*fails, correct[-1]], correct[:-1]
    pool = correct
    if len(pool) < rows - len(fails):  # too few successes: the best of the misclassified too
        spare = wrong[~np.isin(wrong, fails)]
        pool = np.concatenate([pool, spare[np.argsort(dist[spare], kind="stable")]])
    n_ok = rows - len(fails)
    ok = pool[np.linspace(0, len(pool) - 1, n_ok).round().astype(int)] if n_ok and len(pool) else np.zeros(0, int)
    order = np.concatenate([ok, np.array(fails, int)]).astype(int)
    return order, np.isin(order, fails) | ~right[order]


def plot_figure(evaluation: Evaluation, path: Path, rows: int = 6) -> Path | None:
    """Paper Figure 3: input | selected | FFD | final | ground truth for a few test samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import trimesh

    from service.imaging.preprocess import preprocess
    from training.render import MeshRenderer, View

    test, s = evaluation.test, evaluation.samples
    if test is None:
        return None
    order, failed = pick_rows(s, rows)
    if len(order) == 0:
        return None
    graph, gt_graph = load_graph(evaluation.bundle / "graph.npz"), load_graph(evaluation.gt_graph)
    model = OnnxBundle(evaluation.bundle)
    kappa = model.infer(test.images[order])["kappa"]
    fig, axes = plt.subplots(len(order), 5, figsize=(10, 2.1 * len(order)), squeeze=False)
    for r, (j, bad) in enumerate(zip(order, failed, strict=True)):
        c = int(s["predicted"][j])
        pred = reconstruct(graph, c, kappa[r], model.blend_gain, model.shrink(c), model.dp_bounds)
        truth = reconstruct(gt_graph, int(test.index[j]), test.kappa[j])
        view = View(*(float(v) for v in test.view[j]))
        panels = [test.images[j]] + [
            preprocess(MeshRenderer(trimesh.Trimesh(v, f, process=False), supersample=2).render(view))
            for v, f in ((pred.template, pred.faces), (pred.ffd, pred.faces), (pred.final, pred.faces),
                         (truth.final, truth.faces))]
        for c, (ax, image) in enumerate(zip(axes[r], panels, strict=True)):
            ax.imshow(image, cmap="gray", vmin=0, vmax=255)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(("(a) input", "(b) selected", "(c) FFD", "(d) final", "(e) ground truth")[c])
        colour = "tab:red" if bad else "tab:blue"
        axes[r][0].set_ylabel(f"#{int(test.sample_id[j])}\nc={int(s['predicted'][j])} (true {int(test.index[j])})",
                              color=colour, fontsize=8)
        axes[r][3].set_xlabel(f"dist {s['dist3d_full'][j]:.3f}  IoU {s['iou_full'][j]:.2f}", color=colour, fontsize=8)
        for ax in axes[r]:
            for spine in ax.spines.values():
                spine.set_edgecolor(colour)
                spine.set_linewidth(2 if bad else 0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _shrink_section(manifest: dict[str, Any]) -> list[str]:
    shrink = manifest.get("shrink") or {}
    gains, cal = shrink.get("node_gains"), shrink.get("calibration")
    if gains is None:
        return []
    text = ["## Node shrink gains", "",
            "Beyond the paper (`service.geometry.blend`): before the reconstruction, kappa moves towards the selected "
            "node's bare kappa (dP 0, alpha one-hot) by that node's gain s_c (1: the regressed kappa, 0: the template "
            "itself). Both the template + FFD and the full method above start from the shrunk kappa."]
    if cal:
        dp = cal.get("dp_mse", {})
        text[-1] += (f" Export fitted s_c by least squares on dP over {cal.get('samples')} fresh samples (ids from "
                     f"{cal.get('first_id')}, outside both splits; index accuracy on them "
                     f"{100 * cal.get('accuracy', float('nan')):.1f} %), on the draws of node c classified as c; a "
                     f"node with fewer than {cal.get('min_samples')} keeps 1. dP MSE on those draws: "
                     f"{dp.get('regressed', float('nan')):.3g} as regressed, {dp.get('shrunk', float('nan')):.3g} "
                     "shrunk. Table 1's Params MSE is that of the regressed kappa (the regressor's own error).")
    text += ["", "| c | " + " | ".join(str(c) for c in range(len(gains))) + " |",
             "|---|" + "---|" * len(gains), "| s_c | " + " | ".join(f"{g:.2f}" for g in gains) + " |", ""]
    return text


def _blend_section(manifest: dict[str, Any]) -> list[str]:
    blend = manifest.get("blend") or {}
    cal = blend.get("calibration")
    if not cal:
        return [f"Blend gain {blend.get('gain', 1.0):g} (`service.geometry.blend`; 1 is the paper's blend), set at "
                "export, not picked.", ""]
    head = " | ".join(f"{g:g}" for g in cal["gains"])
    row = " | ".join(f"**{d:.5f}**" if g == blend["gain"] else f"{d:.5f}" for g, d in zip(cal["gains"], cal["dist3d"],
                                                                                          strict=True))
    return ["## Blend gain", "",
            f"The final mesh blends the neighbours' correspondences with gain g (`service.geometry.blend`: 0 is the "
            f"FFD alone, 1 the paper's blend). Export picked **g = {blend['gain']:g}**: the lowest mean dist_3D over "
            f"{cal['samples']} fresh samples drawn like the data set's, outside both of its splits (ids from "
            f"{cal['first_id']}; index accuracy on them {100 * cal.get('accuracy', float('nan')):.1f} %).", "",
            f"| g | {head} |", "|---|" + "---|" * len(cal["gains"]), f"| dist_3D | {row} |", ""]


def calibration_section(manifest: dict[str, Any]) -> list[str]:
    """"## Confidence and the prior": the softmax temperature with ECE and NLL before and after, and
    the full method with and without the projection onto the prior (``training.learn.calibration``)."""
    cal = manifest.get("calibration") or {}
    if "ece" not in cal:
        return []
    pr = cal.get("projection") or {}
    text = ["## Confidence and the prior", "",
            f"The service's `template_confidence` is softmax(logits / T) with **T = {cal['temperature']:.3f}**, "
            f"fitted by NLL on {cal['samples'] - cal['held_out']} fresh samples drawn like the data set's (ids from "
            f"{cal['first_id']}, outside both splits) and checked on {cal['held_out']} more (index accuracy on them "
            f"{100 * cal['accuracy']:.1f} %; the temperature changes no arg max). Expected calibration error "
            f"({cal['bins']} bins) and NLL on those:", "",
            "| | before (T = 1) | after |", "|---|---|---|",
            f"| ECE | {cal['ece']['before']:.4f} | {cal['ece']['after']:.4f} |",
            f"| NLL | {cal['nll']['before']:.4f} | {cal['nll']['after']:.4f} |", ""]
    if pr:
        text += [f"The full method on {pr['samples']} of the same draws, without and with kappa projected onto the "
                 "prior (`service.geometry.blend.project_kappa`: dP clipped to the sampler's range, alpha on the "
                 "simplex over the node and its neighbours), which the service, `image2mesh evaluate` and the "
                 "figures apply:", "", "| | dist_3D | IoU |", "|---|---|---|",
                 f"| without | {pr['without']['dist3d']:.5f} | {pr['without']['iou']:.4f} |",
                 f"| with | {pr['with']['dist3d']:.5f} | {pr['with']['iou']:.4f} |", ""]
    return text


def _size_section(manifest: dict[str, Any]) -> list[str]:
    opts = manifest.get("size_options", {})
    if not opts.get("reference_metrics"):
        return ["No size options: the heads are float32 and the graph as built.", ""]
    ref, changes = opts["reference_metrics"], opts["relative_change"]
    kind = opts.get("quantize_kind", "dynamic int8 (MatMul/Gemm)")  # bundles before int8 weights: dynamic
    which = ", ".join(opts.get("quantized_heads", ["classifier", "regressor"]))
    heads = f"Heads quantised ({kind}): {which}" if opts.get("quantize") else "Heads quantised: no"
    lines = [f"{heads}; graph arrays "
             f"in float16: {'yes' if opts.get('graph_float16') else 'no'}. The unchanged export was evaluated on the "
             f"same samples first. **All metrics within {100 * opts['tolerance']:.0f} % of it: "
             f"{'yes' if opts['within_tolerance'] else 'NO'}.**", "",
             "| metric | unchanged | shipped | change | relative change |", "|---|---|---|---|---|"]
    shipped = manifest.get("metrics", {})
    for name, change in changes.items():
        def get(m: dict, key: str = name) -> Any:
            for part in key.split("."):
                m = m.get(part, {}) if isinstance(m, dict) else {}
            return m
        lines.append(f"| {name} | {get(ref):.5g} | {get(shipped):.5g} | {get(shipped) - get(ref):+.3g} | "
                     f"{100 * change:.2f} % |")
    return [*lines, ""]


def _options(manifest: dict[str, Any]) -> str:
    cfg = manifest.get("training", {}).get("config", {})
    opts = manifest.get("size_options", {})
    parts = [f"{cfg.get('preset')}", f"epochs {cfg.get('cae_epochs')}/{cfg.get('classifier_epochs')}/"
             f"{cfg.get('regressor_epochs')}", f"loss {cfg.get('classifier_loss')}"]
    setup = manifest.get("training", {}).get("setup", "final")
    if cfg.get("finetune_epochs"):
        parts.append("paper setup (before the joint stage)" if setup == "paper"
                     else f"joint fine-tuning {cfg['finetune_epochs']} epochs")
    if photo := manifest.get("training", {}).get("data_photo"):
        parts.append(f"photo-like data {photo:g}")
    channels = cfg.get("encoder_channels")
    if channels and list(channels) != [8, 16, 32]:
        parts.append("encoder " + "/".join(str(c) for c in channels))
    gain = (manifest.get("blend") or {}).get("gain", 1.0)
    if gain != 1.0:
        parts.append(f"blend gain {gain:g}")
    if (manifest.get("inference") or {}).get("mirror"):
        parts.append("mirror averaging")
    parts += [name for name, on in (("latent-norm", cfg.get("latent_norm")), ("target-norm", cfg.get("target_norm")),
                                    ("mirror augmentation", cfg.get("mirror_augment")),
                                    ("clean-render CAE targets", cfg.get("cae_target") == "clean"
                                     and _photo_like(manifest)),
                                    ("int8 heads", opts.get("quantize")), ("float16 graph", opts.get("graph_float16")))
              if on]
    return ", ".join(parts)


def _photo_like(manifest: dict[str, Any]) -> bool:
    """Whether the bundle's training set had photo-like or cluttered samples (it recorded the fractions)."""
    training = manifest.get("training", {})
    return bool(training.get("data_photo") or training.get("data_backgrounds"))


def compared_metrics(evaluation: Evaluation, other: Path) -> tuple[dict[str, Any], dict[str, Any], bool]:
    """(manifest, metrics, on the same splits) of another bundle beside ``evaluation``: its own
    evaluation when that was made on the same data set, splits and settings, else the bundle
    evaluated again on this evaluation's splits (its manifest's metrics where it cannot be: a
    graph of another size)."""
    manifest = json.loads((Path(other) / "manifest.json").read_text())
    metrics = manifest.get("metrics", {})
    recorded = manifest.get("training", {}).get("data_path")
    same = (recorded is not None and Path(recorded).resolve() == evaluation.data_dir.resolve()
            and metrics.get("split", "test") == evaluation.split
            and set(metrics.get("splits", {})) == set(evaluation.others)
            and (metrics.get("n_geometry"), metrics.get("n_points")) == (evaluation.metrics["n_geometry"],
                                                                         evaluation.metrics["n_points"]))
    if same:
        return manifest, metrics, True
    try:
        again = evaluate_splits(other, evaluation.data_dir, gt_graph=evaluation.gt_graph, settings=evaluation.settings,
                                progress=False)
    except EvaluationError:
        return manifest, metrics, False
    return manifest, again.metrics, True


def compare_section(evaluation: Evaluation, others: list[Path]) -> list[str]:
    """A table of this bundle's metrics beside other bundles' on the same splits (``compared_metrics``):
    the way to compare options beyond the paper with the paper's own setup, and new bundles with old."""
    lines = ["| bundle | options | split | Acc (%) | Prec (%) | Rec (%) | Params MSE | dist_3D | IoU "
             "| IoU template / +FFD |", "|---|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for manifest, metrics, same in [(evaluation.manifest, evaluation.metrics, True)] + [
            compared_metrics(evaluation, o) for o in others]:
        for split, m in [(metrics.get("split", "test"), metrics), *metrics.get("splits", {}).items()]:
            b = m.get("baselines", {})
            lines.append(f"| {manifest.get('version')} | {_options(manifest)} | {SPLIT_NAMES.get(split, split)} | "
                         f"{100 * m['accuracy']:.2f} | {100 * m['precision']:.2f} | {100 * m['recall']:.2f} | "
                         f"{m['kappa_mse']:.4f} | {m['dist3d']:.4f} | {m['iou']:.3f} | {b['template']['iou']:.3f} / "
                         f"{b['template_ffd']['iou']:.3f} |")
        if not same:
            notes.append(f"- {manifest.get('version')}: its own evaluation, on another data set; not strictly "
                         "comparable.")
    return lines + [""] + notes + ([""] if notes else [])


def _finetune_note(cfg: dict[str, Any], log: dict[str, Any], setup: str) -> str:
    if not cfg.get("finetune_epochs"):
        return ""
    if setup == "paper":
        return "; these are the weights before the joint fine-tuning stage, the paper's own setup"
    minutes = _minutes(log, "finetune")
    return (f"; then {cfg['finetune_epochs']} epochs of joint fine-tuning (beyond the paper: encoder, decoder and "
            f"both heads on reconstruction + classifier + {cfg.get('finetune_weights', [1, 1, 10])[2]:g} x regressor "
            f"losses{'' if minutes is None else f', {minutes:.1f} min'}), not in the times above")


SPLIT_NAMES = {"test": "test", "clean": "clean", "photo": "photo-like"}
FIGURE_CLEAN = "figure-clean.png"


def _split_label(evaluation: Evaluation) -> str:
    return f", {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split" if evaluation.others else ""


def splits_section(evaluation: Evaluation) -> list[str]:
    """The bundle on each evaluation split side by side ([] for a set with its test split alone)."""
    if not evaluation.others:
        return []
    lines = ["## The test splits", "",
             f"The first {evaluation.metrics['n_test']} test samples, drawn again with the same shapes and viewpoints: "
             "`clean` as the paper's test images (grey Lambert, headlight, white background), `photo-like` with "
             "colour, texture, lights, shadows, camera, background, occluders and sensor at random "
             "(`training.data.photo`), then cut out by the service's own GrabCut in colour and preprocessed as a "
             "request is.", "",
             "| split | Acc (%) | Prec (%) | Rec (%) | Params MSE | dist_3D | IoU | IoU template / +FFD "
             "| cut-outs lost |", "|---|---|---|---|---|---|---|---|---|"]
    for ev in (evaluation, *evaluation.others.values()):
        m, b = ev.metrics, ev.metrics["baselines"]
        lost = "-" if ev.test is None else f"{100 * np.mean(ev.test.background == 4):.1f} %"
        lines.append(f"| {SPLIT_NAMES.get(ev.split, ev.split)} | {100 * m['accuracy']:.2f} | "
                     f"{100 * m['precision']:.2f} | {100 * m['recall']:.2f} | {m['kappa_mse']:.4f} | "
                     f"{m['dist3d']:.4f} | {m['iou']:.3f} | {b['template']['iou']:.3f} / "
                     f"{b['template_ffd']['iou']:.3f} | {lost} |")
    return lines + ["", "Cut-outs lost: photo-like images whose GrabCut mask overlaps the object's visible pixels by "
                    "less than half (IoU). They are evaluated as the service would serve them, lost cut-out and "
                    "all: these figures are the whole path's, background removal included.", ""]


def _render_size(evaluation: Evaluation) -> str:
    """", rendered at W x H" from the data set's manifest ("" where it is not at hand)."""
    render = (evaluation.test.manifest if evaluation.test is not None else {}).get("render") or {}
    if not render.get("width") or not render.get("height"):
        return ""
    return f" rendered at {render['width']} x {render['height']}"


def report_markdown(evaluation: Evaluation, curves: Path | None, figure: Path | None,
                    compare: list[Path] | None = None) -> str:
    """The text of report.md (``compare``: other bundles whose metrics to show beside these)."""
    m, man = evaluation.metrics, evaluation.manifest
    category, version = man.get("category", "?"), man.get("version", "?")
    log = _training(evaluation.bundle).get("log", {})
    tr = man.get("training", {})
    cfg = tr.get("config", {})
    ours = (m["cae_mse"], _minutes(log, "cae"), 100 * m["accuracy"], 100 * m["precision"], 100 * m["recall"],
            _minutes(log, "classifier"), m["kappa_mse"], _minutes(log, "regressor"), m["dist3d"], m["iou"])
    lines = [f"# Image2Mesh evaluation: {category}, bundle {version}", "",
             f"Bundle `{evaluation.bundle}`; preset `{tr.get('preset')}`, seed {tr.get('seed')}; data set "
             f"`{evaluation.data_dir}`: {tr.get('data_size')} samples{_render_size(evaluation)}, {m['n_test']} in "
             f"the {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split, "
             f"K = {man.get('graph', {}).get('nodes')} nodes. Evaluated through onnxruntime and "
             "`service.geometry.reconstruct` (the service's path); meshes measured on "
             f"{m['n_geometry']} of the {m['n_test']} samples of each split.", "",
             "## Table 1", "", _HEADER, _row(f"**{category} (ours{_split_label(evaluation)})**", ours)]
    for name, other in evaluation.others.items():
        o = other.metrics
        lines.append(_row(f"{category} (ours, {SPLIT_NAMES.get(name, name)} split)",
                          (o.get("cae_mse"), None, 100 * o["accuracy"], 100 * o["precision"], 100 * o["recall"], None,
                           o["kappa_mse"], None, o["dist3d"], o["iou"])))
    if category in PAPER_TABLE1:
        lines.append(_row(f"{category} (paper)", PAPER_TABLE1[category]))
    lines += [_row("mean of 8 (paper)", PAPER_TABLE1["mean"]), "",
              f"- CAE MSE: {m['cae_mse_source']}, the reconstruction of the test images on the network's [-1, 1] "
              "scale. Params MSE: all 96 + K values of kappa "
              f"(dP alone {m['dp_mse']:.5f}, alpha alone {m['alpha_mse']:.5f}).",
              f"- dist_3D (DESIGN section 6): mean distance of {m['n_points']:,} points on each surface to the other "
              "surface, both directions added, in the ground truth's canonical frame (bounding-box diagonal 1). "
              "The paper's dist_3D is normalised differently (anchor-based, squared vertex distances): its "
              "numbers are context, not a bar. IoU: solids on one 32^3 grid over [-0.5, 0.5]^3.",
              "- Times: wall clock of this run on CPU (paper: a Tesla M40 GPU) and "
              f"{cfg.get('cae_epochs')} / {cfg.get('classifier_epochs')} / {cfg.get('regressor_epochs')} epochs "
              "(paper: 100 / 1000 / 1000)" + _finetune_note(cfg, log, tr.get("setup", "final")) + ".", "",
              *splits_section(evaluation),
              "## Reconstruction against the baselines", "",
              "| method | dist_3D mean | dist_3D median | IoU mean | IoU median |", "|---|---|---|---|---|"]
    shrunk = ", node shrink gains" if (man.get("shrink") or {}).get("node_gains") is not None else ""
    names = {"template": "template only (node c undeformed)", "template_ffd": f"template + FFD (alpha one-hot{shrunk})",
             "full": f"**full method** (FFD + blend, gain {m.get('blend_gain', 1.0):g}{shrunk})"}
    for method in METHODS:
        mean = m["baselines"][method] if method != "full" else {"dist3d": m["dist3d"], "iou": m["iou"]}
        med = m["median"][method]
        lines.append(f"| {names[method]} | {mean['dist3d']:.4f} | {med['dist3d']:.4f} | {mean['iou']:.3f} | "
                     f"{med['iou']:.3f} |")
    beats = m["full_beats_baselines"]
    lines += ["", f"Full method better than both baselines on dist_3D: **{'yes' if beats['dist3d'] else 'no'}**, "
              f"on IoU: **{'yes' if beats['iou'] else 'no'}**. Index accuracy {100 * m['accuracy']:.2f} %.", "",
              *_shrink_section(man), *_blend_section(man), *calibration_section(man), "## Size options", "",
              *_size_section(man)]
    if compare:
        lines += ["## Options compared", "", "Each bundle on the same splits of the same data set (evaluated "
                  "again where its own evaluation was made on others) when the notes below say nothing.", "",
                  *compare_section(evaluation, compare)]
    lines += ["## Bundle files", "", "| file | size |", "|---|---|"]
    for name in sorted(man.get("files", {})):
        p = evaluation.bundle / name
        if p.is_file():
            lines.append(f"| {name} | {p.stat().st_size / 2**20:.2f} MiB |")
    if curves:
        lines += ["", "## Training curves", "", f"![training curves]({curves.name})"]
    if figure:
        drawn = _figure_evaluation(evaluation)
        lines += ["", "## Qualitative results (like the paper's Figure 3)", "",
                  f"Test samples of the {SPLIT_NAMES.get(drawn.split, drawn.split)} split. Columns: (a) input "
                  "image, (b) the selected node, (c) with the FFD, (d) the final blend, (e) the "
                  "ground truth, rendered from the input's viewpoint. Blue rows: successes spread over the range of "
                  "dist_3D; red rows: failures (the worst misclassified samples, else the worst reconstructions).",
                  "", f"![qualitative results]({figure.name})"]
        if drawn is not evaluation and (evaluation.bundle / "manifest.json").exists():
            lines += ["", f"The same on the {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split: "
                      f"[{FIGURE_CLEAN}]({FIGURE_CLEAN})."]
    lines += ["", "## Setup", "", "| setting | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in cfg.items()]
    if sampler := tr.get("data_sampler"):
        lines.append(f"| data sampler | {sampler.get('kind')}, label margin {sampler.get('label_margin')} |")
    lines += [f"| software | {', '.join(f'{k} {v}' for k, v in man.get('software', {}).items())} |", ""]
    return "\n".join(lines)


def _per_sample_csv(evaluation: Evaluation, path: Path) -> Path:
    """The measured samples of one evaluation, one row each."""
    s = evaluation.samples
    columns = ["sample_id", "index", "predicted", *[f"{k}_{m}" for k in ("dist3d", "iou") for m in METHODS]]
    rows = [",".join(columns)] + [",".join(str(s[c][j]) if c in ("sample_id", "index", "predicted")
                                           else f"{s[c][j]:.6f}" for c in columns)
                                  for j in range(len(s["sample_id"])) if s["measured"][j]]
    path.write_text("\n".join(rows) + "\n")
    return path


def _figure_evaluation(evaluation: Evaluation) -> Evaluation:
    """The evaluation the report's figure is drawn from: the photo-like split's where there is one."""
    return evaluation.others.get("photo", evaluation)


def write_report(evaluation: Evaluation, out: Path, *, figure_rows: int = 6,
                 compare: list[Path] | None = None) -> dict[str, Path]:
    """metrics.json, per_sample.csv, report.md, curves.png and figure.png in ``out``; ``compare``:
    other bundles whose metrics the report shows beside these."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"metrics": write_json(out / "metrics.json", evaluation.metrics)}
    paths["per_sample"] = _per_sample_csv(evaluation, out / "per_sample.csv")
    for name, other in evaluation.others.items():
        paths[f"per_sample_{name}"] = _per_sample_csv(other, out / f"per_sample-{name}.csv")
    curves = plot_curves(_training(evaluation.bundle).get("log", {}), out / "curves.png")
    drawn = _figure_evaluation(evaluation)
    figure = plot_figure(drawn, out / "figure.png", figure_rows)
    if drawn is not evaluation and (clean := plot_figure(evaluation, out / FIGURE_CLEAN, figure_rows)):
        paths["figure_clean"] = clean
    paths |= {k: v for k, v in (("curves", curves), ("figure", figure)) if v is not None}
    paths["report"] = out / "report.md"
    paths["report"].write_text(report_markdown(evaluation, curves, figure, compare))
    return paths
