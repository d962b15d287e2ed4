"""Tiny artefacts shared by the learning tests, built once per test session (seconds).

A 3-node graph of trimesh primitives, a 40-sample data set written by the real writer, a
trained ``fast`` run with a few epochs and its bundle. Each builder caches its result in one
temporary folder that is removed when the interpreter exits.
"""
from __future__ import annotations

import atexit
import functools
import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import trimesh

from service.geometry.frame import to_canonical

ROOT = Path(tempfile.mkdtemp(prefix="i2m-learning-"))
atexit.register(shutil.rmtree, ROOT, ignore_errors=True)
REPO = Path(__file__).resolve().parents[2]
CATEGORY = "car"  # a category of the paper's Table 1, so the report shows its row
N_SAMPLES = 40
#: the tiny training settings: fast, a few epochs, one thread, a checkpoint every epoch
TINY = {"cae_epochs": 3, "classifier_epochs": 12, "regressor_epochs": 12, "cae_batch_size": 8,
        "head_batch_size": 8, "threads": 1, "checkpoint_seconds": 60.0}


def primitives() -> list[trimesh.Trimesh]:
    """Three watertight, mirror-symmetric primitives in the canonical frame."""
    rng = np.random.default_rng(0)
    meshes = [trimesh.creation.icosphere(2), trimesh.creation.box().subdivide().subdivide(),
              trimesh.creation.capsule(1.0, 0.4, count=[12, 12])]
    return [trimesh.Trimesh(to_canonical(m.vertices * rng.uniform(0.5, 1.5, 3)), m.faces, process=False)
            for m in meshes]


def write_meshes(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i, m in enumerate(primitives()):
        m.export(folder / f"model_{i}.obj")
    return folder


@functools.cache
def tiny_graph() -> Path:
    from service.geometry.graph import save_graph
    from training.graph.build import GraphSettings, InputMesh, build_graph
    from training.graph.fit import FitSettings

    meshes = [InputMesh(f"m{i}", m.vertices, m.faces) for i, m in enumerate(primitives())]
    settings = GraphSettings(fit=FitSettings(iterations=4, n_source_samples=400, n_target_samples=400, n_eval=400),
                             min_degree=1, max_degree=2)
    return save_graph(build_graph(CATEGORY, meshes, settings, workers=1), ROOT / "graph" / "graph.npz")


@functools.cache
def tiny_data() -> Path:
    from training.data.write import DataSettings, write_dataset

    out = ROOT / "data"
    write_dataset(tiny_graph(), out, DataSettings(count=N_SAMPLES, seed=0, shard_size=20), workers=1)
    return out


@functools.cache
def tiny_photo_data() -> Path:
    """The tiny graph's data with half the samples photo-like (so with clean-render targets)."""
    from training.data.write import DataSettings, write_dataset

    out = ROOT / "photo-data"
    write_dataset(tiny_graph(), out, DataSettings(count=N_SAMPLES, seed=0, shard_size=20, photo=0.5), workers=1)
    return out


def tiny_config(**overrides):
    from training.learn.train import preset

    return preset("fast", **(TINY | overrides))


@functools.cache
def tiny_run() -> Path:
    from training.learn.train import train

    out = ROOT / "run"
    train(tiny_data(), out, tiny_config(), graph=tiny_graph(), progress=False)
    return out


@functools.cache
def tiny_bundle() -> Path:
    from training.evaluation.evaluate import EvalSettings
    from training.learn.export import export_bundle

    bundle, _ = export_bundle(tiny_run(), ROOT / "models", version="0.0.1-test",
                              settings=EvalSettings(n_points=2000, confidence_samples=40), progress=False)
    return bundle


def check_bundle_module():
    """The shared conformance script's module, or None where this checkout has none."""
    for folder in (os.environ.get("IMAGE2MESH_CONFORMANCE"), REPO / "shared" / "conformance",
                   REPO.parent / "shared" / "conformance"):
        if folder and (Path(folder) / "check_bundle.py").is_file():
            spec = importlib.util.spec_from_file_location("check_bundle", Path(folder) / "check_bundle.py")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    return None
