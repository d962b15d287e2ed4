"""``POST /reconstruct``: one image in, one mesh out (a plain ``def``: it runs in the thread pool)."""
from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, Request, Response, UploadFile

from service.api.deps import MetricsDep, MultipartDep, ReconstructAuthDep, RegistryDep, SettingsDep
from service.api.problems import problem_responses
from service.api.schemas import ReconstructionPublic
from service.errors import ImageTooLarge, InvalidField
from service.imaging.background import BackgroundMode, BackgroundParams
from service.imaging.hints import parse_box
from service.inference.pipeline import ImageLimits, MeshFormat, export_result, reconstruct_image, server_timing
from service.registry.operations import ModelRegistry
from service.settings import Settings

router = APIRouter(tags=["reconstruct"])

DESCRIPTION = """\
Reconstruct a 3D mesh from one photo of an object (PNG, JPEG, WebP or BMP; EXIF orientation is
applied; transparent pixels count as white background).

**Frame and scale.** Every mesh is in the canonical frame: **+Y up**, the object's **front towards
-Z**, mirror-symmetric across X = 0, centred on its bounding-box centre and scaled so that the
bounding-box diagonal is **1** (unitless; glTF viewers read it as metres, so it shows about one
metre across). glTF is +Y up too, so any glTF viewer shows the GLB upright; note that glTF's own
convention puts an asset's front towards +Z, so a viewer's default camera may look at the back.
OBJ has no axis convention: importers that assume Z up (some CAD tools) need "Y up" chosen.

`format`: `glb` (default, `model/gltf-binary`), `obj` (`model/obj`) or `json` (the fields below,
with the stages of the paper's Figure 1 when `stages=true`). `background`: `auto` (GrabCut unless
the image border is already near-white), `grabcut` or `none`. `category` may be left out when the
service serves one category (or has `IMAGE2MESH_DEFAULT_CATEGORY`).

**Where the object is.** `box` = `x0,y0,x1,y1` (integers, pixels of the image as displayed, i.e.
after EXIF orientation; x1 and y1 exclusive): GrabCut starts from it and nothing outside it (and a
margin of 15 % of its size) is object. `mask`: an image file of exactly the image's size, a pixel
is object where it is non-zero (and opaque); it replaces background removal. An image with an
alpha channel uses it as the mask. Invalid values answer 422 naming the field. Photos of any size
are reduced to a working image of at most 1024 pixels a side before anything else.

**Never a wrecked mesh.** The regressed shape parameters are projected onto what the synthetic
prior draws before the geometry: FFD displacements clipped to the sampler's range, blend weights
non-negative, summing to 1, only on the template and its graph neighbours (`ffd_displacements`
and `alphas` in the JSON answer are the projected values). When the cut-out failed (empty, a
sliver, or nearly the whole image) the JSON answer's `warnings` says so and `cutout` says what was
used instead.

**Novelty.** `novelty` (and `X-Input-Novelty`) says how far the input is from the images the
networks were trained on: the autoencoder's reconstruction error of the network's input over its
mean on the synthetic test set (about 1 for a render like the training images, larger is
farther). Above 4 the answer carries a warning; it is still a mesh.

**When busy.** Each worker runs a bounded number of reconstructions at once (their networks'
heads in shared runs) and queues a bounded number more (`IMAGE2MESH_MAX_INFLIGHT`,
`IMAGE2MESH_MAX_QUEUE`); past that the answer is 503 with `Retry-After` at once, and a
reconstruction that runs past its time budget (`IMAGE2MESH_REQUEST_TIMEOUT_SECONDS`) stops and
answers 503 too.

Headers: `X-Model-Category`, `X-Model-Version`, `X-Template-Index`, `X-Template-Confidence`,
`X-Input-Novelty`, `X-Cutout` (the cut-out's method), `X-Encoder` (clean or photo), `X-Warnings` (the number of
warnings), `X-Request-Id` and
`Server-Timing` (per stage: decode, background, preprocess, encoder, novelty, classifier,
regressor, batching, geometry, export; with dynamic batching, novelty, classifier and regressor
are the runs the request shared with the requests that came at the same time, and batching its
wait for them).
"""


