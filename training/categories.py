"""The categories of the built-in shape families (``training.shapes``), without importing them:
the command line's choices are made from this at every start, ``image2mesh serve`` included."""
from __future__ import annotations

CATEGORIES: tuple[str, ...] = ("car", "bicycle", "motorbike", "aeroplane", "bus", "chair", "diningtable", "sofa")
