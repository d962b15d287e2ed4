"""What ``image2mesh build CATEGORY`` runs, and how large. It runs the whole pipeline in one work
folder (default ``build/<category>``)::

    OUT/graph/      meshes/ (built-in models, without --meshes), graph.npz, graph.json, graph.png
    OUT/data/       the synthetic set (training.data.write)
    OUT/run/        config.json, log.json, checkpoint.pt, weights.pt (training.learn.train)
    OUT/models/<category>/<version>/   the bundle (training.learn.export)
    OUT/paper_models/<category>/<version>-paper/   with a joint fine-tuning stage: the weights
                    before it (the paper's own setup), which the report compares
    OUT/report/     report.md, metrics.json, per_sample.csv, curves.png, figure.png

Every step keeps what a previous run of the same command finished (the graph, complete data
shards, the training checkpoint), so an interrupted build resumes. ``BUILD_PRESETS`` sizes each
step but the training (``training.learn.train.PRESETS``); ``fast`` is for tests and CI, ``standard``
for shipped bundles, ``paper`` the paper's.
"""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from service.errors import Image2MeshError


class BuildError(Image2MeshError):
    """A build that cannot start."""


@dataclass(frozen=True)
class BuildPreset:
    """Sizes of the non-training steps of ``build`` (training: ``training.learn.train.PRESETS``)."""

    models: int | None  # built-in models (None: the paper's graph size)
    vertices: int
    iterations: int
    samples: int
    min_degree: int
    max_degree: int
    data_count: int
    geometry_limit: int | None  # test samples whose meshes are measured (None: all)
    confidence_samples: int = 400  # fresh draws of the softmax temperature's fit and check
    photo: float = 0.0  # fraction of the data rendered photo-like (training.data.photo)
    eval_count: int = 0  # test samples drawn again into the clean and photo evaluation splits


BUILD_PRESETS: dict[str, BuildPreset] = {
    "fast": BuildPreset(models=6, vertices=600, iterations=5, samples=600, min_degree=2, max_degree=3,
                        data_count=400, geometry_limit=40, confidence_samples=60, eval_count=40),
    "standard": BuildPreset(models=None, vertices=2500, iterations=20, samples=3000, min_degree=3, max_degree=10,
                            data_count=20000, geometry_limit=300, eval_count=2000),
    "paper": BuildPreset(models=None, vertices=2500, iterations=20, samples=3000, min_degree=3, max_degree=10,
                         data_count=5000, geometry_limit=None),
}


def recorded_limit(source: Path) -> int | None:
    """The geometry limit of the build preset named like the training preset a run (config.json)
    or bundle (manifest.json) was made with, so that exporting or evaluating it again measures as
    many meshes as ``image2mesh build`` with that preset does; None (all) when there is none."""
    try:
        if (Path(source) / "config.json").is_file():
            preset = json.loads((Path(source) / "config.json").read_text())["train"]["preset"]
        else:
            preset = json.loads((Path(source) / "manifest.json").read_text())["training"]["preset"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    known = BUILD_PRESETS.get(preset)
    return known.geometry_limit if known else None


def graph_step(category: str, preset: BuildPreset, folder: Path, *, meshes: Path | None = None, seed: int = 0,
               workers: int | None = None, skip_bad: bool = False, up: str = "+y", front: str = "-z",
               vertices: int | None = None, say: Callable[[str], None] = print) -> Path:
    """``folder/graph.npz`` of ``category`` from ``meshes`` (default: its built-in models, written
    to ``folder/meshes``; axes ``up`` and ``front``), sized by ``preset`` (``vertices`` per node
    where given); a graph already there is kept."""
    from training.graph.build import GraphSettings
    from training.graph.fit import FitSettings
    from training.graph.folder import graph_folder
    from training.graph.report import format_summary
    from training.shapes import write_shapes

    path = folder / "graph.npz"
    if path.exists():
        say(f"graph: kept {path}")
        return path
    t0 = time.perf_counter()
    if meshes is None:
        meshes = folder / "meshes"
        write_shapes(category, meshes, count=preset.models, seed=seed)
    fit = FitSettings(iterations=preset.iterations, n_source_samples=preset.samples, n_target_samples=preset.samples,
                      n_eval=preset.samples, seed=seed)
    summary = graph_folder(category, meshes, folder, GraphSettings(fit=fit, min_degree=preset.min_degree,
                                                                   max_degree=preset.max_degree),
                           up=up, front=front, budget=vertices or preset.vertices, skip_bad=skip_bad,
                           workers=workers)
    say(f"graph: {format_summary(summary)} -> {path} ({time.perf_counter() - t0:.0f} s)")
    return path
