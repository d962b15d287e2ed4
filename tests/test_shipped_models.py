"""The bundles shipped in models/: valid, within the size budget, quantised only within tolerance,
and served by the offline reconstruct path."""
import json
from pathlib import Path

import pytest
import trimesh

from service.bundle import newest_shipped, shipped_bundles
from service.serving import validate_bundle
from tests.service.helpers import drawn_gray, encode
from training.cli import main

MODELS = Path(__file__).resolve().parents[1] / "models"
BUNDLES = shipped_bundles(MODELS)
BUDGET_MB = 80


def test_there_are_shipped_bundles_and_they_fit_the_budget():
    assert BUNDLES, "models/ holds no bundle"
    size = sum(p.stat().st_size for p in MODELS.rglob("*") if p.is_file())
    assert size < BUDGET_MB * 2**20, f"models/ holds {size / 2**20:.1f} MiB"
    categories = [b.parent.name for b in BUNDLES]
    assert len(categories) == len(set(categories)), "one shipped version a category"


@pytest.mark.parametrize("bundle", BUNDLES, ids=[f"{b.parent.name}/{b.name}" for b in BUNDLES])
def test_a_shipped_bundle_is_valid_evaluated_and_within_tolerance(bundle):
    manifest = validate_bundle(bundle, category=bundle.parent.name)
    assert manifest.version == bundle.name
    raw = json.loads((bundle / "manifest.json").read_text())
    assert raw["training"]["preset"] == "standard"
    m = raw["metrics"]
    assert {"accuracy", "precision", "recall", "cae_mse", "kappa_mse", "dist3d", "iou", "baselines"} <= set(m)
    opts = raw.get("size_options", {})
    if opts.get("quantize") or opts.get("graph_float16"):
        assert opts["within_tolerance"], f"size options change the evaluation by {opts['relative_change']}"


@pytest.mark.parametrize("category", sorted({b.parent.name for b in BUNDLES}))
def test_the_shipped_bundle_reconstructs_a_picture(category, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("IMAGE2MESH_MODELS_DIR", str(MODELS))
    monkeypatch.setenv("IMAGE2MESH_DATA_DIR", str(tmp_path / "var"))
    photo = tmp_path / "photo.png"
    photo.write_bytes(encode(drawn_gray()))
    out = tmp_path / "mesh.glb"
    assert main(["reconstruct", str(photo), "--category", category, "-o", str(out)]) == 0
    mesh = trimesh.load(out, force="mesh")
    assert len(mesh.faces) >= 100 and mesh.bounds is not None
    assert f"{category}/{newest_shipped(MODELS, category).name}" in capsys.readouterr().out
