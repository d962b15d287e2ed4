"""Domain errors of the whole product, in one place.

The API maps them to problem+json in one handler (``service.api.problems``); the command line
prints them as ``<what>: <reason>``. Nothing here knows about HTTP.
"""
from __future__ import annotations

from pathlib import Path

from .geometry.graph import GraphError  # raised by the NumPy core, which imports nothing of service/

__all__ = [
    "GraphError",
    "Image2MeshError",
    "ImageTooLarge",
    "InvalidBundle",
    "InvalidField",
    "MeshError",
    "NoActiveModel",
    "NoPreviousVersion",
    "PayloadTooLarge",
    "UndecodableImage",
    "UnknownCategory",
    "UnknownVersion",
    "UnsupportedMediaType",
    "VersionConflict",
]


class Image2MeshError(Exception):
    """Base of every error the product raises on purpose."""


class MeshError(Image2MeshError):
    """An input mesh file that cannot be used, with the file and the reason."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class UnknownCategory(Image2MeshError):
    """A category the registry has never heard of."""

    def __init__(self, category: str) -> None:
        self.category = category
        super().__init__(f"unknown category {category!r}")


class UnknownVersion(Image2MeshError):
    """A version label that is not stored for its category."""

    def __init__(self, category: str, version: str) -> None:
        self.category, self.version = category, version
        super().__init__(f"category {category!r} has no version {version!r}")


class NoActiveModel(Image2MeshError):
    """A known category with no active version, or whose active version is not loaded."""

    def __init__(self, category: str, reason: str = "has no active model version") -> None:
        self.category = category
        super().__init__(f"category {category!r} {reason}")


class InsufficientStorage(Image2MeshError):
    """The bundle store's file system is full (answered 507)."""


class DeadlineExceeded(Image2MeshError):
    """A reconstruction that ran past its time budget (``IMAGE2MESH_REQUEST_TIMEOUT_SECONDS``)."""

    def __init__(self, stage: str, budget: float) -> None:
        self.stage, self.budget = stage, budget
        super().__init__(f"the reconstruction ran past its time budget of {budget:g} s (stopped after {stage})")


class VersionConflict(Image2MeshError):
    """A registry change that contradicts what is stored (an existing version, the active one)."""

    def __init__(self, category: str, version: str, reason: str) -> None:
        self.category, self.version, self.reason = category, version, reason
        super().__init__(f"{category}/{version}: {reason}")


class NoPreviousVersion(VersionConflict):
    """A rollback with nothing to roll back to."""

    def __init__(self, category: str) -> None:
        super().__init__(category, "-", "there is no previously active version to roll back to")


class InvalidBundle(Image2MeshError):
    """A bundle (folder or archive) that breaks DESIGN section 3; ``problems`` lists every finding."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("invalid bundle: " + "; ".join(self.problems))


class InvalidField(Image2MeshError):
    """A request field whose value cannot be used (beyond what the schema already checks)."""

    def __init__(self, field: str, reason: str) -> None:
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}")


class PayloadTooLarge(Image2MeshError):
    """An upload over its byte limit."""

    def __init__(self, what: str, limit: int) -> None:
        self.what, self.limit = what, limit
        super().__init__(f"{what} is larger than the limit of {limit} bytes")


class ImageTooLarge(PayloadTooLarge):
    """An image over the byte or the pixel limit."""

    def __init__(self, reason: str, limit: int) -> None:
        self.what, self.limit = "image", limit
        Image2MeshError.__init__(self, reason)


class UndecodableImage(Image2MeshError):
    """Bytes that are no image PIL can read, or a damaged image."""


class UnsupportedMediaType(Image2MeshError):
    """A readable file of a type the service does not take (a GIF image, a RAR archive...)."""
