"""The bundle's manifest (DESIGN section 3): the file names of a bundle, ``manifest.json`` as
pydantic models (``BundleManifest`` and its optional sections, each with its documented default)
and ``read_manifest``. What every part that reads a bundle shares: the registry, inference,
training and the command line."""
from __future__ import annotations

import json
import math
import re
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from service.errors import InvalidBundle
from service.geometry.blend import N_DP, prior_dp_bounds

MANIFEST = "manifest.json"
ENCODER, CLASSIFIER, REGRESSOR, GRAPH = "encoder.onnx", "classifier.onnx", "regressor.onnx", "graph.npz"
REQUIRED_FILES = (ENCODER, CLASSIFIER, REGRESSOR, GRAPH)
DECODER = "decoder.onnx"  # optional: the CAE's decoder, for the service's input-novelty score
#: optional: a second encoder for photos (``InferenceSpec.photo``), the same signature as ENCODER
PHOTO_ENCODER = "photo_encoder.onnx"
#: optional: a learned cut-out (``InferenceSpec.cutout``, ``service.imaging.segment``)
SEGMENTER = "segmenter.onnx"
#: the cut-out methods (``service.imaging.background.Cutout.method``) of an image that was already
#: on white, or that the client said needs no removal: such an image goes to ``encoder.onnx``, the
#: network trained on renders on white; every other cut-out (GrabCut, a box, the client's mask, an
#: alpha channel) is of a photo and goes to the photo encoder where the bundle has one
CLEAN_METHODS = frozenset({"none", "white-border"})
LATENT = 2048
LABEL_PATTERN = r"^[A-Za-z0-9._-]{1,64}$"
_SHA256 = r"^[0-9a-f]{64}$"
#: the most a manifest.json may weigh (the shipped ones are about 20 KiB)
MAX_MANIFEST_BYTES = 1 << 20
#: the kinds of input-novelty score a bundle may name (``service.inference.novelty``)
NoveltyKind = Literal["pixels", "silhouette"]
NOVELTY_KINDS: tuple[NoveltyKind, ...] = ("pixels", "silhouette")

def is_label(text: str) -> bool:
    """Whether ``text`` is a valid category or version label (and safe as one path component)."""
    return bool(re.fullmatch(LABEL_PATTERN, text)) and text not in (".", "..")


class _Open(BaseModel):
    model_config = ConfigDict(extra="allow")


class InputSpec(_Open):
    height: Literal[220]
    width: Literal[220]
    channels: Literal[1]
    normalisation: Any = None


class GraphSpec(_Open):
    nodes: int = Field(ge=2)
    ffd_grid: tuple[Literal[4], Literal[4], Literal[4]]
    symmetric: bool


class BaselineMetrics(_Open):
    dist3d: float
    iou: float


class Baselines(_Open):
    template: BaselineMetrics
    template_ffd: BaselineMetrics


class Metrics(_Open):
    accuracy: float = Field(ge=0, le=1)
    precision: float = Field(ge=0, le=1)
    recall: float = Field(ge=0, le=1)
    cae_mse: float
    kappa_mse: float
    dist3d: float
    iou: float
    baselines: Baselines


class BlendSpec(_Open):
    gain: float = Field(default=1.0, ge=0, le=1)  # service.geometry.blend's blend gain


class ShrinkSpec(_Open):
    #: per node c, the gain s_c in [0, 1] that kappa is moved towards c's bare kappa by
    #: (``service.geometry.blend.shrink_kappa``); absent means all 1, kappa as regressed
    node_gains: list[float] | None = None

    @field_validator("node_gains")
    @classmethod
    def _gains(cls, gains: list[float] | None) -> list[float] | None:
        if gains is not None and not all(0.0 <= g <= 1.0 for g in gains):
            raise ValueError("node gains must all be in [0, 1]")
        return gains

    def gain(self, node: int) -> float:
        """s_c of node ``node`` (1 without node gains)."""
        return 1.0 if self.node_gains is None else float(self.node_gains[int(node)])


