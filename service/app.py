"""The FastAPI app: ``create_app(settings)`` and its lifespan.

The lifespan opens the registry (engine, migrations, bundle store), registers the shipped bundles
of ``models/`` it does not hold yet (``ModelRegistry.seed``, one replica at a time), loads every
active version (sessions and graphs, once), and keeps a worker in step with activations made by
other workers and replicas: on PostgreSQL a listener wakes it at each change
(``service.registry.notify``), and every ``registry_sync_seconds`` it looks anyway. At shutdown
it disposes of the engine. Nothing is created at import time.
"""
from __future__ import annotations

import asyncio
import gc
import logging
import re
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager, suppress
from typing import Any

from anyio import to_thread
from fastapi import FastAPI
from sqlalchemy import Engine

from service.api.admission import AdmissionLimits, AdmissionMiddleware
from service.api.middleware import RequestContextMiddleware
from service.api.openapi import multipart_without_nulls
from service.api.problems import install_problem_handlers
from service.api.routes import health, models, page, reconstruct
from service.inference.pool import ModelPool
from service.inference.sessions import SessionConfig
from service.observability import ServiceMetrics, configure_logging
from service.registry.db import create_registry_engine, exclusive, is_postgresql, migrate, session_factory
from service.registry.notify import ChangeListener
from service.registry.operations import ModelRegistry
from service.registry.store import BundleStore
from service.serving import PoolServing
from service.settings import Settings

log = logging.getLogger(__name__)

VERSION = "0.1.0"
DESCRIPTION = """\
Single-image 3D mesh reconstruction (Image2Mesh) with a model registry.

Meshes are served in the canonical frame: +Y up, front towards -Z, mirror plane X = 0, centred,
bounding-box diagonal 1 (see `POST /reconstruct`). Errors are `application/problem+json`
(RFC 9457). Admin endpoints need `Authorization: Bearer <IMAGE2MESH_ADMIN_TOKEN>`; every setting
is an environment variable prefixed `IMAGE2MESH_`.
"""
_PUSH = re.compile(r"^/models/[^/]+/versions/?$")
_SMALL_BODY = 1 << 20  # form fields and multipart overhead on top of a file's own limit


def open_registry(settings: Settings, *, seed: bool | None = None,
                  load: bool = True) -> tuple[ModelRegistry, Engine]:
    """Engine (migrated), store and pool as one ``ModelRegistry``; seeded from ``models_dir``
    (``seed``: the setting when None; ``ModelRegistry.seed``); with ``load``, every active version
    loaded."""
    engine = create_registry_engine(settings.resolved_database_url)
    migrate(engine)
    config = SessionConfig(cuda=settings.onnx_cuda, intra_op_threads=settings.onnx_intra_op_threads,
                           inter_op_threads=settings.onnx_inter_op_threads, batching=settings.dynamic_batching)
    registry = ModelRegistry(sessions=session_factory(engine), store=BundleStore(settings.bundles_dir),
                             serving=PoolServing(ModelPool(), config),
                             max_unpacked_bytes=settings.max_bundle_unpacked_bytes)
    registry.recover(older_than=settings.recover_after_seconds)
    if settings.seed_on_empty if seed is None else seed:
        with exclusive(engine, settings.bundles_dir / ".seed.lock"):  # replicas started together
            activated = registry.seed(settings.models_dir, updates=settings.shipped_updates)
        if activated:
            log.info("shipped bundles from %s activated: %s", settings.models_dir, ", ".join(activated))
    if load:
        registry.sync()
    return registry, engine


async def _keep_in_step(registry: ModelRegistry, seconds: float, changed: asyncio.Event) -> None:
    """``registry.sync`` whenever ``changed`` is set (a notification), and every ``seconds``
    (0: only when told)."""
    while True:
        with suppress(TimeoutError):
            await asyncio.wait_for(changed.wait(), timeout=seconds or None)
        changed.clear()
        try:
            await to_thread.run_sync(registry.sync)
        except Exception:  # a database hiccup must not end the loop
            log.exception("registry sync failed")


def _listen(engine: Engine, changed: asyncio.Event) -> ChangeListener | None:
    """On PostgreSQL, a listener that sets ``changed`` (from its thread) at every registry change."""
    if not is_postgresql(engine):
        return None
    loop = asyncio.get_running_loop()

    def on_change(category: str) -> None:
        if not loop.is_closed():
            loop.call_soon_threadsafe(changed.set)

    return ChangeListener(engine.url, on_change).start()


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    settings: Settings = app.state.settings
    registry, engine = await to_thread.run_sync(open_registry, settings)
    gc.freeze()  # what start-up made lives as long as the process: keep it out of the collector's scans
    app.state.registry = registry
    app.state.metrics.watch_pool(registry.loaded)
    changed = asyncio.Event()
    listener = _listen(engine, changed) if settings.registry_listen else None
    task = None
    if settings.registry_sync_seconds > 0 or listener is not None:
        task = asyncio.create_task(_keep_in_step(registry, settings.registry_sync_seconds, changed))
    app.state.registry_listener = listener
    try:
        yield
    finally:
        if task is not None:
            task.cancel()
            with suppress(asyncio.CancelledError):
                await task
        if listener is not None:
            await to_thread.run_sync(listener.stop)
        engine.dispose()


def create_app(settings: Settings) -> FastAPI:
    """The app for ``settings``; its lifespan does the loading (see the module docstring)."""
    app = FastAPI(title="Image2Mesh", version=VERSION, description=DESCRIPTION, lifespan=lifespan,
                  generate_unique_id_function=lambda route: route.name)
    app.state.settings = settings
    app.state.metrics = ServiceMetrics()

    def body_limit(method: str, path: str) -> int:
        if method == "POST" and path == "/reconstruct":
            return settings.max_image_bytes + _SMALL_BODY
        if method == "POST" and _PUSH.match(path):
            return settings.max_bundle_bytes + _SMALL_BODY
        return _SMALL_BODY

    limits = AdmissionLimits(max_inflight=settings.max_inflight, max_queue=settings.max_queue,
                             queue_timeout=settings.queue_timeout_seconds,
                             request_timeout=settings.request_timeout_seconds,
                             retry_after=settings.retry_after_seconds)
    app.add_middleware(AdmissionMiddleware, limits=limits, metrics=app.state.metrics)  # inside the next one
    app.add_middleware(RequestContextMiddleware, metrics=app.state.metrics, body_limit=body_limit)
    install_problem_handlers(app)
    _plain_openapi = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = multipart_without_nulls(_plain_openapi())
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
    app.include_router(reconstruct.router)
    app.include_router(models.router)
    app.include_router(health.router)
    app.include_router(page.router)
    app.mount("/static", page.static_files(), name="static")
    return app


def create_app_from_env() -> FastAPI:
    """``create_app(Settings())`` with the logs set up: the factory each uvicorn worker calls."""
    settings = Settings()
    configure_logging(settings.log_level, settings.log_json)
    return create_app(settings)
