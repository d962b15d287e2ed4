import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import learning_support as S  # noqa: E402

from training.files import portable_path  # noqa: E402
from training.learn import train as T  # noqa: E402
from training.learn.engine import batches  # noqa: E402

SHORT = {"cae_epochs": 2, "classifier_epochs": 3, "regressor_epochs": 3, "finetune_epochs": 2}


def test_presets():
    assert set(T.PRESETS) == {"fast", "standard", "paper"}
    paper = T.PRESETS["paper"]
    assert (paper.cae_epochs, paper.classifier_epochs, paper.regressor_epochs) == (100, 1000, 1000)
    assert paper.learning_rate == 1e-3 and paper.cae_weight_decay == 1e-5
    assert (paper.latent_norm, paper.finetune_epochs, paper.classifier_loss) == (False, 0, "multilabel_soft_margin")
    standard = T.PRESETS["standard"]  # the options beyond the paper that the shipped bundles use
    assert standard.latent_norm and standard.finetune_epochs > 0
    assert T.preset("fast", seed=3, cae_epochs=None).seed == 3
    with pytest.raises(T.TrainError):
        T.preset("huge")
    with pytest.raises(T.TrainError):
        T.preset("fast", epochs=3)


def test_batches_cover_every_sample_once():
    idx = torch.cat(list(batches(10, 3, torch.Generator().manual_seed(0))))
    assert sorted(idx.tolist()) == list(range(10))
    assert [len(b) for b in batches(10, 4)] == [4, 4, 2]


def test_training_lowers_the_losses_and_writes_the_run():
    run = S.tiny_run()
    log = json.loads((run / "log.json").read_text())
    for stage in ("cae", "classifier", "regressor"):
        epochs = log["stages"][stage]["epochs"]
        assert len(epochs) == S.TINY[f"{stage}_epochs"] and log["stages"][stage]["done"]
        assert epochs[-1]["train_loss"] < epochs[0]["train_loss"], stage
        assert all(e["seconds"] >= 0 and e["test_loss"] > 0 for e in epochs)
    assert "test_accuracy" in log["stages"]["classifier"]["epochs"][0]
    config = json.loads((run / "config.json").read_text())
    assert config["train"]["seed"] == 0 and config["data"]["count"] == S.N_SAMPLES
    assert config["data"]["train"] + config["data"]["test"] == S.N_SAMPLES and config["graph"]
    assert "torch" in config["software"]
    models, _ = T.load_weights(run)
    assert models["classifier"].n_nodes == 3


def _state(run):
    return torch.load(run / T.WEIGHTS, weights_only=True)["models"]


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    T.train(S.tiny_data(), out, S.tiny_config(**SHORT), progress=False)
    return out


@pytest.mark.parametrize("where", ["train_autoencoder_epoch", "train_head_epoch", "train_joint_epoch"])
def test_an_interrupted_run_resumes_to_the_same_weights(tmp_path, monkeypatch, where, whole_run):
    data = S.tiny_data()
    config = S.tiny_config(**SHORT, checkpoint_seconds=0.0)  # a checkpoint after every epoch
    real, calls = getattr(T, where), []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(T, where, interrupted)
    with pytest.raises(KeyboardInterrupt):
        T.train(data, tmp_path / "cut", config, progress=False)
    assert (tmp_path / "cut" / T.CHECKPOINT).exists() and not (tmp_path / "cut" / T.WEIGHTS).exists()
    monkeypatch.setattr(T, where, real)
    log = T.train(data, tmp_path / "cut", config, progress=False)
    assert [len(s["epochs"]) for s in log["stages"].values()] == [2, 3, 3, 2]
    whole, cut = _state(whole_run), _state(tmp_path / "cut")
    for model in whole:
        for name, tensor in whole[model].items():
            torch.testing.assert_close(cut[model][name], tensor, rtol=0, atol=0, msg=f"{model}.{name}")


