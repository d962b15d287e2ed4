"""Domain errors of the whole product, in one place.

The API maps them to problem+json in one handler; the command line prints them as
``<file>: <reason>``. Nothing here knows about HTTP.
"""
from __future__ import annotations

from pathlib import Path

from .geometry.graph import GraphError  # raised by the NumPy core, which imports nothing of service/

__all__ = ["GraphError", "Image2MeshError", "MeshError"]


class Image2MeshError(Exception):
    """Base of every error the product raises on purpose."""


class MeshError(Image2MeshError):
    """An input mesh file that cannot be used, with the file and the reason."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")
