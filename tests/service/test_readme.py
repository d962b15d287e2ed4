"""The README's promises to its users: the curl and Python examples of "Calling the service" run
against a real server as written (only the address changed), and its settings table names every
setting of the service with its default."""
from __future__ import annotations

import io
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from service.settings import Settings
from tests.service.helpers import ship
from tests.service.servers import serving

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
ADDRESS = "http://127.0.0.1:8000"


def section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def photo() -> bytes:
    """A 1024 x 768 JPEG: a dark car-like shape on a grey street, inside the README's box."""
    rng = np.random.default_rng(3)
    a = rng.integers(120, 170, (768, 1024, 3)).astype(np.uint8)
    a[330:470, 450:690] = (40, 40, 60)
    a[300:350, 500:640] = (50, 50, 70)
    buf = io.BytesIO()
    Image.fromarray(a).save(buf, format="JPEG", quality=90)
    return buf.getvalue()


@pytest.fixture(scope="module")
def server(tmp_path_factory, bundle_cache):
    root = ship(bundle_cache, tmp_path_factory.mktemp("readme"))
    with serving(root) as s:
        yield s


@pytest.mark.skipif(shutil.which("curl") is None, reason="no curl here")
def test_the_curl_examples_run_as_written(server, tmp_path):
    (curl,) = blocks(section("Calling the service"), "sh")
    (tmp_path / "photo.jpg").write_bytes(photo())
    script = "set -euo pipefail\n" + curl.replace(ADDRESS, server["url"]).replace("curl ", "curl -fsS ")
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "car.glb").read_bytes()[:4] == b"glTF"
    assert (tmp_path / "car.obj").read_text().lstrip().startswith(("v ", "#", "o "))
    assert '"model_version"' in (tmp_path / "car.json").read_text()
    assert '"categories"' in r.stdout


def test_the_python_example_runs_as_written(server, tmp_path):
    (code,) = blocks(section("Calling the service"), "python")
    (tmp_path / "photo.jpg").write_bytes(photo())
    r = subprocess.run([sys.executable, "-c", code.replace(ADDRESS, server["url"])], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "car.glb").read_bytes()[:4] == b"glTF"
    version, confidence, warnings = r.stdout.split()
    assert version == "1" and 0 <= float(confidence) <= 1 and int(warnings) >= 0


def test_the_python_example_says_what_the_api_said(server, tmp_path):
    (code,) = blocks(section("Calling the service"), "python")
    (tmp_path / "photo.jpg").write_bytes(b"not an image")
    r = subprocess.run([sys.executable, "-c", code.replace(ADDRESS, server["url"])], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and r.stderr.startswith("400 Bad Request: the bytes are not an image"), r.stderr


def settings_table() -> dict[str, str]:
    rows = re.findall(r"^\| `IMAGE2MESH_([A-Z0-9_]+)` \| ([^|]+) \|", section("Deploying"), flags=re.M)
    return {name.lower(): default.strip() for name, default in rows}


def test_the_settings_table_names_every_setting_with_its_default():
    table = settings_table()
    assert sorted(table) == sorted(Settings.model_fields)
    for name, field in Settings.model_fields.items():
        if field.default_factory is not None:
            continue  # models_dir: the repository's models/, said in words
        default = field.default
        expected = ("unset" if default is None else str(default).lower() if isinstance(default, bool)
                    else str(default))
        assert table[name] == expected, (
            f"IMAGE2MESH_{name.upper()}: README says {table[name]!r}, the default is {expected!r}")
