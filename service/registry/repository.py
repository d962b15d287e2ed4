"""Queries and changes of the registry tables: keyword-only functions on a Session, never committing.

The caller (``service.registry.operations``) owns the transaction, so each registry change is
one transaction however many of these it calls.
"""
from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from service.registry.orm import Activation, AuditEvent, Category, Version, utcnow


def get_category(session: Session, *, name: str) -> Category | None:
    return session.scalars(select(Category).where(Category.name == name)).one_or_none()


def get_or_create_category(session: Session, *, name: str) -> Category:
    category = get_category(session, name=name)
    if category is None:
        category = Category(name=name, created_at=utcnow())
        session.add(category)
        session.flush()
    return category


def list_categories(session: Session) -> list[Category]:
    return list(session.scalars(select(Category).order_by(Category.name)))


def get_version(session: Session, *, category: str, version: str) -> Version | None:
    stmt = select(Version).join(Category).where(Category.name == category, Version.label == version)
    return session.scalars(stmt).one_or_none()


def list_versions(session: Session, *, category: str) -> list[Version]:
    stmt = select(Version).join(Category).where(Category.name == category).order_by(Version.pushed_at, Version.id)
    return list(session.scalars(stmt))


def version_keys(session: Session) -> set[tuple[str, str]]:
    """Every stored (category, version label)."""
    return {(c, v) for c, v in session.execute(select(Category.name, Version.label).join(Version.category))}


def count_versions(session: Session) -> int:
    return int(session.scalar(select(func.count()).select_from(Version)) or 0)


def add_version(session: Session, *, category: Category, label: str, manifest: dict[str, Any],
                created_at: datetime, pushed_by: str, path: str) -> Version:
    version = Version(category_id=category.id, label=label, manifest=manifest, sha256=dict(manifest["files"]),
                      metrics=dict(manifest["metrics"]), created_at=created_at, pushed_at=utcnow(),
                      pushed_by=pushed_by, path=path)
    session.add(version)
    session.flush()  # the unique (category, label) constraint speaks here, inside the transaction
    return version


def get_activation(session: Session, *, category: Category) -> Activation:
    """The category's activation row, made (with nothing active) where there is none yet."""
    activation = session.get(Activation, category.id)
    if activation is None:
        activation = Activation(category_id=category.id, changed_at=utcnow())
        session.add(activation)
        session.flush()
    return activation


def set_active(session: Session, *, activation: Activation, active: Version | None,
               previous: Version | None) -> Activation:
    activation.active_version_id = active.id if active is not None else None
    activation.previous_version_id = previous.id if previous is not None else None
    activation.changed_at = utcnow()
    session.flush()
    session.refresh(activation)
    return activation


def active_versions(session: Session) -> dict[str, Version]:
    """category name -> its active version, for every category that has one."""
    stmt = (select(Category.name, Version).join(Activation, Activation.category_id == Category.id)
            .join(Version, Version.id == Activation.active_version_id))
    return {name: version for name, version in session.execute(stmt)}


def delete_version(session: Session, *, version: Version) -> None:
    session.delete(version)
    session.flush()


def add_audit_event(session: Session, *, action: str, category: str, version: str | None, actor: str,
                    detail: dict[str, Any] | None = None) -> AuditEvent:
    event = AuditEvent(at=utcnow(), action=action, category=category, version=version, actor=actor,
                       detail=detail or {})
    session.add(event)
    return event


def list_audit_events(session: Session, *, category: str, limit: int = 200) -> list[AuditEvent]:
    stmt = (select(AuditEvent).where(AuditEvent.category == category)
            .order_by(AuditEvent.id.desc()).limit(limit))
    return list(session.scalars(stmt))


def deleted_versions(session: Session) -> set[tuple[str, str]]:
    """(category, version) of every version ever deleted (from the audit log)."""
    stmt = select(AuditEvent.category, AuditEvent.version).where(AuditEvent.action == "delete")
    return {(c, v) for c, v in session.execute(stmt) if v is not None}


def last_activation_actor(session: Session, *, category: str) -> str | None:
    """Who last changed the category's active version (activate or rollback), None if nobody did."""
    stmt = (select(AuditEvent.actor).where(AuditEvent.category == category,
                                           AuditEvent.action.in_(("activate", "rollback")))
            .order_by(AuditEvent.id.desc()).limit(1))
    return session.scalars(stmt).one_or_none()
