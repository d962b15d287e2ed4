"""The photo path of a bundle (beyond the paper): a second encoder, ``photo_encoder.onnx``, that
learns photo-like pictures through the bundle's own heads, which stay frozen.

Why: the shipped networks learnt renders on white. Training the whole pipeline on a mix of those
and photo-like pictures helps on photos but costs clean accuracy (9 points on the car at a quarter
photo-like, ``docs/photo-training.md``), and distilling one encoder onto the clean latents
(``training.learn.distill``) cost more. Here the clean path is not touched at all: the service
already knows how each picture was cut out, and sends only those cut out from a background
(GrabCut, a box, the client's mask, an alpha channel; ``service.bundle.CLEAN_METHODS``) through
the photo encoder. Its clean-split figures are the bundle's by construction.

The student starts as the bundle's encoder, or that encoder widened so that it computes the same
function (``encoder_channels``, ``nets.cae.widen_encoder``). It is fitted on the photo-like training pictures of a
data set (``image2mesh data --photo F``, cut out by the service's GrabCut as a request would be)
with the heads' own losses against the samples' true node and kappa: the bundle's classifier loss
plus ``regressor_weight`` times the regressor's standardised MSE (the weights of the bundle's joint
stage), each picture or its mirror image at random. The heads are rebuilt in torch from their ONNX
files (``heads_from``), int8 weights dequantised exactly as onnxruntime does. The epoch with the
lowest loss on the set's held-out photo-like test pictures (outside its evaluation splits) is
kept. On the same held-out pictures, through the exported files and mirror averaging as served,
``photo_bundle`` then fits the photo path's softmax temperature and its novelty reference
(silhouette kind: the decoder draws what it reads from the photo latent), evaluates the new
version on the set's evaluation splits (clean and photo-like) and checks it as a push would.
"""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from service.bundle import DEFAULT_NOVELTY_WARNING, PHOTO_ENCODER, SEGMENTER
from service.bundle.digest import sha256_file
from service.imaging.preprocess import encoder_input, to_network_input
from training.data.dataset import Dataset, load_dataset
from training.data.write import eval_ids, settings_from_manifest
from training.files import new_version, portable_path
from training.learn.distill import student_from
from training.learn.nets.cae import LATENT_SHAPE, widen_encoder
from training.learn.nets.classifier import HIDDEN as CLASSIFIER_HIDDEN
from training.learn.nets.classifier import IndexClassifier, build_classifier_loss
from training.learn.nets.regressor import HIDDEN as REGRESSOR_HIDDEN
from training.learn.nets.regressor import KappaRegressor


@dataclass(frozen=True)
class PhotoPathConfig:
    epochs: int = 8
    batch_size: int = 64
    lr: float = 3e-4
    weight_decay: float = 0.0
    #: the regressor loss's weight against the classifier's; None: the bundle's joint-stage ratio
    regressor_weight: float | None = None
    mirror: bool = True
    seed: int = 0
    threads: int | None = None
    #: what the photo encoder reads: "grey" (the cut-out) or "silhouette" (its outline alone)
    input: str = "grey"
    #: the weights kept: those of the epoch of lowest held-out loss ("best", epoch 0 included) or
    #: the last epoch's ("last")
    keep: str = "best"
    #: (c1, c2): the photo encoder's first two convolutions widened to these, starting from the
    #: bundle's encoder widened so that it computes the same function (``nets.cae.widen_encoder``);
    #: None: the bundle's widths
    encoder_channels: tuple[int, int] | None = None


INPUTS = ("grey", "silhouette")
KEEP = ("best", "last")


def onnx_weights(path: Path) -> dict[str, torch.Tensor]:
    """The float32 initialisers of an ONNX file by their (torch) names; an int8 weight stored as
    ``<name>_int8`` with ``<name>_scale`` (``training.learn.export.int8_weights``: symmetric, one
    scale per output row) comes back as ``<name>``, dequantised as ``DequantizeLinear`` does."""
    import onnx
    from onnx import numpy_helper

    raw = {i.name: numpy_helper.to_array(i) for i in onnx.load(str(path)).graph.initializer}
    out = {}
    for name, value in raw.items():
        if name.endswith("_int8"):
            base = name[: -len("_int8")]
            scale = raw[f"{base}_scale"].astype(np.float32)
            out[base] = torch.from_numpy(value.astype(np.float32) * scale[:, None])
        elif not name.endswith(("_scale", "_zero_point")):
            out[name] = torch.from_numpy(np.asarray(value, np.float32).copy())
    return out


