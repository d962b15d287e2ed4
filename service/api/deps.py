"""Every dependency of the routes, as ``Annotated[..., Depends(...)]`` aliases.

What the lifespan made (settings, registry, metrics) lives on ``app.state`` and is reached only
through these. Each is an ``async def`` that never blocks: FastAPI runs a plain ``def``
dependency in the thread pool, one thread hop each, which cost a reconstruction about 2 ms of its
11 at concurrency 1 (BENCHMARKS.md); the routes themselves stay plain ``def`` where they block.
"""
from __future__ import annotations

import hmac
import re
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from pydantic import SecretStr

from service.errors import UnsupportedMediaType
from service.observability import ServiceMetrics
from service.registry.operations import ModelRegistry
from service.settings import Settings

_bearer = HTTPBearer(auto_error=False, description="`Authorization: Bearer <token>`")
_ACTOR = re.compile(r"[^A-Za-z0-9@._:+ -]")


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


async def get_registry(request: Request) -> ModelRegistry:
    return request.app.state.registry


async def get_metrics(request: Request) -> ServiceMetrics:
    return request.app.state.metrics


SettingsDep = Annotated[Settings, Depends(get_settings)]
RegistryDep = Annotated[ModelRegistry, Depends(get_registry)]
MetricsDep = Annotated[ServiceMetrics, Depends(get_metrics)]
Credentials = Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]


def _check_token(credentials: HTTPAuthorizationCredentials | None, token: SecretStr | None, what: str) -> None:
    if credentials is None:
        raise HTTPException(401, f"{what} needs an `Authorization: Bearer <token>` header",
                            headers={"WWW-Authenticate": 'Bearer realm="image2mesh"'})
    if token is None:
        raise HTTPException(403, f"{what} is refused: the service has no token set for it")
    if not hmac.compare_digest(credentials.credentials.encode(), token.get_secret_value().encode()):
        raise HTTPException(403, "the bearer token is wrong")


async def require_admin(credentials: Credentials, settings: SettingsDep) -> None:
    """401 without a bearer token, 403 with a wrong one (or while no admin token is set)."""
    _check_token(credentials, settings.admin_token, "this admin endpoint")


async def require_reconstruct_token(credentials: Credentials, settings: SettingsDep) -> None:
    """Open unless ``IMAGE2MESH_RECONSTRUCT_TOKEN`` is set; then as ``require_admin`` with that token."""
    if settings.reconstruct_token is not None:
        _check_token(credentials, settings.reconstruct_token, "reconstruct")


async def require_multipart(request: Request) -> None:
    """415 for a body that is not multipart/form-data (before the fields are looked at)."""
    content_type = request.headers.get("content-type", "")
    if not content_type.lower().startswith("multipart/form-data"):
        raise UnsupportedMediaType(f"the request is {content_type or 'without a content type'}; "
                                   "send multipart/form-data")


async def get_actor(request: Request) -> str:
    """Who makes a registry change: the ``X-Actor`` header (or ``admin``) and the client's address."""
    name = _ACTOR.sub("", request.headers.get("x-actor", ""))[:100].strip() or "admin"
    host = request.client.host if request.client else "unknown"
    return f"{name} ({host})"


AdminDep = Annotated[None, Depends(require_admin)]
ReconstructAuthDep = Annotated[None, Depends(require_reconstruct_token)]
MultipartDep = Annotated[None, Depends(require_multipart)]
ActorDep = Annotated[str, Depends(get_actor)]
