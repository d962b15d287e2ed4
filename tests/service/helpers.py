"""Helpers of the service's tests (the fixtures are in conftest.py)."""
from __future__ import annotations

import hashlib
import io
import json
import shutil
import tarfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from service.settings import Settings

TOKEN = "test-admin-token"
ADMIN = {"Authorization": f"Bearer {TOKEN}"}
SHARED = Path(__file__).resolve().parents[2].parent / "shared"


def make_settings(tmp_path: Path, models_dir: Path, **overrides: Any) -> Settings:
    values: dict[str, Any] = {"data_dir": tmp_path / "var", "models_dir": models_dir, "admin_token": TOKEN,
                              "registry_sync_seconds": 0, "log_json": False}
    return Settings(**(values | overrides))


def drawn_gray(h: int = 192, w: int = 256) -> np.ndarray:
    """(h, w) uint8: a dark box with two legs on white (the conformance check's picture)."""
    a = np.full((h, w), 255, np.uint8)
    a[h * 50 // 192:h * 150 // 192, w * 80 // 256:w * 180 // 256] = 90
    a[h * 150 // 192:h * 175 // 192, w * 90 // 256:w * 100 // 256] = 60
    return a


def encode(array: np.ndarray, fmt: str = "PNG", **save: Any) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(array).save(buf, format=fmt, **save)
    return buf.getvalue()


def post_image(client: Any, data: bytes, name: str = "x.png", mime: str = "image/png", **fields: str) -> Any:
    return client.post("/reconstruct", files={"image": (name, data, mime)}, data=fields)


def relabel(src: Path, dest: Path, version: str, **manifest_changes: Any) -> Path:
    """A copy of bundle ``src`` in ``dest`` whose manifest says ``version`` (and the changes)."""
    shutil.copytree(src, dest)
    m = json.loads((dest / "manifest.json").read_text())
    m |= {"version": version, **manifest_changes}
    (dest / "manifest.json").write_text(json.dumps(m))
    return dest


def rehash(folder: Path) -> None:
    """Make the manifest's sha256s agree with the files again (after a test changed one)."""
    m = json.loads((folder / "manifest.json").read_text())
    m["files"] = {name: hashlib.sha256((folder / name).read_bytes()).hexdigest() for name in m["files"]
                  if (folder / name).exists()}
    (folder / "manifest.json").write_text(json.dumps(m))


def zip_folder(folder: Path, under: str | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for f in sorted(folder.iterdir()):
            z.write(f, f"{under}/{f.name}" if under else f.name)
    return buf.getvalue()


def tgz_folder(folder: Path, under: str | None = None) -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as t:
        for f in sorted(folder.iterdir()):
            t.add(f, f"{under}/{f.name}" if under else f.name)
    return buf.getvalue()


def push(client: Any, category: str, body: bytes, *, headers: dict[str, str] | None = None,
         name: str = "b.zip", **fields: str) -> Any:
    return client.post(f"/models/{category}/versions", files={"bundle": (name, body, "application/zip")},
                       data=fields, headers=ADMIN if headers is None else headers)


def ship(bundle_cache: Any, root: Path, categories: tuple[str, ...] = ("car", "chair")) -> Path:
    """``root/models/<category>/1`` for each category: the fixture bundles as a server's shipped
    models; returns ``root``."""
    for c in categories:
        relabel(bundle_cache(c, "1"), root / "models" / c / "1", "1")
    return root