def heads_from(bundle: Path) -> tuple[IndexClassifier, KappaRegressor]:
    """The bundle's classifier and regressor as torch modules, frozen and in eval mode, with the
    weights of its ONNX files (their initialisers carry the torch names)."""
    cls_w, reg_w = onnx_weights(Path(bundle) / "classifier.onnx"), onnx_weights(Path(bundle) / "regressor.onnx")
    n_nodes = int(cls_w["layers.2.bias"].shape[0])
    classifier = IndexClassifier(n_nodes, int(cls_w["layers.0.bias"].shape[0]) or CLASSIFIER_HIDDEN,
                                 latent_norm="norm.mean" in cls_w)
    regressor = KappaRegressor(n_nodes, int(reg_w["layers.0.bias"].shape[0]) or REGRESSOR_HIDDEN,
                               latent_norm="norm.mean" in reg_w, target_norm="mean" in reg_w)
    for module, weights in ((classifier, cls_w), (regressor, reg_w)):
        module.load_state_dict(weights)
        module.eval()
        for p in module.parameters():
            p.requires_grad_(False)
    return classifier, regressor


def photo_rows(dataset: Dataset) -> np.ndarray:
    """The samples of ``dataset`` the service would send through a photo encoder: those cut out
    from a background (background code not 0)."""
    return np.flatnonzero(dataset.background != 0)


