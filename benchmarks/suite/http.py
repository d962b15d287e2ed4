"""HTTP figures on loopback: ``image2mesh serve`` in its own process as deployed, loaded by wrk
(a bounded run of fixed seconds that stops by itself), resident memory per worker, the time from
start to a 200 on ``/readyz``."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np

from benchmarks.suite.common import BOUNDARY, MODELS, ROOT, Images, Settings, multipart

WRK_SCRIPT = Path(__file__).resolve().parents[1] / "load" / "multipart.lua"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service:
    """``image2mesh serve --workers N`` on ``models`` and a registry in ``data`` (kept between
    starts when the caller passes the same folder)."""

    def __init__(self, models: Path, data: Path, workers: int = 1, **settings: str) -> None:
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {k: v for k, v in os.environ.items() if not k.startswith("IMAGE2MESH_")} | {
            "IMAGE2MESH_MODELS_DIR": str(models), "IMAGE2MESH_DATA_DIR": str(data), "IMAGE2MESH_LOG_LEVEL": "WARNING",
            "IMAGE2MESH_MAX_QUEUE": "64"} | {f"IMAGE2MESH_{k.upper()}": v for k, v in settings.items()}
        self.started = time.monotonic()
        self.log = open(data.parent / f"serve-{self.port}.log", "wb")  # noqa: SIM115 (closed in stop)
        self.process = subprocess.Popen([sys.executable, "-m", "training.cli", "serve", "--port", str(self.port),
                                         "--workers", str(workers)], cwd=ROOT, env=env, stdout=self.log,
                                        stderr=subprocess.STDOUT)
        self.workers = workers

    def wait_ready(self, timeout: float = 180) -> float:
        """Seconds from the process start to the first 200 on ``/readyz``."""
        deadline = self.started + timeout
        with httpx.Client(timeout=2) as c:
            while time.monotonic() < deadline and self.process.poll() is None:
                try:
                    if c.get(f"{self.url}/readyz").status_code == 200:
                        return time.monotonic() - self.started
                except httpx.HTTPError:
                    pass
                time.sleep(0.02)
        self.stop()
        raise RuntimeError(f"the service did not become ready (log {self.log.name})")

    def worker_pids(self) -> list[int]:
        """The processes that answer requests: the server itself, or its workers."""
        if self.workers == 1:
            return [self.process.pid]
        children = Path(f"/proc/{self.process.pid}/task/{self.process.pid}/children").read_text().split()
        return [int(c) for c in children if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()]

    def rss_mb(self) -> list[float]:
        return [_rss_mb(pid) for pid in self.worker_pids()]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def wrk(url: str, body: Path, connections: int, seconds: float) -> dict:
    """One wrk run of ``seconds`` at ``connections``: requests/s, latency percentiles in ms, and
    errors (socket errors plus answers other than 2xx)."""
    threads = min(connections, 2)
    cmd = ["wrk", f"-t{threads}", f"-c{connections}", f"-d{max(1, round(seconds))}s", "--timeout", "10s",
           "-s", str(WRK_SCRIPT), f"{url}/reconstruct", "--", str(body), f"multipart/form-data; boundary={BOUNDARY}"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 60, check=True)
    line = next(x for x in reversed(done.stdout.splitlines()) if x.startswith("{"))
    r = json.loads(line)
    errors = sum(r[k] for k in ("connect_errors", "read_errors", "write_errors", "status_errors", "timeouts"))
    return {"connections": connections, "requests": r["requests"], "rps": r["requests"] / (r["duration_us"] / 1e6),
            "p50": r["p50_us"] / 1e3, "p95": r["p95_us"] / 1e3, "p99": r["p99_us"] / 1e3, "errors": errors}


def _body(folder: Path, images: Images, **fields: str) -> Path:
    path = folder / "body.bin"
    path.write_bytes(multipart(images.render, "car.png", "image/png", category="car", **fields))
    return path


def load(images: Images, s: Settings, tmp: Path, registry: Path) -> dict:
    """wrk at concurrency 1, 8 and 32 against 1 and 2 workers (GLB, background none); then at 32
    without dynamic batching and with 2 reconstructions in flight (the settings before it). Every
    server on the same filled ``registry`` (data folder)."""
    body = _body(tmp, images, format="glb", background="none")
    out: dict = {"runs": [], "unbatched": []}
    plans = [(w, "runs", (1, 8, 32), {}) for w in (1, 2)]
    plans += [(w, "unbatched", (32,), {"dynamic_batching": "false", "max_inflight": "2"}) for w in (1, 2)]
    for workers, key, conns, settings in plans:
        service = Service(MODELS, registry, workers=workers, **settings)
        try:
            service.wait_ready()
            if not s.quick:
                wrk(service.url, body, 4, 2.0)  # warm up every worker
            for c in conns:
                out[key].append({"workers": workers, **wrk(service.url, body, c, s.seconds)})
        finally:
            service.stop()
    return out


def _mixed_request(url: str, images: Images, i: int, client: httpx.Client) -> int:
    """Request ``i`` of the mixed load: every category, renders and photos of every size."""
    cats = sorted(images.renders)
    kinds = ["render"] * 14 + ["0.5 MP"] * 4 + ["2 MP"] * 1 + (["12 MP"] if i % 40 == 0 else [])
    kind = kinds[i % len(kinds)]
    if kind == "render":
        cat = cats[i % len(cats)]
        files = {"image": (f"{cat}.png", images.renders[cat], "image/png")}
        fields = {"category": cat, "format": ("glb", "obj", "json")[i % 3], "background": "auto"}
    else:
        files = {"image": ("photo.jpg", images.photos[kind], "image/jpeg")}
        fields = {"category": "car", "format": "glb", "background": "auto",
                  "box": ",".join(map(str, images.boxes[kind]))}
    return client.post(f"{url}/reconstruct", files=files, data=fields).status_code


def memory(images: Images, s: Settings, tmp: Path, data: Path) -> dict:
    """Start-up time (an empty registry in ``data``, then filled), resident memory per worker at
    start and after a mixed load, and memory against the number of loaded categories."""
    out: dict = {}
    first = Service(MODELS, data)
    out["ready_empty_registry_s"] = first.wait_ready()
    first.stop()
    starts = []
    for _ in range(1 if s.quick else 5):
        again = Service(MODELS, data)
        starts.append(again.wait_ready())
        again.stop()
    out["ready_s"] = float(np.median(starts))
    n = 40 if s.quick else 1000
    for workers in (1, 2):
        service = Service(MODELS, data, workers=workers)
        try:
            service.wait_ready()
            time.sleep(1.0)
            at_start = service.rss_mb()
            with httpx.Client(timeout=60) as c, ThreadPoolExecutor(4) as pool:
                codes = list(pool.map(lambda i, c=c, u=service.url: _mixed_request(u, images, i, c), range(n)))
            after = service.rss_mb()
        finally:
            service.stop()
        out[f"workers_{workers}"] = {"at_start_mb": at_start, "after_mb": after, "requests": n,
                                     "not_200": sum(code != 200 for code in codes)}
    out["categories"] = []
    all_categories = sorted(p.name for p in MODELS.iterdir() if p.is_dir())
    for k in ((1,) if s.quick else (1, 2, 4, 8)):
        models = tmp / f"models-{k}"
        models.mkdir()
        for cat in all_categories[:k]:
            (models / cat).symlink_to(MODELS / cat)
        d = tmp / f"cats-{k}" / "var"
        d.parent.mkdir()
        service = Service(models, d)
        try:
            ready = service.wait_ready()
            time.sleep(1.0)
            rss = service.rss_mb()[0]
        finally:
            service.stop()
        out["categories"].append({"categories": k, "rss_mb": rss, "ready_s": ready})
    return out


def measure(images: Images, s: Settings) -> dict:
    if shutil.which("wrk") is None:
        raise RuntimeError("wrk is not installed (Debian's wrk: apt-get install wrk; make system)")
    with tempfile.TemporaryDirectory() as tmp:
        registry = Path(tmp) / "registry" / "var"
        registry.parent.mkdir()
        mem = memory(images, s, Path(tmp), registry)  # first: it measures the start on an empty registry
        return {"load": load(images, s, Path(tmp), registry), "memory": mem}
