"""The registry's schema: the Alembic migrations on SQLite and PostgreSQL, and SQLite's pragmas."""
import subprocess
import sys
import threading
from pathlib import Path

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect, text

from service.registry.db import create_registry_engine, downgrade, exclusive, migrate, registry_url
from service.registry.orm import Base

ROOT = Path(__file__).resolve().parents[3]


def test_migrations_make_the_orm_schema_and_are_idempotent(registry_url):
    engine = create_registry_engine(registry_url)
    migrate(engine)
    migrate(engine)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
        assert diff == []
        assert conn.execute(text("select version_num from alembic_version")).scalar() == "0001"
    assert set(inspect(engine).get_table_names()) >= {"categories", "versions", "activations", "audit_events"}
    engine.dispose()


def test_downgrade_to_nothing_and_back(registry_url):
    engine = create_registry_engine(registry_url)
    migrate(engine)
    downgrade(engine, "base")
    assert "versions" not in inspect(engine).get_table_names()
    migrate(engine)
    assert "versions" in inspect(engine).get_table_names()
    engine.dispose()


def test_replicas_migrating_at_once_each_find_the_schema_made(registry_url):
    """Several processes starting together on an empty database: every migration succeeds, once
    (on PostgreSQL an advisory lock makes them take turns, on SQLite a lock file beside it)."""
    code = ("import sys; from service.registry.db import create_registry_engine, migrate; "
            "migrate(create_registry_engine(sys.argv[1]))")
    procs = [subprocess.Popen([sys.executable, "-c", code, registry_url], cwd=ROOT, stderr=subprocess.PIPE,
                              text=True) for _ in range(4)]
    errors = [p.communicate(timeout=120)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0, 0], "\n".join(errors)
    engine = create_registry_engine(registry_url)
    with engine.connect() as conn:
        assert conn.execute(text("select count(*) from alembic_version")).scalar() == 1
    engine.dispose()


def test_exclusive_lets_one_holder_in_at_a_time(registry_url, tmp_path):
    engine = create_registry_engine(registry_url)
    inside, overlaps = [], []
    lock = threading.Lock()

    def hold():
        with exclusive(engine, tmp_path / "seed.lock"):
            with lock:
                inside.append(1)
                overlaps.append(len(inside))
            threading.Event().wait(0.05)
            with lock:
                inside.pop()

    threads = [threading.Thread(target=hold) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert overlaps == [1, 1, 1, 1]
    engine.dispose()


def test_postgresql_urls_use_the_installed_driver():
    assert registry_url("postgresql://u:p@db:5432/r").drivername == "postgresql+psycopg"
    assert registry_url("postgresql+psycopg://u@db/r").drivername == "postgresql+psycopg"
    assert registry_url("sqlite:///x.db").drivername == "sqlite"


def test_sqlite_runs_in_wal_mode_with_foreign_keys(tmp_path):
    engine = create_registry_engine(f"sqlite:///{tmp_path / 'r.db'}")
    with engine.connect() as conn:
        assert conn.execute(text("pragma journal_mode")).scalar() == "wal"
        assert conn.execute(text("pragma foreign_keys")).scalar() == 1
    engine.dispose()
