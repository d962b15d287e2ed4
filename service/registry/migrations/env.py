"""Alembic environment: runs on the connection ``service.registry.db.migrate`` hands over."""
from __future__ import annotations

from alembic import context
from sqlalchemy import create_engine

from service.registry.orm import Base

config = context.config
connection = config.attributes.get("connection")
if connection is None:  # run by the alembic command line: make a connection from the URL
    engine = create_engine(config.get_main_option("sqlalchemy.url") or "")
    with engine.begin() as connection:
        context.configure(connection=connection, target_metadata=Base.metadata, render_as_batch=True)
        with context.begin_transaction():
            context.run_migrations()
else:
    context.configure(connection=connection, target_metadata=Base.metadata, render_as_batch=True)
    with context.begin_transaction():
        context.run_migrations()
