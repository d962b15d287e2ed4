"""The pipeline's own costs: graph build, data generation (clean and photo-like), training per
preset, evaluation; and what mirror averaging buys, measured on one test split with it on and off."""
from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path

from benchmarks.suite.common import MODELS, Settings
from benchmarks.suite.inprocess import shipped


def graph_build(s: Settings) -> dict:
    """Seconds of a graph build from the built-in shapes: the fast preset's (6 models, 600
    vertices) and, unless quick, a standard-preset category (30 models, 2,500 vertices)."""
    from training.graph.build import GraphSettings, InputMesh, build_graph
    from training.graph.fit import FitSettings
    from training.ingest import ingest_folder
    from training.shapes import write_shapes

    out = []
    plans = [("fast", "chair", 6, 600, 600, 5)] + ([] if s.quick else [("standard", "chair", 30, 2500, 3000, 20)])
    for preset, category, count, vertices, samples, iterations in plans:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            write_shapes(category, Path(tmp), count=count)
            meshes = ingest_folder(Path(tmp), budget=vertices)
        inputs = [InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in meshes]
        fit = FitSettings(iterations=iterations, n_source_samples=samples, n_target_samples=samples, n_eval=samples)
        graph = build_graph(category, inputs, GraphSettings(fit=fit), workers=2)
        out.append({"preset": preset, "category": category, "K": graph.n_nodes,
                    "seconds": time.perf_counter() - t0, "pairs_per_s": graph.n_nodes * (graph.n_nodes - 1)
                    / graph.build_info["seconds"]["fit"]})
    return out


def _write(graph: Path, out: Path, count: int, photo: float) -> float:
    from training.data.write import DataSettings, write_dataset

    t0 = time.perf_counter()
    write_dataset(graph, out, DataSettings(count=count, photo=photo, seed=21), workers=2)
    return count / (time.perf_counter() - t0)


def _evaluate(bundle: Path, data: Path, geometry: int) -> tuple[dict, float]:
    from training.evaluation.evaluate import EvalSettings, evaluate_bundle

    t0 = time.perf_counter()
    ev = evaluate_bundle(bundle, data, settings=EvalSettings(geometry_limit=geometry, workers=2), progress=False)
    m = ev.metrics
    return {"accuracy": m["accuracy"], "iou": m["iou"], "dist3d": m["dist3d"], "n": m["n_test"],
            "n_geometry": m["n_geometry"]}, time.perf_counter() - t0


def data_and_mirror(s: Settings) -> dict:
    """Images per second of the data writer, clean and photo-like (2 processes), on the shipped
    car graph; then the shipped car bundle evaluated on both sets' test splits with mirror
    averaging on (as shipped) and off, and the seconds each evaluation took."""
    count = 35 if s.quick else 2100  # the test split is 3/7 of it
    geometry = 5 if s.quick else 150
    bundle = shipped("car")
    out: dict = {"bundle": f"car/{bundle.name}", "count": count, "geometry": geometry, "rates": {}, "mirror": {}}
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        off = tmp_path / "mirror-off"
        shutil.copytree(bundle, off)
        manifest = json.loads((off / "manifest.json").read_text())
        manifest["inference"]["mirror"] = False  # not among the files' sha256: the manifest itself
        (off / "manifest.json").write_text(json.dumps(manifest, indent=1))
        for kind, photo in (("clean", 0.0), ("photo-like", 1.0)):
            data = tmp_path / kind
            out["rates"][kind] = _write(bundle / "graph.npz", data, count, photo)
            on, seconds = _evaluate(bundle, data, geometry)
            out["mirror"][kind] = {"on": on, "off": _evaluate(off, data, geometry)[0]}
            out.setdefault("evaluation_s", {})[kind] = seconds
    return out


def training_recorded() -> list[dict]:
    """The seconds each shipped bundle's training took, as its build recorded them."""
    rows = []
    for folder in sorted(MODELS.iterdir()):
        if not folder.is_dir():
            continue
        manifest = json.loads((shipped(folder.name) / "manifest.json").read_text())
        training = manifest.get("training") or {}
        rows.append({"category": folder.name, "preset": training.get("preset"), "samples": training.get("data_size"),
                     **(training.get("seconds") or {})})
    return rows


def measure(s: Settings) -> dict:
    return {"graph": graph_build(s), "data": data_and_mirror(s), "training": training_recorded()}
