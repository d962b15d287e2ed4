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


@contextmanager
def serving(root: Path, **settings: str) -> Iterator[dict]:
    """``{"url", "root", "log", "pid"}`` of a server on ``root/models`` and ``root/var``, with the
    ``IMAGE2MESH_*`` ``settings`` given (names without the prefix); stopped on exit."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("IMAGE2MESH_")} | {
        "IMAGE2MESH_MODELS_DIR": str(root / "models"), "IMAGE2MESH_DATA_DIR": str(root / "var"),
        "IMAGE2MESH_ADMIN_TOKEN": TOKEN, "IMAGE2MESH_LOG_JSON": "true"} | {
        f"IMAGE2MESH_{k.upper()}": v for k, v in settings.items()}
    log_path = root / "server.log"
    with open(log_path, "wb") as log:
        proc = subprocess.Popen([sys.executable, "-m", "training.cli", "serve", "--port", str(port)], cwd=ROOT,
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 90
        try:
            while True:
                try:
                    if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                        break
                except httpx.HTTPError:
                    pass
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("the server did not become ready:\n" + log_path.read_text()[-3000:])
                time.sleep(0.2)
            yield {"url": url, "root": root, "log": log_path, "pid": proc.pid, "process": proc}
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()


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
