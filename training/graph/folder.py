"""A folder of meshes in, a graph folder out: ingestion (``training.ingest``), the graph builder
(``training.graph.build``), then ``graph.npz``, its summary ``graph.json`` and its picture
``graph.png``. What ``image2mesh graph`` and the graph step of ``image2mesh build`` both run."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from service.geometry.graph import save_graph
from training.files import write_json
from training.graph.build import GraphSettings, InputMesh, build_graph
from training.graph.report import graph_summary, plot_graph
from training.ingest import ingest_folder


def graph_folder(category: str, meshes: Path, out: Path, settings: GraphSettings, *, up: str = "+y",
                 front: str = "-z", budget: int = 2500, skip_bad: bool = False, workers: int | None = None,
                 progress: Callable[[int, int], None] | None = None, plot: bool = True) -> dict:
    """Ingest the meshes of folder ``meshes`` (axes ``up``, ``front``; ``budget`` vertices each),
    build the graph of ``category`` from them and write ``out/graph.npz``, ``out/graph.json`` and,
    with ``plot``, ``out/graph.png``; returns the summary (``graph_summary``)."""
    out.mkdir(parents=True, exist_ok=True)
    ingested = ingest_folder(meshes, up=up, front=front, budget=budget, skip_bad=skip_bad)
    inputs = [InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in ingested]
    graph = build_graph(category, inputs, settings, workers=workers, progress=progress)
    save_graph(graph, out / "graph.npz")
    summary = graph_summary(graph)
    write_json(out / "graph.json", summary)
    if plot:
        plot_graph(graph, out / "graph.png")
    return summary
