"""Fixtures shared by every test folder: the PostgreSQL server of the registry tests."""
from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from tests.postgres import PostgresServer, PostgresUnavailable


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    """A PostgreSQL server on a loopback port for the whole session. Fails under CI where none
    can be started (the PostgreSQL tests must run there), skips elsewhere with the reason."""
    server = PostgresServer()
    try:
        server.start()
    except PostgresUnavailable as e:
        server.stop()
        if os.environ.get("CI"):
            pytest.fail(f"PostgreSQL is needed under CI: {e}")
        pytest.skip(str(e))
    try:
        yield server
    finally:
        server.stop()
