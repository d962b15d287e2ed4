"""A loaded bundle version: its manifest, graph and three ONNX sessions, created once.

Mirror averaging (a bundle's ``inference.mirror``): every model of a category is mirror-symmetric
about its plane X = 0 (DESIGN section 2), so the left-right mirror image of a view is a view of
the same object from the mirrored viewpoint, with the same node c and the same kappa (dP is of the
symmetric lattice, alpha of whole nodes). Such a bundle runs each image and its mirror image as one
batch and averages the two answers, logits and kappa: the networks' errors on the two views are
partly independent, so the average is the better estimate of both.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import onnxruntime as ort

from service.bundle import (
    CLASSIFIER,
    DECODER,
    ENCODER,
    GRAPH,
    PHOTO_ENCODER,
    REGRESSOR,
    SEGMENTER,
    BundleManifest,
    read_manifest,
)
from service.bundle.digest import sha256_file
from service.errors import InvalidBundle
from service.geometry.graph import CategoryGraph, load_graph
from service.imaging.segment import Segmenter
from service.inference.batching import HeadsBatcher, timed_run
from service.inference.decision import choose, distance_matrix, softmax
from service.inference.novelty import raw_errors
from service.inference.sessions import SessionConfig, create_session


@dataclass(frozen=True)
class Prediction:
    """The networks' answer for one image: logits (K,), kappa (96 + K,), both float32; the
    bundle's softmax temperature (``manifest.calibration``) for the confidence; ``distances``
    (K, K) where the path decides by expected distance (``service.inference.decision``)."""

    logits: np.ndarray
    kappa: np.ndarray
    temperature: float = 1.0
    distances: np.ndarray | None = None
    #: with ``distances``: choose among this many most probable nodes (None: all)
    candidates: int | None = None
    #: with ``distances``: the price of a wrong index in the rule's loss (``decision.choose``)
    index_weight: float = 0.0

    @property
    def argmax(self) -> int:
        """The classifier's most probable template."""
        return int(np.argmax(self.logits))

    @cached_property
    def node(self) -> int:
        """The selected template: the arg max, or the node of least expected distance (once)."""
        return int(choose(self.logits, self.temperature, self.distances, self.candidates, self.index_weight))

    @property
    def decision(self) -> str:
        return "argmax" if self.distances is None else "expected_distance"

    def probability(self, node: int) -> float:
        """Calibrated softmax probability of ``node``, ``softmax(logits / T)[node]``."""
        return float(softmax(self.logits, self.temperature)[node])

    @property
    def confidence(self) -> float:
        """Calibrated softmax probability of the selected template."""
        return self.probability(self.node)


def with_mirrors(images: np.ndarray) -> np.ndarray:
    """(2N, 1, H, W): network images (N, 1, H, W) followed by their left-right mirror images."""
    return np.concatenate([images, images[..., ::-1]])


def merge_mirrors(out: np.ndarray, mirror: bool) -> np.ndarray:
    """(N, ...) float32: the mean of the two halves of an answer (2N, ...) to ``with_mirrors``, or
    ``out`` itself where ``mirror`` is false."""
    if not mirror:
        return out
    n = len(out) // 2
    return ((out[:n].astype(np.float64) + out[n:]) / 2).astype(np.float32)


