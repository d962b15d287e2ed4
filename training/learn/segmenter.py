"""A bundle's learned cut-out (beyond the paper): ``segmenter.onnx``, trained on photo-like renders
of the bundle's own graph with their true masks (``service.imaging.segment`` says why and how the
service uses it).

The pictures: ``count`` samples drawn as the data writer draws them (``training.data.sampler``,
the category's views), rendered photo-like (``training.data.photo.render_photo``: colour, texture,
lights, floor, occluders, background, sensor) with the object's visible mask. Half of them
(``box_fraction``) are seen as the service sees a photo sent with a box: the region of a client-like
box (``training.data.write.jittered_box``) grown by ``BackgroundParams.box_margin``; the others
whole. Each region is resized to the network's 96 x 128 (``service.imaging.segment.network_input``),
its mask alike (the share of object in each pixel, the soft target).

Training: binary cross-entropy plus a soft Dice loss (the Dice term keeps thin parts, which are few
pixels), AdamW with a one-cycle schedule, each picture or its mirror image at random. The last
``held_out`` samples are not learnt: at the end, through the exported file, they are cut out whole
(no box) by the service's ``remove_background`` with and without the network, and the mask IoU with
the visible object (and the share below ``MIN_CUTOUT_IOU``, "lost") goes in the manifest. The new
version is the bundle with ``segmenter.onnx`` and ``inference.cutout``; every other file is kept byte
for byte. Its photo path, where it has one, learnt GrabCut's cut-outs: train one on a data set
written with ``image2mesh data --cutout-bundle`` (the same cut-outs as served) before shipping.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from service.bundle import SEGMENTER
from service.bundle.digest import sha256_file
from service.imaging.background import DEFAULT_PARAMS, box_region, remove_background
from service.imaging.segment import INPUT_HEIGHT, INPUT_WIDTH, Segmenter, network_input
from training.files import new_version
from training.learn.nets.segmenter import CHANNELS, SegmenterNet


@dataclass(frozen=True)
class SegmenterConfig:
    count: int = 6000
    held_out: int = 200
    epochs: int = 6
    batch_size: int = 32
    lr: float = 3e-3
    weight_decay: float = 1e-4
    #: share of the pictures seen as the region of a client-like box
    box_fraction: float = 0.5
    box_jitter: float = 0.15
    channels: tuple[int, ...] = CHANNELS
    #: the pictures' generators (``training.data.sampler.sample_rng``); not a data set's seed, so that
    #: the pictures differ from those of the data sets the photo path learns and is measured on
    seed: int = 1016
    threads: int | None = None
    workers: int | None = None


_STATE: dict[str, Any] = {}


def _init(graph_path: str, seed: int) -> None:
    from service.geometry.graph import load_graph
    from training.data import sampler
    from training.data.write import DataSettings, node_distances

    graph = load_graph(graph_path)
    settings = DataSettings(seed=seed)
    _STATE.update(graph=graph, settings=settings,
                  prior=sampler.fit_displacement_prior(graph, settings.sampler, seed=seed),
                  distances=node_distances(graph, settings))


def render_picture(sample_id: int, box_fraction: float, box_jitter: float, full: bool = False) -> tuple:
    """(network image (3, 96, 128) float32, soft mask (96, 128) uint8 0-255) of one sample, or with
    ``full`` (rgb (H, W, 3) uint8, visible (H, W) bool) at the renderer's size (held-out pictures)."""
    import trimesh

    from training.data import sampler
    from training.data.photo import render_photo
    from training.data.write import jittered_box, sample_view
    from training.render import MeshRenderer

    graph, settings = _STATE["graph"], _STATE["settings"]
    rng = sampler.sample_rng(settings.seed, int(sample_id))
    _, _, rec = sampler.sample_labelled(graph, _STATE["prior"], settings.sampler, rng, _STATE["distances"])
    view = sample_view(graph.category, rng)
    width, height = settings.render_size
    renderer = MeshRenderer(trimesh.Trimesh(rec.final, rec.faces, process=False), width=width, height=height)
    rgb, visible = render_photo(renderer.mesh, view, rng, width=width, height=height, renderer=renderer)
    if full:
        return rgb, visible
    if rng.random() < box_fraction:
        box = jittered_box(visible, box_jitter, rng)
        if box is not None:
            x0, y0, x1, y1 = box_region(box, rgb.shape, DEFAULT_PARAMS.box_margin)
            rgb, visible = rgb[y0:y1, x0:x1], visible[y0:y1, x0:x1]
    soft = cv2.resize(visible.astype(np.float32), (INPUT_WIDTH, INPUT_HEIGHT), interpolation=cv2.INTER_AREA)
    return network_input(rgb)[0], np.round(255 * soft).astype(np.uint8)


