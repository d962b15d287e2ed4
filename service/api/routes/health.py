"""``/healthz`` (liveness), ``/readyz`` (every active version loaded) and ``/metrics`` (Prometheus)."""
from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from prometheus_client import CONTENT_TYPE_LATEST

from service.api.deps import MetricsDep, RegistryDep
from service.api.problems import problem_response
from service.api.schemas import Health, Problem, Readiness

router = APIRouter(tags=["health"])


@router.get("/healthz", summary="Liveness: the process answers")
async def healthz() -> Health:
    return Health(status="ok")


@router.get("/readyz", summary="Readiness: every category's active version is loaded", response_model=Readiness,
            responses={503: {"description": "an active version is not loaded (yet)", "model": Problem,
                             "content": {"application/problem+json": {}}}})
def readyz(request: Request, registry: RegistryDep) -> Readiness | JSONResponse:
    categories, providers = registry.readiness(), registry.providers()
    if all(categories.values()):
        return Readiness(status="ready", categories=categories, providers=providers)
    missing = sorted(c for c, ok in categories.items() if not ok)
    return problem_response(request, 503, "not-ready", f"not loaded yet: {', '.join(missing)}",
                            {"Retry-After": "5"}, categories=categories, providers=providers)


@router.get("/metrics", summary="Prometheus metrics", response_class=Response,
            responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}}})
def metrics(metrics: MetricsDep) -> Response:
    return Response(metrics.render(), media_type=CONTENT_TYPE_LATEST)
