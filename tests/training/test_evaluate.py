import json

import numpy as np
import pytest

pytest.importorskip("torch")  # the tiny bundle is trained here first

import learning_support as S  # noqa: E402

from training.evaluation.evaluate import EvalSettings, EvaluationError, evaluate_bundle  # noqa: E402
from training.evaluation.figures import pick_rows  # noqa: E402
from training.evaluation.report import PAPER_TABLE1, write_report  # noqa: E402


@pytest.fixture(scope="module")
def evaluation():
    return evaluate_bundle(S.tiny_bundle(), settings=EvalSettings(n_points=2000), progress=False)


def test_metrics_follow_design_section_6(evaluation):
    m = evaluation.metrics
    assert m["n_test"] == m["n_geometry"] == 12  # 30 % of 40
    for key in ("accuracy", "precision", "recall", "iou"):
        assert 0 <= m[key] <= 1
    assert m["cae_mse_source"] == "decoder.onnx" and m["cae_mse"] > 0 and m["kappa_mse"] > 0
    assert m["dist3d"] > 0 and set(m["baselines"]) == {"template", "template_ffd"}
    s = evaluation.samples
    assert np.isfinite(s["dist3d_full"]).all() and s["predicted"].dtype == np.int64
    assert m["accuracy"] == pytest.approx(np.mean(s["predicted"] == s["index"]))
    assert m["iou"] == pytest.approx(np.mean(s["iou_full"]))
    # the bundle's manifest carries the export's evaluation (same samples, same seeds)
    shipped = json.loads((S.tiny_bundle() / "manifest.json").read_text())["metrics"]
    assert shipped["accuracy"] == m["accuracy"] and shipped["iou"] == pytest.approx(m["iou"])


def test_geometry_limit_measures_a_subset_but_classifies_all():
    m = evaluate_bundle(S.tiny_bundle(), settings=EvalSettings(n_points=500, geometry_limit=3), progress=False).metrics
    assert m["n_geometry"] == 3 and m["n_test"] == 12


def test_two_workers_give_the_same_numbers(evaluation):
    settings = EvalSettings(n_points=2000, workers=2)
    other = evaluate_bundle(S.tiny_bundle(), settings=settings, progress=False)
    np.testing.assert_allclose(other.samples["dist3d_full"], evaluation.samples["dist3d_full"], rtol=1e-12)


def test_report_files(evaluation, tmp_path):
    paths = write_report(evaluation, tmp_path, figure_rows=3)
    assert json.loads(paths["metrics"].read_text())["accuracy"] == evaluation.metrics["accuracy"]
    text = paths["report"].read_text()
    assert "samples rendered at 256 x 192, 12 in the test split" in text
    assert "## Node shrink gains" in text and "| s_c |" in text and "node shrink gains)" in text
    assert "## Table 1" in text and "car (paper)" in text and "92.13" in text and "template + FFD" in text
    assert "![qualitative results](figure.png)" in text and "![training curves](curves.png)" in text
    assert paths["figure"].stat().st_size > 20_000 and paths["curves"].stat().st_size > 10_000
    assert len(paths["per_sample"].read_text().splitlines()) == 13
    assert "| data sampler | gmm-dp + sparse-dirichlet-alpha + nearest-node labels, label margin 0.75 |" in text
    assert set(PAPER_TABLE1) >= {"car", "bicycle", "motorbike", "aeroplane", "bus", "chair", "diningtable", "sofa"}


def test_report_compares_other_bundles(evaluation, tmp_path):
    paths = write_report(evaluation, tmp_path, figure_rows=1, compare=[S.tiny_bundle()])
    text = paths["report"].read_text()
    assert "## Options compared" in text and text.count("| 0.0.1-test | fast, epochs 3/12/12") == 2


