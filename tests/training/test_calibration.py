"""Temperature scaling of the classifier and the recalibrated bundle the service reads it from."""
import json

import numpy as np
import pytest

from training.learn.calibration import expected_calibration_error, fit_temperature, nll, softmax


def overconfident(n: int = 4000, k: int = 10, t_true: float = 3.0, seed: int = 0):
    """Logits whose labels are drawn from softmax(logits / t_true): the right temperature is t_true."""
    rng = np.random.default_rng(seed)
    logits = rng.normal(0.0, 4.0, (n, k))
    p = softmax(logits, t_true)
    labels = np.array([rng.choice(k, p=row) for row in p])
    return logits, labels


def test_the_fitted_temperature_recovers_the_true_one_and_lowers_the_error():
    logits, labels = overconfident()
    t = fit_temperature(logits, labels)
    assert t == pytest.approx(3.0, rel=0.1)
    assert nll(logits, labels, t) < nll(logits, labels)
    before = expected_calibration_error(softmax(logits), labels)
    after = expected_calibration_error(softmax(logits, t), labels)
    assert after < 0.5 * before and after < 0.03
    np.testing.assert_array_equal(softmax(logits, t).argmax(axis=1), logits.argmax(axis=1))


def test_ece_of_a_perfectly_calibrated_and_a_perfectly_wrong_classifier():
    probs = np.array([[0.9, 0.1]] * 10)
    labels = np.array([0] * 9 + [1])
    assert expected_calibration_error(probs, labels) == pytest.approx(0.0, abs=1e-12)
    assert expected_calibration_error(np.array([[1.0, 0.0]] * 5), np.ones(5, int)) == pytest.approx(1.0)


def test_recalibrate_writes_a_new_version_the_service_reads(tmp_path):
    pytest.importorskip("torch")
    import learning_support as S

    from service.bundle import read_manifest
    from service.inference.model import load_model
    from service.inference.sessions import SessionConfig
    from training.data.write import settings_from_manifest
    from training.learn.calibration import recalibrate

    settings = settings_from_manifest(json.loads((S.tiny_data() / "manifest.json").read_text()))
    src = S.tiny_bundle()
    out = recalibrate(src, tmp_path, "recal", settings, samples=8)
    old, new = read_manifest(src), read_manifest(out)
    assert new.version == "recal" and new.files == old.files  # the same files, byte for byte
    assert new.calibration.temperature > 0 and new.prior.dp_low is not None
    cal = json.loads((out / "manifest.json").read_text())["calibration"]
    assert set(cal["ece"]) == {"before", "after"} and cal["projection"]["samples"] > 0
    model = load_model(out, SessionConfig())
    assert model.manifest.calibration.temperature == pytest.approx(cal["temperature"])
    from training.evaluation.report import calibration_section

    section = "\n".join(calibration_section(json.loads((out / "manifest.json").read_text())))
    assert "## Confidence and the prior" in section and f"{cal['ece']['after']:.4f}" in section
    assert "| with |" in section and "| without |" in section
    exported = json.loads((src / "manifest.json").read_text())["calibration"]  # export fits one too
    assert exported["temperature"] > 0 and exported["samples"] == 40 and "## Confidence" in "".join(
        calibration_section(json.loads((src / "manifest.json").read_text())))
    with pytest.raises(FileExistsError):
        recalibrate(src, tmp_path, "recal", settings, samples=8)
    assert [p.name for p in (tmp_path / new.category).iterdir()] == ["recal"]  # no staging left behind