def test_a_finished_run_is_kept_and_other_settings_are_refused(whole_run):
    data = S.tiny_data()
    stamp = (whole_run / T.WEIGHTS).stat().st_mtime_ns
    T.train(data, whole_run, S.tiny_config(**SHORT, checkpoint_seconds=5.0), progress=False)  # not a setting
    assert (whole_run / T.WEIGHTS).stat().st_mtime_ns == stamp
    with pytest.raises(T.TrainError, match="other settings"):
        T.train(data, whole_run, S.tiny_config(**SHORT, seed=1), progress=False)
    assert (whole_run / T.WEIGHTS).stat().st_mtime_ns == stamp


def test_a_run_on_another_sampler_s_data_is_refused(whole_run, tmp_path):
    # same graph and size, another label margin: another data set, not this run's
    from training.data.sampler import SamplerSettings
    from training.data.write import DataSettings, write_dataset

    other = tmp_path / "data"
    write_dataset(S.tiny_graph(), other, DataSettings(count=S.N_SAMPLES, seed=0, shard_size=20,
                                                      sampler=SamplerSettings(label_margin=1.0)), workers=1)
    stamp = (whole_run / T.WEIGHTS).stat().st_mtime_ns
    with pytest.raises(T.TrainError, match="another data set"):
        T.train(other, whole_run, S.tiny_config(**SHORT), progress=False)
    assert (whole_run / T.WEIGHTS).stat().st_mtime_ns == stamp
    assert json.loads((whole_run / "config.json").read_text())["data"]["sampler"]["label_margin"] == 0.75


def test_restart_starts_again(tmp_path):
    data = S.tiny_data()
    T.train(data, tmp_path, S.tiny_config(cae_epochs=1, classifier_epochs=1, regressor_epochs=1), progress=False)
    T.train(data, tmp_path, S.tiny_config(**SHORT, seed=1), restart=True, progress=False)
    assert json.loads((tmp_path / "config.json").read_text())["train"]["seed"] == 1
    assert len(json.loads((tmp_path / "log.json").read_text())["stages"]["cae"]["epochs"]) == 2


def test_latent_norm_option_fits_the_training_latents(tmp_path):
    T.train(S.tiny_data(), tmp_path, S.tiny_config(cae_epochs=1, classifier_epochs=1, regressor_epochs=1,
                                                   latent_norm=True), progress=False)
    models, config = T.load_weights(tmp_path)
    assert config["train"]["latent_norm"] is True
    std = models["classifier"].norm.std
    assert not torch.all(std == 1) and torch.equal(std, models["regressor"].norm.std)


def test_a_wider_encoder_trains_and_loads_back(tmp_path):
    T.train(S.tiny_data(), tmp_path, S.tiny_config(cae_epochs=1, classifier_epochs=1, regressor_epochs=1,
                                                   encoder_channels=[12, 20, 32]), progress=False)
    models, config = T.load_weights(tmp_path)
    assert config["train"]["encoder_channels"] == [12, 20, 32]
    assert models["cae"].encoder.features[0].out_channels == 12
    assert models["cae"].encoder(torch.zeros((1, 1, 220, 220))).shape == (1, 2048)
    with pytest.raises(T.TrainError, match="encoder_channels"):
        T.preset("fast", encoder_channels=(8, 16, 64))


def test_the_finetune_stage_trains_everything_and_keeps_the_paper_weights(whole_run):
    log = json.loads((whole_run / "log.json").read_text())
    epochs = log["stages"]["finetune"]["epochs"]
    assert len(epochs) == 2 and log["stages"]["finetune"]["done"]
    assert {"test_accuracy", "test_reconstruction", "test_classifier", "test_regressor"} <= set(epochs[0])
    saved = torch.load(whole_run / T.WEIGHTS, weights_only=True)
    for model in ("cae", "classifier", "regressor"):  # every part moved during the joint stage
        changed = [not torch.equal(saved["models"][model][n], t) for n, t in saved["models_paper"][model].items()]
        assert any(changed), model
    paper, _ = T.load_weights(whole_run, setup="paper")
    for name, tensor in paper["classifier"].state_dict().items():
        torch.testing.assert_close(tensor, saved["models_paper"]["classifier"][name], rtol=0, atol=0)
    with pytest.raises(T.TrainError):
        T.load_weights(whole_run, setup="best")


