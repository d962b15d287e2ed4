"""Write a synthetic training set of a category graph (paper section 3.2; format in ``dataset``).

Each sample: (c, kappa) from ``sampler``; its ground-truth mesh is the service's own
``reconstruct(graph, c, kappa).final``; rendered by ``render.MeshRenderer`` (grayscale Lambert,
white background, 256 x 192 as in the paper, or ``render_scale`` times that) from a random
viewpoint of the category's range (``VIEW_RANGES``); then ``service.imaging.preprocess.preprocess``
on the rendered image alone, exactly what the service does to the same picture sent with
``background=none`` (object pixels are at most 204, so the white-level mask equals the
renderer's object mask).

With ``backgrounds > 0``, that fraction of the samples (chosen by their own generator) is put on
a random cluttered background (``random_background``: a grey gradient, low-frequency noise and a
few rectangles) and cut out again by the service's own GrabCut (``remove_background(...,
"grabcut")``) before ``preprocess``, so the networks also learn from the masks GrabCut really
produces on a photo, not only from perfect ones.

With ``photo > 0``, that fraction is rendered photo-like instead (``training.data.photo``: colour,
texture, lights, shadows, roll, field of view, truncation, occluders, background and sensor drawn
at random) and goes the way a photo goes through the service: the decoder's grey conversion, the
service's GrabCut in colour, the shared preprocessing. With ``photo == 0`` no draw is made for
it, so today's data sets come out byte for byte as before. With ``photo_box`` set, GrabCut starts
from a box as a client sends one (``jittered_box``: the visible object's bounding box, each side
moved out or in by a random share of the box's size) instead of the whole picture; the picture
itself is drawn as without it, so the two kinds of set hold the same photos cut out two ways.
Where GrabCut lost the object (its mask under ``MIN_CUTOUT_IOU`` of the visible object's), the
training picture is cut out by the renderer's visible mask instead, or with ``lost_cutouts =
"served"`` kept as GrabCut cut it, so the networks also learn the pictures a lost cut-out brings.

With ``eval_count > 0``, the first ``eval_count`` test samples (in sample order) are rendered
again as two evaluation splits of the same shapes and viewpoints (``EVAL_SPLITS``): ``clean``,
the paper's kind of test image (grey Lambert on white, whatever ``photo`` and ``backgrounds``
say), and ``photo``, every one photo-like; ``image2mesh evaluate`` reports Table 1 on both. They
are written after the main shards (``eval-<split>-NNNNN.npz``) and do not change the set's
identity, so an existing set gains them by running the writer again with ``eval_count``.

A set with photo-like or cluttered samples also stores each sample's clean render (``target``,
``clean_target``): the autoencoder learns to draw the object as the paper's renders show it from
whatever the picture looks like, so its latent holds the shape and not the paint, the lights or the
background. Shards of an older set of this kind gain it when the writer runs again (from their
stored labels and views; the pictures are kept).

Shards of ``shard_size`` samples are written by worker processes, each to a temporary file then
renamed; the manifest comes last. Rerunning with the same graph, seed and count keeps the shards
already complete (checked by their sha256) and writes only the missing ones, so an interrupted
run resumes. An output folder holding a different set is refused, never overwritten.
"""
from __future__ import annotations

import functools
import json
import multiprocessing as mp
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import trimesh
from threadpoolctl import threadpool_limits

from service.bundle.digest import sha256_file
from service.errors import Image2MeshError
from service.geometry.graph import CategoryGraph, load_graph
from service.geometry.reconstruct import reconstruct
from service.imaging.background import Box, SegmentFn, mask_box, remove_background
from service.imaging.preprocess import SIZE, preprocess
from service.imaging.segment import Segmenter
from training.render import DEFAULT_HEIGHT, DEFAULT_WIDTH, MeshRenderer, View

from . import sampler
from .dataset import EVAL_SPLITS, FORMAT_VERSION, MANIFEST, shard_name
from .photo import DEFAULT_PHOTO, render_photo

#: (elevation low, high) in degrees per category; azimuth is uniform all round everywhere
VIEW_RANGES: dict[str, tuple[float, float]] = {
    "aeroplane": (-15.0, 45.0),
    "chair": (5.0, 40.0),
    "diningtable": (5.0, 40.0),
    "sofa": (5.0, 40.0),
}
DEFAULT_ELEVATION = (0.0, 30.0)
DISTANCE = (1.9, 2.6)
FOV = 30.0
TEST_FRACTION = 0.3
MIN_CUTOUT_IOU = 0.5  # a GrabCut mask this far from the object's counts as lost
LOST_CUTOUTS = ("mask", "served")  # DataSettings.lost_cutouts
MAX_BOX_JITTER = 0.5  # photo_box: a client box off by more than half its size is no box


