"""The registry's tests run on both databases the service supports: SQLite and PostgreSQL."""
from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(params=["sqlite", "postgresql"])
def registry_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A new empty registry database: a SQLite file, or a database on the session's PostgreSQL."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'registry' / 'registry.db'}"
    return request.getfixturevalue("postgres").create_database()


@pytest.fixture
def on_each_database(registry_url: str, monkeypatch: pytest.MonkeyPatch) -> str:
    """The ``Settings`` a test makes use ``registry_url`` (``IMAGE2MESH_DATABASE_URL``)."""
    monkeypatch.setenv("IMAGE2MESH_DATABASE_URL", registry_url)
    return registry_url
