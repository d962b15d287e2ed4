"""The wiring between what is stored and what runs: the registry's ``Serving`` on the model pool.

The registry (``service.registry``) knows what is stored and what is active; inference
(``service.inference``) knows what is loaded and how it runs. ``PoolServing`` is the one place
that joins them: a version the registry activates is loaded with the app's session options
(``load_model``, every file's sha256 checked again unless it was just checked) and swapped into the
``ModelPool`` that requests read, and a pushed bundle gets a smoke inference
(``service.inference.smoke``) after the checks of its files. ``validate_bundle`` runs both checks
outside a registry (the command line, the tests of the shipped bundles, the export).
"""
from __future__ import annotations

from pathlib import Path

from service.bundle import BundleManifest, check_bundle
from service.errors import InvalidBundle, NoActiveModel
from service.inference.model import LoadedModel, load_model
from service.inference.pool import ModelPool
from service.inference.sessions import SessionConfig
from service.inference.smoke import smoke_inference


class PoolServing:
    """The registry's ``Serving``: versions loaded with ``config`` into ``pool``."""

    def __init__(self, pool: ModelPool, config: SessionConfig) -> None:
        self.pool, self.config = pool, config

    def check(self, folder: Path, manifest: BundleManifest) -> list[str]:
        return smoke_inference(folder, manifest)

    def load(self, folder: Path, *, verify: bool = True) -> LoadedModel:
        return load_model(folder, self.config, verify=verify)

    def put(self, loaded: LoadedModel) -> None:
        self.pool.put(loaded)

    def get(self, category: str) -> LoadedModel:
        return self.pool.get(category)

    def loaded(self) -> dict[str, str]:
        return self.pool.loaded()

    def remove(self, category: str) -> None:
        self.pool.remove(category)

    def provider(self, category: str) -> str | None:
        try:
            return self.pool.get(category).providers[0]
        except NoActiveModel:
            return None


def validate_bundle(folder: Path, *, category: str | None = None) -> BundleManifest:
    """The manifest of the bundle in ``folder`` after every check of a push: its files
    (``service.bundle.check_bundle``), then one smoke inference; ``InvalidBundle`` otherwise.
    ``category``: where given, the manifest's category must be this one."""
    manifest = check_bundle(folder, category=category)
    problems = smoke_inference(Path(folder), manifest)
    if problems:
        raise InvalidBundle(problems)
    return manifest