EVAL_KINDS = {"clean": "grey Lambert headlight on white, the paper's test images",
              "photo": "photo-like (training.data.photo), cut out by the service's GrabCut in colour"}


class DatasetError(Image2MeshError):
    """An output folder or input that the data writer cannot use."""


@dataclass(frozen=True)
class DataSettings:
    count: int = 5000
    seed: int = 0
    shard_size: int = 500
    backgrounds: float = 0.0  # fraction of samples on a random background, cut out by GrabCut
    #: fraction of samples rendered photo-like (``training.data.photo``: colour, texture, lights,
    #: background, camera and sensor at random) and cut out by the service's GrabCut in colour
    photo: float = 0.0
    sampler: sampler.SamplerSettings = field(default_factory=sampler.SamplerSettings)
    #: the renderer draws (256 s) x (192 s) pixels; 1 is the paper's size. A car seen from the
    #: front covers about 90 x 70 of the paper's pixels, which ``preprocess`` blows up to 220:
    #: blocky inputs, unlike a photo, which it shrinks. Beyond the paper when above 1.
    render_scale: int = 1
    #: test samples rendered again into the ``clean`` and ``photo`` evaluation splits (0: none)
    eval_count: int = 0
    #: photo-like pictures are cut out from a client-like box (``jittered_box``), each side moved
    #: by up to this share of the box's size (None: no box, GrabCut on the whole picture)
    photo_box: float | None = None
    #: what a training picture becomes when GrabCut lost the object (code 4): "mask", cut out by
    #: the renderer's visible mask instead (no request gets that), or "served", kept as GrabCut cut
    #: it, what the service would see. The photo-like evaluation split is always as served.
    lost_cutouts: str = "mask"
    #: a bundle's learned cut-out (``segmenter.onnx``, ``service.imaging.segment``): the photo-like
    #: pictures are cut out as that bundle serves them, the network before GrabCut (None: GrabCut)
    segmenter: str | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.photo <= 1.0 or not 0.0 <= self.backgrounds <= 1.0:
            raise DatasetError(f"photo and backgrounds are fractions in [0, 1], got {self.photo}, {self.backgrounds}")
        if self.photo_box is not None and not 0.0 <= self.photo_box <= MAX_BOX_JITTER:
            raise DatasetError(f"photo_box is a share of the box's size in [0, {MAX_BOX_JITTER}], got {self.photo_box}")
        if self.lost_cutouts not in LOST_CUTOUTS:
            raise DatasetError(f"lost_cutouts is one of {', '.join(LOST_CUTOUTS)}, got {self.lost_cutouts!r}")
        if int(self.eval_count) != self.eval_count or self.eval_count < 0:
            raise DatasetError(f"eval_count must be a whole number >= 0, got {self.eval_count}")
        if int(self.render_scale) != self.render_scale or self.render_scale < 1:
            raise DatasetError(f"render_scale must be a whole number >= 1, got {self.render_scale}")

    @property
    def render_size(self) -> tuple[int, int]:
        """(width, height) of the rendered pictures, before ``preprocess``."""
        return DEFAULT_WIDTH * int(self.render_scale), DEFAULT_HEIGHT * int(self.render_scale)


def settings_from_manifest(manifest: dict) -> DataSettings:
    """The ``DataSettings`` a data set was written with, from its manifest's ``settings``
    (fields this version does not know are dropped, missing ones take their defaults)."""
    raw = dict(manifest.get("settings", {}))
    known = {f.name for f in fields(sampler.SamplerSettings)}
    raw["sampler"] = sampler.SamplerSettings(**{k: v for k, v in raw.get("sampler", {}).items() if k in known})
    return DataSettings(**{k: v for k, v in raw.items() if k in {f.name for f in fields(DataSettings)}})


def sample_view(category: str, rng: np.random.Generator) -> View:
    lo, hi = VIEW_RANGES.get(category, DEFAULT_ELEVATION)
    return View(azimuth=float(rng.uniform(0, 360)), elevation=float(rng.uniform(lo, hi)),
                distance=float(rng.uniform(*DISTANCE)), fov=FOV)


