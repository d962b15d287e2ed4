"""The bundle (DESIGN section 3): the one place that knows its layout, its manifest and its checks.

A bundle is a folder of ``manifest.json``, ``encoder.onnx``, ``classifier.onnx``,
``regressor.onnx`` and ``graph.npz`` (plus any further files the manifest lists). ``validate_bundle``
runs the checks of a push, in order, and raises ``InvalidBundle`` with every finding:

1. ``manifest.json`` parses into ``BundleManifest`` (labels, input 220 x 220 x 1, graph K, metrics);
2. every file is listed with its sha256 and matches it, nothing unlisted is there;
3. ``onnx.checker`` passes on each network, whose input and output names, dtypes and shapes
   match the contract for the manifest's K (the batch axis dynamic);
4. ``graph.npz`` loads without pickle and has K nodes of the manifest's category;
5. one smoke inference (batch of 2) through the three networks and the reconstruction is finite.
"""
from __future__ import annotations

import json
import math
import re
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from service.errors import GraphError, InvalidBundle
from service.geometry.blend import N_DP, prior_dp_bounds
from service.geometry.graph import load_graph
from service.geometry.reconstruct import reconstruct
from service.imaging.preprocess import SIZE, preprocess, to_network_input
from service.inference.sessions import SessionConfig, create_session
from service.registry.digest import sha256_file

MANIFEST = "manifest.json"
ENCODER, CLASSIFIER, REGRESSOR, GRAPH = "encoder.onnx", "classifier.onnx", "regressor.onnx", "graph.npz"
REQUIRED_FILES = (ENCODER, CLASSIFIER, REGRESSOR, GRAPH)
DECODER = "decoder.onnx"  # optional: the CAE's decoder, for the service's input-novelty score
LATENT = 2048
LABEL_PATTERN = r"^[A-Za-z0-9._-]{1,64}$"
_SHA256 = r"^[0-9a-f]{64}$"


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

    kind: Literal["pixels", "silhouette"] = "pixels"  # service.inference.novelty.NOVELTY_KINDS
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


class InferenceSpec(_Open):
    #: average the networks' answers for the image and its left-right mirror image
    #: (``service.inference.model.with_mirrors``); absent means no, the paper's single pass
    mirror: bool = False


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


