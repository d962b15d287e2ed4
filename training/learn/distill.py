"""A photo encoder distilled onto a bundle's own (beyond the paper): the bundle's heads, graph and
decoder stay as they are; only ``encoder.onnx`` is trained again.

Why: training the whole pipeline on photo-like data (``--photo``) closes much of the gap on photos
but costs clean accuracy, as the heads then fit a mix of two kinds of latents. Here the shipped
encoder is the teacher and stays fixed; the student, initialised from it, learns to map every
picture of a data set with clean-render targets (``training.data``: photo-like samples and their
clean renders of the same shape and view) to the latent the teacher gives the *clean render*.
On clean pictures that is the teacher's own latent, so the clean path keeps what the heads were
trained on; on photo-like ones the student has to see through paint, light and background to
the shape. The loss is the mean square latent difference in units of the teacher's per-dimension
spread on the training split (what the heads' latent standardisation reads), over each picture
and its mirror image.

``distill_bundle`` writes a new version of the bundle (the same files, a new ``encoder.onnx``),
evaluates it on the data set's splits (clean and photo-like), records the metrics and the
distillation in the manifest, checks it as a push would, and renames it into place.
"""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from service.bundle import DEFAULT_NOVELTY_WARNING
from service.bundle.digest import sha256_file
from service.imaging.preprocess import to_network_input
from training.data.dataset import Dataset, load_dataset
from training.files import new_version, portable_path
from training.learn.nets.cae import Encoder


@dataclass(frozen=True)
class DistillConfig:
    epochs: int = 6
    batch_size: int = 64
    lr: float = 1e-4
    weight_decay: float = 0.0
    mirror: bool = True
    seed: int = 0
    threads: int | None = None
    #: the weight of a clean picture's loss against a photo-like one's (1: the same); above 1 keeps
    #: the clean path closer to the teacher's latents, which the heads were trained on
    clean_weight: float = 1.0


def teacher_latents(encoder: Path, images: np.ndarray, batch: int = 256) -> np.ndarray:
    """(N, 2048) float32: the ONNX ``encoder`` on (N, 220, 220) uint8 pictures."""
    from service.inference.sessions import SessionConfig, create_session

    session = create_session(encoder, SessionConfig(intra_op_threads=0))
    out = [session.run(["latent"], {"image": to_network_input(images[i:i + batch])})[0]
           for i in range(0, len(images), batch)]
    return np.concatenate(out).astype(np.float32)


def student_from(encoder: Path) -> Encoder:
    """A torch ``Encoder`` holding the ONNX encoder's weights (its initialisers carry the torch
    parameter names, as ``training.learn.export`` wrote them)."""
    import onnx
    from onnx import numpy_helper

    weights = {i.name: torch.from_numpy(numpy_helper.to_array(i).copy())
               for i in onnx.load(str(encoder)).graph.initializer}
    channels = tuple(int(weights[f"features.{k}.weight"].shape[0]) for k in (0, 2, 4))
    student = Encoder(channels=channels)
    student.load_state_dict(weights)
    return student


def _batches(n: int, size: int, rng: np.random.Generator) -> list[np.ndarray]:
    order = rng.permutation(n)
    return [order[i:i + size] for i in range(0, n, size)]


def latent_loss(student: Encoder, images: np.ndarray, targets: np.ndarray, scale: torch.Tensor,
                weights: np.ndarray | None = None) -> torch.Tensor:
    """The mean square latent difference in units of ``scale``; ``weights``: one per picture."""
    x = torch.from_numpy(to_network_input(images))
    per_picture = (((student(x) - torch.from_numpy(targets)) / scale) ** 2).mean(dim=1)
    if weights is None:
        return per_picture.mean()
    w = torch.from_numpy(weights.astype(np.float32))
    return (per_picture * w).sum() / w.sum()


