from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect, text

from service.registry.db import create_registry_engine, downgrade, migrate
from service.registry.orm import Base


def test_migrations_make_the_orm_schema_and_are_idempotent(tmp_path):
    engine = create_registry_engine(f"sqlite:///{tmp_path / 'sub' / 'r.db'}")
    migrate(engine)
    migrate(engine)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
        assert diff == []
        assert conn.execute(text("select version_num from alembic_version")).scalar() == "0001"
    assert set(inspect(engine).get_table_names()) >= {"categories", "versions", "activations", "audit_events"}
    engine.dispose()


def test_sqlite_runs_in_wal_mode_with_foreign_keys(tmp_path):
    engine = create_registry_engine(f"sqlite:///{tmp_path / 'r.db'}")
    with engine.connect() as conn:
        assert conn.execute(text("pragma journal_mode")).scalar() == "wal"
        assert conn.execute(text("pragma foreign_keys")).scalar() == 1
    engine.dispose()


def test_downgrade_to_nothing_and_back(tmp_path):
    engine = create_registry_engine(f"sqlite:///{tmp_path / 'r.db'}")
    migrate(engine)
    downgrade(engine, "base")
    assert "versions" not in inspect(engine).get_table_names()
    migrate(engine)
    assert "versions" in inspect(engine).get_table_names()
    engine.dispose()
