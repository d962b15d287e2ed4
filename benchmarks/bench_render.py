"""Rendering speed of training.render at the paper's 256 x 192 on a ~5k-face mesh.

With the project installed (``pip install -e .``): ``python benchmarks/bench_render.py
[--repeats N]``. Prints the median milliseconds per image and images per second with the mesh
(and its embree scene) reused across views, with a new ``MeshRenderer`` per image, and with 2x2
supersampling, then the process's peak resident memory.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import time
from collections.abc import Callable

import numpy as np
import trimesh

from training.render import MeshRenderer, View


def bench_mesh() -> trimesh.Trimesh:
    """A canonical-frame mesh of 5,120 faces: a sphere stretched and dented into a car-like blob."""
    mesh = trimesh.creation.icosphere(subdivisions=4)
    v = mesh.vertices * [0.35, 0.2, 0.8]
    v[:, 1] += 0.05 * np.sin(6 * v[:, 2])
    mesh = trimesh.Trimesh(v, mesh.faces, process=False)
    lo, hi = mesh.bounds
    mesh.apply_translation(-(lo + hi) / 2)
    mesh.apply_scale(1 / np.linalg.norm(hi - lo))
    return mesh


def median_ms(fn: Callable[[View], object], views: list[View]) -> float:
    times = []
    for view in views:
        start = time.perf_counter()
        fn(view)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=100, help="images per measurement")
    args = parser.parse_args()
    mesh = bench_mesh()
    rng = np.random.default_rng(0)
    views = [View(azimuth=a, elevation=e) for a, e in zip(rng.uniform(-180, 180, args.repeats),
                                                          rng.uniform(-10, 60, args.repeats), strict=True)]
    reused = MeshRenderer(mesh)
    reused.render(views[0])  # builds the embree scene
    aa = MeshRenderer(mesh, supersample=2)
    aa.render(views[0])
    rows = [
        ("mesh reused", median_ms(reused.render, views)),
        ("new MeshRenderer per image", median_ms(lambda v: MeshRenderer(mesh).render(v), views)),
        ("mesh reused, supersample 2", median_ms(aa.render, views)),
    ]
    print(f"{len(mesh.faces)} faces, {reused.width} x {reused.height}, {args.repeats} views, median")
    for name, ms in rows:
        print(f"  {name:<28} {ms:7.2f} ms/image  {1e3 / ms:7.1f} images/s")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    print(f"peak RSS {peak / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
