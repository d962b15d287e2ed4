"""Registry operations: push, activate, roll back, delete, seed: what is stored and what is active.

Each change is one database transaction; the files follow it (a push is moved into place inside
the transaction and removed again if it fails; a deletion is put back if it fails). What serves
the active versions is the registry's ``Serving``, which it knows only through that protocol
(``service.serving`` wires the model pool in; ``RecordsOnly`` serves nothing): a change that makes
a version active has it loaded before it commits and swapped in after, so a request is served
either by the old version or the new one, never by none. Changes within one process are
serialised by a lock; ``sync`` brings a worker's serving side in step with what another worker
activated.
"""
from __future__ import annotations

import logging
import os
import shutil
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any, Protocol

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, sessionmaker

from service.bundle import BundleManifest, check_bundle, read_manifest, shipped_bundles
from service.errors import (
    Image2MeshError,
    InvalidBundle,
    NoActiveModel,
    NoPreviousVersion,
    UnknownCategory,
    UnknownVersion,
    VersionConflict,
)
from service.registry import repository as repo
from service.registry.notify import notify_change
from service.registry.orm import Activation, AuditEvent, Category, Version
from service.registry.store import BundleStore, copy_file, unpack_archive

log = logging.getLogger(__name__)


def _utc(t: datetime) -> datetime:
    return t if t.tzinfo is not None else t.replace(tzinfo=UTC)


@dataclass(frozen=True)
class VersionRecord:
    category: str
    version: str
    status: str  # active | previous | inactive
    created_at: datetime
    pushed_at: datetime
    pushed_by: str
    sha256: dict[str, str]
    metrics: dict[str, Any]
    manifest: dict[str, Any]


@dataclass(frozen=True)
class CategoryRecord:
    name: str
    active_version: str | None
    previous_version: str | None
    loaded_version: str | None
    versions: int


@dataclass(frozen=True)
class AuditRecord:
    at: datetime
    action: str
    category: str
    version: str | None
    actor: str
    detail: dict[str, Any]


def _status(v: Version, activation: Activation | None) -> str:
    if activation is not None and activation.active_version_id == v.id:
        return "active"
    if activation is not None and activation.previous_version_id == v.id:
        return "previous"
    return "inactive"


def _version_record(v: Version, activation: Activation | None, category: str) -> VersionRecord:
    return VersionRecord(category=category, version=v.label, status=_status(v, activation),
                         created_at=_utc(v.created_at), pushed_at=_utc(v.pushed_at), pushed_by=v.pushed_by,
                         sha256=dict(v.sha256), metrics=dict(v.metrics), manifest=dict(v.manifest))


def _audit_record(e: AuditEvent) -> AuditRecord:
    return AuditRecord(at=_utc(e.at), action=e.action, category=e.category, version=e.version, actor=e.actor,
                       detail=dict(e.detail))


class Serving(Protocol):
    """What the registry needs of whatever serves the active versions: a check of a bundle beyond
    its files, a version loaded from its folder (before the change that activates it commits: a
    version that does not load is never made active), the loaded one put in service (after the
    commit), the one served of a category, what is served, an end to serving a category, and
    where a category's model runs (an onnxruntime execution provider; None: it runs nowhere)."""

    def check(self, folder: Path, manifest: BundleManifest) -> list[str]: ...

    def load(self, folder: Path, *, verify: bool = True) -> Any: ...

    def put(self, loaded: Any) -> None: ...

    def get(self, category: str) -> Any: ...

    def loaded(self) -> dict[str, str]: ...

    def remove(self, category: str) -> None: ...

    def provider(self, category: str) -> str | None: ...


class RecordsOnly:
    """A ``Serving`` that serves nothing: a version "loads" as its (category, version) label, so
    the registry keeps its records (and ``loaded``, ``readiness``) without running any model."""

    def __init__(self) -> None:
        self._loaded: dict[str, str] = {}

    def check(self, folder: Path, manifest: BundleManifest) -> list[str]:
        return []

    def load(self, folder: Path, *, verify: bool = True) -> tuple[str, str]:
        m = read_manifest(folder)
        return m.category, m.version

    def put(self, loaded: tuple[str, str]) -> None:
        self._loaded = {**self._loaded, loaded[0]: loaded[1]}

    def get(self, category: str) -> Any:
        raise NoActiveModel(category, "is recorded, not served (a records-only registry)")

    def loaded(self) -> dict[str, str]:
        return dict(self._loaded)

    def remove(self, category: str) -> None:
        self._loaded = {k: v for k, v in self._loaded.items() if k != category}

    def provider(self, category: str) -> str | None:
        return None


