"""Latency of the service over HTTP: p50 / p95 per pipeline stage (from ``Server-Timing``) and end
to end as the client sees it.

With the project installed (``pip install -e '.[dev]'``)::

    python benchmarks/bench_service.py [--requests 200] [--url URL --category C]

Without ``--url`` it builds a bundle of the paper's sizes (CAE encoder 8/16/32 convolutions,
classifier 2048-1050-K, regressor 2048-1500-(96+K), K = 30 nodes of 2,562 vertices / 5,120
faces, random weights), serves it with ``image2mesh serve`` (uvicorn) on a loopback port in a
process of its own, and measures glb / obj / json with ``background=none`` and glb with
``grabcut``, one client at a time.
"""
from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np
import onnx
import trimesh
from onnx import TensorProto, helper, numpy_helper

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from service.geometry.ffd import control_points, lattice_box  # noqa: E402
from service.geometry.frame import to_canonical  # noqa: E402
from service.geometry.graph import CategoryGraph, Node, save_graph  # noqa: E402
from tests.service.bundles import write_manifest  # noqa: E402
from tests.service.helpers import drawn_gray, encode  # noqa: E402

K = 30


def _save(nodes: list, inputs: list, outputs: list, weights: dict[str, np.ndarray], path: Path) -> None:
    inits = [numpy_helper.from_array(w.astype(np.float32), name) for name, w in weights.items()]
    model = helper.make_model(helper.make_graph(nodes, path.stem, inputs, outputs, inits),
                              opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def paper_bundle(folder: Path, category: str = "car", nodes: int = K, subdivisions: int = 4) -> Path:
    """A bundle of the paper's network and graph sizes with random weights: ``nodes`` graph nodes
    (K), each an icosphere of ``subdivisions`` (4: 2,562 vertices; 3: 642, 5: 10,242, 6: 40,962)."""
    K = nodes
    folder.mkdir(parents=True)
    rng = np.random.default_rng(0)
    t = helper.make_tensor_value_info
    convs, w, prev = [], {}, "image"
    for i, (cin, cout, k) in enumerate([(1, 8, 5), (8, 16, 3), (16, 32, 3)]):
        w[f"w{i}"] = rng.normal(0, np.sqrt(2 / (cin * k * k)), (cout, cin, k, k))
        w[f"b{i}"] = np.zeros(cout)
        convs += [helper.make_node("Conv", [prev, f"w{i}", f"b{i}"], [f"c{i}"], kernel_shape=[k, k], strides=[3, 3]),
                  helper.make_node("Relu", [f"c{i}"], [f"r{i}"])]
        prev = f"r{i}"
    convs.append(helper.make_node("Flatten", [prev], ["latent"], axis=1))
    _save(convs, [t("image", TensorProto.FLOAT, ["N", 1, 220, 220])], [t("latent", TensorProto.FLOAT, ["N", 2048])],
          w, folder / "encoder.onnx")
    for name, hidden, out in (("classifier", 1050, "logits"), ("regressor", 1500, "kappa")):
        width = K if out == "logits" else 96 + K
        w = {"w1": rng.normal(0, 0.02, (2048, hidden)), "b1": np.zeros(hidden),
             "w2": rng.normal(0, 0.001, (hidden, width)),
             "b2": np.zeros(width) if out == "logits" else np.r_[np.zeros(96), np.full(K, 0.5)]}
        nodes = [helper.make_node("MatMul", ["latent", "w1"], ["h"]), helper.make_node("Add", ["h", "b1"], ["hb"]),
                 helper.make_node("Relu", ["hb"], ["hr"]), helper.make_node("MatMul", ["hr", "w2"], ["o"]),
                 helper.make_node("Add", ["o", "b2"], [out])]
        _save(nodes, [t("latent", TensorProto.FLOAT, ["N", 2048])], [t(out, TensorProto.FLOAT, ["N", width])], w,
              folder / f"{name}.onnx")
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    nodes_ = []
    for c in range(K):
        v = to_canonical(sphere.vertices * rng.uniform(0.5, 1.5, 3))
        nodes_.append(Node(f"{category}_{c}", v, np.asarray(sphere.faces, np.int64), control_points(*lattice_box(v))))
    neighbors = [np.array([(c + d) % K for d in range(1, min(6, K))], np.int64) for c in range(K)]
    corr = [np.stack([nodes_[c].vertices + rng.normal(0, 0.003, nodes_[c].vertices.shape) for _ in nb])
            for c, nb in enumerate(neighbors)]
    save_graph(CategoryGraph(category, nodes_, neighbors, corr, np.zeros((K, K, 32, 3)), np.ones((K, K))),
               folder / "graph.npz")
    write_manifest(folder, category, "bench", K)
    return folder


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(models: Path, data: Path) -> tuple[str, subprocess.Popen]:
    """``image2mesh serve`` in its own process (as deployed), on a free loopback port."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("IMAGE2MESH_")} | {
        "IMAGE2MESH_MODELS_DIR": str(models), "IMAGE2MESH_DATA_DIR": str(data), "IMAGE2MESH_LOG_LEVEL": "WARNING"}
    proc = subprocess.Popen([sys.executable, "-m", "training.cli", "serve", "--port", str(port)], cwd=ROOT, env=env)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                return url, proc
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("the server did not start")


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


def measure(client: httpx.Client, url: str, category: str, images: list[bytes], fmt: str, background: str,
            n: int, warmup: int) -> tuple[dict[str, list[float]], list[float]]:
    stages: dict[str, list[float]] = {}
    e2e: list[float] = []
    for i in range(warmup + n):
        t0 = time.perf_counter()
        r = client.post(f"{url}/reconstruct", files={"image": ("x.png", images[i % len(images)], "image/png")},
                        data={"category": category, "format": fmt, "background": background})
        dt = (time.perf_counter() - t0) * 1e3
        r.raise_for_status()
        if i < warmup:
            continue
        e2e.append(dt)
        for part in r.headers["server-timing"].split(", "):
            name, dur = part.split(";dur=")
            stages.setdefault(name, []).append(float(dur))
    return stages, e2e


def report(title: str, stages: dict[str, list[float]], e2e: list[float], size: int) -> None:
    print(f"\n{title}  ({len(e2e)} requests, body {size / 1024:.0f} KiB)")
    print(f"  {'stage':<22}{'p50 ms':>9}{'p95 ms':>9}")
    for name, values in stages.items():
        label = "server total" if name == "total" else name
        print(f"  {label:<22}{pct(values, 50):>9.3f}{pct(values, 95):>9.3f}")
    print(f"  {'end to end (HTTP)':<22}{pct(e2e, 50):>9.3f}{pct(e2e, 95):>9.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="a running service (default: start one on a paper-size bundle)")
    parser.add_argument("--category", default="car")
    parser.add_argument("--requests", type=int, default=200)
    parser.add_argument("--warmup", type=int, default=40)
    args = parser.parse_args()
    images = [encode(drawn_gray()), encode(drawn_gray(240, 320)), encode(drawn_gray(150, 200))]
    photo = np.clip(np.random.default_rng(0).normal(150, 20, (192, 256)), 0, 255).astype(np.uint8)
    photo[50:150, 80:180] = 60
    with tempfile.TemporaryDirectory() as tmp:
        server = None
        url = args.url
        if url is None:
            t0 = time.perf_counter()
            paper_bundle(Path(tmp) / "models" / args.category / "bench", args.category)
            print(f"paper-size bundle built in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
            url, server = start_server(Path(tmp) / "models", Path(tmp) / "var")
        print(f"service {url}, category {args.category}, cpu count {os.cpu_count()}")
        with httpx.Client(timeout=60) as client:
            for fmt, background, imgs in (("glb", "none", images), ("obj", "none", images),
                                          ("json", "none", images), ("glb", "grabcut", [encode(photo)])):
                stages, e2e = measure(client, url, args.category, imgs, fmt, background, args.requests, args.warmup)
                size = len(client.post(f"{url}/reconstruct", files={"image": ("x.png", imgs[0], "image/png")},
                                       data={"category": args.category, "format": fmt}).content)
                report(f"format={fmt} background={background}", stages, e2e, size)
        if server is not None:
            server.terminate()
            server.wait(timeout=30)


if __name__ == "__main__":
    main()
