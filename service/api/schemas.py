"""The API's pydantic schemas, in families (``VersionPublic`` / ``VersionsPublic``...).

Built from the registry's records at the edge; ORM objects never leave the registry.
"""
from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field


class _FromRecord(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class CategoryPublic(_FromRecord):
    name: str = Field(examples=["car"])
    active_version: str | None = Field(description="the version the registry makes active")
    previous_version: str | None = Field(description="the version active before it (what a rollback serves)")
    loaded_version: str | None = Field(description="the version this worker has loaded and serves")
    versions: int = Field(description="how many versions are stored")


class CategoriesPublic(BaseModel):
    categories: list[CategoryPublic]
    count: int


class VersionPublic(_FromRecord):
    category: str
    version: str = Field(examples=["2026.12.14-1"])
    status: str = Field(description="active, previous (what a rollback serves) or inactive")
    created_at: datetime = Field(description="when the bundle was made (its manifest's created_at)")
    pushed_at: datetime
    pushed_by: str
    sha256: dict[str, str] = Field(description="file name -> sha256 of the bundle's files")
    metrics: dict[str, Any] = Field(description="the manifest's evaluation metrics")


class VersionDetailPublic(VersionPublic):
    manifest: dict[str, Any]


class VersionsPublic(BaseModel):
    category: str
    versions: list[VersionPublic]
    count: int


class AuditEventPublic(_FromRecord):
    at: datetime
    action: str = Field(description="push, activate, rollback or delete")
    category: str
    version: str | None
    actor: str
    detail: dict[str, Any]


class AuditEventsPublic(BaseModel):
    category: str
    events: list[AuditEventPublic]


class MeshPublic(BaseModel):
    vertices: list[list[float]] = Field(description="(n, 3) positions in the canonical frame")
    faces: list[list[int]] = Field(description="(f, 3) vertex indices, counter-clockwise seen from outside")


class StagesPublic(BaseModel):
    template: MeshPublic = Field(description="the selected graph node, undeformed")
    ffd: MeshPublic = Field(description="after the symmetric FFD")
    final: MeshPublic = Field(description="after the blend with the node's neighbours (the served mesh)")
    input_png: str | None = Field(None, description="the network's input: the cut-out on white, square, 220 x 220 "
                                                    "grey, as a data:image/png;base64 URL")


class CutoutPublic(BaseModel):
    method: str = Field(description="none, white-border, grabcut, grabcut-empty, grabcut-implausible, mask, alpha, "
                                    "too-small, segmenter (the bundle's learned cut-out)")
    box: list[int] | None = Field(description="the object's box x0, y0, x1, y1 in pixels of the image as displayed")
    fraction: float = Field(description="the object's share of the image's pixels")


class ProjectionPublic(BaseModel):
    dp_clipped: int = Field(description="how many of the 96 regressed dP values were outside the prior's range")
    alphas_changed: bool = Field(description="whether the regressed alphas were off the simplex over the template "
                                             "and its neighbours")


class DecisionPublic(BaseModel):
    rule: Literal["argmax", "expected_distance"] = Field(
        description="how node c was chosen: argmax, the classifier's most probable node; expected_distance, the "
                    "node of least expected distance to the truth under the calibrated probabilities (the photo "
                    "path of a bundle whose manifest inference.photo.decision says so)")
    candidates: int | None = Field(None, description="with expected_distance: the choice was among the classifier's "
                                                     "this many most probable nodes (null: among all)")
    index_weight: float | None = Field(None, description="with expected_distance: the price w of a wrong index in "
                                                         "the rule's loss D[k, c] + w [k != c] (0: the distance "
                                                         "alone; null under argmax)")
    argmax_index: int = Field(description="the classifier's most probable node (node c under argmax)")
    argmax_confidence: float = Field(description="its calibrated probability")


class ReconstructionPublic(BaseModel):
    """The ``format=json`` answer of ``POST /reconstruct``."""

    category: str
    model_version: str
    template_index: int = Field(description="the selected graph node c")
    template_name: str = Field(description="the source model of node c")
    template_confidence: float = Field(description="probability of node c: softmax(logits / T), T the bundle's "
                                                   "calibrated temperature (manifest calibration; 1 without)")
    decision: DecisionPublic | None = Field(None, description="how node c was chosen")
    ffd_displacements: list[list[float]] = Field(description="dP, 32 x 3, in the free control points' order, as "
                                                    "regressed and projected onto the prior (before the node "
                                                    "shrink of node_gain)")
    alphas: list[float] = Field(description="alpha over all K nodes (kappa[96:]), as regressed and projected onto "
                                         "the prior (before the node shrink of node_gain)")
    projection: ProjectionPublic = Field(description="what the projection onto the prior changed")
    blend_gain: float = Field(1.0, description="the bundle's blend gain in [0, 1] (1: the paper's blend)")
    node_gain: float = Field(1.0, description="the bundle's node shrink gain of node c in [0, 1] (manifest "
                                              "shrink.node_gains; 1: kappa as regressed, 0: the template itself)")
    mirror: bool = Field(False, description="whether the answer averages the image's and its mirror image's "
                                            "(the bundle's inference.mirror)")
    encoder: Literal["clean", "photo"] = Field(
        "clean", description="which encoder saw the image: clean (the bundle's encoder.onnx, trained on renders on "
                             "white; for cut-outs none and white-border) or photo (its photo encoder, trained on "
                             "photo-like pictures; for every other cut-out, where the bundle ships one)")
    background: str = Field(description="what background removal did: none, white-border, grabcut, ...")
    cutout: CutoutPublic
    novelty: float | None = Field(description="how far the input is from the training images: the autoencoder's "
                                              "reconstruction error over its synthetic test mean (about 1 alike, "
                                              "larger is farther; a warning above 4); null without a decoder")
    warnings: list[str] = Field(description="what went wrong on the way that the mesh may show (empty when none)")
    timings_ms: dict[str, float] = Field(description="stage -> milliseconds")
    mesh: MeshPublic
    stages: StagesPublic | None = Field(None, description="only with stages=true")


class Health(BaseModel):
    status: str = Field(examples=["ok"])


class Readiness(BaseModel):
    status: str = Field(examples=["ready"])
    categories: dict[str, bool] = Field(description="category -> whether its active version is loaded")
    providers: dict[str, str] = Field(default_factory=dict, examples=[{"car": "CPUExecutionProvider"}],
                                      description="category -> the onnxruntime execution provider its loaded "
                                                  "model runs on (CUDAExecutionProvider with IMAGE2MESH_ONNX_CUDA "
                                                  "on a GPU, else CPUExecutionProvider)")


class Problem(BaseModel):
    """An error (RFC 9457 problem details), served as application/problem+json."""

    type: str = Field(examples=["urn:image2mesh:problem:unknown-category"])
    title: str
    status: int
    detail: str
    instance: str
    request_id: str | None
    errors: list[Any] | None = Field(None, description="the fields or bundle checks that failed")
