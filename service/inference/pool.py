"""The loaded versions, one per category: what requests read and what activation swaps.

A request takes a reference to one ``LoadedModel`` at its start and keeps it to its end, so a
swap never disturbs a request in flight: the old version is freed when its last request ends.
"""
from __future__ import annotations

import threading

from service.errors import NoActiveModel
from service.inference.model import LoadedModel


class ModelPool:
    """category -> LoadedModel, swapped atomically under a lock."""

    def __init__(self) -> None:
        self._models: dict[str, LoadedModel] = {}
        self._lock = threading.Lock()

    def get(self, category: str) -> LoadedModel:
        """The loaded active model of ``category``; ``NoActiveModel`` when there is none."""
        model = self._models.get(category)
        if model is None:
            raise NoActiveModel(category, "has no loaded active model version")
        return model

    def put(self, model: LoadedModel) -> None:
        with self._lock:
            self._models = {**self._models, model.category: model}

    def remove(self, category: str) -> None:
        with self._lock:
            self._models = {k: v for k, v in self._models.items() if k != category}

    def loaded(self) -> dict[str, str]:
        """category -> loaded version."""
        return {c: m.version for c, m in self._models.items()}

    def categories(self) -> list[str]:
        return sorted(self._models)
