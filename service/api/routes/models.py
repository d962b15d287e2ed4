"""``/models``: categories, versions, push, activation, rollback, deletion, audit trail.

Changes need the admin token. Registry work (unpacking, checks, loading sessions) is blocking,
so every route here is a plain ``def`` and runs in the thread pool.
"""
from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Path, Response, UploadFile

from service.api.deps import ActorDep, AdminDep, MultipartDep, RegistryDep, SettingsDep
from service.api.problems import problem_responses
from service.api.schemas import (
    AuditEventPublic,
    AuditEventsPublic,
    CategoriesPublic,
    CategoryPublic,
    VersionDetailPublic,
    VersionPublic,
    VersionsPublic,
)
from service.bundle import LABEL_PATTERN
from service.errors import PayloadTooLarge

router = APIRouter(prefix="/models", tags=["models"])

NewCategory = Annotated[str, Path(pattern=LABEL_PATTERN, description="1-64 of [A-Za-z0-9._-]")]


def _link(operation: str, **extra: str) -> dict[str, Any]:
    return {"operationId": operation, "parameters": {"category": "$response.body#/category", **extra}}


#: OpenAPI links from a pushed version to what can be done with it (clients and fuzzers follow them)
_VERSION_LINKS = {
    "GetVersion": _link("get_version", version="$response.body#/version"),
    "ActivateVersion": _link("activate_version", version="$response.body#/version"),
    "DeleteVersion": _link("delete_version", version="$response.body#/version"),
    "ListVersions": _link("list_versions"),
    "GetCategory": _link("get_category"),
    "Rollback": _link("rollback"),
    "AuditTrail": _link("audit_trail"),
}


@router.get("", summary="Categories and their active versions")
def list_categories(registry: RegistryDep) -> CategoriesPublic:
    items = [CategoryPublic.model_validate(c) for c in registry.categories()]
    return CategoriesPublic(categories=items, count=len(items))


@router.get("/{category}", summary="One category", responses=problem_responses(404))
def get_category(category: str, registry: RegistryDep) -> CategoryPublic:
    return CategoryPublic.model_validate(registry.category(category))


@router.get("/{category}/versions", summary="Versions of a category with their metrics and status",
            responses=problem_responses(404))
def list_versions(category: str, registry: RegistryDep) -> VersionsPublic:
    items = [VersionPublic.model_validate(v) for v in registry.versions(category)]
    return VersionsPublic(category=category, versions=items, count=len(items))


@router.get("/{category}/versions/{version}", summary="One version with its manifest",
            responses=problem_responses(404))
def get_version(category: str, version: str, registry: RegistryDep) -> VersionDetailPublic:
    return VersionDetailPublic.model_validate(registry.version(category, version))


@router.post(
    "/{category}/versions", status_code=201, summary="Push a bundle (zip or tar.gz)",
    description="The archive holds the bundle's files at its root or under one folder. It is unpacked "
                "into a staging folder, checked (manifest, every sha256, onnx.checker, input and output names, "
                "shapes and dtypes, graph.npz, one smoke inference), then stored and recorded in one step. "
                "Anything that fails leaves nothing behind and answers 422 with what failed.",
    responses={201: {"links": _VERSION_LINKS}, **problem_responses(400, 401, 403, 409, 413, 415, 422, 507)},
)
def push_version(
    category: NewCategory,
    bundle: Annotated[UploadFile, File(description="zip or tar.gz of the bundle folder")],
    _admin: AdminDep,
    _multipart: MultipartDep,
    registry: RegistryDep,
    settings: SettingsDep,
    actor: ActorDep,
    response: Response,
    activate: Annotated[bool, Form(description="also make it the active version")] = False,
) -> VersionPublic:
    if bundle.size is not None and bundle.size > settings.max_bundle_bytes:
        raise PayloadTooLarge("the bundle archive", settings.max_bundle_bytes)
    bundle.file.seek(0)
    record = registry.push(bundle.file, category=category, actor=actor, activate=activate)
    response.headers["Location"] = f"/models/{category}/versions/{record.version}"
    return VersionPublic.model_validate(record)


@router.post("/{category}/versions/{version}/activate", summary="Serve this version (hot swap)",
             responses=problem_responses(401, 403, 404, 422))
def activate_version(category: str, version: str, _admin: AdminDep, registry: RegistryDep,
                     actor: ActorDep) -> CategoryPublic:
    return CategoryPublic.model_validate(registry.activate(category=category, version=version, actor=actor))


@router.post("/{category}/rollback", summary="Serve the previously active version again",
             responses=problem_responses(401, 403, 404, 409, 422))
def rollback(category: str, _admin: AdminDep, registry: RegistryDep, actor: ActorDep) -> CategoryPublic:
    return CategoryPublic.model_validate(registry.rollback(category=category, actor=actor))


@router.delete("/{category}/versions/{version}", status_code=204, response_class=Response,
               summary="Remove a version that is not active", responses=problem_responses(401, 403, 404, 409))
def delete_version(category: str, version: str, _admin: AdminDep, registry: RegistryDep, actor: ActorDep) -> Response:
    registry.delete(category=category, version=version, actor=actor)
    return Response(status_code=204)


@router.get("/{category}/audit", summary="Audit trail of a category (newest first)",
            responses=problem_responses(401, 403, 404))
def audit_trail(category: str, _admin: AdminDep, registry: RegistryDep) -> AuditEventsPublic:
    events = [AuditEventPublic.model_validate(e) for e in registry.audit(category)]
    return AuditEventsPublic(category=category, events=events)