def test_without_the_finetune_stage_both_setups_are_the_same(tmp_path):
    T.train(S.tiny_data(), tmp_path, S.tiny_config(**SHORT | {"finetune_epochs": 0}), progress=False)
    saved = torch.load(tmp_path / T.WEIGHTS, weights_only=True)
    assert json.loads((tmp_path / "log.json").read_text())["stages"]["finetune"]["epochs"] == []
    for model, state in saved["models"].items():
        for name, tensor in state.items():
            assert torch.equal(saved["models_paper"][model][name], tensor)


def test_recorded_paths_are_relative_below_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "build" / "data").mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    assert portable_path("build/data") == "build/data"
    assert portable_path(tmp_path / "build" / "data") == "build/data"
    outside = tmp_path.parent
    assert portable_path(outside) == str(outside.resolve())


def test_clipping_bounds_each_step():
    from training.learn.engine import _optimise

    lin = torch.nn.Linear(4, 1)
    before = torch.cat([p.detach().flatten().clone() for p in lin.parameters()])
    opt = torch.optim.SGD(lin.parameters(), lr=1.0)
    x = torch.full((8, 4), 100.0)
    _optimise(8, 8, torch.Generator().manual_seed(0), opt, lambda idx: (lin(x[idx]) ** 2).mean(), clip=0.5)
    after = torch.cat([p.detach().flatten() for p in lin.parameters()])
    assert 0 < float((after - before).norm()) <= 0.5 + 1e-6
    assert T.PRESETS["standard"].finetune_clip == 1.0


def test_image_batch_mirrors_the_flagged_images_only():
    from training.learn.engine import image_batch, mirrored

    images = torch.randint(0, 256, (4, 220, 220), generator=torch.Generator().manual_seed(0)).to(torch.uint8).numpy()
    idx = torch.tensor([2, 0, 3])
    out = image_batch(images, idx, torch.tensor([True, False, True]))
    plain = image_batch(images, idx)
    torch.testing.assert_close(out[1], plain[1])
    torch.testing.assert_close(out[0], image_batch(mirrored(images), torch.tensor([2]))[0])
    torch.testing.assert_close(out[2, 0], plain[2, 0].flip(-1))
    assert not torch.equal(out[0], plain[0])


def test_mirror_augmentation_fits_the_heads_on_both_views(tmp_path):
    from training.data.dataset import load_dataset
    from training.learn.engine import encode, mirrored

    data = S.tiny_data()
    config = S.tiny_config(cae_epochs=1, classifier_epochs=1, regressor_epochs=1, finetune_epochs=0,
                           latent_norm=True, mirror_augment=True)
    T.train(data, tmp_path, config, progress=False)
    models, recorded = T.load_weights(tmp_path)
    assert recorded["train"]["mirror_augment"] is True
    images = load_dataset(data).train().images
    encoder = models["cae"].encoder
    both = torch.cat([encode(encoder, images), encode(encoder, mirrored(images))])
    torch.testing.assert_close(models["classifier"].norm.mean, both.mean(0), atol=1e-5, rtol=1e-4)
    assert not torch.allclose(models["classifier"].norm.mean, encode(encoder, images).mean(0), atol=1e-5)
    assert T.PRESETS["standard"].mirror_augment and not T.PRESETS["paper"].mirror_augment


