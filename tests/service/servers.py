"""A real ``image2mesh serve`` (uvicorn) on a loopback port, for the tests that need one."""
from __future__ import annotations

import io
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import numpy as np
from PIL import Image

from tests.service.helpers import TOKEN

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """An ``image2mesh serve`` process started on ``root/models`` and ``root/var`` (unless the
    settings name others), logging to ``root/<name>.log``; ``url``, ``log``, ``pid``, ``process``."""

    def __init__(self, root: Path, name: str = "server", **settings: str) -> None:
        port = free_port()
        env = {k: v for k, v in os.environ.items() if not k.startswith("IMAGE2MESH_")} | {
            "IMAGE2MESH_MODELS_DIR": str(root / "models"), "IMAGE2MESH_DATA_DIR": str(root / "var"),
            "IMAGE2MESH_ADMIN_TOKEN": TOKEN, "IMAGE2MESH_LOG_JSON": "true"} | {
            f"IMAGE2MESH_{k.upper()}": v for k, v in settings.items()}
        self.root, self.url, self.log = root, f"http://127.0.0.1:{port}", root / f"{name}.log"
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen([sys.executable, "-m", "training.cli", "serve", "--port", str(port)],
                                            cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
        self.pid = self.process.pid

    def wait_ready(self, timeout: float = 90) -> Server:
        deadline = time.monotonic() + timeout
        while True:
            try:
                if httpx.get(f"{self.url}/readyz", timeout=2).status_code == 200:
                    return self
            except httpx.HTTPError:
                pass
            if self.process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the server did not become ready:\n" + self.log.read_text()[-3000:])
            time.sleep(0.2)

    def stop(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.process.kill()

    def as_dict(self) -> dict:
        return {"url": self.url, "root": self.root, "log": self.log, "pid": self.pid, "process": self.process}


@contextmanager
def serving(root: Path, **settings: str) -> Iterator[dict]:
    """``{"url", "root", "log", "pid", "process"}`` of a ready ``Server(root, **settings)`` (setting
    names without the prefix); stopped on exit."""
    server = Server(root, **settings)
    try:
        yield server.wait_ready().as_dict()
    finally:
        server.stop()


@contextmanager
def serving_together(root: Path, names: list[str], **settings: str) -> Iterator[list[Server]]:
    """Several servers on the same ``root`` and settings, started at once (as replicas are), each
    waited for; all stopped on exit."""
    servers: list[Server] = []
    try:
        for name in names:
            servers.append(Server(root, name, **settings))
        yield [s.wait_ready() for s in servers]
    finally:
        for s in servers:
            s.stop()


class HealthProbe:
    """Asks ``url``'s ``/healthz``, ``/readyz`` and ``/metrics`` in turn, one every ``every`` seconds,
    in a thread while in its ``with`` block; ``seconds`` holds each answer's latency, ``failures``
    the answers other than 200."""

    PATHS = ("/healthz", "/readyz", "/metrics")

    def __init__(self, url: str, every: float = 0.05) -> None:
        self.url, self.every = url, every
        self.seconds: list[float] = []
        self.failures = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        with httpx.Client(timeout=10) as c:
            while not self._stop.is_set():
                t0 = time.monotonic()
                ok = c.get(self.url + self.PATHS[len(self.seconds) % len(self.PATHS)]).status_code == 200
                self.seconds.append(time.monotonic() - t0)
                self.failures += not ok
                time.sleep(self.every)

    def __enter__(self) -> HealthProbe:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(10)


def phone_photo(seed: int = 0) -> bytes:
    """A 12 MP (3024 x 4032) JPEG: a dark car-like blob on a textured street, about 2 MB."""
    rng = np.random.default_rng(seed)
    small = rng.integers(60, 200, (63, 84, 3)).astype(np.uint8)
    small[25:45, 20:60] = (150, 20, 30)
    img = Image.fromarray(small).resize((3024, 4032), Image.Resampling.BICUBIC)
    buf = io.BytesIO()
    img.save(buf, format="JPEG", quality=92)
    return buf.getvalue()


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")
