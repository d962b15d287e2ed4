"""The synthetic data set on disk, and its loader.

``DIR/manifest.json``: format_version, category, nodes K, graph_sha256 (the graph.npz used),
seed, count, image {height 220, width 220, dtype uint8, preprocessing}, render, sampler,
split {train, test}, shards [{file, count, sha256}].

``DIR/shard-NNNNN.npz`` (loads with ``allow_pickle=False``):

==============  ======================  ===========================================================
``images``      (n, 220, 220) uint8     ``service.imaging.preprocess.preprocess`` of the render
``index``       (n,) int64              the node c, an integer label in 0..K-1
``kappa``       (n, 96 + K) float32     dP (32 x 3 row-major) then alphas over all K nodes
``view``        (n, 4) float32          azimuth, elevation, distance, fov of the camera
``sample_id``   (n,) int64              0..count-1
``split``       (n,) uint8              0 train (70 %), 1 test (30 %), fixed by the seed
``target``      (n, 220, 220) uint8     only in sets with photo-like or cluttered samples: the
                                        ``preprocess`` of the sample's clean render (grey Lambert on
                                        white, the camera without roll or other field of view),
                                        what the autoencoder learns to draw from the image
``background``  (n,) uint8              0 on white; 1 on clutter cut out by GrabCut; 2 on clutter
                                        GrabCut lost, cut out by the renderer's mask; 3 photo-like,
                                        cut out by GrabCut; 4 photo-like, GrabCut lost
==============  ======================  ===========================================================

A sample's ground-truth mesh is ``reconstruct(load_graph(graph.npz), index, kappa).final``.

Evaluation splits (``EVAL_SPLITS``; manifest ``eval``: count, splits {name: {kind, shards}}):
``DIR/eval-<split>-NNNNN.npz``, the same fields, every sample a test sample drawn again with the
same shape and viewpoint: ``clean`` on white as the paper's test images, ``photo`` photo-like.
``load_dataset(DIR, split)`` loads one.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from service.errors import Image2MeshError

FORMAT_VERSION = 1
MANIFEST = "manifest.json"
FIELDS = ("images", "index", "kappa", "view", "sample_id", "split", "background")
EVAL_SPLITS = ("clean", "photo")


def shard_name(shard: int, split: str | None = None) -> str:
    """The file of shard ``shard`` of the set (``split`` None) or of an evaluation split."""
    return f"shard-{shard:05d}.npz" if split is None else f"eval-{split}-{shard:05d}.npz"


def eval_splits(manifest: dict) -> tuple[str, ...]:
    """The evaluation splits a data set's manifest holds (none for sets written without them)."""
    return tuple(name for name in EVAL_SPLITS if name in ((manifest.get("eval") or {}).get("splits") or {}))


@dataclass(frozen=True)
class Dataset:
    images: np.ndarray
    index: np.ndarray
    kappa: np.ndarray
    view: np.ndarray
    sample_id: np.ndarray
    split: np.ndarray
    background: np.ndarray
    manifest: dict
    target: np.ndarray | None = None  # the clean renders (module docstring), where the set has them

    def __len__(self) -> int:
        return len(self.index)

    @property
    def clean(self) -> np.ndarray:
        """(n, 220, 220) uint8: each sample's clean render, the image itself where it is one."""
        return self.images if self.target is None else self.target

    def subset(self, mask: np.ndarray) -> Dataset:
        return Dataset(*(getattr(self, f)[mask] for f in FIELDS), manifest=self.manifest,
                       target=None if self.target is None else self.target[mask])

    def train(self) -> Dataset:
        return self.subset(self.split == 0)

    def test(self) -> Dataset:
        return self.subset(self.split == 1)


def load_dataset(folder: Path, split: str | None = None) -> Dataset:
    """All shards of a complete set (or of its evaluation split ``split``), concatenated in sample
    order; Image2MeshError if incomplete or when the set has no such split."""
    folder = Path(folder)
    mpath = folder / MANIFEST
    if not mpath.is_file():
        raise Image2MeshError(f"{folder}: no {MANIFEST}; is the data set complete?")
    manifest = json.loads(mpath.read_text())
    if manifest.get("format_version") != FORMAT_VERSION:
        raise Image2MeshError(f"{mpath}: format_version {manifest.get('format_version')}, want {FORMAT_VERSION}")
    shards = manifest["shards"]
    if split is not None:
        if split not in eval_splits(manifest):
            have = ", ".join(eval_splits(manifest)) or "none"
            raise Image2MeshError(f"{folder}: no evaluation split {split!r} (it has: {have}); write the set again "
                                  "with an evaluation count (image2mesh data --eval-count N)")
        shards = manifest["eval"]["splits"][split]["shards"]
    parts: dict[str, list[np.ndarray]] = {f: [] for f in (*FIELDS, "target")}
    for shard in shards:
        with np.load(folder / shard["file"], allow_pickle=False) as z:
            for f in FIELDS:
                # sets written before the background option have no such array: all on white
                parts[f].append(z[f] if f in z.files else np.zeros(len(z["index"]), np.uint8))
            if "target" in z.files:
                parts["target"].append(z["target"])
    if parts["target"] and len(parts["target"]) != len(shards):
        raise Image2MeshError(f"{folder}: some shards have clean renders, others not; run the writer again")
    targets = parts.pop("target")
    target = np.concatenate(targets) if targets else None
    arrays = {f: np.concatenate(v) for f, v in parts.items()}
    order = np.argsort(arrays["sample_id"], kind="stable")
    return Dataset(**{f: a[order] for f, a in arrays.items()}, manifest=manifest,
                   target=None if target is None else target[order])
