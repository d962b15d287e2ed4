"""Train the autoencoder, then both heads on its frozen latents (paper sections 3.3-3.5, 4.5).

Stages, in order: ``cae`` (MSE, Adam 1e-3, weight decay 1e-5), the latents of the train and test
splits computed once with the frozen encoder, ``classifier`` (multi-label soft margin on the
one-hot node index, Adam 1e-3) and ``regressor`` (MSE on kappa, Adam 1e-3). Each epoch also
measures the loss on the test split, for the curves only (nothing is selected on it).

Beyond the paper, ``finetune_epochs > 0`` adds a last stage, ``finetune``: the encoder, decoder
and both heads, initialised from the stages above, trained together on
``w_rec L_rec + w_cls L_cls + w_reg L_reg`` (``finetune_weights``), so that the latent becomes
discriminative for the index and kappa instead of only reconstructive (the frozen reconstruction
latent left the car classifier at 29 % test accuracy while its training accuracy reached 100 %).
The decoder stays in the objective, so the autoencoder still reconstructs and its MSE is still
reported. The weights as they were before this stage (the paper's setup) are kept too
(``weights.pt`` ``models_paper``), so export can write both and the report compare them.

A run folder holds:

- ``config.json``: the ``TrainConfig``, the data set (path, identity, split sizes), the graph path
  and the software versions, written before the first epoch;
- ``log.json``: per stage the epochs' ``train_loss``, ``test_loss`` (the classifier also
  ``test_accuracy``), their seconds and the stage's total, rewritten after every epoch;
- ``checkpoint.pt``: everything needed to resume (weights, the current stage's optimizer, the
  log), written atomically at most every ``checkpoint_seconds`` and at the end of each stage;
- ``weights.pt``: the final weights with the config, written last (its presence means done).

The same data, config and seed give the same weights whether or not the run was interrupted:
models are initialised from ``seed`` and each epoch shuffles from its own generator.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
import zlib
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from service.errors import Image2MeshError
from training.data.dataset import Dataset, load_dataset
from training.files import portable_path, write_json
from training.learn.engine import (
    autoencoder_loss,
    encode,
    head_loss,
    joint_test,
    mirrored,
    train_autoencoder_epoch,
    train_head_epoch,
    train_joint_epoch,
)
from training.learn.nets import (
    build_cae,
    build_classifier,
    build_classifier_loss,
    build_regressor,
    build_regressor_loss,
)
from training.learn.nets.cae import PAPER_CHANNELS

STAGES = ("cae", "classifier", "regressor", "finetune")
CONFIG, LOG, CHECKPOINT, WEIGHTS = "config.json", "log.json", "checkpoint.pt", "weights.pt"
SETUPS = ("final", "paper")


class TrainError(Image2MeshError):
    """A run folder or data set that training cannot use."""


def default_threads() -> int:
    """Intra-op threads: 1. The layers are small, and on the shared 2-core machine (other jobs
    running) two threads made a CAE step 4x slower, waiting on each other; on an idle machine
    ``threads=2`` is worth trying (it changes nothing but the speed)."""
    return 1


CAE_TARGETS = ("input", "clean")
HEADS_ON = ("all", "clean")


@dataclass(frozen=True)
class TrainConfig:
    """Everything that decides the weights (plus ``threads`` and ``checkpoint_seconds``, which don't)."""

    preset: str = "standard"
    seed: int = 0
    cae_epochs: int = 25
    classifier_epochs: int = 200
    regressor_epochs: int = 80
    cae_batch_size: int = 32
    head_batch_size: int = 64
    learning_rate: float = 1e-3
    cae_weight_decay: float = 1e-5
    classifier_loss: str = "multilabel_soft_margin"
    latent_norm: bool = False  # beyond the paper: standardise the latent at the heads' input
    target_norm: bool = False  # beyond the paper: the regressor learns kappa in standardised units
    finetune_epochs: int = 0  # beyond the paper: the joint stage (module docstring); 0 = off
    finetune_learning_rate: float = 3e-4
    finetune_clip: float = 1.0  # the gradients' global norm is clipped to this in the joint stage
    finetune_weights: tuple[float, float, float] = (1.0, 1.0, 10.0)  # reconstruction, classifier, regressor
    encoder_channels: tuple[int, int, int] = PAPER_CHANNELS  # beyond the paper when wider (nets/cae.py)
    #: beyond the paper: mirror augmentation (``training.learn.engine``): random left-right mirror images in
    #: the CAE and joint stages, and the heads trained on the latents of both each image and its mirror
    mirror_augment: bool = False
    #: what the autoencoder draws: "input" the image itself (the paper's), "clean" the sample's clean
    #: render where the data set stores one (``training.data.write``: photo-like and cluttered
    #: samples), so the latent holds the shape and not the appearance; the same as "input" on a set
    #: of clean renders alone
    cae_target: str = "input"
    #: beyond the paper: the samples the heads learn from, in their own stages and the joint one:
    #: "all", or "clean" (the renders on white only: the photo-like samples then shape the latent
    #: through the reconstruction, and ``align_weight``, and the heads fit the clean distribution
    #: as the paper's do; the same as "all" on a set of clean renders alone)
    heads_on: str = "all"
    #: beyond the paper: in the joint stage, the weight of the MSE of each latent from its clean
    #: render's latent (``training.learn.engine.joint_losses``); 0 is off
    align_weight: float = 0.0
    threads: int = 0  # 0: default_threads()
    checkpoint_seconds: float = 60.0

    def __post_init__(self) -> None:  # from JSON or a checkpoint the weights come back as a list
        object.__setattr__(self, "finetune_weights", tuple(float(w) for w in self.finetune_weights))
        object.__setattr__(self, "encoder_channels", tuple(int(c) for c in self.encoder_channels))
        if len(self.encoder_channels) != 3 or self.encoder_channels[2] != PAPER_CHANNELS[2]:
            raise TrainError(f"encoder_channels needs 3 widths ending in {PAPER_CHANNELS[2]} (the latent), "
                             f"got {self.encoder_channels}")
        if self.heads_on not in HEADS_ON:
            raise TrainError(f"heads_on must be one of {', '.join(HEADS_ON)}, got {self.heads_on!r}")
        if not self.align_weight >= 0:
            raise TrainError(f"align_weight must be >= 0, got {self.align_weight}")
        if self.cae_target not in CAE_TARGETS:
            raise TrainError(f"cae_target must be one of {', '.join(CAE_TARGETS)}, got {self.cae_target!r}")
        if len(self.finetune_weights) != 3:
            raise TrainError(f"finetune_weights needs 3 values (reconstruction, classifier, regressor), "
                             f"got {self.finetune_weights}")

    def epochs(self, stage: str) -> int:
        return {"cae": self.cae_epochs, "classifier": self.classifier_epochs, "regressor": self.regressor_epochs,
                "finetune": self.finetune_epochs}[stage]

    def identity(self) -> dict[str, Any]:
        """The fields that decide the weights (a resumed run must match them)."""
        return {k: v for k, v in asdict(self).items() if k not in ("threads", "checkpoint_seconds", "preset")}


#: fast: tests and CI (``image2mesh build car --preset fast``, 6 models, end to end: ~1 minute);
#: standard: shipped bundles, at most 20 minutes of training a category on the 2-core machine, with
#: two options beyond the paper that the report compares against the weights before the joint
#: stage: the latent standardised at the heads' input (without it the frozen-latent regressor's
#: first epoch saw losses near 10 and collapsed onto the mean kappa) and 4 epochs of joint
#: fine-tuning (Adam 3e-4, gradients clipped to norm 1: at 1e-3 unclipped, the car run's tenth joint
#: epoch diverged, train loss 0.063 -> 0.107 and test accuracy 57 % -> 23 %). Epochs from the car
#: run of 2026.12.14 (K = 30, 14,000 training images, 1 thread, another build on the other core):
#: CAE ~80 s an epoch, test loss still falling at 8; classifier ~5 s, test accuracy flat after
#: 15 (0.596, then 0.59-0.60); regressor ~8 s, best test loss at epoch 8 (0.912); joint stage
#: ~83 s, test accuracy highest at epochs 2-4 (0.626-0.630) and 0.617 at 10. That is ~19 minutes
#: against 29 with the earlier 20 / 15 / 10. Since 2026.12.15 standard also mirrors (``mirror_augment``):
#: the heads train on twice the latents, about 90 s more. paper: the paper's epochs (section 4.5),
#: none of the options.
PRESETS: dict[str, TrainConfig] = {
    "fast": TrainConfig(preset="fast", cae_epochs=6, classifier_epochs=40, regressor_epochs=40,
                        cae_batch_size=16, head_batch_size=32, latent_norm=True, target_norm=True,
                        finetune_epochs=4, finetune_weights=(1.0, 1.0, 0.1), checkpoint_seconds=30.0,
                        cae_target="clean"),
    "standard": TrainConfig(preset="standard", cae_epochs=8, classifier_epochs=15, regressor_epochs=10,
                            latent_norm=True, target_norm=True, finetune_epochs=4,
                            finetune_weights=(1.0, 1.0, 0.1), mirror_augment=True, cae_target="clean"),
    "paper": TrainConfig(preset="paper", cae_epochs=100, classifier_epochs=1000, regressor_epochs=1000,
                         cae_batch_size=32, head_batch_size=64, checkpoint_seconds=120.0),
}


def preset(name: str, **overrides: Any) -> TrainConfig:
    """The named preset with some fields replaced (None values are ignored)."""
    if name not in PRESETS:
        raise TrainError(f"unknown preset {name!r}; expected one of {', '.join(PRESETS)}")
    known = {f.name for f in fields(TrainConfig)}
    bad = set(overrides) - known
    if bad:
        raise TrainError(f"unknown training options {sorted(bad)}")
    return replace(PRESETS[name], **{k: v for k, v in overrides.items() if v is not None})


#: the distributions whose versions every artefact records
SOFTWARE = ("torch", "numpy", "onnx", "onnxruntime", "scipy", "trimesh", "scikit-learn", "point-cloud-utils",
            "embreex", "opencv-python-headless", "image2mesh")


def software_versions() -> dict[str, str]:
    """``{"python": ..., distribution: version}`` of what is installed (absent ones left out)."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in SOFTWARE:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def _save_torch(path: Path, obj: Any) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _data_identity(data: Dataset, folder: Path) -> dict[str, Any]:
    m = data.manifest
    identity = {"path": portable_path(folder), "category": m["category"], "nodes": int(m["nodes"]),
                "graph_sha256": m["graph_sha256"], "seed": m.get("seed"), "count": int(len(data)),
                "train": int((data.split == 0).sum()), "test": int((data.split == 1).sum()),
                "sampler": m.get("sampler")}
    return identity | {k: m[k] for k in ("photo", "backgrounds") if m.get(k)}  # where the set has such samples


def build_models(n_nodes: int, latent_norm: bool = False, target_norm: bool = False,
                 encoder_channels: tuple[int, int, int] = PAPER_CHANNELS) -> dict[str, torch.nn.Module]:
    """``{"cae", "classifier", "regressor"}`` freshly initialised (seed torch first)."""
    return {"cae": build_cae(tuple(encoder_channels)), "classifier": build_classifier(n_nodes, latent_norm=latent_norm),
            "regressor": build_regressor(n_nodes, latent_norm=latent_norm, target_norm=target_norm)}


def _generator(seed: int, stage: str, epoch: int) -> torch.Generator:
    return torch.Generator().manual_seed(int(zlib.crc32(f"{seed}/{stage}/{epoch}".encode())))


class _Run:
    """The models, optimizers and log of one run folder, and their checkpoint."""

    def __init__(self, out: Path, config: TrainConfig, n_nodes: int) -> None:
        self.out, self.config = out, config
        torch.manual_seed(config.seed)
        self.models = build_models(n_nodes, config.latent_norm, config.target_norm, config.encoder_channels)
        self.log: dict[str, Any] = {"stages": {s: {"epochs": [], "seconds": 0.0, "done": False} for s in STAGES}}
        self.optimizer: torch.optim.Optimizer | None = None
        self.paper_models: dict[str, Any] | None = None  # the weights before the finetune stage
        self.last_save = time.monotonic()

    def make_optimizer(self, stage: str) -> torch.optim.Optimizer:
        if stage == "finetune":
            params = [p for m in self.models.values() for p in m.parameters()]
            return torch.optim.Adam(params, lr=self.config.finetune_learning_rate,
                                    weight_decay=self.config.cae_weight_decay)
        decay = self.config.cae_weight_decay if stage == "cae" else 0.0
        return torch.optim.Adam(self.models[stage].parameters(), lr=self.config.learning_rate, weight_decay=decay)

    def state(self, stage: str) -> dict[str, Any]:
        return {"config": asdict(self.config), "stage": stage, "log": self.log,
                "models": {k: m.state_dict() for k, m in self.models.items()}, "paper_models": self.paper_models,
                "optimizer": self.optimizer.state_dict() if self.optimizer is not None else None}

    def save(self, stage: str, force: bool = False) -> None:
        if force or time.monotonic() - self.last_save >= self.config.checkpoint_seconds:
            _save_torch(self.out / CHECKPOINT, self.state(stage))
            self.last_save = time.monotonic()

    def resume(self) -> str | None:
        """Load the checkpoint if there is one; returns its stage."""
        path = self.out / CHECKPOINT
        if not path.exists():
            return None
        ck = torch.load(path, map_location="cpu", weights_only=True)
        saved = TrainConfig(**ck["config"])
        if saved.identity() != self.config.identity():
            raise TrainError(f"{self.out} holds a run with other settings ({CHECKPOINT}); "
                             "use --restart or another --out")
        for k, m in self.models.items():
            m.load_state_dict(ck["models"][k])
        self.log = ck["log"]
        for s in STAGES:  # a checkpoint from before the finetune stage existed
            self.log["stages"].setdefault(s, {"epochs": [], "seconds": 0.0, "done": False})
        self.paper_models = ck.get("paper_models")
        self.optimizer = None
        if ck["optimizer"] is not None:
            self.optimizer = self.make_optimizer(ck["stage"])
            self.optimizer.load_state_dict(ck["optimizer"])
        return str(ck["stage"])


def _bar(desc: str, total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="epoch", file=sys.stderr, dynamic_ncols=True, disable=not enabled,
                leave=False)


def _check_run_folder(out: Path, identity: dict[str, Any], config: TrainConfig, restart: bool) -> bool:
    """Whether ``out`` already holds this very run, finished; TrainError when it holds another."""
    if restart:
        for name in (CHECKPOINT, WEIGHTS, LOG, CONFIG):
            (out / name).unlink(missing_ok=True)
    if (out / CONFIG).exists():
        old = json.loads((out / CONFIG).read_text()).get("data", {})
        if [old.get(k) for k in ("graph_sha256", "count", "sampler")] != [
                identity[k] for k in ("graph_sha256", "count", "sampler")]:
            raise TrainError(f"{out} holds a run on another data set; use --restart or another --out")
    if not (out / WEIGHTS).exists():
        return False
    saved = torch.load(out / WEIGHTS, map_location="cpu", weights_only=True)
    if TrainConfig(**saved["config"]).identity() != config.identity():
        raise TrainError(f"{out} holds a finished run with other settings; use --restart or another --out")
    return True


def _epoch_done(run: _Run, stage: str, entry: dict[str, Any]) -> None:
    log = run.log["stages"][stage]
    log["epochs"].append(entry)
    log["seconds"] = round(log["seconds"] + entry["seconds"], 3)
    write_json(run.out / LOG, run.log)
    run.save(stage)


def _head_rows(config: TrainConfig, data: Dataset) -> np.ndarray | None:
    """(n,) bool: the samples of ``data`` the heads learn from (``heads_on``); None: all of them."""
    return data.background == 0 if config.heads_on == "clean" else None


def _cae_targets(config: TrainConfig, data: Dataset) -> np.ndarray | None:
    """What the autoencoder draws from ``data``'s images: None for the images themselves."""
    return data.target if config.cae_target == "clean" else None


def _train_cae(run: _Run, train_set: Dataset, test_set: Dataset, resumed: str | None, progress: bool) -> None:
    config, cae, stage_log = run.config, run.models["cae"], run.log["stages"]["cae"]
    if resumed != "cae" or run.optimizer is None:
        run.optimizer = run.make_optimizer("cae")
    with _bar("cae", config.cae_epochs, progress) as bar:
        bar.update(len(stage_log["epochs"]))
        for epoch in range(len(stage_log["epochs"]) + 1, config.cae_epochs + 1):
            t0 = time.perf_counter()
            loss = train_autoencoder_epoch(cae, train_set.images, run.optimizer, config.cae_batch_size,
                                           _generator(config.seed, "cae", epoch), mirror=config.mirror_augment,
                                           targets=_cae_targets(config, train_set))
            test = autoencoder_loss(cae, test_set.images, targets=_cae_targets(config, test_set)) if len(
                test_set) else float("nan")
            _epoch_done(run, "cae", {"epoch": epoch, "train_loss": loss, "test_loss": test,
                                     "seconds": round(time.perf_counter() - t0, 3)})
            bar.set_postfix(train=f"{loss:.4f}", test=f"{test:.4f}")
            bar.update(1)


def _train_head(run: _Run, stage: str, loss_fn: torch.nn.Module, z: tuple[torch.Tensor, torch.Tensor],
                y: tuple[torch.Tensor, torch.Tensor], resumed: str | None, progress: bool) -> None:
    config, head, stage_log = run.config, run.models[stage], run.log["stages"][stage]
    if resumed != stage or run.optimizer is None:
        run.optimizer = run.make_optimizer(stage)
    with _bar(stage, config.epochs(stage), progress) as bar:
        bar.update(len(stage_log["epochs"]))
        for epoch in range(len(stage_log["epochs"]) + 1, config.epochs(stage) + 1):
            t0 = time.perf_counter()
            loss = train_head_epoch(head, loss_fn, z[0], y[0], run.optimizer, config.head_batch_size,
                                    _generator(config.seed, stage, epoch))
            test, outputs = head_loss(head, loss_fn, z[1], y[1])
            entry = {"epoch": epoch, "train_loss": loss, "test_loss": test}
            if stage == "classifier" and len(z[1]):
                entry["test_accuracy"] = float((outputs.argmax(1) == y[1]).float().mean())
            entry["seconds"] = round(time.perf_counter() - t0, 3)
            _epoch_done(run, stage, entry)
            bar.set_postfix(train=f"{loss:.4f}", test=f"{test:.4f}")
            bar.update(1)


def train(data_dir: Path, out: Path, config: TrainConfig, *, graph: Path | None = None, restart: bool = False,
          progress: bool = True) -> dict[str, Any]:
    """Train (or resume) a run in ``out`` on the data set in ``data_dir``; returns the log.

    ``graph`` (the graph.npz the data set was made from) is only recorded, for the export;
    default: the path in the data set's manifest. Raises TrainError when ``out`` holds a
    different run (unless ``restart``).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = load_dataset(Path(data_dir))
    train_set, test_set = data.train(), data.test()
    if len(train_set) == 0:
        raise TrainError(f"{data_dir}: the data set has no training samples")
    identity = _data_identity(data, Path(data_dir))
    if _check_run_folder(out, identity, config, restart):
        return json.loads((out / LOG).read_text())
    threads = config.threads or default_threads()
    torch.set_num_threads(threads)
    run = _Run(out, config, identity["nodes"])
    resumed = run.resume()  # raises before anything is written when the checkpoint is another run's
    graph_path = portable_path(graph) if graph else data.manifest.get("graph_path")
    write_json(out / CONFIG, {"train": asdict(config) | {"threads": threads}, "data": identity, "graph": graph_path,
                              "software": software_versions()})
    t_start = time.perf_counter()
    if not run.log["stages"]["cae"]["done"]:
        _train_cae(run, train_set, test_set, resumed, progress)
        run.log["stages"]["cae"]["done"] = True
        run.optimizer = None
        run.save("classifier", force=True)
    t0 = time.perf_counter()
    encoder = run.models["cae"].encoder
    z = (encode(encoder, train_set.images), encode(encoder, test_set.images))
    if config.mirror_augment:  # the heads see each training image and its mirror image, with one target
        z = (torch.cat([z[0], encode(encoder, mirrored(train_set.images))]), z[1])
    run.log["latent_seconds"] = round(time.perf_counter() - t0, 3)
    copies = 2 if config.mirror_augment else 1
    rows = _head_rows(config, train_set)
    keep = slice(None) if rows is None else torch.from_numpy(np.tile(rows, copies))
    if rows is not None:
        z = (z[0][keep], z[1])
    if config.latent_norm:  # the same statistics on a resume: the same encoder, the same images
        for stage in ("classifier", "regressor"):
            if not run.log["stages"][stage]["done"]:
                run.models[stage].norm.fit(z[0])
    targets = {"classifier": (torch.from_numpy(np.tile(train_set.index.astype(np.int64), copies))[keep],
                              torch.from_numpy(test_set.index.astype(np.int64))),
               "regressor": (torch.from_numpy(np.tile(train_set.kappa.astype(np.float32), (copies, 1)))[keep],
                             torch.from_numpy(test_set.kappa.astype(np.float32)))}
    if config.target_norm and not run.log["stages"]["regressor"]["done"]:  # from the same kappas on a resume
        run.models["regressor"].fit_targets(targets["regressor"][0])
    losses = {"classifier": build_classifier_loss(config.classifier_loss),
              "regressor": build_regressor_loss(run.models["regressor"])}
    for stage, following in (("classifier", "regressor"), ("regressor", "done")):
        if not run.log["stages"][stage]["done"]:
            _train_head(run, stage, losses[stage], z, targets[stage], resumed, progress)
            run.log["stages"][stage]["done"] = True
            run.optimizer = None
            run.save(following, force=True)
    if config.finetune_epochs > 0 and not run.log["stages"]["finetune"]["done"]:
        del z
        if run.paper_models is None:
            run.paper_models = {k: {n: t.clone() for n, t in m.state_dict().items()} for k, m in run.models.items()}
        _finetune(run, train_set, test_set, losses, resumed, progress)
        run.log["stages"]["finetune"]["done"] = True
        run.optimizer = None
    run.log["seconds_this_session"] = round(time.perf_counter() - t_start, 3)
    write_json(out / LOG, run.log)
    final = {k: m.state_dict() for k, m in run.models.items()}
    _save_torch(out / WEIGHTS, {"config": asdict(config), "n_nodes": identity["nodes"], "models": final,
                                "models_paper": run.paper_models or final})
    return run.log


def _finetune(run: _Run, train_set: Dataset, test_set: Dataset, losses: dict[str, torch.nn.Module],
              resumed: str | None, progress: bool) -> None:
    config, stage_log = run.config, run.log["stages"]["finetune"]
    if resumed != "finetune" or run.optimizer is None:
        run.optimizer = run.make_optimizer("finetune")
    labels = [torch.from_numpy(d.index.astype(np.int64)) for d in (train_set, test_set)]
    kappa = [torch.from_numpy(d.kappa.astype(np.float32)) for d in (train_set, test_set)]
    w = config.finetune_weights
    with _bar("finetune", config.finetune_epochs, progress) as bar:
        bar.update(len(stage_log["epochs"]))
        for epoch in range(len(stage_log["epochs"]) + 1, config.finetune_epochs + 1):
            t0 = time.perf_counter()
            loss = train_joint_epoch(run.models, losses, train_set.images, labels[0], kappa[0], run.optimizer,
                                     config.cae_batch_size, _generator(config.seed, "finetune", epoch), w,
                                     clip=config.finetune_clip, mirror=config.mirror_augment,
                                     targets=_cae_targets(config, train_set),
                                     heads=_head_rows(config, train_set),
                                     align_weight=config.align_weight)
            entry: dict[str, Any] = {"epoch": epoch, "train_loss": loss}
            if len(test_set):
                t = joint_test(run.models, losses, test_set.images, labels[1], kappa[1],
                               targets=_cae_targets(config, test_set))
                entry |= {"test_loss": w[0] * t["reconstruction"] + w[1] * t["classifier"] + w[2] * t["regressor"],
                          "test_accuracy": t["accuracy"], "test_reconstruction": t["reconstruction"],
                          "test_classifier": t["classifier"], "test_regressor": t["regressor"]}
            else:
                entry["test_loss"] = float("nan")
            entry["seconds"] = round(time.perf_counter() - t0, 3)
            _epoch_done(run, "finetune", entry)
            bar.set_postfix(train=f"{loss:.4f}", acc=f"{entry.get('test_accuracy', float('nan')):.3f}")
            bar.update(1)


def load_weights(run_dir: Path, setup: str = "final") -> tuple[dict[str, torch.nn.Module], dict[str, Any]]:
    """The trained models of a finished run (eval mode) and its config.json; ``setup="paper"``:
    the weights before the finetune stage (the same as the final ones without that stage)."""
    if setup not in SETUPS:
        raise TrainError(f"unknown setup {setup!r}; expected one of {', '.join(SETUPS)}")
    run_dir = Path(run_dir)
    if not (run_dir / WEIGHTS).exists():
        raise TrainError(f"{run_dir}: no {WEIGHTS}; has the run finished? (run image2mesh train again to resume)")
    saved = torch.load(run_dir / WEIGHTS, map_location="cpu", weights_only=True)
    models = build_models(int(saved["n_nodes"]), bool(saved["config"].get("latent_norm", False)),
                          bool(saved["config"].get("target_norm", False)),
                          tuple(saved["config"].get("encoder_channels", PAPER_CHANNELS)))
    for k, m in models.items():
        m.load_state_dict(saved["models_paper" if setup == "paper" and "models_paper" in saved else "models"][k])
        m.eval()
    return models, json.loads((run_dir / CONFIG).read_text())