def random_background(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """(height, width) uint8 clutter: a grey gradient, smooth noise and a few rectangles."""
    import cv2

    a, b = rng.uniform(40, 235, 2)
    ramp = np.linspace(0.0, 1.0, width)[None, :] if rng.random() < 0.5 else np.linspace(0.0, 1.0, height)[:, None]
    img = np.broadcast_to(a + (b - a) * ramp, (height, width)).astype(np.float64)
    coarse = rng.normal(0, rng.uniform(5, 35), (rng.integers(3, 9), rng.integers(3, 9)))
    img = img + cv2.resize(coarse, (width, height), interpolation=cv2.INTER_CUBIC)
    for _ in range(int(rng.integers(0, 4))):
        y0, x0 = int(rng.integers(0, height - 8)), int(rng.integers(0, width - 8))
        y1, x1 = y0 + int(rng.integers(8, height // 2)), x0 + int(rng.integers(8, width // 2))
        img[y0:y1, x0:x1] = rng.uniform(30, 250)
    return np.clip(img, 0, 255).astype(np.uint8)


def node_distances(graph: CategoryGraph, settings: DataSettings) -> sampler.NodeDistances | None:
    """The graph's node distances for nearest-node labels (None when they are off)."""
    if not settings.sampler.nearest_labels:
        return None
    return sampler.NodeDistances(graph, points=settings.sampler.label_points, seed=settings.seed)


def test_split(count: int, seed: int) -> np.ndarray:
    """(count,) uint8: 1 for the test samples, a fixed 30 % chosen by ``seed``."""
    order = np.random.default_rng([seed, 0x5E7]).permutation(count)
    split = np.zeros(count, np.uint8)
    split[order[: int(round(TEST_FRACTION * count))]] = 1
    return split


def render_sample(graph: CategoryGraph, prior: sampler.DisplacementPrior, settings: DataSettings,
                  sample_id: int, distances: sampler.NodeDistances | None = None, *, as_served: bool = False,
                  ) -> tuple[int, np.ndarray, np.ndarray, View, int]:
    """(c, kappa (96 + K,), image (220, 220) uint8, view, background) of one sample; background:
    0 on white, 1 on clutter cut out by GrabCut, 2 on clutter that GrabCut lost (cut out by the
    renderer's mask instead), 3 photo-like and cut out by GrabCut in colour, 4 photo-like and lost
    by GrabCut (cut out by the visible mask, or with ``as_served`` as GrabCut cut it: what the
    service would see, for the photo-like evaluation split). ``distances``: the graph's
    ``sampler.NodeDistances``, which nearest-node labels need (built from ``settings`` when None)."""
    rng = sampler.sample_rng(settings.seed, sample_id)
    if distances is None and settings.sampler.nearest_labels:
        distances = node_distances(graph, settings)
    node, kappa, rec = sampler.sample_labelled(graph, prior, settings.sampler, rng, distances)
    view = sample_view(graph.category, rng)
    mesh = trimesh.Trimesh(rec.final, rec.faces, process=False)
    width, height = settings.render_size
    renderer = MeshRenderer(mesh, width=width, height=height)
    if settings.photo > 0 and rng.random() < settings.photo:
        return (node, kappa, *photo_input(renderer, view, rng, as_served=as_served or settings.lost_cutouts == "served",
                                          box_jitter=settings.photo_box, segmenter=segment_fn(settings.segmenter)))
    image, mask = renderer.render(view, return_mask=True)
    cluttered = settings.backgrounds > 0 and rng.random() < settings.backgrounds
    if not cluttered:
        return node, kappa, preprocess(image), view, 0
    photo = np.where(mask, image, random_background(rng, *image.shape))
    cut = remove_background(photo, "grabcut")
    if cut.mask is None or (cut.mask & mask).sum() < MIN_CUTOUT_IOU * (cut.mask | mask).sum():
        # GrabCut lost the object: a picture of clutter labelled as a shape teaches nothing
        return node, kappa, preprocess(photo, mask), view, 2
    return node, kappa, preprocess(cut.image, cut.mask), view, 1


def split_settings(settings: DataSettings, split: str) -> DataSettings:
    """The settings that render evaluation split ``split`` (``EVAL_SPLITS``) of a set written with
    ``settings``: the same shapes and viewpoints, drawn clean or photo-like."""
    if split not in EVAL_SPLITS:
        raise DatasetError(f"unknown evaluation split {split!r}; known: {', '.join(EVAL_SPLITS)}")
    return replace(settings, photo=1.0 if split == "photo" else 0.0, backgrounds=0.0)


def eval_ids(settings: DataSettings) -> np.ndarray:
    """The sample ids of the evaluation splits: the first ``eval_count`` test samples."""
    return np.flatnonzero(test_split(settings.count, settings.seed) == 1)[: settings.eval_count].astype(np.int64)


def needs_target(settings: DataSettings) -> bool:
    """Whether the set stores clean renders: it has photo-like or cluttered samples."""
    return settings.photo > 0 or settings.backgrounds > 0


def clean_target(graph: CategoryGraph, settings: DataSettings, node: int, kappa: np.ndarray, view: View) -> np.ndarray:
    """(220, 220) uint8: the ``preprocess`` of a sample's clean render, the picture a sample on
    white would have had (grey Lambert headlight, the camera of ``view``)."""
    rec = reconstruct(graph, int(node), np.asarray(kappa, np.float64))
    width, height = settings.render_size
    return preprocess(MeshRenderer(trimesh.Trimesh(rec.final, rec.faces, process=False), width=width,
                                   height=height).render(view))


def draw_samples(graph: CategoryGraph, settings: DataSettings, ids: np.ndarray) -> list[tuple]:
    """``render_sample`` of each of ``ids``, drawn like a data set written with ``settings`` on
    ``graph`` (its displacement prior and node distances made once); the export-time calibrations'
    fresh draws."""
    prior = sampler.fit_displacement_prior(graph, settings.sampler, seed=settings.seed)
    distances = node_distances(graph, settings)
    return [render_sample(graph, prior, settings, int(i), distances) for i in ids]


def jittered_box(visible: np.ndarray, jitter: float, rng: np.random.Generator) -> Box | None:
    """A box around the visible object as a client draws one: its bounding box with each side
    moved out by up to ``jitter`` of the box's size, or in by up to half that (a hand-drawn or
    detected box is more often loose than tight), kept inside the picture; None when nothing is
    visible. Four draws from ``rng``, even with ``jitter`` 0."""
    box = mask_box(visible)
    moves = rng.uniform(-0.5 * jitter, jitter, 4)
    if box is None:
        return None
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    height, width = visible.shape
    x0, x1 = x0 - moves[0] * w, x1 + moves[2] * w
    y0, y1 = y0 - moves[1] * h, y1 + moves[3] * h
    x0, y0 = max(0, int(round(x0))), max(0, int(round(y0)))
    x1, y1 = min(width, max(x0 + 1, int(round(x1)))), min(height, max(y0 + 1, int(round(y1))))
    return x0, y0, x1, y1


@functools.lru_cache(maxsize=4)
def _segmenter(path: str) -> Segmenter:
    return Segmenter.load(Path(path))


def segment_fn(path: str | None) -> SegmentFn | None:
    """The learned cut-out of the ``segmenter.onnx`` at ``path`` (loaded once a process), None
    without one."""
    return None if path is None else _segmenter(str(path)).mask


def photo_input(renderer: MeshRenderer, view: View, rng: np.random.Generator, *,
                as_served: bool = False, box_jitter: float | None = None,
                segmenter: SegmentFn | None = None) -> tuple[np.ndarray, View, int]:
    """(network image (220, 220) uint8, view, background code 3 or 4) of a photo-like render,
    treated as the service treats a photo: grey as decoding makes it, the service's GrabCut in
    colour (from a ``jittered_box`` when ``box_jitter`` is set, as for a request with a box), the
    shared preprocessing (``segmenter``: a bundle's learned cut-out, before GrabCut, as that
    bundle serves a photo). A cut-out GrabCut lost (code 4) is replaced by the visible mask (a
    training image of clutter teaches nothing), unless ``as_served``."""
    from PIL import Image

    rgb, visible = render_photo(renderer.mesh, view, rng, width=renderer.width, height=renderer.height,
                                renderer=renderer)
    gray = np.asarray(Image.fromarray(rgb).convert("L"))
    box = None if box_jitter is None else jittered_box(visible, box_jitter, rng)
    cut = remove_background(gray, "grabcut", colour=rgb, box=box, segmenter=segmenter)
    lost = cut.mask is None or (cut.mask & visible).sum() < MIN_CUTOUT_IOU * (cut.mask | visible).sum()
    if as_served:
        return preprocess(cut.image, cut.mask), view, 4 if lost else 3
    if not visible.any():
        return preprocess(gray), view, 4
    if lost:
        return preprocess(gray, visible), view, 4
    return preprocess(cut.image, cut.mask), view, 3


# Set in the parent before the workers fork; read-only in the workers.
_STATE: dict = {}


def _shard_ids(settings: DataSettings, part: str, shard: int) -> np.ndarray:
    """The sample ids of shard ``shard`` of ``part``: "main" (the set) or an evaluation split."""
    ids = np.arange(settings.count) if part == "main" else eval_ids(settings)
    return ids[shard * settings.shard_size:(shard + 1) * settings.shard_size]


def _write_shard(job: tuple[str, int]) -> dict:
    part, shard = job
    graph, prior, settings, out, split, distances = (
        _STATE[k] for k in ("graph", "prior", "settings", "out", "split", "distances"))
    ids = _shard_ids(settings, part, shard)
    targets = part == "main" and needs_target(settings)
    if part != "main":
        settings = split_settings(settings, part)
    n, K = len(ids), graph.n_nodes
    images = np.empty((n, SIZE, SIZE), np.uint8)
    index = np.empty(n, np.int64)
    kappa = np.empty((n, 96 + K), np.float32)
    views = np.empty((n, 4), np.float32)
    background = np.zeros(n, np.uint8)
    with threadpool_limits(1):
        for j, sid in enumerate(ids):
            index[j], kappa[j], images[j], v, background[j] = render_sample(graph, prior, settings, int(sid), distances,
                                                                            as_served=part == "photo")
            views[j] = (v.azimuth, v.elevation, v.distance, v.fov)
        arrays = {"images": images, "index": index, "kappa": kappa, "view": views, "sample_id": ids.astype(np.int64),
                  "split": split[ids], "background": background}
        if targets:
            arrays["target"] = _targets(graph, settings, arrays)
    return _save_shard(out / shard_name(shard, None if part == "main" else part), arrays) | {"part": part,
                                                                                               "shard": shard}


def _targets(graph: CategoryGraph, settings: DataSettings, arrays: dict) -> np.ndarray:
    """The clean renders of a shard's samples: the image itself for a sample on white."""
    target = arrays["images"].copy()
    for j in np.flatnonzero(arrays["background"] != 0):
        target[j] = clean_target(graph, settings, arrays["index"][j], arrays["kappa"][j],
                                 View(*(float(v) for v in arrays["view"][j])))
    return target


def _add_targets(job: tuple[str, int]) -> dict:
    """A complete shard written without clean renders, written again with them."""
    _, shard = job
    graph, settings, out = (_STATE[k] for k in ("graph", "settings", "out"))
    path = out / shard_name(shard)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    with threadpool_limits(1):
        arrays["target"] = _targets(graph, settings, arrays)
    return _save_shard(path, arrays) | {"part": "main", "shard": shard}


def _save_shard(path: Path, arrays: dict) -> dict:
    """Write ``arrays`` to ``path`` through a temporary file in the same folder, then rename."""
    fd, tmp = tempfile.mkstemp(prefix=".shard-", suffix=".npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, **arrays)
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)
    return {"file": path.name, "count": len(arrays["index"]), "sha256": sha256_file(path)}


def _run_job(job: tuple[str, int, bool]) -> dict:
    part, shard, only_targets = job
    return _add_targets((part, shard)) if only_targets else _write_shard((part, shard))


def _complete(path: Path, count: int) -> bool | None:
    """Whether ``path`` is a readable shard of ``count`` samples (a damaged one is written again):
    True, False, or None for a complete one without clean renders."""
    if not path.exists():
        return False
    try:
        with np.load(path, allow_pickle=False) as z:
            if len(z["sample_id"]) != count:
                return False
            return True if "target" in z.files else None
    except Exception:
        return False


def _identity(graph_sha: str, settings: DataSettings, category: str, K: int) -> dict:
    return {"format_version": FORMAT_VERSION, "category": category, "nodes": K, "graph_sha256": graph_sha,
            "seed": settings.seed, "count": settings.count, "shard_size": settings.shard_size,
            "backgrounds": settings.backgrounds,
            "sampler": sampler.describe(settings.sampler)} | (
            {"render_scale": int(settings.render_scale)} if settings.render_scale != 1 else {}) | (
            {"photo": settings.photo} if settings.photo > 0 else {}) | (
            {"photo_box": settings.photo_box} if settings.photo > 0 and settings.photo_box is not None else {}) | (
            {"lost_cutouts": settings.lost_cutouts}
            if settings.photo > 0 and settings.lost_cutouts != "mask" else {}) | (
            {"segmenter_sha256": sha256_file(Path(settings.segmenter))}
            if settings.photo > 0 and settings.segmenter is not None else {})


def write_dataset(graph_path: Path, out: Path, settings: DataSettings, *, workers: int | None = None,
                  progress: Callable[[int], None] | None = None) -> dict:
    """Write (or complete) the set; returns the manifest. ``progress(n)`` after each shard of n."""
    if settings.count < 1:
        raise DatasetError(f"count must be at least 1, got {settings.count}")
    graph_path = Path(graph_path)
    graph = load_graph(graph_path)
    graph_sha = sha256_file(graph_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    identity = _identity(graph_sha, settings, graph.category, graph.n_nodes)
    progress_file = out / ".progress.json"
    for existing in (out / MANIFEST, progress_file):
        if existing.exists():
            old = json.loads(existing.read_text())
            if {k: old.get(k) for k in identity} != identity:
                raise DatasetError(f"{out} already holds a different data set ({existing.name}); choose another --out")
    t0 = time.perf_counter()
    tmp = progress_file.with_suffix(".tmp")
    tmp.write_text(json.dumps(identity))
    tmp.replace(progress_file)
    split = test_split(settings.count, settings.seed)
    jobs = {part: -(-n // settings.shard_size)
            for part, n in (("main", settings.count), *((p, len(eval_ids(settings))) for p in EVAL_SPLITS))}
    done: dict[tuple[str, int], dict] = {}
    retarget = []
    for part, n_shards in jobs.items():  # resume: keep complete shards of this very set
        for s in range(n_shards):
            p = out / shard_name(s, None if part == "main" else part)
            n = len(_shard_ids(settings, part, s))
            state = _complete(p, n)
            if state is None and part == "main" and needs_target(settings):
                retarget.append((part, s, True))  # written before clean renders: add them
            elif state is not False:
                done[part, s] = {"file": p.name, "count": n, "sha256": sha256_file(p)}
                if progress:
                    progress(n)
    todo = retarget + [(part, s, False) for part, n_shards in jobs.items() for s in range(n_shards)
                       if (part, s) not in done and (part, s, True) not in retarget]
    prior = sampler.fit_displacement_prior(graph, settings.sampler, seed=settings.seed)
    _STATE.update(graph=graph, prior=prior, settings=settings, out=out, split=split,
                  distances=node_distances(graph, settings))
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    try:
        if workers == 1 or len(todo) <= 1:
            results = map(_run_job, todo)
            pool = None
        else:
            pool = mp.get_context("fork").Pool(workers)
            results = pool.imap_unordered(_run_job, todo)
        try:
            for info in results:
                done[info.pop("part"), info.pop("shard")] = info
                if progress:
                    progress(info["count"])
        finally:
            if pool is not None:
                pool.terminate()
    finally:
        _STATE.clear()
    manifest = {
        **identity,
        "graph_path": str(graph_path),
        "image": {"height": SIZE, "width": SIZE, "dtype": "uint8", "preprocessing": "service.imaging.preprocess"},
        "render": {"renderer": "trimesh+embree ray casting, Lambert headlight, two-sided",
                   "width": settings.render_size[0], "height": settings.render_size[1], "azimuth": [0.0, 360.0],
                   "elevation": list(VIEW_RANGES.get(graph.category, DEFAULT_ELEVATION)),
                   "distance": list(DISTANCE), "fov": FOV},
        "split": {"train": int((split == 0).sum()), "test": int((split == 1).sum()), "rule": "seeded permutation",
                  "test_fraction": TEST_FRACTION},
        "shards": [done["main", s] for s in range(jobs["main"])],
        "settings": asdict(settings),
        **({"photo_settings": asdict(DEFAULT_PHOTO)} if settings.photo > 0 else {}),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    if settings.eval_count:
        manifest["eval"] = {"count": len(eval_ids(settings)), "ids": "the first test samples in sample order",
                            "splits": {p: {"kind": EVAL_KINDS[p], "shards": [done[p, s] for s in range(jobs[p])]}
                                       for p in EVAL_SPLITS}}
    tmp = (out / MANIFEST).with_suffix(".tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    tmp.replace(out / MANIFEST)
    progress_file.unlink(missing_ok=True)
    return manifest
