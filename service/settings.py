"""Every knob of the service, from the environment (prefix ``IMAGE2MESH_``) or from the caller.

Nothing reads the environment at import time: ``Settings()`` is built by the command line or
``service.app.create_app_from_env``, and tests pass their own ``Settings(...)``.

=====================================  ==========================================================
variable                               meaning (default)
=====================================  ==========================================================
``IMAGE2MESH_ADMIN_TOKEN``             bearer token of the admin endpoints; unset: they refuse all
``IMAGE2MESH_RECONSTRUCT_TOKEN``       when set, ``POST /reconstruct`` needs this bearer token too
``IMAGE2MESH_DATA_DIR``                registry database and bundle store (``./var``)
``IMAGE2MESH_DATABASE_URL``            SQLAlchemy URL (SQLite ``<data dir>/registry.db``);
                                       ``postgresql://user:password@host/db`` for a registry that
                                       several replicas share (with one bundle store)
``IMAGE2MESH_ADMIN_TOKEN_FILE``,       read that setting from this file instead (a Docker or
``_RECONSTRUCT_TOKEN_FILE``,           Kubernetes secret); surrounding white space is dropped
``_DATABASE_URL_FILE``
``IMAGE2MESH_MODELS_DIR``              shipped bundles ``<category>/<version>/`` (repo ``models/``)
``IMAGE2MESH_SEED_ON_EMPTY``           register + activate the shipped bundles when the registry
                                       holds no version (true)
``IMAGE2MESH_SHIPPED_UPDATES``         on a registry that holds versions: register the shipped
                                       versions it never held (nor deleted), and activate the newest
                                       where no admin chose the active one (true)
``IMAGE2MESH_HOST`` / ``_PORT`` /      ``image2mesh serve`` defaults (127.0.0.1, 8000, 1)
``_WORKERS``
``IMAGE2MESH_MAX_IMAGE_BYTES``         413 above this many bytes of image (20 MiB)
``IMAGE2MESH_MAX_IMAGE_PIXELS``        413 above this many pixels (40 M)
``IMAGE2MESH_MAX_BUNDLE_BYTES``        413 above this many bytes of pushed archive (1 GiB)
``IMAGE2MESH_MAX_BUNDLE_UNPACKED_BYTES`` an archive unpacking to more is refused (4 GiB)
``IMAGE2MESH_ONNX_CUDA``               ask for onnxruntime's CUDA provider (false); CPU without it
``IMAGE2MESH_ONNX_INTRA_OP_THREADS``   threads inside one ONNX op (1: requests run in parallel)
``IMAGE2MESH_ONNX_INTER_OP_THREADS``   threads across ops (1)
``IMAGE2MESH_DYNAMIC_BATCHING``        concurrent requests of one category share one run of the
                                       heads (true; ``service.inference.batching``)
``IMAGE2MESH_MAX_INFLIGHT``            reconstructions running at once in one worker (8)
``IMAGE2MESH_MAX_QUEUE``               reconstructions waiting for a slot in one worker (64); past
                                       it, 503 with ``Retry-After`` at once
``IMAGE2MESH_QUEUE_TIMEOUT_SECONDS``   the longest wait for a slot before 503 (5)
``IMAGE2MESH_REQUEST_TIMEOUT_SECONDS`` a reconstruction's time budget from its arrival; past it the
                                       work stops between stages and the answer is 503 (10)
``IMAGE2MESH_RETRY_AFTER_SECONDS``     the ``Retry-After`` of a refused request (1)
``IMAGE2MESH_RECOVER_AFTER_SECONDS``   at start, store entries a killed process left (unfinished
                                       staging, uncommitted pushes and deletes) older than this
                                       are cleaned up (600; younger ones may be another
                                       replica's push in progress)
``IMAGE2MESH_GRABCUT_ITERATIONS``      GrabCut iterations (3)
``IMAGE2MESH_GRABCUT_SIDE``            GrabCut's working image, longer side in pixels (96: about
                                       20 ms; 160 cuts out more exactly from a box, about 45 ms)
``IMAGE2MESH_WHITE_LEVEL``             a border pixel at or above this grey is white (240)
``IMAGE2MESH_WHITE_BORDER_FRACTION``   ``auto`` skips GrabCut when this share of the border is
                                       white (0.95)
``IMAGE2MESH_DEFAULT_CATEGORY``        category of a request that names none (unset: the only
                                       served category, else 422)
``IMAGE2MESH_REGISTRY_SYNC_SECONDS``   how often a worker looks for what another worker or replica
                                       activated (1; 0 turns it off)
``IMAGE2MESH_REGISTRY_LISTEN``         on PostgreSQL, also be told of each change at once by
                                       LISTEN / NOTIFY (true)
``IMAGE2MESH_LOG_LEVEL`` / ``_LOG_JSON`` request log level (INFO) and JSON lines (true)
=====================================  ==========================================================
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, SecretStr, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

ENV_PREFIX = "IMAGE2MESH_"
SECRET_FILES = ("admin_token", "reconstruct_token", "database_url")


def repository_models_dir() -> Path:
    """The repository's ``models/`` folder (next to ``service/``)."""
    return Path(__file__).resolve().parent.parent / "models"