RESPONSE_HEADERS = {
    "X-Model-Category": {"description": "the category served", "schema": {"type": "string"}},
    "X-Model-Version": {"description": "the model version that answered", "schema": {"type": "string"}},
    "X-Template-Index": {"description": "the selected graph node", "schema": {"type": "integer"}},
    "X-Template-Confidence": {"description": "the classifier's probability of the selected node",
                              "schema": {"type": "number"}},
    "X-Input-Novelty": {"description": "the JSON answer's novelty (absent when the bundle has no decoder)",
                        "schema": {"type": "number"}},
    "X-Cutout": {"description": "how the object was cut out (none, white-border, grabcut, mask, alpha, ...)",
                 "schema": {"type": "string"}},
    "X-Encoder": {"description": "which encoder saw the image: clean, or photo (the bundle's photo path, for "
                             "cut-outs other than none and white-border)", "schema": {"type": "string"}},
    "X-Warnings": {"description": "how many warnings the JSON answer's `warnings` holds",
                   "schema": {"type": "integer"}},
    "X-Request-Id": {"description": "the request's id (also in the logs)", "schema": {"type": "string"}},
    "Server-Timing": {"description": "milliseconds per stage and in total", "schema": {"type": "string"}},
}


def _resolve_category(category: str | None, settings: Settings, registry: ModelRegistry) -> str:
    if category:
        return category
    if settings.default_category:
        return settings.default_category
    served = sorted(registry.loaded())
    if len(served) == 1:
        return served[0]
    raise InvalidField("category", "required: the service serves more than one category")


def _read_upload(image: UploadFile, limit: int) -> bytes:
    data = image.file.read(limit + 1)
    if len(data) > limit:
        raise ImageTooLarge(f"the image is larger than the limit of {limit} bytes", limit)
    return data


@router.post(
    "/reconstruct",
    summary="Reconstruct a mesh from one image",
    description=DESCRIPTION,
    response_class=Response,
    responses={
        200: {"description": "the mesh", "model": ReconstructionPublic, "headers": RESPONSE_HEADERS, "content": {
            "model/gltf-binary": {"schema": {"type": "string", "format": "binary"}},
            "model/obj": {"schema": {"type": "string"}}}},
        **problem_responses(400, 401, 403, 404, 413, 415, 422, 503),
    },
    # the bearer token is optional here: needed only when IMAGE2MESH_RECONSTRUCT_TOKEN is set
    openapi_extra={"security": [{}]},
)
def reconstruct(
    request: Request,
    image: Annotated[UploadFile, File(description="the photo: PNG, JPEG, WebP or BMP")],
    registry: RegistryDep,
    settings: SettingsDep,
    metrics: MetricsDep,
    _auth: ReconstructAuthDep,
    _multipart: MultipartDep,
    category: Annotated[str | None, Form(description="e.g. car; optional with one served category")] = None,
    mesh_format: Annotated[MeshFormat, Form(alias="format", description="glb, obj or json")] = "glb",
    background: Annotated[BackgroundMode, Form(description="auto, grabcut or none")] = "auto",
    stages: Annotated[bool, Form(description="json only: add the template and after-FFD meshes")] = False,
    box: Annotated[str | None, Form(description="x0,y0,x1,y1: where the object is, pixels of the image "
                                                "as displayed", examples=["120,80,560,400"])] = None,
    mask: Annotated[UploadFile | None, File(description="an image of the image's size, non-zero = object")] = None,
) -> Response:
    name = _resolve_category(category, settings, registry)
    model = registry.model(name)
    request.state.log.update(category=name, model_version=model.version)
    params = BackgroundParams(white_level=settings.white_level, white_border_fraction=settings.white_border_fraction,
                              iterations=settings.grabcut_iterations, work_side=settings.grabcut_side)
    limits = ImageLimits(max_bytes=settings.max_image_bytes, max_pixels=settings.max_image_pixels)
    object_box = parse_box(box) if box else None
    mask_data = _read_upload(mask, settings.max_image_bytes) if mask is not None else None
    result = reconstruct_image(model, _read_upload(image, settings.max_image_bytes), background=background,
                               limits=limits, params=params, box=object_box, mask=mask_data,
                               deadline=getattr(request.state, "deadline", None),
                               budget=settings.request_timeout_seconds)
    out = export_result(result, mesh_format, stages=stages)
    metrics.observe_stages(result.timings_ms)
    metrics.reconstructions.labels(name, model.version, mesh_format).inc()
    request.state.log.update(template_index=result.prediction.node, format=mesh_format,
                             background=result.background)
    headers = {
        "X-Model-Category": name,
        "X-Model-Version": model.version,
        "X-Template-Index": str(result.prediction.node),
        "X-Template-Confidence": f"{result.prediction.confidence:.4f}",
        "X-Cutout": result.background,
        "X-Encoder": result.encoder,
        **({"X-Input-Novelty": f"{result.novelty:.4f}"} if result.novelty is not None else {}),
        "X-Warnings": str(len(result.warnings)),
        "Server-Timing": server_timing(result.timings_ms),
    }
    if mesh_format != "json":
        headers["Content-Disposition"] = f'inline; filename="{name}.{mesh_format}"'
    return Response(content=out.body, media_type=out.media_type, headers=headers)
