"""Fixtures of the service's tests: tiny real bundles, settings in a temporary folder, the app
through httpx (Starlette's TestClient, which runs the lifespan)."""
from __future__ import annotations

import os
import shutil
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from service.settings import ENV_PREFIX, Settings
from tests.service.bundles import make_bundle
from tests.service.helpers import drawn_gray, encode, make_settings

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


def pytest_configure(config: pytest.Config) -> None:
    # Starlette 1.x asks for httpx2 under its TestClient; httpx is what the project uses
    config.addinivalue_line("filterwarnings", "ignore:Using `httpx` with `starlette.testclient`")


@pytest.fixture(autouse=True)
def _no_outside_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    """The developer's IMAGE2MESH_* variables must not leak into a test."""
    for key in list(os.environ):
        if key.startswith(ENV_PREFIX):
            monkeypatch.delenv(key)


@pytest.fixture(scope="session")
def bundle_cache(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """``bundle_cache(category, version, n_nodes=3)``: a fixture bundle folder, built once per
    session. Read-only: copy it to change it."""
    root = tmp_path_factory.mktemp("bundles")
    built: dict[tuple[str, str, int], Path] = {}

    def bundle(category: str = "car", version: str = "1", n_nodes: int = 3) -> Path:
        key = (category, version, n_nodes)
        if key not in built:
            built[key] = make_bundle(root / f"{category}-{version}-{n_nodes}", category, version, n_nodes)
        return built[key]

    return bundle


@pytest.fixture
def models_dir(tmp_path: Path, bundle_cache: Callable[..., Path]) -> Path:
    """A shipped-models folder with car/1 and chair/1."""
    root = tmp_path / "models"
    for category in ("car", "chair"):
        shutil.copytree(bundle_cache(category, "1"), root / category / "1")
    return root


@pytest.fixture
def settings(tmp_path: Path, models_dir: Path) -> Settings:
    return make_settings(tmp_path, models_dir)


@pytest.fixture
def client_for() -> Iterator[Callable[[Settings], TestClient]]:
    """``client_for(settings)``: a started client of a new app; all are closed at the end."""
    from service.app import create_app

    opened: list[TestClient] = []

    def make(settings: Settings) -> TestClient:
        c = TestClient(create_app(settings))
        c.__enter__()
        opened.append(c)
        return c

    yield make
    for c in reversed(opened):
        c.__exit__(None, None, None)


@pytest.fixture
def client(settings: Settings, client_for: Callable[[Settings], TestClient]) -> TestClient:
    return client_for(settings)


@pytest.fixture
def png() -> bytes:
    return encode(drawn_gray())