class Settings(BaseSettings):
    """All settings of the service; see the module docstring for the environment variables."""

    model_config = SettingsConfigDict(env_prefix=ENV_PREFIX, extra="ignore", frozen=True)

    admin_token: SecretStr | None = None
    reconstruct_token: SecretStr | None = None
    data_dir: Path = Path("var")
    database_url: str | None = None
    admin_token_file: Path | None = None
    reconstruct_token_file: Path | None = None
    database_url_file: Path | None = None
    models_dir: Path = Field(default_factory=repository_models_dir)
    seed_on_empty: bool = True
    shipped_updates: bool = True

    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    workers: int = Field(default=1, ge=1)

    max_image_bytes: int = Field(default=20 * 2**20, ge=1)
    max_image_pixels: int = Field(default=40_000_000, ge=1)
    max_bundle_bytes: int = Field(default=2**30, ge=1)
    max_bundle_unpacked_bytes: int = Field(default=4 * 2**30, ge=1)

    onnx_cuda: bool = False
    onnx_intra_op_threads: int = Field(default=1, ge=0)
    onnx_inter_op_threads: int = Field(default=1, ge=0)
    dynamic_batching: bool = True

    max_inflight: int = Field(default=8, ge=1)
    max_queue: int = Field(default=64, ge=0)
    queue_timeout_seconds: float = Field(default=5.0, gt=0)
    request_timeout_seconds: float = Field(default=10.0, gt=0)
    retry_after_seconds: float = Field(default=1.0, gt=0)
    recover_after_seconds: float = Field(default=600.0, ge=0)
    grabcut_iterations: int = Field(default=3, ge=1, le=50)
    grabcut_side: int = Field(default=96, ge=32, le=1024)
    white_level: int = Field(default=240, ge=0, le=255)
    white_border_fraction: float = Field(default=0.95, ge=0.0, le=1.0)

    default_category: str | None = None
    registry_sync_seconds: float = Field(default=1.0, ge=0.0)
    registry_listen: bool = True
    log_level: str = "INFO"
    log_json: bool = True

    @model_validator(mode="before")
    @classmethod
    def _from_files(cls, data: Any) -> Any:
        """``<name>_file`` fills ``<name>`` where that is not set itself."""
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for name in SECRET_FILES:
            path = out.get(f"{name}_file")
            if path and not out.get(name):
                try:
                    out[name] = Path(path).read_text(encoding="utf-8").strip()
                except OSError as e:
                    raise ValueError(f"{ENV_PREFIX}{name.upper()}_FILE: cannot read {path}: {e.strerror}") from None
        return out

    @property
    def resolved_database_url(self) -> str:
        """The database URL: the setting, or SQLite in the data dir."""
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'registry.db').resolve()}"

    @property
    def bundles_dir(self) -> Path:
        """Where the stored bundles live: ``<data dir>/bundles/<category>/<version>/``."""
        return self.data_dir / "bundles"
