"""``image2mesh reconstruct`` and ``openapi`` in-process (push and serve: tests/service/test_server.py)."""
import io
import json
import subprocess
import sys
from pathlib import Path

import trimesh

from service.app import open_registry
from tests.service.helpers import drawn_gray, encode, make_settings, relabel, zip_folder
from training.cli import main

ROOT = Path(__file__).resolve().parents[2]


def env(monkeypatch, tmp_path, models_dir):
    monkeypatch.setenv("IMAGE2MESH_MODELS_DIR", str(models_dir))
    monkeypatch.setenv("IMAGE2MESH_DATA_DIR", str(tmp_path / "var"))


def image(tmp_path) -> Path:
    p = tmp_path / "photo.png"
    p.write_bytes(encode(drawn_gray()))
    return p


def test_reconstruct_from_the_shipped_models_without_a_registry(monkeypatch, tmp_path, models_dir, capsys):
    env(monkeypatch, tmp_path, models_dir)
    monkeypatch.chdir(tmp_path)
    assert main(["reconstruct", str(image(tmp_path)), "--category", "car"]) == 0
    mesh = trimesh.load(tmp_path / "photo.glb", force="mesh")
    assert len(mesh.faces) >= 100
    assert "photo.glb: car/1, template" in capsys.readouterr().out
    assert not (tmp_path / "var").exists()  # offline use leaves no registry behind


def test_reconstruct_json_with_stages_and_an_explicit_bundle(monkeypatch, tmp_path, models_dir, bundle_cache):
    env(monkeypatch, tmp_path, models_dir)
    out = tmp_path / "o.json"
    assert main(["reconstruct", str(image(tmp_path)), "--category", "chair", "--format", "json", "--stages",
                 "--background", "grabcut", "-o", str(out), "--bundle", str(bundle_cache("chair", "1"))]) == 0
    doc = json.loads(out.read_text())
    assert doc["category"] == "chair" and doc["background"] == "grabcut" and set(doc["stages"]) == {
        "template", "ffd", "final", "input_png"}


def test_reconstruct_blends_with_the_manifest_s_gain(monkeypatch, tmp_path, models_dir, bundle_cache):
    import shutil

    import numpy as np

    env(monkeypatch, tmp_path, models_dir)
    meshes = {}
    for gain in (1.0, 0.0):
        folder = tmp_path / f"gain{gain:g}"
        shutil.copytree(bundle_cache("chair", "1"), folder)
        manifest = json.loads((folder / "manifest.json").read_text())
        (folder / "manifest.json").write_text(json.dumps(manifest | {"blend": {"gain": gain}}))
        out = tmp_path / f"{gain:g}.json"
        assert main(["reconstruct", str(image(tmp_path)), "--category", "chair", "--format", "json", "--stages",
                     "--background", "none", "-o", str(out), "--bundle", str(folder)]) == 0
        meshes[gain] = json.loads(out.read_text())
    final, ffd = (np.array(meshes[0.0]["stages"][k]["vertices"]) for k in ("final", "ffd"))
    np.testing.assert_allclose(final, ffd, atol=1e-6)  # gain 0: the FFD alone
    assert not np.allclose(np.array(meshes[1.0]["stages"]["final"]["vertices"]), ffd, atol=1e-6)


def test_reconstruct_uses_the_registry_s_active_version(monkeypatch, tmp_path, models_dir, bundle_cache):
    env(monkeypatch, tmp_path, models_dir)
    registry, engine = open_registry(make_settings(tmp_path, models_dir))
    registry.push(io.BytesIO(zip_folder(relabel(bundle_cache("car", "7"), tmp_path / "v7", "7"))), category="car",
                  actor="t", activate=True)
    engine.dispose()
    out = tmp_path / "o.json"
    assert main(["reconstruct", str(image(tmp_path)), "--category", "car", "--format", "json", "-o", str(out)]) == 0
    assert json.loads(out.read_text())["model_version"] == "7"


def test_reconstruct_errors_are_one_line(monkeypatch, tmp_path, models_dir, capsys):
    env(monkeypatch, tmp_path, models_dir)
    assert main(["reconstruct", str(image(tmp_path)), "--category", "sofa"]) == 2
    assert main(["reconstruct", str(tmp_path / "missing.png"), "--category", "car"]) == 2
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    assert main(["reconstruct", str(bad), "--category", "car"]) == 2
    err = capsys.readouterr().err
    assert "'sofa' has no active version" in err and "missing.png" in err and "Traceback" not in err


def test_push_without_a_token(tmp_path, bundle_cache, capsys):
    assert main(["push", str(bundle_cache("car", "1")), "--url", "http://127.0.0.1:9"]) == 2
    assert "no admin token" in capsys.readouterr().err


def test_openapi_command_writes_the_committed_file(tmp_path):
    assert main(["openapi", "-o", str(tmp_path / "o.yaml")]) == 0
    assert (tmp_path / "o.yaml").read_text() == (ROOT / "openapi.yaml").read_text()


def test_the_service_never_imports_torch():
    code = ("import sys; import service.app, service.cli, training.cli; training.cli.build_parser(); "
            "from service.app import create_app; from service.settings import Settings; create_app(Settings()); "
            "print('torch' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