class ModelRegistry:
    """The registry of one app: database sessions, the bundle store, and what serves the active
    versions (``serving``; default ``RecordsOnly``)."""

    def __init__(self, *, sessions: sessionmaker[Session], store: BundleStore, max_unpacked_bytes: int,
                 serving: Serving | None = None) -> None:
        self.sessions, self.store = sessions, store
        self.serving: Serving = serving if serving is not None else RecordsOnly()
        self.max_unpacked_bytes = max_unpacked_bytes
        self._lock = threading.RLock()

    def loaded(self) -> dict[str, str]:
        """category -> the version its serving side serves now."""
        return self.serving.loaded()

    # -- reading ---------------------------------------------------------------------------------
    def categories(self) -> list[CategoryRecord]:
        loaded = self.serving.loaded()
        with self.sessions() as s:
            out = []
            for c in repo.list_categories(s):
                a = c.activation
                out.append(CategoryRecord(name=c.name, active_version=a.active.label if a and a.active else None,
                                          previous_version=a.previous.label if a and a.previous else None,
                                          loaded_version=loaded.get(c.name), versions=len(c.versions)))
            return out

    def category(self, name: str) -> CategoryRecord:
        for c in self.categories():
            if c.name == name:
                return c
        raise UnknownCategory(name)

    def versions(self, category: str) -> list[VersionRecord]:
        with self.sessions() as s:
            c = _require_category(s, category)
            return [_version_record(v, c.activation, category) for v in repo.list_versions(s, category=category)]

    def version(self, category: str, version: str) -> VersionRecord:
        with self.sessions() as s:
            c, v = _require_version(s, category, version)
            return _version_record(v, c.activation, category)

    def audit(self, category: str) -> list[AuditRecord]:
        with self.sessions() as s:
            _require_category(s, category)
            return [_audit_record(e) for e in repo.list_audit_events(s, category=category)]

    def model(self, category: str) -> Any:
        """The served active model (what ``serving`` loaded); ``UnknownCategory`` / ``NoActiveModel``
        say why there is none."""
        try:
            return self.serving.get(category)
        except Image2MeshError:
            with self.sessions() as s:
                if repo.get_category(s, name=category) is None:
                    raise UnknownCategory(category) from None
            raise

    def active_path(self, category: str) -> Path | None:
        """Where the active version of ``category`` is stored (None without one)."""
        with self.sessions() as s:
            v = repo.active_versions(s).get(category)
            return self.store.path(category, v.label) if v is not None else None

    def providers(self) -> dict[str, str]:
        """category -> the execution provider its loaded model runs on (CUDA or CPU)."""
        out = {}
        for category in sorted(self.serving.loaded()):
            provider = self.serving.provider(category)
            if provider is not None:
                out[category] = provider
        return out

    def readiness(self) -> dict[str, bool]:
        """category -> whether its active version is the loaded one (categories with one only)."""
        loaded = self.serving.loaded()
        with self.sessions() as s:
            return {c: loaded.get(c) == v.label for c, v in repo.active_versions(s).items()}

    # -- changing --------------------------------------------------------------------------------
    def push(self, archive: IO[bytes], *, category: str, actor: str, activate: bool = False) -> VersionRecord:
        """Unpack, check, store and record a pushed archive (and activate it if asked)."""
        with self.store.staging() as staging:
            root = unpack_archive(archive, staging, max_unpacked_bytes=self.max_unpacked_bytes)
            return self._register(root, category=category, actor=actor, activate=activate)

    def register_folder(self, folder: Path, *, actor: str, activate: bool = False) -> VersionRecord:
        """Check, copy into the store and record the bundle folder ``folder`` (left as it is)."""
        with self.store.staging() as staging:
            root = staging / "bundle"
            shutil.copytree(folder, root, copy_function=copy_file)
            return self._register(root, category=None, actor=actor, activate=activate)

    def _register(self, root: Path, *, category: str | None, actor: str, activate: bool) -> VersionRecord:
        manifest = read_manifest(root)
        category = category or manifest.category
        if manifest.category != category:
            raise InvalidBundle([f"the manifest's category is {manifest.category!r}, pushed to {category!r}"])
        self._refuse_existing(category, manifest.version)
        manifest = check_bundle(root, category=category)
        problems = self.serving.check(root, manifest)
        if problems:
            raise InvalidBundle(problems)
        with self._lock:
            model, installed = None, None
            with self.sessions() as s:
                try:
                    with s.begin():
                        v, activation = self._record_push(s, manifest, actor)
                        installed = self.store.install(root, category, manifest.version)
                        if activate:
                            model = self.serving.load(installed, verify=False)
                            self._make_active(s, activation, v, actor, "activate")
                        record = _version_record(v, activation, category)
                except BaseException:
                    if installed is not None:
                        self.store.remove(category, manifest.version)
                    raise
            if model is not None:
                self.serving.put(model)
        log.info("pushed %s/%s by %s%s", category, manifest.version, actor, " (active)" if activate else "")
        return record

    def _refuse_existing(self, category: str, version: str) -> None:
        with self.sessions() as s:
            if repo.get_version(s, category=category, version=version) is not None:
                raise VersionConflict(category, version, "the version is already stored; versions never change")

    def _record_push(self, s: Session, manifest: BundleManifest, actor: str) -> tuple[Version, Activation]:
        category = repo.get_or_create_category(s, name=manifest.category)
        try:
            v = repo.add_version(s, category=category, label=manifest.version,
                                 manifest=manifest.model_dump(mode="json"), created_at=manifest.created_at,
                                 pushed_by=actor, path=str(self.store.path(manifest.category, manifest.version)))
        except IntegrityError:
            raise VersionConflict(manifest.category, manifest.version, "the version is already stored") from None
        repo.add_audit_event(s, action="push", category=manifest.category, version=manifest.version, actor=actor,
                             detail={"sha256": manifest.files})
        return v, repo.get_activation(s, category=category)

    def _make_active(self, s: Session, activation: Activation, v: Version, actor: str, action: str) -> None:
        before = activation.active
        previous = before if before is not None and before.id != v.id else activation.previous
        if action == "rollback":
            previous = before
        repo.set_active(s, activation=activation, active=v, previous=previous)
        repo.add_audit_event(s, action=action, category=activation.category.name, version=v.label, actor=actor,
                             detail={"from": before.label if before is not None else None})
        notify_change(s, activation.category.name)

    def activate(self, *, category: str, version: str, actor: str) -> CategoryRecord:
        """Make ``version`` the served one of ``category`` (hot swap)."""
        with self._lock:
            with self.sessions() as s:
                c, v = _require_version(s, category, version)
                activation = repo.get_activation(s, category=c)
                if activation.active_version_id == v.id and self.serving.loaded().get(category) == v.label:
                    s.commit()
                    return self.category(category)
                model = self.serving.load(self.store.path(category, v.label))
                self._make_active(s, activation, v, actor, "activate")
                s.commit()
            self.serving.put(model)
        log.info("activated %s/%s by %s", category, version, actor)
        return self.category(category)

    def rollback(self, *, category: str, actor: str) -> CategoryRecord:
        """Serve the previously active version again (the two swap places)."""
        with self._lock:
            with self.sessions() as s:
                c = _require_category(s, category)
                activation = repo.get_activation(s, category=c)
                target = activation.previous
                if target is None:
                    raise NoPreviousVersion(category)
                label = target.label
                model = self.serving.load(self.store.path(category, label))
                self._make_active(s, activation, target, actor, "rollback")
                s.commit()
            self.serving.put(model)
        log.info("rolled %s back to %s by %s", category, label, actor)
        return self.category(category)

    def delete(self, *, category: str, version: str, actor: str) -> None:
        """Remove a version that is not active, its files and its row."""
        with self._lock:
            with self.sessions() as s:
                c, v = _require_version(s, category, version)
                activation = repo.get_activation(s, category=c)
                if activation.active_version_id == v.id:
                    raise VersionConflict(category, version, "the version is active; activate another one first")
                if activation.previous_version_id == v.id:
                    repo.set_active(s, activation=activation, active=activation.active, previous=None)
                repo.delete_version(s, version=v)
                repo.add_audit_event(s, action="delete", category=category, version=version, actor=actor)
                notify_change(s, category)
                trashed = self.store.trash(category, version)
                try:
                    s.commit()
                except BaseException:
                    if trashed is not None:
                        self.store.restore(trashed, category, version)
                    raise
            if trashed is not None:
                shutil.rmtree(trashed, ignore_errors=True)
        log.info("deleted %s/%s by %s", category, version, actor)

    # -- start-up and workers --------------------------------------------------------------------
    def recover(self, *, older_than: float) -> list[str]:
        """Clean up after a process killed mid-way (``BundleStore.recover``): what the registry holds
        is the truth, the store follows it. Returns and logs what was done."""
        with self.sessions() as s:
            stored = repo.version_keys(s)
        done = self.store.recover(stored, older_than=older_than)
        for line in done:
            log.warning("start-up recovery: %s", line)
        return done

    def seed(self, models_dir: Path, *, updates: bool = True, actor: str = "seed") -> list[str]:
        """Register the bundles shipped in ``models_dir/<category>/<version>/`` and activate the
        newest (manifest ``created_at``, then label) of each category.

        An empty registry gets every shipped bundle. One that holds versions (a deployment started
        again from a newer image) gets, with ``updates``, the shipped versions it has never held (not
        those an admin deleted), and a category's newest shipped version is activated only where
        nothing is active or where the active version was last chosen by this seeding, never by an
        admin, and is older. Without ``updates`` such a registry is left as it is. Bundles that fail
        their checks are logged and left out. Returns the ``category/version`` activated."""
        with self.sessions() as s:
            empty = repo.count_versions(s) == 0
            if not empty and not updates:
                return []
            skip = repo.deleted_versions(s) | {(c.name, v.label) for c in repo.list_categories(s) for v in c.versions}
        newest: dict[str, tuple[datetime, str]] = {}
        for folder in shipped_bundles(models_dir):
            try:
                manifest = read_manifest(folder)
                if (manifest.category, manifest.version) in skip:  # held, or deleted by an admin
                    continue
                record = self.register_folder(folder, actor=actor)
            except Image2MeshError as e:
                log.error("shipped bundle %s left out: %s", folder, e)
                continue
            key = (record.created_at, record.version)
            if record.category not in newest or key > newest[record.category]:
                newest[record.category] = key
        activated = []
        for category, (created_at, version) in sorted(newest.items()):
            with self.sessions() as s:
                active = repo.active_versions(s).get(category)
                chosen_by = repo.last_activation_actor(s, category=category)
                if active is not None and (chosen_by != actor or _utc(active.created_at) >= _utc(created_at)):
                    continue
            self.activate(category=category, version=version, actor=actor)
            activated.append(f"{category}/{version}")
        return activated

    def sync(self) -> None:
        """Load what the database says is active where the serving side serves something else."""
        with self._lock:
            with self.sessions() as s:
                wanted = {c: v.label for c, v in repo.active_versions(s).items()}
            loaded = self.serving.loaded()
            todo = [(c, v) for c, v in sorted(wanted.items()) if loaded.get(c) != v]

            def load(item: tuple[str, str]) -> None:
                category, label = item
                try:
                    self.serving.put(self.serving.load(self.store.path(category, label)))
                    log.info("loaded %s/%s", category, label)
                except Exception:  # one broken version must not keep the others from loading
                    log.exception("could not load %s/%s", category, label)
            # several at once (at start): reading the graphs and making the sessions let go of the
            # GIL, so the eight shipped bundles load in about half the time on two cores
            with ThreadPoolExecutor(max(1, min(len(todo), os.cpu_count() or 1))) as pool:
                list(pool.map(load, todo))
            for category in loaded.keys() - wanted.keys():
                self.serving.remove(category)


def _require_category(s: Session, category: str) -> Category:
    """The category's row; UnknownCategory where there is none."""
    c = repo.get_category(s, name=category)
    if c is None:
        raise UnknownCategory(category)
    return c


def _require_version(s: Session, category: str, version: str) -> tuple[Category, Version]:
    """The (category, version) rows; UnknownCategory / UnknownVersion where missing."""
    c = _require_category(s, category)
    v = repo.get_version(s, category=category, version=version)
    if v is None:
        raise UnknownVersion(category, version)
    return c, v
