"""Time and peak memory of building a category graph.

usage: python benchmarks/bench_graph.py [--category chair] [--count 30] [--vertices 2500] [--workers 2]

Prints the wall time of each phase (built-in shapes, ingestion, pairwise fits, correspondences),
the peak resident memory of this process and of its worker processes, and the pairs fitted per
second. Cost grows with K (K - 1) pairs; per pair it depends on the number of surface samples
(``--samples``, default 3000), not on the vertex count N, except for B and the projections.
"""
from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from training.graph.build import GraphSettings, InputMesh, build_graph
from training.graph.fit import FitSettings
from training.ingest import ingest_folder
from training.shapes import write_shapes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--category", default="chair")
    ap.add_argument("--count", type=int, default=30)
    ap.add_argument("--vertices", type=int, default=2500)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--samples", type=int, default=3000)
    ap.add_argument("--iterations", type=int, default=20)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_shapes(args.category, Path(tmp), count=args.count)
        t1 = time.perf_counter()
        meshes = ingest_folder(Path(tmp), budget=args.vertices)
        t2 = time.perf_counter()
    inputs = [InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in meshes]
    fit = FitSettings(iterations=args.iterations, n_source_samples=args.samples, n_target_samples=args.samples,
                      n_eval=args.samples)
    graph = build_graph(args.category, inputs, GraphSettings(fit=fit), workers=args.workers)
    t3 = time.perf_counter()
    K = graph.n_nodes
    secs = graph.build_info["seconds"]
    self_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    n_vertices = sum(len(n.vertices) for n in graph.nodes) / K
    print(f"category {args.category}: K={K} nodes, mean {n_vertices:.0f} vertices, {graph.n_edges} edges, "
          f"{args.workers} workers")
    print(f"shapes {t1 - t0:.1f} s | ingest {t2 - t1:.1f} s | graph {t3 - t2:.1f} s "
          f"(prepare {secs['prepare']} s, fits {secs['fit']} s, correspondences "
          f"{secs['total'] - secs['fit'] - secs['prepare']:.1f} s)")
    print(f"total {t3 - t0:.1f} s; {K * (K - 1) / secs['fit']:.1f} pairs/s; "
          f"peak RSS {self_mb:.0f} MB (parent), {child_mb:.0f} MB (largest worker)")


if __name__ == "__main__":
    main()