def check_files(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems with the files: missing, sha256 differing from the manifest, unlisted ones."""
    problems = []
    for name, sha in manifest.files.items():
        p = folder / name
        if not p.is_file():
            problems.append(f"{name} is listed in the manifest but missing")
        elif sha256_file(p) != sha:
            problems.append(f"{name}: sha256 differs from the manifest")
    listed = set(manifest.files) | {MANIFEST}
    problems += [f"{p.name} is not listed in manifest.files" for p in sorted(folder.iterdir()) if p.name not in listed]
    return problems


def onnx_signatures(n_nodes: int) -> dict[str, tuple[tuple[str, tuple[int, ...]], tuple[str, tuple[int, ...]]]]:
    """file -> ((input name, shape without batch), (output name, shape without batch))."""
    return {
        ENCODER: (("image", (1, SIZE, SIZE)), ("latent", (LATENT,))),
        CLASSIFIER: (("latent", (LATENT,)), ("logits", (n_nodes,))),
        REGRESSOR: (("latent", (LATENT,)), ("kappa", (N_DP + n_nodes,))),
        DECODER: (("latent", (LATENT,)), ("reconstruction", (1, SIZE, SIZE))),
    }


#: operator domains a bundle's ONNX files may use: the standard ones, no custom operators
ONNX_DOMAINS = frozenset({"", "ai.onnx"})
#: the most a manifest.json may weigh (the shipped ones are about 20 KiB)
MAX_MANIFEST_BYTES = 1 << 20


def _self_contained(file: str, model: Any) -> list[str]:
    """Problems of an ONNX model that would read outside its file or need custom operators."""
    import onnx

    problems = []
    graphs = [model.graph, *(a.g for n in model.graph.node for a in n.attribute if a.type == onnx.AttributeProto.GRAPH)]
    tensors = [t for g in graphs for t in g.initializer]
    tensors += [a.t for g in graphs for n in g.node for a in n.attribute if a.type == onnx.AttributeProto.TENSOR]
    if any(t.data_location == onnx.TensorProto.EXTERNAL or t.external_data for t in tensors):
        problems.append(f"{file}: refers to external data files; a bundle's networks carry their weights inside")
    domains = {o.domain for o in model.opset_import} | {n.domain for g in graphs for n in g.node}
    if domains - ONNX_DOMAINS:
        problems.append(f"{file}: uses operator domains {sorted(domains - ONNX_DOMAINS)}; only the standard ONNX "
                        "operators are served")
    return problems


def _value_info_problems(file: str, what: str, info: Any, want: tuple[int, ...]) -> list[str]:
    import onnx

    t = info.type.tensor_type
    problems = []
    if t.elem_type != onnx.TensorProto.FLOAT:
        problems.append(f"{file}: {what} {info.name!r} is {onnx.TensorProto.DataType.Name(t.elem_type)}, want FLOAT")
    dims = list(t.shape.dim)
    if len(dims) != 1 + len(want):
        return problems + [f"{file}: {what} {info.name!r} has rank {len(dims)}, want {1 + len(want)}"]
    if dims[0].HasField("dim_value"):
        problems.append(f"{file}: {what} {info.name!r} has a fixed batch axis {dims[0].dim_value}, want dynamic")
    for d, w in zip(dims[1:], want, strict=True):
        if d.HasField("dim_value") and d.dim_value != w:
            shape = [x.dim_value if x.HasField("dim_value") else x.dim_param or "?" for x in dims]
            problems.append(f"{file}: {what} {info.name!r} has shape {shape}, want [N, {', '.join(map(str, want))}]")
            break
    return problems


def check_onnx(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of ``onnx.checker`` and of the networks' names, dtypes and shapes."""
    import onnx

    problems = []
    for file, ((in_name, in_shape), (out_name, out_shape)) in onnx_signatures(manifest.n_nodes).items():
        if file not in REQUIRED_FILES and file not in manifest.files:
            continue  # an optional network the bundle does not carry
        try:
            model = onnx.load(str(folder / file), load_external_data=False)
        except Exception as e:  # onnx raises its own and protobuf errors on damaged files
            problems.append(f"{file}: not a valid ONNX model ({type(e).__name__}: {str(e)[:200]})")
            continue
        unsafe = _self_contained(file, model)
        if unsafe:
            problems += unsafe
            continue
        try:
            onnx.checker.check_model(model)
        except Exception as e:
            problems.append(f"{file}: not a valid ONNX model ({type(e).__name__}: {str(e)[:200]})")
            continue
        initialisers = {i.name for i in model.graph.initializer}
        inputs = {i.name: i for i in model.graph.input if i.name not in initialisers}
        outputs = {o.name: o for o in model.graph.output}
        if set(inputs) != {in_name}:
            problems.append(f"{file}: inputs are {sorted(inputs)}, want [{in_name!r}]")
        else:
            problems += _value_info_problems(file, "input", inputs[in_name], in_shape)
        if out_name not in outputs:
            problems.append(f"{file}: outputs are {sorted(outputs)}, want {out_name!r} among them")
        else:
            problems += _value_info_problems(file, "output", outputs[out_name], out_shape)
    return problems


def check_graph(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of ``graph.npz``: not loadable without pickle, or disagreeing with the manifest."""
    try:
        graph = load_graph(folder / GRAPH)
    except GraphError as e:
        return [f"{GRAPH}: {str(e).removeprefix(str(folder / GRAPH) + ': ')}"]
    problems = []
    if graph.n_nodes != manifest.n_nodes:
        problems.append(f"{GRAPH} has {graph.n_nodes} nodes, the manifest says K = {manifest.n_nodes}")
    if graph.category != manifest.category:
        problems.append(f"{GRAPH} is of category {graph.category!r}, the manifest says {manifest.category!r}")
    return problems


def smoke_image() -> np.ndarray:
    """(2, 1, 220, 220) float32: a drawn dark box on white and a blank white image."""
    drawn = np.full((192, 256), 255, np.uint8)
    drawn[50:150, 70:190] = 90
    blank = np.full((192, 256), 255, np.uint8)
    return to_network_input(np.stack([preprocess(drawn), preprocess(blank)]))


def smoke_inference(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of one batch-of-2 inference and reconstruction on the CPU."""
    K = manifest.n_nodes
    config = SessionConfig(cuda=False, intra_op_threads=1, inter_op_threads=1)
    try:
        x = smoke_image()
        z = create_session(folder / ENCODER, config).run(["latent"], {"image": x})[0]
        logits = create_session(folder / CLASSIFIER, config).run(["logits"], {"latent": z})[0]
        kappa = create_session(folder / REGRESSOR, config).run(["kappa"], {"latent": z})[0]
    except Exception as e:  # onnxruntime's errors have no common base worth naming
        return [f"smoke inference failed: {type(e).__name__}: {str(e)[:200]}"]
    problems = []
    for name, arr, shape in (("latent", z, (2, LATENT)), ("logits", logits, (2, K)), ("kappa", kappa, (2, N_DP + K))):
        if arr.shape != shape or arr.dtype != np.float32:
            problems.append(f"smoke inference: {name} is {arr.dtype} {arr.shape}, want float32 {shape}")
        elif not np.isfinite(arr).all():
            problems.append(f"smoke inference: {name} is not finite")
    if problems:
        return problems
    node = int(np.argmax(logits[0]))
    mesh = reconstruct(load_graph(folder / GRAPH), node, kappa[0], manifest.blend.gain, manifest.shrink.gain(node))
    if not np.isfinite(mesh.final).all():
        problems.append("smoke inference: the reconstructed mesh is not finite")
    return problems


def validate_bundle(folder: Path, *, category: str | None = None) -> BundleManifest:
    """The manifest of the bundle in ``folder`` after every check; ``InvalidBundle`` otherwise.

    ``category``: where given, the manifest's category must be this one.
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    if category is not None and manifest.category != category:
        raise InvalidBundle([f"the manifest's category is {manifest.category!r}, pushed to {category!r}"])
    problems = check_files(folder, manifest)
    if problems:
        raise InvalidBundle(problems)
    problems = check_onnx(folder, manifest) + check_graph(folder, manifest)
    if problems:
        raise InvalidBundle(problems)
    problems = smoke_inference(folder, manifest)
    if problems:
        raise InvalidBundle(problems)
    return manifest


def shipped_bundles(models_dir: Path, category: str | None = None) -> list[Path]:
    """The bundle folders ``models_dir/<category>/<version>/`` (those with a manifest), sorted."""
    if category is not None and not is_label(category):
        return []
    pattern = f"{category}/*" if category else "*/*"
    return sorted(p for p in Path(models_dir).glob(pattern) if (p / MANIFEST).is_file())


def newest_shipped(models_dir: Path, category: str) -> Path | None:
    """The shipped bundle of ``category`` with the newest manifest ``created_at`` (then label)."""
    found = []
    for folder in shipped_bundles(models_dir, category):
        try:
            m = read_manifest(folder)
        except InvalidBundle:
            continue
        found.append((m.created_at, m.version, folder))
    return max(found)[2] if found else None
