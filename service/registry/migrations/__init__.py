"""Alembic migrations of the registry (run by ``service.registry.db.migrate``)."""
