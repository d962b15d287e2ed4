"""Export a finished run as a bundle (DESIGN section 3): ``ROOT/<category>/<version>/``.

Files (each listed in ``manifest.json`` with its sha256):

=====================  ==========================================================================
``encoder.onnx``       ``image`` float32 [N, 1, 220, 220] -> ``latent`` float32 [N, 2048]
``classifier.onnx``    ``latent`` float32 [N, 2048] -> ``logits`` float32 [N, K]
``regressor.onnx``     ``latent`` float32 [N, 2048] -> ``kappa`` float32 [N, 96 + K]
``decoder.onnx``       ``latent`` float32 [N, 2048] -> ``reconstruction`` float32 [N, 1, 220, 220]
                       (not needed to serve; the evaluation's CAE MSE runs through it)
``graph.npz``          the category graph the data set was made from (``service.geometry.graph``)
``training.json``      the run's config.json and log.json (losses per epoch), for the report
=====================  ==========================================================================

N is a dynamic axis. The ONNX files come from the legacy TorchScript exporter
(``dynamo=False``, opset 17), which needs only ``onnx``. Everything is written into a hidden
staging folder beside the target, evaluated there through onnxruntime (``training.evaluation.evaluate``,
the service's path) so the manifest carries the evaluation's metrics, then renamed into place:
a bundle folder is either complete or absent, and an existing version is never overwritten.

Size options: ``quantize`` stores the heads' Gemm/MatMul weights as int8, one scale per output
channel, dequantised in the graph (``int8_weights``; about a quarter of the size), both heads or
only those of ``quantized_heads``;
``graph_float16`` stores the graph's vertex, correspondence and displacement arrays as float16.
With either, the unchanged export is evaluated first and ``manifest.size_options`` records both
sets of metrics, their relative changes and whether all stay within 1 %.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from service.bundle import DEFAULT_NOVELTY_WARNING
from service.bundle.digest import sha256_file
from service.errors import Image2MeshError
from service.geometry.blend import DEFAULT_DP_SCALE, prior_dp_bounds
from service.geometry.graph import load_graph
from training.files import portable_path, write_json
from training.learn.train import STAGES, load_weights, software_versions

FORMAT_VERSION = 1
ONNX_OPSET = 17
ONNX_FILES = ("encoder.onnx", "classifier.onnx", "regressor.onnx", "decoder.onnx")
#: graph arrays stored as float16 by ``graph_float16``
FLOAT16_ARRAYS = ("vertices", "correspondences", "pairwise_dp")
#: metrics compared by the size options' 1 % rule
COMPARED = ("accuracy", "precision", "recall", "cae_mse", "kappa_mse", "dist3d", "iou")
TOLERANCE = 0.01


class ExportError(Image2MeshError):
    """A run that cannot be exported, or a bundle folder that already exists."""


def default_version() -> str:
    """A version label from the UTC time, e.g. ``2026.12.14-093015``."""
    return time.strftime("%Y.%m.%d-%H%M%S", time.gmtime())


def export_onnx(module: torch.nn.Module, example: torch.Tensor, path: Path, input_name: str,
                output_name: str) -> Path:
    """Export ``module`` (eval mode) to ``path`` with a dynamic batch axis on its input and output."""
    module.eval()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation notice
        torch.onnx.export(module, (example,), str(path), dynamo=False, opset_version=ONNX_OPSET,
                          input_names=[input_name], output_names=[output_name],
                          dynamic_axes={input_name: {0: "N"}, output_name: {0: "N"}})
    return path


def write_onnx_files(models: dict[str, torch.nn.Module], folder: Path) -> list[Path]:
    """encoder / classifier / regressor / decoder .onnx of trained models in ``folder``."""
    image = torch.zeros((2, 1, 220, 220))
    latent = torch.zeros((2, 2048))
    cae = models["cae"]
    return [export_onnx(cae.encoder, image, folder / "encoder.onnx", "image", "latent"),
            export_onnx(models["classifier"], latent, folder / "classifier.onnx", "latent", "logits"),
            export_onnx(models["regressor"], latent, folder / "regressor.onnx", "latent", "kappa"),
            export_onnx(cae.decoder, latent, folder / "decoder.onnx", "latent", "reconstruction")]


#: what ``quantize`` does, as the manifest's ``size_options.quantize_kind`` records it
QUANTIZE_KIND = "int8 weights per output channel (DequantizeLinear), float32 arithmetic"


def int8_weights(model: Any) -> Any:
    """The ONNX model with every Gemm/MatMul weight initializer stored as int8.

    Each weight W becomes ``DequantizeLinear(W_int8, scale, 0, axis)`` with one symmetric scale
    per output channel (``max |W| / 127``), so the file is about a quarter of the size while the
    arithmetic stays float32: only the weights are rounded, not the activations. Standard ONNX
    (opset 13+), so any runtime reads it. Measured on the car bundle's heads over 512 latents
    drawn from their own input statistics, against float32: the classifier's argmax agreed on
    99.0 % (onnxruntime's dynamic int8, which also rounds the activations: 98.4 %); the
    regressor's dP error was 0.8 % of dP's spread (dynamic: 1.5 %) and alpha's 1.9 % (2.4 %).
    onnxruntime's weight-only quantiser (``MatMulNBitsQuantizer``) handles MatMul but not the
    Gemm that torch's Linear exports to, and writes a contrib op that only onnxruntime runs.
    """
    import onnx
    from onnx import helper, numpy_helper

    graph = model.graph
    inits = {i.name: i for i in graph.initializer}
    dequantize = []
    for node in graph.node:
        if node.op_type not in ("Gemm", "MatMul") or len(node.input) < 2 or node.input[1] not in inits:
            continue
        attrs = {a.name: helper.get_attribute_value(a) for a in node.attribute}
        name = node.input[1]
        W = numpy_helper.to_array(inits[name]).astype(np.float32)
        if W.ndim != 2:
            continue
        axis = 0 if node.op_type == "Gemm" and attrs.get("transB", 0) else 1  # the output channels
        scale = np.abs(W).max(axis=1 - axis) / 127.0
        scale[scale == 0] = 1.0
        q = np.clip(np.rint(W / np.expand_dims(scale, 1 - axis)), -127, 127).astype(np.int8)
        graph.initializer.remove(inits.pop(name))
        graph.initializer.extend([numpy_helper.from_array(q, f"{name}_int8"),
                                  numpy_helper.from_array(scale.astype(np.float32), f"{name}_scale"),
                                  numpy_helper.from_array(np.zeros(len(scale), np.int8), f"{name}_zero_point")])
        dequantize.append(helper.make_node("DequantizeLinear", [f"{name}_int8", f"{name}_scale", f"{name}_zero_point"],
                                           [name], name=f"{name}_dequantize", axis=axis))
    nodes = dequantize + list(graph.node)
    del graph.node[:]
    graph.node.extend(nodes)
    onnx.checker.check_model(model)
    return model


#: the heads that ``quantize`` may store as int8
HEADS = ("classifier", "regressor")


def quantize_heads(folder: Path, heads: tuple[str, ...] = HEADS) -> None:
    """Replace the ``heads`` (classifier.onnx, regressor.onnx) in ``folder`` by their ``int8_weights`` form."""
    import onnx

    for name in (f"{h}.onnx" for h in heads):
        src = folder / name
        tmp = folder / f".{name}.int8"
        onnx.save(int8_weights(onnx.load(src)), tmp)
        tmp.replace(src)


def graph_to_float16(src: Path, dst: Path) -> None:
    """Copy graph.npz with ``FLOAT16_ARRAYS`` stored as float16 (the loader reads them as float64)."""
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: (z[k].astype(np.float16) if k in FLOAT16_ARRAYS else z[k]) for k in z.files}
    with open(dst, "wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]


def _manifest(*, category: str, version: str, K: int, files: dict[str, str], metrics: dict[str, Any],
              config: dict[str, Any], log: dict[str, Any], options: dict[str, Any], setup: str = "final",
              source: dict[str, Any] | None = None, blend: dict[str, Any] | None = None,
              mirror: bool = False, shrink: dict[str, Any] | None = None,
              prior: dict[str, Any] | None = None, calibration: dict[str, Any] | None = None) -> dict[str, Any]:
    data = config["data"]
    novelty = novelty_section(config, metrics)
    stages = log.get("stages", {})
    return {
        "format_version": FORMAT_VERSION, "category": category, "version": version,
        "created_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "input": {"height": 220, "width": 220, "channels": 1, "dtype": "float32", "layout": "NCHW",
                  "normalisation": {"preprocess": "service.imaging.preprocess.preprocess",
                                    "to_input": "service.imaging.preprocess.to_network_input",
                                    "formula": "x / 127.5 - 1", "range": [-1.0, 1.0]}},
        "graph": {"nodes": K, "ffd_grid": [4, 4, 4], "symmetric": True, "file": "graph.npz",
                  "source_sha256": data["graph_sha256"], "float16": bool(options.get("graph_float16"))},
        "signatures": {
            "encoder.onnx": {"inputs": {"image": ["N", 1, 220, 220]}, "outputs": {"latent": ["N", 2048]}},
            "classifier.onnx": {"inputs": {"latent": ["N", 2048]}, "outputs": {"logits": ["N", K]}},
            "regressor.onnx": {"inputs": {"latent": ["N", 2048]}, "outputs": {"kappa": ["N", 96 + K]}},
            "decoder.onnx": {"inputs": {"latent": ["N", 2048]}, "outputs": {"reconstruction": ["N", 1, 220, 220]}},
        },
        "files": files,
        "metrics": metrics,
        "training": {"preset": config["train"]["preset"], "seed": config["train"]["seed"],
                     "data_size": data["count"], "train_size": data["train"], "test_size": data["test"],
                     "data_path": data["path"], "data_sampler": data.get("sampler"), "config": config["train"],
                     **{f"data_{k}": data[k] for k in ("photo", "backgrounds") if data.get(k)},
                     "setup": setup,
                     "seconds": {s: stages.get(s, {}).get("seconds") for s in STAGES},
                     "source": source or {"kind": "run"}},
        "software": config.get("software", {}) | software_versions(),
        "size_options": options,
        "blend": blend or {"gain": 1.0, "calibration": None},
        "inference": {"mirror": bool(mirror)},
        "shrink": shrink or {"node_gains": None, "calibration": None},
        "prior": prior or {},
        "calibration": calibration or {"temperature": 1.0},
        **({"novelty": novelty} if novelty else {}),
    }


def novelty_section(config: dict[str, Any], metrics: dict[str, Any]) -> dict[str, Any] | None:
    """``manifest.novelty`` (``service.inference.novelty``) from the evaluation's references: the
    silhouette kind where the autoencoder was trained to draw clean renders of photo-like or
    cluttered pictures (its pixels differ from such an input's by design); None (the pixels kind
    over ``cae_mse``, the default) otherwise, or before the evaluation."""
    data = config["data"]
    clean = config["train"].get("cae_target") == "clean" and (data.get("photo") or data.get("backgrounds"))
    reference = metrics.get("novelty", {}).get("silhouette", {}).get("mean")
    if not clean or not reference:
        return None
    return {"kind": "silhouette", "reference": reference, "warning": DEFAULT_NOVELTY_WARNING,
            "score_p99": metrics["novelty"]["silhouette"]["score_p99"]}


def calibrate_confidence(staging: Path, data_dir: Path, graph_path: Path, samples: int) -> dict[str, Any]:
    """``manifest.calibration``: the softmax temperature on fresh samples (``training.learn.calibration``)."""
    from training.data.write import settings_from_manifest
    from training.learn.calibration import calibrate_bundle

    settings = settings_from_manifest(json.loads((Path(data_dir) / "manifest.json").read_text()))
    return calibrate_bundle(staging, settings, load_graph(graph_path), samples=samples)


def prior_section(graph_path: Path, sampler: dict[str, Any] | None) -> dict[str, Any]:
    """``manifest.prior``: the dP bounds the data set's sampler drew within (the graph's pairwise
    dP range times its ``dp_scale``), which the service projects kappa onto."""
    scale = float((sampler or {}).get("dp_scale", DEFAULT_DP_SCALE))
    low, high = prior_dp_bounds(load_graph(graph_path).pairwise_dp, scale)
    return {"dp_low": [round(float(v), 7) for v in low], "dp_high": [round(float(v), 7) for v in high],
            "dp_scale": scale}


def _relative_changes(reference: dict[str, Any], shipped: dict[str, Any]) -> dict[str, float]:
    out = {}
    pairs = [(k, reference.get(k), shipped.get(k)) for k in COMPARED]
    for b in ("template", "template_ffd"):
        for k in ("dist3d", "iou"):
            pairs.append((f"baselines.{b}.{k}", reference["baselines"][b][k], shipped["baselines"][b][k]))
    for name, r, s in pairs:
        if isinstance(r, (int, float)) and isinstance(s, (int, float)):
            out[name] = abs(s - r) / abs(r) if r else abs(s - r)
    return out


def portable_config(config: dict[str, Any]) -> dict[str, Any]:
    """A run's config.json with its data set and graph paths made relative to the working
    directory where they lie below it (``training.files.portable_path``), for the bundle."""
    out = json.loads(json.dumps(config))
    if out.get("data", {}).get("path"):
        out["data"]["path"] = portable_path(out["data"]["path"])
    if out.get("graph"):
        out["graph"] = portable_path(out["graph"])
    return out


class _Source(NamedTuple):
    """What a bundle is made from (``_source``)."""

    write: Callable[[Path], Any]  # writes the four ONNX files into a folder
    config: dict[str, Any]
    log: dict[str, Any]
    setup: str
    graph: Path | None  # the recorded graph.npz
    origin: dict[str, Any]  # the manifest's training.source


def _source(source: Path, setup: str) -> _Source:
    """A run folder (its weights) or an unchanged earlier bundle (its ONNX files)."""
    source = Path(source)
    manifest_path = source / "manifest.json"
    if manifest_path.is_file() and not (source / "weights.pt").exists():
        manifest = json.loads(manifest_path.read_text())
        opts = manifest.get("size_options") or {}
        if opts.get("quantize") or opts.get("graph_float16"):
            raise ExportError(f"{source}: a bundle with size options cannot be exported again (its float32 "
                              f"weights or float64 graph are gone); export from the run or an unchanged bundle")
        missing = [n for n in (*ONNX_FILES, "graph.npz", "training.json") if not (source / n).is_file()]
        if missing:
            raise ExportError(f"{source}: not a complete bundle, missing {', '.join(missing)}")
        recorded = json.loads((source / "training.json").read_text())

        def copy(folder: Path) -> None:
            for name in ONNX_FILES:
                shutil.copyfile(source / name, folder / name)

        origin = {"kind": "bundle", "category": manifest.get("category"), "version": manifest.get("version"),
                  "manifest_sha256": sha256_file(manifest_path)}
        return _Source(copy, portable_config(recorded["config"]), recorded["log"],
                       manifest.get("training", {}).get("setup", "final"), source / "graph.npz", origin)
    models, config = load_weights(source, setup)
    return _Source(lambda folder: write_onnx_files(models, folder), portable_config(config),
                   json.loads((source / "log.json").read_text()), setup,
                   Path(config["graph"]) if config.get("graph") else None, {"kind": "run"})


def export_bundle(source: Path, root: Path, *, data: Path | None = None, graph: Path | None = None,
                  version: str | None = None, quantize: bool = False, graph_float16: bool = False,
                  quantized_heads: tuple[str, ...] = HEADS,
                  settings: Any = None, progress: bool = True, setup: str = "final",
                  blend_gain: float | None = None, mirror: bool = True,
                  node_gains: bool = True) -> tuple[Path, Any]:
    """Export a run (or re-export a bundle) to ``root/<category>/<version>``; returns (bundle, Evaluation).

    source : a run folder of ``training.learn.train``, or a bundle exported without size options (its
    ONNX files are copied, then evaluated again with today's service code and optionally shrunk;
    its setup is kept). data : the data set to evaluate on (default: the recorded one); graph : the
    graph.npz the data set was made from (default: the recorded one, or the bundle's own; its
    sha256 must match the data set's). settings : ``training.evaluation.evaluate.EvalSettings``.
    setup : for a run, ``final`` (its last weights) or ``paper`` (the weights before its finetune
    stage, the paper's own setup, for the report to compare).
    blend_gain : the bundle's blend gain (``service.geometry.blend``); None picks it on fresh
    samples (``training.learn.blend_gain``), 1.0 is the paper's blend.
    mirror : whether the bundle averages each image's answers with its mirror image's
    (``service.inference.model``; False is the paper's single pass). node_gains : whether to fit
    per-node shrink gains on fresh samples (``training.learn.node_gains``; False keeps the regressed
    kappa, as the paper does). The node gains are fitted first, then the blend gain is picked with
    them, and the bundle evaluated the way it will be served.
    """
    from training.evaluation.evaluate import EvalSettings

    settings = settings or EvalSettings()
    if not quantized_heads or set(quantized_heads) - set(HEADS):
        raise ExportError(f"quantized heads must be some of {', '.join(HEADS)}, got {list(quantized_heads)}")
    if blend_gain is not None and not 0.0 <= blend_gain <= 1.0:
        raise ExportError(f"blend gain must be in [0, 1], got {blend_gain}")
    src = _source(source, setup)
    data_info = src.config["data"]
    data_dir = Path(data or data_info["path"])
    graph_path = Path(graph or src.graph or "")
    if not graph_path.is_file():
        raise ExportError(f"{source}: no graph.npz recorded or found ({graph_path}); pass --graph")
    if sha256_file(graph_path) != data_info["graph_sha256"]:
        raise ExportError(f"{graph_path} is not the graph the training data was made from (sha256 differs)")
    version = version or default_version()
    target = Path(root) / data_info["category"] / version
    if target.exists():
        raise ExportError(f"{target} already exists; a version never changes (choose another --version)")
    target.parent.mkdir(parents=True, exist_ok=True)
    options: dict[str, Any] = {"quantize": quantize, "graph_float16": graph_float16}
    if quantize:
        options |= {"quantize_kind": QUANTIZE_KIND, "quantized_heads": list(quantized_heads)}
    staged = _Staged(Path(tempfile.mkdtemp(prefix=f".{version}-", dir=target.parent)), src, version, mirror=mirror,
                     blend={"gain": 1.0 if blend_gain is None else float(blend_gain), "calibration": None},
                     prior=prior_section(graph_path, data_info.get("sampler")), options=options)
    try:
        staged.write_files(graph_path)
        _calibrate(staged, data_dir, graph_path, settings, node_gains=node_gains, pick_blend=blend_gain is None)
        evaluation = _evaluate(staged, data_dir, graph_path, settings, progress, quantize=quantize,
                               quantized_heads=quantized_heads, graph_float16=graph_float16)
        staged.finish(evaluation.metrics)
        staged.folder.rename(target)
    except BaseException:
        shutil.rmtree(staged.folder, ignore_errors=True)
        raise
    manifest = json.loads((target / "manifest.json").read_text())
    for ev in (evaluation, *evaluation.others.values()):  # they were made in the staging folder
        ev.bundle, ev.manifest = target, manifest
    return target, evaluation


@dataclass
class _Staged:
    """A bundle being made in a hidden staging folder: its manifest's sections as export fills them
    in, and ``finish`` to write the manifest with them (again after each step, so each calibration
    runs through the files and options written so far)."""

    folder: Path
    src: _Source
    version: str
    mirror: bool
    blend: dict[str, Any]
    prior: dict[str, Any]
    shrink: dict[str, Any] = field(default_factory=lambda: {"node_gains": None, "calibration": None})
    calibration: dict[str, Any] | None = None
    options: dict[str, Any] = field(default_factory=dict)

    def write_files(self, graph_path: Path) -> None:
        """The ONNX files, the graph, the run's config and log, and a first manifest."""
        self.src.write(self.folder)
        shutil.copyfile(graph_path, self.folder / "graph.npz")
        write_json(self.folder / "training.json", {"config": self.src.config, "log": self.src.log})
        self.finish({})

    def finish(self, metrics: dict[str, Any]) -> None:
        """Write ``manifest.json`` with every file's sha256 and the sections as they are now."""
        data = self.src.config["data"]
        files = {p.name: sha256_file(p) for p in sorted(self.folder.iterdir()) if p.name != "manifest.json"}
        write_json(self.folder / "manifest.json", _manifest(
            category=data["category"], version=self.version, K=int(data["nodes"]), files=files, metrics=metrics,
            config=self.src.config, log=self.src.log, options=self.options, setup=self.src.setup,
            source=self.src.origin, blend=self.blend, mirror=self.mirror, shrink=self.shrink, prior=self.prior,
            calibration=self.calibration))


def _calibrate(staged: _Staged, data_dir: Path, graph_path: Path, settings: Any, *, node_gains: bool,
               pick_blend: bool) -> None:
    """The calibrations on fresh samples, through the files written so far, in order: the node
    shrink gains, the blend gain (with them), the softmax temperature (with both)."""
    if node_gains:
        from training.learn.node_gains import calibrate as fit_node_gains

        staged.shrink = fit_node_gains(staged.folder, data_dir, graph_path, samples_per_node=settings.node_gain_draws)
        staged.finish({})
    if pick_blend:
        from training.learn.blend_gain import calibrate

        picked = calibrate(staged.folder, data_dir, graph_path, samples=settings.calibration_samples)
        staged.blend = {"gain": picked.pop("gain"), "calibration": picked}
        staged.finish({})
    staged.calibration = calibrate_confidence(staged.folder, data_dir, graph_path, settings.confidence_draws)
    staged.finish({})


def _evaluate(staged: _Staged, data_dir: Path, graph_path: Path, settings: Any, progress: bool, *, quantize: bool,
              quantized_heads: tuple[str, ...], graph_float16: bool) -> Any:
    """The evaluation of the staged bundle on every split; with size options, of the unchanged
    files first, then of the shrunk ones, their relative changes recorded in ``size_options``."""
    from training.evaluation.evaluate import evaluate_splits

    evaluation = evaluate_splits(staged.folder, data_dir, gt_graph=graph_path, settings=settings, progress=progress)
    if quantize or graph_float16:
        reference = evaluation.metrics
        if quantize:
            quantize_heads(staged.folder, quantized_heads)
        if graph_float16:
            graph_to_float16(graph_path, staged.folder / "graph.npz")
        staged.finish({})
        evaluation = evaluate_splits(staged.folder, data_dir, gt_graph=graph_path, settings=settings,
                                     progress=progress)
        changes = _relative_changes(reference, evaluation.metrics)
        staged.options |= {"reference_metrics": reference, "relative_change": changes, "tolerance": TOLERANCE,
                           "within_tolerance": all(v <= TOLERANCE for v in changes.values())}
    staged.options["eval_settings"] = asdict(settings)
    return evaluation
