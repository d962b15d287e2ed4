"""The service from its own lock alone: a fresh virtual environment with requirements/service.txt
(no torch, none of the build extras) and the package without extras serves the shipped bundles'
``image2mesh reconstruct``, and the training commands name the extra they need."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A fresh venv installed the way docker/Dockerfile installs the image: the service lock with its
    hashes, then the package (a copy of its sources) without dependencies."""
    work = tmp_path_factory.mktemp("alone")
    src = work / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("service", "training"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    env = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True, timeout=300)
    pip = [str(env / "bin" / "python"), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    subprocess.run([*pip, "--require-hashes", "--no-deps", "-r", str(ROOT / "requirements" / "service.txt")],
                   check=True, timeout=1200)
    subprocess.run([*pip, "--no-deps", "--no-build-isolation", str(src)], check=True, timeout=600, cwd=work)
    return env


def run(venv, *args, cwd):
    return subprocess.run([str(venv / "bin" / "image2mesh"), *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd, env={"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(cwd),
                                        "IMAGE2MESH_DATA_DIR": str(cwd / "var")})


@pytest.mark.slow
def test_no_extra_is_installed(venv):
    code = ("import importlib.util as u; "
            "print([m for m in ('torch', 'manifold3d', 'embreex', 'sklearn') if u.find_spec(m)])")
    r = subprocess.run([str(venv / "bin" / "python"), "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "[]", r.stdout + r.stderr


@pytest.mark.slow
def test_the_installed_package_carries_the_page(venv, tmp_path):
    """The page's static files are package data: installed (not from the source tree), the app
    serves them."""
    code = ("import sys; from fastapi.testclient import TestClient; from service.app import create_app; "
            "from service.settings import Settings; from pathlib import Path; "
            "c = TestClient(create_app(Settings(data_dir=Path(sys.argv[1]), models_dir=Path(sys.argv[1]))));"
            "paths = ['/', '/static/app.js', '/static/vendor/three/three.module.js', "
            "'/static/vendor/three/addons/controls/OrbitControls.js', '/static/examples/car.jpg'];"
            "print([c.get(p).status_code for p in paths], 'Image2Mesh' in c.get('/').text)")
    r = subprocess.run([str(venv / "bin" / "python"), "-c", code, str(tmp_path)], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.stdout.split("\n")[-2] == "[200, 200, 200, 200, 200] True", r.stdout + r.stderr


@pytest.mark.slow
def test_reconstruct_runs_on_a_shipped_bundle(venv, tmp_path):
    picture = np.full((192, 256), 255, np.uint8)
    picture[70:150, 40:220] = 100  # a long dark body
    picture[140:165, 60:90] = picture[140:165, 170:200] = 30  # and two wheels
    Image.fromarray(picture).save(tmp_path / "car.png")
    bundle = sorted((ROOT / "models" / "car").iterdir())[-1]
    r = run(venv, "reconstruct", str(tmp_path / "car.png"), "--category", "car", "--background", "none",
            "--bundle", str(bundle), "-o", str(tmp_path / "car.glb"), cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "car.glb").read_bytes()[:4] == b"glTF"


@pytest.mark.slow
@pytest.mark.parametrize("argv, extra", [
    (["shapes", "--category", "car", "--out", "shapes"], "build"),
    (["train", "--data", "data", "--out", "run"], "train"),
])
def test_a_training_command_names_the_extra_it_needs(venv, tmp_path, argv, extra):
    r = run(venv, *argv, cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"pip install 'image2mesh[{extra}]'" in r.stderr and "Traceback" not in r.stderr
