"""Image bytes -> mesh: the one reconstruct path of the HTTP service and of ``image2mesh reconstruct``.

decode (to a working image of at most ``WORK_SIDE`` pixels a side, ``service.imaging.decode``) ->
background (the client's mask, the alpha channel, or GrabCut from the client's box or on its own,
``service.imaging.background``) -> preprocess (the shared one of training) -> encoder -> classifier ->
regressor (a bundle with ``inference.mirror`` runs the image and its mirror image as one batch and
averages the answers, ``service.inference.model``) -> geometry (node c = arg max logits, symmetric
FFD of kappa[:96], blend by kappa[96:], ``service.geometry.reconstruct``, after kappa is projected
onto the synthetic prior, ``service.geometry.blend.project_kappa``) -> export (GLB, OBJ or JSON,
``service.geometry.meshfiles``).

Meshes are in the canonical frame of DESIGN section 2: +Y up, the object's front towards -Z, mirror
plane X = 0, centred, bounding-box diagonal 1 (so a glTF viewer shows it upright, about one metre
across). Each stage's wall time is kept in ``timings_ms``.
"""
from __future__ import annotations

import base64
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np

from service.bundle import DEFAULT_NOVELTY_WARNING
from service.errors import DeadlineExceeded
from service.geometry import meshfiles
from service.geometry.blend import project_kappa
from service.geometry.reconstruct import Reconstruction, reconstruct
from service.imaging.background import (
    DEFAULT_PARAMS,
    BackgroundMode,
    BackgroundParams,
    Box,
    Cutout,
    SegmentFn,
    box_mask,
    mask_cutout,
    remove_background,
)
from service.imaging.decode import WORK_SIDE, Photo, decode_photo
from service.imaging.hints import decode_mask, work_box
from service.imaging.preprocess import encoder_input, preprocess, to_network_input
from service.inference.model import LoadedModel, Prediction, merge_mirrors, with_mirrors

MeshFormat = Literal["glb", "obj", "json"]
MESH_FORMATS: tuple[MeshFormat, ...] = ("glb", "obj", "json")
MEDIA_TYPES: dict[str, str] = {"glb": "model/gltf-binary", "obj": "model/obj", "json": "application/json"}
STAGES = ("decode", "background", "preprocess", "encoder", "novelty", "classifier", "regressor", "geometry", "export")
#: the extra stage of a request whose heads ran batched: its wait for the batch and its share out
BATCHING_STAGE = "batching"
#: an input whose novelty (``LoadedModel.novelty``) is above this gets a warning, unless its bundle
#: names another threshold (``manifest.novelty.warning``)
NOVELTY_WARNING = DEFAULT_NOVELTY_WARNING


@dataclass(frozen=True)
class ImageLimits:
    max_bytes: int
    max_pixels: int


