"""Engine, sessions and schema migrations of the registry database.

The URL is a setting (``IMAGE2MESH_DATABASE_URL``); SQLite by default, where every connection
runs in WAL mode with foreign keys on and a busy timeout, so readers never wait for a writer.
PostgreSQL (``postgresql://...``) runs through psycopg 3, the driver the service installs; there
several replicas share one registry, so ``migrate`` and the seeding of shipped bundles
(``exclusive``) hold an advisory lock: replicas started together do each step once, one after the
other. The schema is made and upgraded by the Alembic migrations in
``service/registry/migrations`` (``migrate(engine)``, run when the app starts); a new revision is
one more file in its ``versions/`` folder, named by the ``revision`` / ``down_revision`` strings
in it.
"""
from __future__ import annotations

import fcntl
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event, text
from sqlalchemy.engine import URL, make_url
from sqlalchemy.orm import Session, sessionmaker

MIGRATIONS = Path(__file__).resolve().parent / "migrations"
# PostgreSQL advisory lock keys (any two bigints that no other user of the database takes)
MIGRATE_LOCK = 0x494D324D0001
SEED_LOCK = 0x494D324D0002


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA busy_timeout=10000")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


def registry_url(url: str) -> URL:
    """``url`` parsed; ``postgresql://`` (no driver named, as ops and PostgreSQL's own tools write
    it) means psycopg 3, the driver installed with the service."""
    parsed = make_url(url)
    if parsed.drivername in ("postgresql", "postgres"):
        parsed = parsed.set(drivername="postgresql+psycopg")
    return parsed


def is_postgresql(engine: Engine | Connection) -> bool:
    return engine.dialect.name == "postgresql"


def create_registry_engine(url: str) -> Engine:
    """An engine for ``url``; SQLite files get their folder created and the pragmas above."""
    parsed = registry_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(parsed, connect_args={"check_same_thread": False})
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    return create_engine(parsed, pool_pre_ping=True)


@contextmanager
def _flock(path: Path) -> Iterator[None]:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@contextmanager
def exclusive(engine: Engine, lock_file: Path) -> Iterator[None]:
    """One holder at a time across processes and machines: a PostgreSQL advisory lock held on its
    own connection, or (SQLite: one machine) an exclusive ``flock`` on ``lock_file``."""
    if not is_postgresql(engine):
        with _flock(lock_file):
            yield
        return
    with engine.connect() as conn:
        conn.execute(text("SELECT pg_advisory_lock(:k)"), {"k": SEED_LOCK})
        conn.commit()
        try:
            yield
        finally:
            conn.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": SEED_LOCK})
            conn.commit()


def session_factory(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(bind=engine, expire_on_commit=False)


def alembic_config(engine: Engine) -> Any:
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.set_main_option("sqlalchemy.url", engine.url.render_as_string(hide_password=False))
    return cfg


def migrate(engine: Engine, revision: str = "head") -> None:
    """Bring the schema up to ``revision`` (an empty database included)."""
    from alembic import command

    cfg = alembic_config(engine)
    lock: AbstractContextManager[None]
    database = engine.url.database
    if engine.dialect.name == "sqlite" and database and database != ":memory:":
        lock = _flock(Path(database + ".migrate.lock"))  # workers of one machine take turns
    else:
        lock = nullcontext()
    with lock, engine.begin() as connection:
        if is_postgresql(connection):  # held to the commit: a second replica waits, then finds it done
            connection.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": MIGRATE_LOCK})
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, revision)


def downgrade(engine: Engine, revision: str) -> None:
    """Take the schema back to ``revision`` (``base``: no tables)."""
    from alembic import command

    cfg = alembic_config(engine)
    with engine.begin() as connection:
        cfg.attributes["connection"] = connection
        command.downgrade(cfg, revision)
