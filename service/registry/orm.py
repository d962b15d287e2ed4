"""The registry's tables as typed SQLAlchemy 2.0 classes (the schema of migration 0001).

- ``categories``: one row per category name.
- ``versions``: one row per stored bundle version (the manifest, its files' sha256s, its metrics,
  when it was made and pushed, and by whom); (category, version) is unique; never updated.
- ``activations``: per category, the active version and the one active before it.
- ``audit_events``: every push, activation, rollback and deletion, append only.

These classes stay in the registry; routes get pydantic schemas built from them.
"""
from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, DateTime, ForeignKey, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


def utcnow() -> datetime:
    return datetime.now(UTC)


class Base(DeclarativeBase):
    pass


class Category(Base):
    __tablename__ = "categories"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    versions: Mapped[list[Version]] = relationship(back_populates="category", order_by="Version.id")
    activation: Mapped[Activation | None] = relationship(back_populates="category", uselist=False)


class Version(Base):
    __tablename__ = "versions"
    __table_args__ = (UniqueConstraint("category_id", "label", name="uq_versions_category_label"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    category_id: Mapped[int] = mapped_column(ForeignKey("categories.id", ondelete="CASCADE"), index=True)
    label: Mapped[str] = mapped_column(String(64))
    manifest: Mapped[dict[str, Any]] = mapped_column(JSON)
    sha256: Mapped[dict[str, str]] = mapped_column(JSON)
    metrics: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    pushed_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    pushed_by: Mapped[str] = mapped_column(String(200))
    path: Mapped[str] = mapped_column(Text)  # where it was stored when pushed (the store derives it)

    category: Mapped[Category] = relationship(back_populates="versions")


class Activation(Base):
    __tablename__ = "activations"

    category_id: Mapped[int] = mapped_column(ForeignKey("categories.id", ondelete="CASCADE"), primary_key=True)
    active_version_id: Mapped[int | None] = mapped_column(ForeignKey("versions.id"), nullable=True)
    previous_version_id: Mapped[int | None] = mapped_column(ForeignKey("versions.id"), nullable=True)
    changed_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    category: Mapped[Category] = relationship(back_populates="activation")
    active: Mapped[Version | None] = relationship(foreign_keys=[active_version_id])
    previous: Mapped[Version | None] = relationship(foreign_keys=[previous_version_id])


class AuditEvent(Base):
    __tablename__ = "audit_events"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    action: Mapped[str] = mapped_column(String(16))  # push | activate | rollback | delete
    category: Mapped[str] = mapped_column(String(64), index=True)
    version: Mapped[str | None] = mapped_column(String(64), nullable=True)
    actor: Mapped[str] = mapped_column(String(200))
    detail: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
