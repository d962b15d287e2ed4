"""Procedural CAD families: the built-in models of the eight categories.

Each category module (``training/shapes/<category>.py``) exposes

- ``VARIANTS``: the sub-types it makes (``("sedan", "hatchback", ...)``), and
- ``make(rng, variant) -> trimesh.Trimesh``: one watertight, mirror-symmetric model of that
  variant with parameters drawn from ``rng``, in any scale, +Y up, front towards -Z.

``generate`` cycles through the variants so that every sub-type appears, draws each model from
its own seed (model ``i`` does not depend on how many were asked for), and puts every model in
the canonical frame of DESIGN section 2.
"""
from __future__ import annotations

import importlib
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from training.categories import CATEGORIES  # re-exported: the one list

#: the paper's graph sizes (section 4, Datasets)
DEFAULT_COUNTS: dict[str, int] = {c: 30 for c in CATEGORIES} | {"bicycle": 21, "motorbike": 27}


@dataclass(frozen=True)
class Shape:
    """One built-in model: its file stem (``car_07_suv``), sub-type and canonical mesh."""

    name: str
    variant: str
    mesh: trimesh.Trimesh


def category_module(category: str):
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    return importlib.import_module(f"training.shapes.{category}")


def model_rng(category: str, seed: int, index: int) -> np.random.Generator:
    """The generator of model ``index``: independent of the other models and of the count."""
    return np.random.default_rng([seed, zlib.crc32(category.encode()), index])


def generate(category: str, count: int | None = None, seed: int = 0) -> Iterator[Shape]:
    """Yield ``count`` (default: the paper's graph size) canonical models of ``category``."""
    from .parts import to_canonical

    module = category_module(category)
    n = DEFAULT_COUNTS[category] if count is None else count
    if n < 1:
        raise ValueError(f"count must be at least 1, got {n}")
    variants = tuple(module.VARIANTS)
    for i in range(n):
        variant = variants[i % len(variants)]
        mesh = to_canonical(module.make(model_rng(category, seed, i), variant))
        yield Shape(name=f"{category}_{i:02d}_{variant}", variant=variant, mesh=mesh)


def write_shapes(category: str, out_dir: Path, count: int | None = None, seed: int = 0) -> list[Path]:
    """Write each model as ``<name>.obj`` under ``out_dir`` (atomically, file by file)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for shape in generate(category, count, seed):
        path = out_dir / f"{shape.name}.obj"
        tmp = path.with_suffix(".obj.tmp")
        tmp.write_text(trimesh.exchange.obj.export_obj(shape.mesh, include_normals=False, digits=6))
        tmp.replace(path)
        paths.append(path)
    return paths