@dataclass
class ReconstructResult:
    """What one reconstruction produced; ``timings_ms`` stage -> milliseconds."""

    model: LoadedModel
    prediction: Prediction
    mesh: Reconstruction
    background: str
    timings_ms: dict[str, float] = field(default_factory=dict)
    cutout: dict[str, Any] = field(default_factory=dict)  # method, box (displayed pixels), fraction
    novelty: float | None = None  # LoadedModel.novelty of the input; None without a decoder
    kappa: np.ndarray | None = None  # (96 + K,) projected onto the prior; None: the regressed one
    warnings: list[str] = field(default_factory=list)
    network_input: np.ndarray | None = None  # (220, 220) uint8: the cut-out as the encoder saw it
    #: which encoder saw it: "clean" (encoder.onnx) or "photo" (the bundle's photo path)
    encoder: str = "clean"

    @contextmanager
    def timed(self, stage: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings_ms[stage] = self.timings_ms.get(stage, 0.0) + (time.perf_counter() - t0) * 1e3


@dataclass(frozen=True)
class ReconstructOutput:
    body: bytes
    media_type: str
    result: ReconstructResult


class _Stopwatch:
    """Stage times; with a ``deadline`` (``time.monotonic()`` seconds), ``DeadlineExceeded`` at the
    first lap past it, so a request over its budget stops between two stages."""

    def __init__(self, deadline: float | None = None, budget: float = 0.0) -> None:
        self.timings_ms: dict[str, float] = {}
        self._t = time.perf_counter()
        self.deadline, self.budget = deadline, budget

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings_ms[stage] = (now - self._t) * 1e3
        self._t = now
        self._check(stage)

    def split(self, parts_ms: dict[str, float], rest: str) -> None:
        """A lap made of ``parts_ms`` (stage -> ms, measured elsewhere), the rest of it as ``rest``."""
        now = time.perf_counter()
        total = (now - self._t) * 1e3
        self.timings_ms.update(parts_ms)
        self.timings_ms[rest] = max(0.0, total - sum(parts_ms.values()))
        self._t = now
        self._check(rest)

    def _check(self, stage: str) -> None:
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise DeadlineExceeded(stage, self.budget)


def cut_out(photo: Photo, background: BackgroundMode, params: BackgroundParams, *, box: Box | None = None,
            mask: np.ndarray | None = None, segmenter: SegmentFn | None = None) -> Cutout:
    """The object of ``photo``: the client's ``mask`` (working pixels) where given, else the alpha
    channel where the file has one, else background removal by ``background`` (from ``box``,
    working pixels, where given; the bundle's learned cut-out ``segmenter`` before GrabCut)."""
    if mask is not None:
        return mask_cutout(photo.gray, mask & box_mask(mask.shape, box) if box is not None else mask, "mask")
    if photo.alpha is not None and background != "none":
        alpha = photo.alpha & box_mask(photo.alpha.shape, box) if box is not None else photo.alpha
        return mask_cutout(photo.gray, alpha, "alpha")
    return remove_background(photo.gray, background, params, colour=photo.rgb, box=box, segmenter=segmenter)


def warnings(cutout: Cutout, novelty: float | None, threshold: float) -> list[str]:
    """The answer's warnings: a failed cut-out, an input whose novelty is above ``threshold``
    (the bundle's ``manifest.novelty.warning``)."""
    out = [cutout.warning] if cutout.warning else []
    if novelty is not None and novelty > threshold:
        out.append(f"novelty: the input is far from the training images ({novelty:.1f} > {threshold:g}); "
                   "the template and shape may be wrong")
    return out


def reconstruct_image(model: LoadedModel, data: bytes, *, background: BackgroundMode, limits: ImageLimits,
                      params: BackgroundParams = DEFAULT_PARAMS, box: Box | None = None,
                      mask: bytes | None = None, work_side: int = WORK_SIDE, deadline: float | None = None,
                      budget: float = 0.0) -> ReconstructResult:
    """Decode ``data`` and reconstruct it with ``model`` (every stage but the export).

    box : where the object is, ``(x0, y0, x1, y1)`` in pixels of the image as displayed; mask : an
    image file of the image's size, non-zero = object (``service.imaging.hints``); deadline : the
    ``time.monotonic()`` past which ``DeadlineExceeded`` stops the work between stages (``budget``,
    the seconds it stands for, goes in the message)."""
    watch = _Stopwatch(deadline, budget)
    photo = decode_photo(data, max_bytes=limits.max_bytes, max_pixels=limits.max_pixels, max_side=work_side)
    wbox = None if box is None else work_box(box, photo)
    object_mask = None if mask is None else decode_mask(mask, photo, max_bytes=limits.max_bytes,
                                                        max_pixels=limits.max_pixels)
    watch.lap("decode")
    cutout = cut_out(photo, background, params, box=wbox, mask=object_mask,
                     segmenter=model.segmenter.mask if model.segmenter is not None else None)
    watch.lap("background")
    network_input = preprocess(cutout.image, cutout.mask)
    photo_path = model.uses_photo_path(cutout.method)
    network_input = encoder_input(network_input, model.manifest.inference.encoder_reads(photo_path))
    x = to_network_input(network_input)
    if model.mirror:
        x = with_mirrors(x)
    watch.lap("preprocess")
    latent = model.encode(x, photo_path)
    watch.lap("encoder")
    if model.batcher is not None:  # with the requests that came at the same time
        heads = model.batcher.run(latent)
        logits_all, kappa_all = heads.logits, heads.kappa
        novelty = model.novelty_of(x, heads.reconstruction, photo_path)
        watch.split(heads.timings_ms, BATCHING_STAGE)
    else:
        novelty = model.novelty(x, latent, photo_path)
        watch.lap("novelty")
        logits_all = model.classify(latent)
        watch.lap("classifier")
        kappa_all = model.regress(latent)
        watch.lap("regressor")
    logits, kappa = merge_mirrors(logits_all, model.mirror)[0], merge_mirrors(kappa_all, model.mirror)[0]
    prediction = Prediction(logits=logits, kappa=kappa, temperature=model.manifest.temperature_for(photo_path),
                            distances=model.distances_for(photo_path),
                            candidates=model.manifest.candidates_for(photo_path),
                            index_weight=model.manifest.index_weight_for(photo_path))
    node = prediction.node
    projected = project_kappa(kappa, node, model.graph.neighbors[node], *model.dp_bounds)  # once, kept for the answer
    mesh = reconstruct(model.graph, node, projected, model.manifest.blend.gain, model.manifest.shrink.gain(node))
    watch.lap("geometry")
    shown = None if cutout.box is None else [round(v / photo.scale) for v in cutout.box]
    return ReconstructResult(model=model, prediction=prediction, mesh=mesh, background=cutout.method,
                             timings_ms=watch.timings_ms,
                             cutout={"method": cutout.method, "box": shown, "fraction": round(cutout.fraction, 4)},
                             warnings=warnings(cutout, novelty, model.manifest.novelty_for(photo_path).warning),
                             kappa=projected, novelty=novelty, network_input=network_input,
                             encoder="photo" if photo_path else "clean")


def _png_data_url(image: np.ndarray | None) -> str | None:
    """``data:image/png;base64,...`` of a uint8 picture (None without one)."""
    if image is None:
        return None
    ok, png = cv2.imencode(".png", np.ascontiguousarray(image))
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode() if ok else None


def result_json(result: ReconstructResult) -> dict[str, Any]:
    """The JSON form of DESIGN section 4 without its meshes (``_meshes_json`` writes them)."""
    p = result.prediction
    kappa = p.kappa.astype(np.float64) if result.kappa is None else result.kappa
    out: dict[str, Any] = {
        "category": result.model.category,
        "model_version": result.model.version,
        "template_index": p.node,
        "template_name": result.model.graph.nodes[p.node].name,
        "template_confidence": p.confidence,
        "decision": {"rule": p.decision, "candidates": p.candidates if p.distances is not None else None,
                     "index_weight": p.index_weight if p.distances is not None else None,
                     "argmax_index": p.argmax, "argmax_confidence": p.probability(p.argmax)},
        "ffd_displacements": np.round(kappa[:96].reshape(32, 3), 7).tolist(),
        "alphas": np.round(kappa[96:], 7).tolist(),
        "projection": {"dp_clipped": int(np.sum(np.abs(kappa[:96] - p.kappa[:96]) > 1e-7)),
                       "alphas_changed": bool(np.abs(kappa[96:] - p.kappa[96:]).max(initial=0.0) > 1e-6)},
        "blend_gain": result.model.manifest.blend.gain,
        "node_gain": result.model.manifest.shrink.gain(p.node),
        "mirror": result.model.mirror,
        "encoder": result.encoder,
        "background": result.background,
        "cutout": result.cutout,
        "novelty": None if result.novelty is None else round(result.novelty, 4),
        "warnings": result.warnings,
        "timings_ms": {},
    }
    return out


def _meshes_json(result: ReconstructResult, *, stages: bool) -> str:
    """``"mesh":{...}`` (and ``,"stages":{...}``) of the JSON answer, as text."""
    m = result.mesh
    faces = result.model.graph.mesh_faces(m.node)
    final = meshfiles.json_mesh(m.final, faces)
    text = '"mesh":' + final
    if stages:
        text += (',"stages":{"template":' + meshfiles.json_mesh(m.template, faces) + ',"ffd":'
                 + meshfiles.json_mesh(m.ffd, faces) + ',"final":' + final + ',"input_png":'
                 + json.dumps(_png_data_url(result.network_input)) + "}")
    return text


def export_result(result: ReconstructResult, fmt: MeshFormat, *, stages: bool = False) -> ReconstructOutput:
    """The response body of ``result`` in ``fmt``; the time it takes is the ``export`` stage (for
    JSON all but writing the small head with the timings themselves)."""
    with result.timed("export"):
        faces = result.model.graph.mesh_faces(result.mesh.node)
        if fmt == "glb":
            body = meshfiles.glb(result.mesh.final, faces)
        elif fmt == "obj":
            body = meshfiles.obj(result.mesh.final, faces)
        else:
            doc = result_json(result)
            meshes = _meshes_json(result, stages=stages)
    if fmt == "json":
        doc["timings_ms"] = {k: round(v, 3) for k, v in result.timings_ms.items()}
        head = json.dumps(doc, separators=(",", ":"))
        body = (head[:-1] + "," + meshes + "}").encode()
    return ReconstructOutput(body=body, media_type=MEDIA_TYPES[fmt], result=result)


def server_timing(timings_ms: dict[str, float]) -> str:
    """A ``Server-Timing`` header value from stage -> milliseconds, with the total last."""
    parts = [f"{k};dur={v:.3f}" for k, v in timings_ms.items()]
    return ", ".join([*parts, f"total;dur={sum(timings_ms.values()):.3f}"])