def _render(job: tuple[int, float, float, bool]) -> tuple:
    return render_picture(*job)


def render_pictures(graph_path: Path, config: SegmenterConfig, ids: np.ndarray, *, full: bool = False) -> list[tuple]:
    """``render_picture`` of each of ``ids``, in ``config.workers`` processes."""
    jobs = [(int(i), config.box_fraction, config.box_jitter, full) for i in ids]
    workers = max(1, min(config.workers or os.cpu_count() or 1, len(jobs)))
    if workers == 1:
        _init(str(graph_path), config.seed)
        try:
            return [_render(j) for j in jobs]
        finally:
            _STATE.clear()
    with mp.get_context("fork").Pool(workers, initializer=_init, initargs=(str(graph_path), config.seed)) as pool:
        return pool.map(_render, jobs, chunksize=max(1, len(jobs) // (8 * workers)))


def dice_bce(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy plus the soft Dice loss of ``logits`` against ``target`` in [0, 1]."""
    p = torch.sigmoid(logits)
    dice = 1 - (2 * (p * target).sum((1, 2, 3)) + 1) / (p.sum((1, 2, 3)) + target.sum((1, 2, 3)) + 1)
    return F.binary_cross_entropy_with_logits(logits, target) + dice.mean()


def train_segmenter(images: np.ndarray, masks: np.ndarray, config: SegmenterConfig,
                    say: Callable[[str], None] = print) -> tuple[SegmenterNet, list[dict[str, float]]]:
    """The network fitted on ``images`` (N, 3, 96, 128) float32 and ``masks`` (N, 96, 128) uint8."""
    torch.manual_seed(config.seed)
    if config.threads:
        torch.set_num_threads(config.threads)
    net = SegmenterNet(config.channels)
    x_all = torch.from_numpy(images)
    y_all = torch.from_numpy(masks)[:, None]
    n = len(x_all)
    steps = max(1, n // config.batch_size)
    optimiser = torch.optim.AdamW(net.parameters(), config.lr, weight_decay=config.weight_decay)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, config.lr, total_steps=config.epochs * steps)
    generator = torch.Generator().manual_seed(config.seed)
    log = []
    for epoch in range(1, config.epochs + 1):
        t0, total = time.perf_counter(), 0.0
        net.train()
        order = torch.randperm(n, generator=generator)
        for s in range(steps):
            idx = order[s * config.batch_size:(s + 1) * config.batch_size]
            x, y = x_all[idx], y_all[idx].float() / 255
            flip = torch.rand(len(idx), generator=generator) < 0.5
            x, y = torch.where(flip[:, None, None, None], x.flip(3), x), torch.where(flip[:, None, None, None],
                                                                                     y.flip(3), y)
            loss = dice_bce(net(x), y)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            total += loss.item()
        log.append({"epoch": epoch, "train_loss": total / steps, "seconds": round(time.perf_counter() - t0, 1)})
        say(f"segmenter: epoch {epoch}/{config.epochs}: loss {total / steps:.4f} ({log[-1]['seconds']:.0f} s)")
    net.eval()
    return net, log


def cutout_quality(pictures: list[tuple[np.ndarray, np.ndarray]], segmenter: Segmenter | None) -> dict[str, float]:
    """Mean and median mask IoU with the visible object, and the share "lost" (IoU under
    ``MIN_CUTOUT_IOU``), of the service's ``remove_background`` on whole pictures (no box), with the
    learned cut-out ``segmenter`` or GrabCut alone (None); ms a picture (median)."""
    from PIL import Image

    from training.data.write import MIN_CUTOUT_IOU

    ious, ms = [], []
    for rgb, visible in pictures:
        gray = np.asarray(Image.fromarray(rgb).convert("L"))
        t0 = time.perf_counter()
        cut = remove_background(gray, "grabcut", colour=rgb, segmenter=None if segmenter is None else segmenter.mask)
        ms.append(1000 * (time.perf_counter() - t0))
        mask = cut.mask if cut.mask is not None else np.zeros_like(visible)
        union = (mask | visible).sum()
        ious.append(float((mask & visible).sum() / union) if union else 1.0)
    iou = np.array(ious)
    return {"iou": float(iou.mean()), "median_iou": float(np.median(iou)), "lost": float(np.mean(iou < MIN_CUTOUT_IOU)),
            "ms": float(np.median(ms)), "pictures": len(iou)}


def segmenter_bundle(bundle: Path, out_root: Path, version: str, config: SegmenterConfig | None = None, *,
                     say: Callable[[str], None] = print) -> Path:
    """``out_root/<category>/<version>``: ``bundle`` with a learned cut-out (module docstring)."""
    from service.serving import validate_bundle
    from training.learn.export import export_onnx

    config = config or SegmenterConfig()
    if config.count <= config.held_out or config.held_out < 1:
        raise ValueError(f"count ({config.count}) must exceed held_out ({config.held_out}), which is at least 1")
    bundle = Path(bundle)
    t_start = time.perf_counter()
    with new_version(bundle, out_root, version) as (staging, manifest):
        if SEGMENTER in manifest["files"]:
            raise ValueError(f"{bundle}: the bundle has a learned cut-out already; start from one without")
        graph = staging / "graph.npz"
        ids = np.arange(config.count)
        t0 = time.perf_counter()
        train = render_pictures(graph, config, ids[:-config.held_out])
        held = render_pictures(graph, config, ids[-config.held_out:], full=True)
        seconds_render = time.perf_counter() - t0
        say(f"segmenter: {len(train)} pictures to learn, {len(held)} held out ({seconds_render:.0f} s)")
        t0 = time.perf_counter()
        net, log = train_segmenter(np.stack([p[0] for p in train]), np.stack([p[1] for p in train]), config, say)
        seconds_train = time.perf_counter() - t0
        export_onnx(net, torch.zeros(2, 3, INPUT_HEIGHT, INPUT_WIDTH), staging / SEGMENTER, "image", "logits")
        manifest["files"][SEGMENTER] = sha256_file(staging / SEGMENTER)
        quality = {"grabcut": cutout_quality(held, None),
                   "segmenter": cutout_quality(held, Segmenter.load(staging / SEGMENTER, config.threads))}
        grab, learned = quality["grabcut"], quality["segmenter"]
        say(f"segmenter: held-out pictures, mask IoU / lost: GrabCut {grab['iou']:.3f} / {100 * grab['lost']:.0f} %, "
            f"learned {learned['iou']:.3f} / {100 * learned['lost']:.0f} %")
        previous = manifest["version"]
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest.setdefault("inference", {})["cutout"] = {"kind": "segmenter"}
        manifest["training"]["segmenter"] = {
            "from_version": previous, "config": asdict(config), "log": log, "held_out": quality,
            "note": "the photo-like metrics are the source version's, measured on GrabCut's cut-outs",
            "seconds": {"render": round(seconds_render, 1), "train": round(seconds_train, 1),
                        "all": round(time.perf_counter() - t_start, 1)}}
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    target = Path(out_root) / manifest["category"] / version
    say(f"segmenter: {target} ({time.perf_counter() - t_start:.0f} s)")
    return target
