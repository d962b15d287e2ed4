"""Every error answer as ``application/problem+json`` (RFC 9457), from one mapping.

Domain errors (``service.errors``) map by class to a status and a problem type; FastAPI's request
validation errors become 422 with the offending fields under ``errors``; HTTP exceptions keep
their status. Each problem carries the request id.
"""
from __future__ import annotations

import logging
from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from service.errors import (
    DeadlineExceeded,
    GraphError,
    Image2MeshError,
    ImageTooLarge,
    InsufficientStorage,
    InvalidBundle,
    InvalidField,
    MeshError,
    NoActiveModel,
    NoPreviousVersion,
    PayloadTooLarge,
    UndecodableImage,
    UnknownCategory,
    UnknownVersion,
    UnsupportedMediaType,
    VersionConflict,
)

log = logging.getLogger(__name__)

PROBLEM_JSON = "application/problem+json"
TYPE_PREFIX = "urn:image2mesh:problem:"

#: most specific class first
DOMAIN_PROBLEMS: list[tuple[type[Exception], int, str]] = [
    (UnknownCategory, 404, "unknown-category"),
    (UnknownVersion, 404, "unknown-version"),
    (NoPreviousVersion, 409, "no-previous-version"),
    (VersionConflict, 409, "version-conflict"),
    (ImageTooLarge, 413, "image-too-large"),
    (PayloadTooLarge, 413, "payload-too-large"),
    (UndecodableImage, 400, "undecodable-image"),
    (UnsupportedMediaType, 415, "unsupported-media-type"),
    (InvalidBundle, 422, "invalid-bundle"),
    (GraphError, 422, "invalid-bundle"),
    (MeshError, 422, "invalid-mesh"),
    (InvalidField, 422, "invalid-field"),
    (NoActiveModel, 503, "no-active-model"),
    (DeadlineExceeded, 503, "deadline-exceeded"),
    (InsufficientStorage, 507, "insufficient-storage"),
]


def problem_response(request: Request, status: int, kind: str, detail: str,
                     headers: dict[str, str] | None = None, **extensions: Any) -> JSONResponse:
    body = {"type": TYPE_PREFIX + kind, "title": HTTPStatus(status).phrase, "status": status, "detail": detail,
            "instance": request.url.path, "request_id": getattr(request.state, "request_id", None), **extensions}
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


def domain_problem(request: Request, exc: Exception) -> JSONResponse:
    for cls, status, kind in DOMAIN_PROBLEMS:
        if isinstance(exc, cls):
            ext: dict[str, Any] = {}
            headers = None
            if isinstance(exc, InvalidBundle):
                ext["errors"] = exc.problems
            if isinstance(exc, InvalidField):
                ext["errors"] = [{"field": exc.field, "message": exc.reason}]
            if status == 503:
                headers = {"Retry-After": "5"}
            return problem_response(request, status, kind, str(exc), headers, **ext)
    log.error("unmapped domain error %s: %s", type(exc).__name__, exc)
    return problem_response(request, 500, "internal", "an unexpected error")


def _validation_problem(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = [{"field": ".".join(str(p) for p in e.get("loc", ()) if p not in ("body", "query", "path", "header")),
               "message": e.get("msg", ""), "type": e.get("type", "")} for e in exc.errors()]
    detail = "; ".join(f"{e['field'] or '(request)'}: {e['message']}" for e in errors) or "invalid request"
    return problem_response(request, 422, "invalid-field", detail, errors=errors)


def _http_problem(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    kind = {401: "missing-token", 403: "wrong-token", 404: "not-found", 405: "method-not-allowed",
            413: "payload-too-large"}.get(exc.status_code, "http-error")
    if exc.status_code == 400:
        kind = "malformed-request"
    headers = dict(exc.headers or {})
    if exc.status_code == 405:  # every method of the path, not only the matched route's
        headers["Allow"] = ", ".join(_allowed_methods(request))
    return problem_response(request, exc.status_code, kind, str(exc.detail), headers)


def _allowed_methods(request: Request) -> list[str]:
    """The methods the app serves on ``request``'s path, over all its routes."""
    methods: set[str] = set()
    for route in request.app.routes:
        regex, route_methods = getattr(route, "path_regex", None), getattr(route, "methods", None)
        if regex is not None and route_methods and regex.match(request.url.path):
            methods |= set(route_methods)
    return sorted(methods)


def install_problem_handlers(app: FastAPI) -> None:
    app.add_exception_handler(Image2MeshError, domain_problem)
    app.add_exception_handler(GraphError, domain_problem)
    app.add_exception_handler(RequestValidationError, _validation_problem)
    app.add_exception_handler(StarletteHTTPException, _http_problem)


_DESCRIPTIONS = {
    400: "undecodable image, or a malformed multipart body",
    401: "no bearer token",
    403: "wrong bearer token (or none is set on the service)",
    404: "unknown category or version",
    409: "conflict: the version exists, is active, or there is nothing to roll back to",
    413: "too large (bytes or pixels)",
    415: "unsupported media type (image or archive format, or a body that is not multipart)",
    422: "invalid field or invalid bundle",
    507: "the bundle store is out of disk space; nothing was stored",
    503: "no active model for the category; or, on /reconstruct, the worker is busy (queue full, no slot in "
         "time) or the work ran past its time budget: retry after the Retry-After header's seconds",
}


def problem_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries of problem+json answers for ``codes``."""
    from service.api.schemas import Problem

    schema = {"$ref": "#/components/schemas/Problem"}
    return {code: {"description": _DESCRIPTIONS[code], "model": Problem,
                   "content": {PROBLEM_JSON: {"schema": schema}}} for code in codes}