@dataclass(frozen=True)
class LoadedModel:
    """One version of one category, ready to serve; immutable, shared by concurrent requests."""

    category: str
    version: str
    path: Path
    manifest: BundleManifest
    graph: CategoryGraph
    encoder: ort.InferenceSession
    classifier: ort.InferenceSession
    regressor: ort.InferenceSession
    #: (low, high) (96,) float64 each: the dP bounds kappa is projected onto before the geometry
    dp_bounds: tuple[np.ndarray, np.ndarray]
    #: the CAE's decoder where the bundle ships one (``decoder.onnx``), for the input-novelty score
    decoder: ort.InferenceSession | None = None
    #: concurrent requests' heads run together (``service.inference.batching``); None: each alone
    batcher: HeadsBatcher | None = None
    #: the photo path's encoder where the bundle ships one (``manifest.inference.photo``)
    photo_encoder: ort.InferenceSession | None = None
    #: the graph's ``decision.distance_matrix`` where a path decides by expected distance
    distances: np.ndarray | None = None
    #: the learned cut-out where the bundle ships one (``manifest.inference.cutout``)
    segmenter: Segmenter | None = None

    def distances_for(self, photo: bool) -> np.ndarray | None:
        """The graph's distance matrix where the clean or the photo path decides by expected
        distance (``service.inference.decision``), else None (the arg max)."""
        return self.distances if self.manifest.decision_for(photo) == "expected_distance" else None

    @property
    def providers(self) -> list[str]:
        return list(self.encoder.get_providers())

    def encode(self, images: np.ndarray, photo: bool = False) -> np.ndarray:
        """latent (N, 2048) float32 from network images (N, 1, 220, 220) float32, by the photo
        encoder where ``photo`` and the bundle has one (``uses_photo_path``)."""
        encoder = self.photo_encoder if photo and self.photo_encoder is not None else self.encoder
        return encoder.run(["latent"], {"image": images})[0]

    def uses_photo_path(self, method: str) -> bool:
        """Whether an image cut out by ``method`` goes through the photo encoder."""
        return self.photo_encoder is not None and self.manifest.uses_photo_path(method)

    def classify(self, latent: np.ndarray) -> np.ndarray:
        """logits (N, K) float32."""
        return self.classifier.run(["logits"], {"latent": latent})[0]

    def regress(self, latent: np.ndarray) -> np.ndarray:
        """kappa (N, 96 + K) float32."""
        return self.regressor.run(["kappa"], {"latent": latent})[0]

    def novelty(self, images: np.ndarray, latent: np.ndarray, photo: bool = False) -> float | None:
        """How far the first of network images (N, 1, 220, 220) is from the training images: the
        decoder's raw error of it (``service.inference.novelty``, of the bundle's ``novelty.kind``)
        over its reference on the synthetic test set; about 1 for an image like the training
        set's, larger is farther. None without a decoder or a reference. ``photo``: the image
        went through the photo encoder, scored against the photo path's reference."""
        if self.decoder is None:
            return None
        return self.novelty_of(images, self.decoder.run(["reconstruction"], {"latent": latent[:1]})[0], photo)

    def novelty_of(self, images: np.ndarray, reconstruction: np.ndarray | None, photo: bool = False) -> float | None:
        """``novelty`` from the decoder's drawing (1, 1, H, W) of the first image's latent."""
        spec = self.manifest.novelty_for(photo)
        reference = spec.reference_for(self.manifest.metrics)
        if reconstruction is None or reference is None or reconstruction.shape != images[:1].shape:
            return None
        return float(raw_errors(spec.kind, images[:1], reconstruction)[0] / reference)

    @property
    def mirror(self) -> bool:
        """Whether this bundle averages each image's answers with its mirror image's."""
        return self.manifest.inference.mirror


def load_model(folder: Path, config: SessionConfig, *, verify: bool = True) -> LoadedModel:
    """Load the bundle in ``folder``: sessions and graph once. ``verify``: re-check every sha256,
    so that a stored file changed on disk is refused rather than served."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    if verify:
        bad = [n for n, sha in manifest.files.items() if not (folder / n).is_file() or sha256_file(folder / n) != sha]
        if bad:
            raise InvalidBundle([f"{n}: missing, or its sha256 differs from the manifest" for n in bad])
    graph = load_graph(folder / GRAPH)
    classifier, regressor = create_session(folder / CLASSIFIER, config), create_session(folder / REGRESSOR, config)
    decoder = create_session(folder / DECODER, config) if DECODER in manifest.files else None
    batcher = HeadsBatcher(timed_run(decoder, classifier, regressor)) if config.batching else None
    photo = create_session(folder / PHOTO_ENCODER, config) if PHOTO_ENCODER in manifest.files else None
    segmenter = Segmenter(create_session(folder / SEGMENTER, config)) if SEGMENTER in manifest.files else None
    return LoadedModel(category=manifest.category, version=manifest.version, path=folder, manifest=manifest,
                       graph=graph, encoder=create_session(folder / ENCODER, config), classifier=classifier,
                       regressor=regressor, dp_bounds=manifest.prior.dp_bounds(graph.pairwise_dp), decoder=decoder,
                       batcher=batcher, photo_encoder=photo, segmenter=segmenter,
                       distances=distance_matrix(graph) if manifest.decision_for(True) == "expected_distance" else None)