@dataclass
class _Heads:
    classifier: IndexClassifier
    regressor: KappaRegressor
    classifier_loss: nn.Module
    regressor_weight: float

    def losses(self, latent: torch.Tensor, node: torch.Tensor, kappa: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """(total, classifier loss, regressor loss, logits) of latents against true node and kappa."""
        logits = self.classifier(latent)
        cls = self.classifier_loss(logits, node)
        pred = self.regressor(latent)
        std = self.regressor.std if self.regressor.target_norm else torch.ones_like(pred[0])
        reg = (((pred - kappa) / std) ** 2).mean()
        return cls + self.regressor_weight * reg, cls, reg, logits


def _validate(student: nn.Module, heads: _Heads, images: np.ndarray, node: np.ndarray, kappa: np.ndarray,
              batch: int = 256) -> dict[str, float]:
    student.eval()
    sums = np.zeros(3)
    right = 0
    with torch.no_grad():
        for i in range(0, len(images), batch):
            x = torch.from_numpy(to_network_input(images[i:i + batch]))
            n = torch.from_numpy(node[i:i + batch])
            total, cls, reg, logits = heads.losses(student(x), n, torch.from_numpy(kappa[i:i + batch]))
            sums += np.array([total.item(), cls.item(), reg.item()]) * len(x)
            right += int((logits.argmax(dim=1) == n).sum())
    loss, cls, reg = sums / max(1, len(images))
    return {"loss": float(loss), "classifier": float(cls), "regressor": float(reg),
            "accuracy": right / max(1, len(images))}


def train_photo_encoder(student: nn.Module, heads: _Heads, train: Dataset, held_out: Dataset,
                        config: PhotoPathConfig, say: Callable[[str], None] = print) -> list[dict[str, float]]:
    """Fit ``student`` on ``train``'s pictures through the frozen ``heads`` (module docstring);
    leaves it with the weights of the epoch of lowest loss on ``held_out`` (``config.keep``
    "best") or of the last. One log entry an epoch (epoch 0: before training); the kept one has
    ``"kept": True``."""
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    optimiser = torch.optim.Adam(student.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    node, kappa = train.index.astype(np.int64), train.kappa.astype(np.float32)
    h_node, h_kappa = held_out.index.astype(np.int64), held_out.kappa.astype(np.float32)
    first = _validate(student, heads, held_out.images, h_node, h_kappa)
    log: list[dict[str, float]] = [{"epoch": 0, **{f"held_out_{k}": v for k, v in first.items()}}]
    best, best_state, kept = first["loss"], {k: v.clone() for k, v in student.state_dict().items()}, 0
    say(f"photo path: before training, held-out accuracy {100 * first['accuracy']:.1f} %, loss {first['loss']:.4f}")
    for epoch in range(1, config.epochs + 1):
        student.train()
        t0, total, seen = time.perf_counter(), 0.0, 0
        order = rng.permutation(len(train))
        for start in range(0, len(order), config.batch_size):
            idx = np.sort(order[start:start + config.batch_size])
            images = train.images[idx]
            if config.mirror:  # the mirror image shows the same node and kappa (service.inference.model)
                flip = rng.random(len(idx)) < 0.5
                images = np.where(flip[:, None, None], images[:, :, ::-1], images)
            x = torch.from_numpy(to_network_input(np.ascontiguousarray(images)))
            loss = heads.losses(student(x), torch.from_numpy(node[idx]), torch.from_numpy(kappa[idx]))[0]
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total, seen = total + loss.item() * len(idx), seen + len(idx)
        held = _validate(student, heads, held_out.images, h_node, h_kappa)
        entry = {"epoch": epoch, "train_loss": total / max(1, seen), **{f"held_out_{k}": v for k, v in held.items()},
                 "seconds": time.perf_counter() - t0}
        log.append(entry)
        say(f"photo path: epoch {epoch}/{config.epochs}: train loss {entry['train_loss']:.4f}, held-out accuracy "
            f"{100 * held['accuracy']:.1f} %, loss {held['loss']:.4f} ({entry['seconds']:.0f} s)")
        if held["loss"] < best:
            best, best_state, kept = held["loss"], {k: v.clone() for k, v in student.state_dict().items()}, epoch
    if config.keep == "best":
        student.load_state_dict(best_state)
    else:
        kept = config.epochs
    log[kept]["kept"] = True
    return log


def check_cutouts(bundle_files: dict[str, str], data_manifest: dict[str, Any], data: Path) -> None:
    """A ``ValueError`` unless the photo-like pictures of the set at ``data`` were cut out as the
    bundle (its manifest's ``files``) serves them: by its learned cut-out (``segmenter.onnx``, the
    same sha256), or by GrabCut where it has none. A photo path learns, and is calibrated and
    measured on, the cut-outs it will be served."""
    want, have = bundle_files.get(SEGMENTER), data_manifest.get("segmenter_sha256")
    if want != have:
        served = "its learned cut-out (segmenter.onnx)" if want else "GrabCut"
        made = "another learned cut-out" if want and have else ("GrabCut" if want else "a learned cut-out")
        raise ValueError(f"{data}: its photo-like pictures were cut out by {made}, but the bundle serves photos "
                         f"through {served}; write the set with image2mesh data"
                         + (" --cutout-bundle <this bundle>" if want else " without --cutout-bundle"))


def held_out_split(dataset: Dataset) -> Dataset:
    """The photo-like test pictures of ``dataset`` outside its evaluation splits (those are
    re-renders of the first test samples: the same shapes and views)."""
    test = dataset.test()
    evaluated = eval_ids(settings_from_manifest(dataset.manifest))
    keep = (test.background != 0) & ~np.isin(test.sample_id, evaluated)
    return test.subset(keep)


#: background codes (``training.data.write.render_sample``) of pictures GrabCut cut out
CUT_OUT = (1, 3)


def as_served(held_out: Dataset) -> Dataset:
    """The pictures of ``held_out`` a request can bring: those GrabCut cut out (``CUT_OUT``).
    Where it lost the object the training picture was cut out by the renderer's mask instead
    (``training.data.write.photo_input``), which no request gets, and which the classifier gets
    right far more often (chair: 72 % against 22 % of those kept), so a temperature fitted on them
    makes the photo path overconfident. All of ``held_out`` where GrabCut kept none."""
    kept = cut_out(held_out)
    return kept if len(kept) else held_out


def cut_out(pictures: Dataset) -> Dataset:
    """The pictures of ``pictures`` GrabCut cut out (``CUT_OUT``), none where it kept none."""
    return pictures.subset(np.isin(pictures.background, CUT_OUT))


def photo_calibration(staging: Path, held_out: Dataset) -> dict[str, Any]:
    """``inference.photo`` of the staged bundle: the softmax temperature fitted on the held-out
    photo-like pictures (NLL and ECE before and after), and the novelty reference (silhouette
    kind), both through the exported files as served (``OnnxBundle`` applies the photo input)."""
    from training.evaluation.evaluate import OnnxBundle
    from training.learn.calibration import expected_calibration_error, fit_temperature, nll, softmax

    model = OnnxBundle(staging)
    out = model.infer(held_out.images, photo=np.ones(len(held_out), bool))
    labels = held_out.index.astype(np.int64)
    temperature = fit_temperature(out["logits"], labels)
    section: dict[str, Any] = {
        "temperature": temperature,
        "fitted_on": {"samples": len(held_out), "accuracy": float((out["logits"].argmax(1) == labels).mean()),
                      "nll": {"before": nll(out["logits"], labels), "after": nll(out["logits"], labels, temperature)},
                      "ece": {"before": expected_calibration_error(softmax(out["logits"]), labels),
                              "after": expected_calibration_error(softmax(out["logits"], temperature), labels)}}}
    if "silhouette_error" in out:
        errors = out["silhouette_error"]
        mean = float(errors.mean())
        if mean > 0:
            section["novelty"] = {"kind": "silhouette", "reference": mean, "warning": DEFAULT_NOVELTY_WARNING,
                                  "score_p99": float(np.percentile(errors, 99) / mean)}
    return section


def photo_bundle(bundle: Path, data: Path, out_root: Path, version: str, config: PhotoPathConfig | None = None, *,
                 evaluate: Callable[[Path, Path], dict[str, Any]] | None = None,
                 say: Callable[[str], None] = print) -> Path:
    """``out_root/<category>/<version>``: ``bundle`` with a photo path (module docstring); every
    other file byte for byte. ``evaluate(bundle, data)`` gives the new version's metrics (default:
    Table 1 on the data set's evaluation splits, ``training.learn.distill.evaluate_metrics``)."""
    from service.serving import validate_bundle
    from training.learn.distill import evaluate_metrics
    from training.learn.export import export_onnx

    config = config or PhotoPathConfig()
    if config.input not in INPUTS:
        raise ValueError(f"input must be one of {', '.join(INPUTS)}, got {config.input!r}")
    if config.keep not in KEEP:
        raise ValueError(f"keep must be one of {', '.join(KEEP)}, got {config.keep!r}")
    bundle = Path(bundle)
    t_start = time.perf_counter()
    with new_version(bundle, out_root, version) as (staging, manifest):
        if PHOTO_ENCODER in manifest["files"]:
            raise ValueError(f"{bundle}: the bundle has a photo path already; start from one without")
        dataset = load_dataset(Path(data))
        check_cutouts(manifest["files"], dataset.manifest, Path(data))
        if int(dataset.manifest["nodes"]) != int(manifest["graph"]["nodes"]):
            raise ValueError(f"{data}: the data set has {dataset.manifest['nodes']} nodes, "
                             f"the bundle {manifest['graph']['nodes']}")
        train = dataset.train()
        train = train.subset(train.background != 0)
        held_out = held_out_split(dataset)
        if len(train) == 0 or len(held_out) == 0:
            raise ValueError(f"{data}: no photo-like pictures to learn from or to hold out (write it with --photo)")
        trained = manifest["training"].get("config", {})
        weights = trained.get("finetune_weights") or [1.0, 1.0, 1.0]
        loss = build_classifier_loss(trained.get("classifier_loss", "multilabel_soft_margin"))
        heads = _Heads(*heads_from(bundle), loss,
                       config.regressor_weight if config.regressor_weight is not None else weights[2] / weights[1])
        student = student_from(bundle / "encoder.onnx")
        if config.encoder_channels:
            student = widen_encoder(student, (*config.encoder_channels, LATENT_SHAPE[0]), seed=config.seed)
        t_train = time.perf_counter()
        seen = [replace(d, images=encoder_input(d.images, config.input)) for d in (train, held_out)]
        log = train_photo_encoder(student, heads, *seen, config, say)
        seconds_train = time.perf_counter() - t_train
        student.eval()
        export_onnx(student, torch.zeros(2, 1, 220, 220), staging / PHOTO_ENCODER, "image", "latent")
        manifest["files"][PHOTO_ENCODER] = sha256_file(staging / PHOTO_ENCODER)
        if "size_options" in manifest:  # measured on the shared files, kept byte for byte; the photo encoder is float32
            manifest["size_options"]["measured_on_version"] = manifest["version"]
        previous = manifest["version"]
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest.setdefault("inference", {})["photo"] = {"temperature": 1.0, "input": config.input}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        manifest["inference"]["photo"] = {"input": config.input, **photo_calibration(staging, as_served(held_out))}
        manifest["training"]["photo_path"] = {
            "from_version": previous, "data_path": portable_path(data), "data_size": len(dataset),
            "train_size": len(train), "held_out_size": len(held_out), "photo": dataset.manifest.get("photo"),
            "regressor_weight": heads.regressor_weight, "config": asdict(config), "log": log,
            "seconds": {"train": round(seconds_train, 1)}}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        metrics = (evaluate or evaluate_metrics)(staging, Path(data))
        manifest["metrics"] = metrics
        manifest["training"]["photo_path"]["seconds"]["all"] = round(time.perf_counter() - t_start, 1)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    target = Path(out_root) / manifest["category"] / version
    say(f"photo path: {target} ({time.perf_counter() - t_start:.0f} s)")
    return target
