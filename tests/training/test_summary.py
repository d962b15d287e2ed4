import json

from training.cli import main
from training.evaluation.summary import latest_manifests, summary_markdown


def _manifest(root, category, version, created, acc, iou, base_iou, dist=0.01, base_dist=0.02):
    folder = root / category / version
    folder.mkdir(parents=True)
    base = {"dist3d": base_dist, "iou": base_iou}
    m = {"category": category, "version": version, "created_at": created,
         "metrics": {"accuracy": acc, "precision": acc, "recall": acc, "kappa_mse": 0.001, "dist3d": dist,
                     "iou": iou, "baselines": {"template": base, "template_ffd": base},
                     "full_beats_baselines": {"dist3d": dist < base_dist, "iou": iou > base_iou}}}
    (folder / "manifest.json").write_text(json.dumps(m))


def test_the_newest_bundle_of_each_category_and_the_verdict(tmp_path, capsys):
    _manifest(tmp_path, "car", "old", "2026-01-01T00:00:00Z", 0.30, 0.80, 0.70)
    _manifest(tmp_path, "car", "new", "2026-02-01T00:00:00Z", 0.95, 0.80, 0.70)
    _manifest(tmp_path, "bus", "v1", "2026-01-01T00:00:00Z", 0.91, 0.70, 0.75)  # loses to a baseline on IoU
    found = latest_manifests(tmp_path)
    assert {c: m["version"] for c, m in found.items()} == {"car": "new", "bus": "v1"}
    text = summary_markdown(found)
    assert "| car | new | 95.0 |" in text and "| bus | v1 | 91.0 |" in text
    assert "mean index accuracy 93.0 % (bar 90 %): **met**" in text
    assert "mean IoU 0.750 (bar 0.60): **met**" in text
    assert "in every category: **no**" in text and "yes, no" in text
    assert "without a bundle: aeroplane, bicycle, chair, diningtable, motorbike, sofa" in text
    out = tmp_path / "docs" / "summary.md"
    assert main(["summary", str(tmp_path), "--out", str(out)]) == 0
    assert out.read_text() == capsys.readouterr().out == text


def test_a_folder_without_bundles_is_an_error(tmp_path, capsys):
    assert main(["summary", str(tmp_path)]) == 2
    assert "no evaluated bundle" in capsys.readouterr().err