def test_figure_rows_include_failures():
    s = {"measured": np.ones(6, bool), "dist3d_full": np.array([0.1, 0.2, 0.3, 0.05, 0.4, 0.15]),
         "predicted": np.array([0, 1, 1, 0, 0, 0]), "index": np.array([0, 1, 0, 0, 0, 0])}
    order, failed = pick_rows(s, 3)
    assert len(order) == 3 and order[failed].tolist() == [2]  # the misclassified one, flagged
    assert set(order[~failed]) <= {0, 1, 3, 4, 5}
    order, failed = pick_rows({**s, "predicted": s["index"]}, 3)
    assert order[failed].tolist() == [4]  # no misclassification: the worst reconstruction


def test_missing_data_is_named(tmp_path):
    with pytest.raises(EvaluationError, match="no data set"):
        evaluate_bundle(S.tiny_bundle(), tmp_path, progress=False)


@pytest.fixture(scope="module")
def with_splits(tmp_path_factory):
    """The tiny bundle on a copy of its data set that gained the clean and photo-like splits."""
    import shutil

    from training.data.write import DataSettings, write_dataset
    from training.evaluation.evaluate import evaluate_splits

    data = tmp_path_factory.mktemp("splits") / "data"
    shutil.copytree(S.tiny_data(), data)
    write_dataset(S.tiny_graph(), data, DataSettings(count=S.N_SAMPLES, seed=0, shard_size=20, eval_count=6),
                  workers=1)
    return evaluate_splits(S.tiny_bundle(), data, settings=EvalSettings(n_points=1000), progress=False)


def test_a_set_with_evaluation_splits_is_evaluated_on_both(with_splits, evaluation):
    m = with_splits.metrics
    assert m["split"] == "clean" and set(m["splits"]) == {"photo"}
    assert m["n_test"] == m["splits"]["photo"]["n_test"] == 6
    photo = with_splits.others["photo"]
    assert photo.split == "photo" and set(photo.test.background) <= {3, 4}
    # the clean split is the first test samples again: their predictions are the test split's
    np.testing.assert_array_equal(with_splits.samples["predicted"], evaluation.samples["predicted"][:6])
    assert m["splits"]["photo"]["accuracy"] == pytest.approx(np.mean(photo.samples["predicted"] == photo.test.index))


def test_the_report_shows_both_splits_and_draws_the_photo_like_one(with_splits, tmp_path):
    paths = write_report(with_splits, tmp_path, figure_rows=2, compare=[S.tiny_bundle()])
    text = paths["report"].read_text()
    assert "## The test splits" in text and "| photo-like |" in text and "car (ours, photo-like split)" in text
    assert "Test samples of the photo-like split" in text and paths["figure_clean"].is_file()
    assert len(paths["per_sample_photo"].read_text().splitlines()) == 7
    # the compared bundle was evaluated on the same two splits (its own evaluation was on the test split)
    rows = [line for line in text.splitlines() if line.startswith("| 0.0.1-test | fast")]
    assert len(rows) == 4 and sum("| photo-like |" in r for r in rows) == 2
    assert "not strictly comparable" not in text


def test_the_photo_split_gives_the_kept_cut_outs_apart(with_splits):
    from types import SimpleNamespace

    from training.evaluation.evaluate import _on_kept

    photo = with_splits.others["photo"]
    lost = photo.test.background == 4
    assert ("cutouts_kept" in photo.metrics) == bool(lost.any()) and "cutouts_kept" not in with_splits.metrics
    # by hand: four pictures, the second lost, the last not measured
    test = SimpleNamespace(index=np.array([1, 2, 0, 1]))
    dist, ious = np.full((4, 3), np.nan), np.full((4, 3), np.nan)
    dist[:3, 2], ious[:3, 2] = [0.01, 0.5, 0.03], [0.9, 0.1, 0.7]
    got = _on_kept(test, np.array([1, 2, 2, 1]), np.array([True, False, True, True]),
                   np.array([True, True, True, False]), dist, ious)
    assert got == pytest.approx({"n": 3, "accuracy": 2 / 3, "n_geometry": 2, "dist3d": 0.02, "iou": 0.8})
