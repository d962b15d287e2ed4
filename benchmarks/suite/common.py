"""What every part of the suite shares: the machine, a timer, the request images, multipart bodies."""
from __future__ import annotations

import io
import os
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"
BOUNDARY = "----image2mesh-bench"
#: the photo sizes of the issue: (width, height) of 0.5, 2 and 12 megapixels, 4:3
PHOTO_SIZES = {"0.5 MP": (816, 612), "2 MP": (1632, 1224), "12 MP": (4032, 3024)}


@dataclass
class Settings:
    """How long each measurement runs: ``quick`` for a smoke run of the suite (its test)."""

    quick: bool = False

    @property
    def repeats(self) -> int:
        return 15 if self.quick else 300

    @property
    def seconds(self) -> float:
        return 1.0 if self.quick else 10.0


def median_ms(fn: Callable[[], object], repeats: int, warmup: int | None = None) -> float:
    """Median wall time of ``fn()`` in milliseconds, after ``warmup`` calls (default a tenth)."""
    for _ in range(max(2, repeats // 10) if warmup is None else warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def _first_line(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=10).stdout.strip().splitlines()[0]
    except (OSError, IndexError, subprocess.SubprocessError):
        return "unknown"


def machine() -> dict[str, str]:
    """The machine and software the figures were measured on."""
    cpu = "unknown"
    caches = []
    for line in _lscpu():
        key, _, value = line.partition(":")
        if key.strip() == "Model name":
            cpu = value.strip()
        elif key.strip() in ("L2 cache", "L3 cache"):
            caches.append(f"{key.strip().split()[0]} {value.strip()}")
    mem = next((int(line.split()[1]) / 2**20 for line in Path("/proc/meminfo").read_text().splitlines()
                if line.startswith("MemTotal")), float("nan"))
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    simd = [f for f in ("avx512f", "avx512_vnni", "avx_vnni", "avx2") if f" {f}" in flags]
    versions = {p: _version(p) for p in ("onnxruntime", "numpy", "torch", "fastapi", "uvicorn", "uvloop",
                                         "httptools", "opencv-python-headless", "pillow")}
    commit = _first_line(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"])
    return {"cpu": cpu, "cores": str(os.cpu_count()), "caches": ", ".join(caches) or "unknown",
            "simd": ", ".join(simd) or "none of avx2/avx512", "memory": f"{mem:.1f} GiB",
            "os": platform.platform(), "python": platform.python_version(),
            "packages": ", ".join(f"{k} {v}" for k, v in versions.items()), "commit": commit,
            "wrk": _first_line(["wrk", "--version"]).split(" [")[0]}


def _lscpu() -> list[str]:
    try:
        return subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        return []


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def encode(image: np.ndarray, fmt: str = "PNG", **save: object) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format=fmt, **save)
    return buf.getvalue()


@dataclass(frozen=True)
class Images:
    """The requests' pictures: ``render`` a 256 x 192 grey render of a built-in car on white (as the
    issue's figures), ``photos`` JPEGs of a photo-like render at each of ``PHOTO_SIZES``, with the
    object's box in their pixels."""

    render: bytes
    photos: dict[str, bytes]
    boxes: dict[str, tuple[int, int, int, int]]
    renders: dict[str, bytes]  # category -> a 256 x 192 render of one of its built-in models


def make_images(categories: list[str]) -> Images:
    from training.data.photo import render_photo
    from training.render import View, render
    from training.shapes import generate

    view = View(azimuth=35.0, elevation=12.0)
    renders = {}
    for category in categories:
        shape = next(iter(generate(category, 1, seed=11)))  # not a shipped graph's seed
        renders[category] = encode(render(shape.mesh.vertices, shape.mesh.faces, view, width=256, height=192))
    car = next(iter(generate("car", 1, seed=11))).mesh
    rgb, mask = render_photo(car, view, np.random.default_rng(5), width=640, height=480)
    rng = np.random.default_rng(0)
    photos, boxes = {}, {}
    ys, xs = np.nonzero(mask)
    for name, (w, h) in PHOTO_SIZES.items():
        big = np.asarray(Image.fromarray(rgb).resize((w, h), Image.Resampling.BICUBIC), np.float32)
        big += rng.normal(0, 3, big.shape)  # sensor noise: a JPEG of a real photo's size and entropy
        photos[name] = encode(np.clip(big, 0, 255).astype(np.uint8), "JPEG", quality=90)
        k = w / 640
        boxes[name] = (int(xs.min() * k), int(ys.min() * k), int((xs.max() + 1) * k), int((ys.max() + 1) * k))
    return Images(render=renders["car"], photos=photos, boxes=boxes, renders=renders)


def multipart(image: bytes, filename: str, content_type: str, **fields: str) -> bytes:
    """A ``multipart/form-data`` body (boundary ``BOUNDARY``) of ``image`` and ``fields``."""
    parts = [f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="image"; filename="{filename}"\r\n'
             f"Content-Type: {content_type}\r\n\r\n".encode() + image + b"\r\n"]
    parts += [f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="{k}"\r\n\r\n{v}\r\n'.encode()
              for k, v in fields.items()]
    return b"".join(parts) + f"--{BOUNDARY}--\r\n".encode()