class PriorSpec(_Open):
    """The support of the synthetic prior that the service projects kappa onto
    (``service.geometry.blend.project_kappa``). Absent (older bundles): dP bounds from the graph's
    pairwise dPs times ``DEFAULT_DP_SCALE`` (``service.geometry.blend.prior_dp_bounds``)."""

    dp_low: list[float] | None = None  # (96,) per coordinate of dP, in kappa's order
    dp_high: list[float] | None = None
    dp_scale: float | None = Field(default=None, gt=0)  # the sampler's, for the record

    @model_validator(mode="after")
    def _bounds(self) -> PriorSpec:
        low, high = self.dp_low, self.dp_high
        if (low is None) != (high is None):
            raise ValueError("prior: dp_low and dp_high come together")
        if low is not None and high is not None:
            if len(low) != N_DP or len(high) != N_DP:
                raise ValueError(f"prior: dp_low and dp_high need {N_DP} values each")
            if not all(math.isfinite(a) and math.isfinite(b) and a <= 0.0 <= b for a, b in zip(low, high, strict=True)):
                raise ValueError("prior: each dp_low <= 0 <= dp_high, finite")
        return self

    def dp_bounds(self, pairwise_dp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """((96,), (96,)) float64: the stored bounds, or those of the graph's ``pairwise_dp``."""
        if self.dp_low is not None and self.dp_high is not None:
            return np.asarray(self.dp_low, np.float64), np.asarray(self.dp_high, np.float64)
        return prior_dp_bounds(pairwise_dp)


class CalibrationSpec(_Open):
    """The classifier's calibration: ``template_confidence`` is ``softmax(logits / temperature)`` of
    the selected node (``training.learn.calibration``); absent: temperature 1, the raw softmax."""

    temperature: float = Field(default=1.0, gt=0, le=1000)


#: the novelty warning threshold of a bundle that names none: with kind pixels the autoencoder
#: reconstructs the input this many times worse than the synthetic test images on average. Renders
#: of the built-in models score about 1, photos cut out well 2-6, photos with clutter left in more
#: (benchmarks/bench_cutout.py prints the spread on the photo set)
DEFAULT_NOVELTY_WARNING = 4.0


class NoveltySpec(_Open):
    """The input-novelty score (``service.inference.novelty``): the decoder's raw error of the
    input of this ``kind`` over ``reference`` (its mean on the synthetic test images; absent: the
    metrics' ``cae_mse``, for kind ``pixels`` only), warned about above ``warning``. Absent
    (older bundles): pixels, ``cae_mse``, 4."""

    kind: NoveltyKind = "pixels"
    reference: float | None = Field(default=None, gt=0)
    warning: float = Field(default=DEFAULT_NOVELTY_WARNING, gt=0)

    @model_validator(mode="after")
    def _reference(self) -> NoveltySpec:
        if self.kind != "pixels" and self.reference is None:
            raise ValueError(f"novelty: kind {self.kind} needs a reference")
        return self

    def reference_for(self, metrics: Metrics) -> float | None:
        """The reference the raw error is divided by (None: no usable one)."""
        ref = self.reference if self.reference is not None else metrics.cae_mse
        return ref if ref > 0 else None


class PhotoPathSpec(_Open):
    """The photo path of a bundle that ships ``photo_encoder.onnx`` (``training.learn.photo_encoder``):
    an encoder trained on photo-like pictures, as the service cuts them out, through the bundle's
    own frozen heads. Images whose cut-out method is not one of ``CLEAN_METHODS`` go through it;
    ``temperature`` and ``novelty`` replace the bundle's ``calibration`` and ``novelty`` for them,
    fitted on photo-like pictures (absent: the bundle's own)."""

    temperature: float = Field(default=1.0, gt=0, le=1000)
    novelty: NoveltySpec | None = None
    #: what the photo encoder reads: the cut-out in grey (as ``encoder.onnx`` does), or its
    #: ``silhouette`` alone (``service.imaging.preprocess.silhouette``)
    input: Literal["grey", "silhouette"] = "grey"
    #: which template the photo path answers with (``service.inference.decision``): the
    #: classifier's arg max, or the node of least expected distance to the truth
    decision: Literal["argmax", "expected_distance"] = "argmax"
    #: with ``expected_distance``: choose among the classifier's this many most probable nodes
    #: (absent: among all)
    decision_candidates: int | None = Field(default=None, ge=1)
    #: with ``expected_distance``: the price w of a wrong index in the rule's loss,
    #: D[k, c] + w [k != c] (0: the distance alone; large: back to the arg max)
    decision_index_weight: float = Field(default=0.0, ge=0, le=1e6)


class CutoutSpec(_Open):
    """The learned cut-out of a bundle that ships ``segmenter.onnx`` (``service.imaging.segment``,
    ``training.learn.segmenter``): asked before GrabCut where the service would run GrabCut."""

    kind: Literal["segmenter"] = "segmenter"


class InferenceSpec(_Open):
    #: average the networks' answers for the image and its left-right mirror image
    #: (``service.inference.model.with_mirrors``); absent means no, the paper's single pass
    mirror: bool = False
    #: the photo path (``PhotoPathSpec``), present exactly when the bundle ships ``photo_encoder.onnx``
    photo: PhotoPathSpec | None = None
    #: the learned cut-out (``CutoutSpec``), present exactly when the bundle ships ``segmenter.onnx``
    cutout: CutoutSpec | None = None

    def encoder_reads(self, photo: bool) -> str:
        """What the encoder of the clean or the photo path reads (``service.imaging.preprocess.encoder_input``)."""
        return self.photo.input if photo and self.photo else "grey"


class BundleManifest(_Open):
    """``manifest.json``; fields beyond the contract's are kept as they are."""

    format_version: int = Field(ge=1)
    category: str = Field(pattern=LABEL_PATTERN)
    version: str = Field(pattern=LABEL_PATTERN)
    created_at: datetime
    input: InputSpec
    graph: GraphSpec
    files: dict[str, str]
    metrics: Metrics
    training: dict[str, Any]
    software: dict[str, Any]
    blend: BlendSpec = Field(default_factory=BlendSpec)  # optional: absent means gain 1, the paper's blend
    inference: InferenceSpec = Field(default_factory=InferenceSpec)  # optional: absent means one pass
    shrink: ShrinkSpec = Field(default_factory=ShrinkSpec)  # optional: absent means no node shrink
    prior: PriorSpec = Field(default_factory=PriorSpec)  # optional: absent means bounds from the graph
    calibration: CalibrationSpec = Field(default_factory=CalibrationSpec)  # optional: absent means T = 1
    novelty: NoveltySpec = Field(default_factory=NoveltySpec)  # optional: absent means pixels over cae_mse

    @field_validator("category", "version")
    @classmethod
    def _not_dots(cls, v: str) -> str:
        if v in (".", ".."):
            raise ValueError("'.' and '..' are not labels")
        return v

    @field_validator("files")
    @classmethod
    def _files(cls, files: dict[str, str]) -> dict[str, str]:
        for name, sha in files.items():
            if not is_label(name) or name == MANIFEST:
                raise ValueError(f"{name!r} is not a plain file name of the bundle")
            if not re.fullmatch(_SHA256, sha):
                raise ValueError(f"{name}: {sha!r} is not a lowercase hex sha256")
        missing = [n for n in REQUIRED_FILES if n not in files]
        if missing:
            raise ValueError(f"lacks {', '.join(missing)}")
        return files

    @model_validator(mode="after")
    def _one_gain_a_node(self) -> BundleManifest:
        gains = self.shrink.node_gains
        if gains is not None and len(gains) != self.graph.nodes:
            raise ValueError(f"shrink.node_gains has {len(gains)} values for {self.graph.nodes} graph nodes")
        return self

    @model_validator(mode="after")
    def _photo_path(self) -> BundleManifest:
        if (PHOTO_ENCODER in self.files) != (self.inference.photo is not None):
            raise ValueError(f"inference.photo and {PHOTO_ENCODER} in files go together: "
                             + ("the file is listed without the section" if PHOTO_ENCODER in self.files
                                else "the section is there without the file"))
        if (SEGMENTER in self.files) != (self.inference.cutout is not None):
            raise ValueError(f"inference.cutout and {SEGMENTER} in files go together: "
                             + ("the file is listed without the section" if SEGMENTER in self.files
                                else "the section is there without the file"))
        return self

    def uses_photo_path(self, method: str) -> bool:
        """Whether an image cut out by ``method`` goes through the photo encoder."""
        return self.inference.photo is not None and method not in CLEAN_METHODS

    def temperature_for(self, photo: bool) -> float:
        """The softmax temperature of the clean or the photo path."""
        return self.inference.photo.temperature if photo and self.inference.photo else self.calibration.temperature

    def decision_for(self, photo: bool) -> str:
        """The decision rule (``service.inference.decision``) of the clean or the photo path."""
        return self.inference.photo.decision if photo and self.inference.photo else "argmax"

    def candidates_for(self, photo: bool) -> int | None:
        """How many of the most probable nodes the decision rule chooses among (None: all)."""
        return self.inference.photo.decision_candidates if photo and self.inference.photo else None

    def index_weight_for(self, photo: bool) -> float:
        """The decision rule's price of a wrong index (``PhotoPathSpec.decision_index_weight``)."""
        return self.inference.photo.decision_index_weight if photo and self.inference.photo else 0.0

    def novelty_for(self, photo: bool) -> NoveltySpec:
        """The novelty score's spec of the clean or the photo path."""
        spec = self.inference.photo.novelty if photo and self.inference.photo else None
        return spec or self.novelty

    @property
    def n_nodes(self) -> int:
        return self.graph.nodes


def read_manifest(folder: Path) -> BundleManifest:
    """The parsed ``manifest.json`` of ``folder``; ``InvalidBundle`` naming each wrong field."""
    path = folder / MANIFEST
    if not path.is_file():
        raise InvalidBundle([f"no {MANIFEST}"])
    size = path.stat().st_size
    if size > MAX_MANIFEST_BYTES:
        raise InvalidBundle([f"{MANIFEST} has {size} bytes, more than the limit of {MAX_MANIFEST_BYTES}"])
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InvalidBundle([f"{MANIFEST} is not JSON: {e}"]) from None
    try:
        return BundleManifest.model_validate(raw)
    except ValidationError as e:
        raise InvalidBundle([f"{MANIFEST}: {'.'.join(str(p) for p in err['loc']) or '(root)'}: {err['msg']}"
                             for err in e.errors()]) from None