def train_student(student: Encoder, train: Dataset, latents: np.ndarray, mirrored: np.ndarray | None,
                  test: Dataset, test_latents: np.ndarray, config: DistillConfig,
                  say: Callable[[str], None] = print) -> list[dict[str, float]]:
    """Fit ``student`` so that each training picture (and, with ``mirrored``, its mirror image)
    maps to ``latents`` (the teacher's latents of the clean renders; ``mirrored`` of their mirror
    images). Returns one log entry an epoch: the training loss and the test loss on the test
    split's photo-like and clean pictures."""
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    scale = torch.from_numpy(latents.std(axis=0) + 1e-3)
    optimiser = torch.optim.Adam(student.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    photo_test = test.background >= 3
    weights = np.where(train.background >= 3, 1.0, config.clean_weight)
    log = []

    def test_loss(mask: np.ndarray) -> float:
        if not mask.any():
            return float("nan")
        student.eval()
        with torch.no_grad():
            parts = [latent_loss(student, test.images[idx], test_latents[idx], scale).item() * len(idx)
                     for idx in np.array_split(np.flatnonzero(mask), max(1, int(mask.sum()) // 256))]
        return float(sum(parts) / mask.sum())

    before = {"photo": test_loss(photo_test), "clean": test_loss(~photo_test)}
    say(f"distill: before training, test loss photo-like {before['photo']:.4f}, clean {before['clean']:.4f}")
    for epoch in range(config.epochs):
        student.train()
        t0, total, seen = time.perf_counter(), 0.0, 0
        for idx in _batches(len(train), config.batch_size, rng):
            images, targets = train.images[idx], latents[idx]
            if mirrored is not None:
                flip = rng.random(len(idx)) < 0.5
                images = np.where(flip[:, None, None], images[:, :, ::-1], images)
                targets = np.where(flip[:, None], mirrored[idx], targets)
            loss = latent_loss(student, np.ascontiguousarray(images), targets, scale, weights[idx])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total, seen = total + loss.item() * len(idx), seen + len(idx)
        entry = {"epoch": epoch + 1, "train": total / seen, "test_photo": test_loss(photo_test),
                 "test_clean": test_loss(~photo_test), "seconds": time.perf_counter() - t0}
        log.append(entry)
        say(f"distill: epoch {epoch + 1}/{config.epochs}: train {entry['train']:.4f}, test photo-like "
            f"{entry['test_photo']:.4f}, clean {entry['test_clean']:.4f} ({entry['seconds']:.0f} s)")
    return [{"epoch": 0, "test_photo": before["photo"], "test_clean": before["clean"]}, *log]


def distill_bundle(teacher: Path, data: Path, out_root: Path, version: str, config: DistillConfig | None = None, *,
                   evaluate: Callable[[Path, Path], dict[str, Any]] | None = None,
                   say: Callable[[str], None] = print) -> Path:
    """``out_root/<category>/<version>``: ``teacher`` with a distilled ``encoder.onnx`` (module
    docstring). ``evaluate(bundle, data)`` gives the new bundle's metrics (default: Table 1 on the
    data set's evaluation splits, ``evaluate_metrics``)."""
    from service.serving import validate_bundle
    from training.learn.export import export_onnx

    config = config or DistillConfig()
    teacher = Path(teacher)
    t_start = time.perf_counter()
    with new_version(teacher, out_root, version) as (staging, manifest):
        dataset = load_dataset(Path(data))
        if dataset.target is None:
            raise ValueError(f"{data}: the data set has no clean-render targets (write it with --photo)")
        if int(dataset.manifest["nodes"]) != int(manifest["graph"]["nodes"]):
            raise ValueError(f"{data}: the data set has {dataset.manifest['nodes']} nodes, "
                             f"the bundle {manifest['graph']['nodes']}")
        train, test = dataset.train(), dataset.test()
        encoder = teacher / "encoder.onnx"
        latents = teacher_latents(encoder, train.clean)
        mirrored = teacher_latents(encoder, np.ascontiguousarray(train.clean[:, :, ::-1])) if config.mirror else None
        test_latents = teacher_latents(encoder, test.clean)
        student = student_from(encoder)
        log = train_student(student, train, latents, mirrored, test, test_latents, config, say)

        student.eval()
        export_onnx(student, torch.zeros(2, 1, 220, 220), staging / "encoder.onnx", "image", "latent")
        manifest["files"]["encoder.onnx"] = sha256_file(staging / "encoder.onnx")
        manifest.pop("size_options", None)  # measured on the teacher's files
        teacher_version = manifest["version"]
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest["training"] = {**manifest["training"], "source": {
            "kind": "distilled",
            "teacher": {"category": manifest["category"], "version": teacher_version,
                        "source": manifest["training"].get("source")},
            "data_path": portable_path(data), "data_size": len(dataset), "train_size": len(train),
            "photo": dataset.manifest.get("photo"), "config": asdict(config), "log": log,
            "seconds": round(time.perf_counter() - t_start, 1)}}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        metrics = (evaluate or evaluate_metrics)(staging, Path(data))
        manifest["metrics"] = metrics
        silhouette = metrics.get("novelty", {}).get("silhouette", {})
        if silhouette.get("mean"):  # its decoder draws clean renders of photos: novelty by silhouette
            manifest["novelty"] = {"kind": "silhouette", "reference": silhouette["mean"],
                                   "warning": DEFAULT_NOVELTY_WARNING, "score_p99": silhouette["score_p99"]}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    target = Path(out_root) / manifest["category"] / version
    say(f"distill: {target} ({time.perf_counter() - t_start:.0f} s)")
    return target


def evaluate_metrics(bundle: Path, data: Path, settings: Any = None) -> dict[str, Any]:
    """Table 1 of ``bundle`` on ``data``'s evaluation splits (its test split without them);
    ``settings``: ``EvalSettings`` (default: 300 meshes measured a split, as ``standard``)."""
    from training.evaluation.evaluate import EvalSettings, evaluate_splits

    settings = settings or EvalSettings(geometry_limit=300, workers=2)
    return evaluate_splits(bundle, data, settings=settings, progress=False).metrics