def test_the_autoencoder_draws_the_clean_renders_of_photo_like_samples():
    from training.learn.engine import autoencoder_loss, train_autoencoder_epoch
    from training.learn.nets import build_cae

    rng = np.random.default_rng(0)
    images = rng.integers(0, 256, (6, 220, 220), dtype=np.uint8)
    targets = np.full_like(images, 255)
    results = []
    for t in (None, targets):
        torch.manual_seed(0)
        cae = build_cae()
        opt = torch.optim.Adam(cae.parameters(), lr=1e-3)
        train_autoencoder_epoch(cae, images, opt, 3, torch.Generator().manual_seed(0), mirror=True, targets=t)
        results.append((autoencoder_loss(cae, images), autoencoder_loss(cae, images, targets=targets)))
    (self_loss, _), (_, target_loss) = results
    assert results[0] != results[1] and target_loss < results[0][1]  # it learnt to draw the targets instead
    assert T.PRESETS["standard"].cae_target == "clean" and T.PRESETS["paper"].cae_target == "input"
    with pytest.raises(T.TrainError, match="cae_target"):
        T.preset("fast", cae_target="photo")


def test_heads_on_clean_fit_the_heads_on_the_renders_on_white(tmp_path):
    from training.data.dataset import load_dataset
    from training.learn.engine import encode

    data = S.tiny_photo_data()
    train_set = load_dataset(data).train()
    assert 0 < (train_set.background == 0).sum() < len(train_set)
    config = S.tiny_config(cae_epochs=1, classifier_epochs=1, regressor_epochs=1, finetune_epochs=1,
                           latent_norm=True, mirror_augment=False, heads_on="clean", align_weight=1.0)
    log = T.train(data, tmp_path, config, progress=False)
    assert log["stages"]["finetune"]["epochs"]
    models, recorded = T.load_weights(tmp_path, "paper")  # the heads as their own stages left them
    assert (recorded["train"]["heads_on"], recorded["train"]["align_weight"]) == ("clean", 1.0)
    z = encode(models["cae"].encoder, train_set.images)
    clean = torch.from_numpy(train_set.background == 0)
    torch.testing.assert_close(models["classifier"].norm.mean, z[clean].mean(0), atol=1e-5, rtol=1e-4)
    assert not torch.allclose(models["classifier"].norm.mean, z.mean(0), atol=1e-5)
    with pytest.raises(T.TrainError, match="heads_on"):
        T.preset("fast", heads_on="photo")
    with pytest.raises(T.TrainError, match="align_weight"):
        T.preset("fast", align_weight=-1.0)


def test_joint_losses_take_the_heads_on_their_rows_and_align_on_the_clean_latent():
    from training.learn.engine import joint_losses
    from training.learn.nets import build_classifier_loss, build_regressor_loss

    torch.manual_seed(0)
    models = T.build_models(3)
    losses = {"classifier": build_classifier_loss("cross_entropy"),
              "regressor": build_regressor_loss(models["regressor"])}
    x, y = torch.rand(4, 1, 220, 220) * 2 - 1, torch.rand(4, 1, 220, 220) * 2 - 1
    label, kappa = torch.tensor([0, 1, 2, 0]), torch.zeros(4, 99)
    with torch.no_grad():
        rec, cls, reg, _, align = joint_losses(models, losses, x, label, kappa, y, torch.zeros(4, dtype=torch.bool),
                                               align=True)
        assert float(cls) == float(reg) == 0.0  # no row for the heads
        z, anchor = models["cae"].encoder(x), models["cae"].encoder(y)
        assert float(align) == pytest.approx(float(torch.nn.functional.mse_loss(z, anchor)), rel=1e-5)
        rows = torch.tensor([True, False, True, False])
        _, cls2, _, logits, _ = joint_losses(models, losses, x, label, kappa, y, rows)
        assert float(cls2) == pytest.approx(float(losses["classifier"](logits[rows], label[rows])), rel=1e-5)
        assert float(joint_losses(models, losses, x, label, kappa, x, align=True)[4]) == 0.0  # its own clean render
