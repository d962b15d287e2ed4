import pytest

torch = pytest.importorskip("torch")

from training.learn.nets import (  # noqa: E402
    LATENT_SIZE,
    LatentStandardizer,
    build_cae,
    build_classifier,
    build_classifier_loss,
    build_regressor,
)


def test_encoder_follows_the_papers_sizes():
    cae = build_cae()
    x = torch.zeros((2, 1, 220, 220))
    sizes = []
    for layer in cae.encoder.features:
        x = layer(x)
        if isinstance(layer, torch.nn.Conv2d):
            sizes.append(tuple(x.shape[1:]))
    assert sizes == [(8, 72, 72), (16, 24, 24), (32, 8, 8)]
    assert [m.kernel_size for m in cae.encoder.features if isinstance(m, torch.nn.Conv2d)] == [(5, 5), (3, 3), (3, 3)]
    assert cae.encoder(torch.zeros((3, 1, 220, 220))).shape == (3, LATENT_SIZE) == (3, 2048)


def test_a_wider_encoder_keeps_the_latent_and_the_decoder():
    cae = build_cae((16, 32, 32))
    widths = [m.out_channels for m in cae.encoder.features if isinstance(m, torch.nn.Conv2d)]
    assert widths == [16, 32, 32]
    assert cae.encoder(torch.zeros((2, 1, 220, 220))).shape == (2, 2048)
    assert [type(m) for m in cae.decoder.layers] == [type(m) for m in build_cae().decoder.layers]
    with pytest.raises(ValueError, match="encoder channels"):
        build_cae((8, 16, 64))


def test_a_widened_encoder_computes_the_same_function_and_its_copies_can_part():
    from training.learn.nets.cae import widen_encoder

    torch.manual_seed(0)
    narrow = build_cae().encoder
    with torch.no_grad():  # trained-looking weights: not PyTorch's small initial ones
        for p in narrow.parameters():
            p.mul_(3.0)
    x = torch.rand((4, 1, 220, 220)) * 2 - 1
    wide = widen_encoder(narrow, (20, 40, 32), seed=3)
    assert [m.out_channels for m in wide.features if isinstance(m, torch.nn.Conv2d)] == [20, 40, 32]
    want = narrow(x).detach()
    assert want.abs().max() > 0.1
    assert torch.allclose(wide(x), want, atol=1e-5 * float(want.abs().max()))
    assert torch.equal(widen_encoder(narrow, (20, 40, 32), seed=3).features[2].weight, wide.features[2].weight)
    # copies of one kernel get different gradients (their outgoing shares differ), so they can part
    wide(x).square().sum().backward()
    kernels, grad = wide.features[0].weight, wide.features[0].weight.grad
    pairs = [(i, j) for i in range(8, 20) for j in range(8) if torch.equal(kernels[i], kernels[j])]
    assert len(pairs) == 12  # every new kernel is a copy of an old one
    assert all(not torch.allclose(grad[i], grad[j]) for i, j in pairs)
    assert torch.equal(widen_encoder(narrow, (8, 16, 32)).features[0].weight, narrow.features[0].weight)
    for bad in ((4, 16, 32), (8, 16, 64)):
        with pytest.raises(ValueError, match="can widen to"):
            widen_encoder(narrow, bad)


def test_decoder_returns_to_220_in_tanh_range():
    cae = build_cae()
    z = torch.rand((2, 2048)) * 5
    sizes = []
    x = z.reshape(2, 32, 8, 8)
    for layer in cae.decoder.layers:
        x = layer(x)
        if isinstance(layer, torch.nn.ConvTranspose2d):
            sizes.append(tuple(x.shape[1:]))
    assert sizes == [(16, 24, 24), (8, 72, 72), (1, 220, 220)]
    out = cae.decoder(z)
    assert out.shape == (2, 1, 220, 220) and out.abs().max() <= 1
    assert cae(torch.zeros((1, 1, 220, 220))).shape == (1, 1, 220, 220)


def test_heads_shapes_and_hidden_sizes():
    z = torch.rand((4, 2048))
    cls, reg = build_classifier(7), build_regressor(7)
    assert cls(z).shape == (4, 7) and reg(z).shape == (4, 96 + 7)
    assert cls.layers[0].out_features == 1050 and reg.layers[0].out_features == 1500
    with pytest.raises(ValueError):
        build_classifier(1)


def test_soft_margin_loss_takes_the_integer_label():
    logits = torch.randn((5, 4))
    label = torch.tensor([0, 3, 1, 1, 2])
    loss = build_classifier_loss()(logits, label)
    target = torch.nn.functional.one_hot(label, 4).float()
    manual = -(target * torch.nn.functional.logsigmoid(logits)
               + (1 - target) * torch.nn.functional.logsigmoid(-logits)).mean()
    torch.testing.assert_close(loss, manual)
    ce = build_classifier_loss("cross_entropy")(logits, label)
    torch.testing.assert_close(ce, torch.nn.functional.cross_entropy(logits, label))
    with pytest.raises(ValueError):
        build_classifier_loss("hinge")


def test_latent_norm_option_standardises_inside_the_head():
    z = torch.rand((50, 2048)) * 20
    z[:, 0] = 3.0  # a feature that never varies
    norm = LatentStandardizer()
    torch.testing.assert_close(norm(z), z)  # the identity until fitted
    norm.fit(z)
    out = norm(z)
    torch.testing.assert_close(out[:, 1:].mean(0), torch.zeros(2047), atol=1e-5, rtol=0)
    torch.testing.assert_close(out[:, 1:].std(0), torch.ones(2047), atol=1e-4, rtol=0)
    assert torch.isfinite(norm(torch.full((1, 2048), 100.0))).all()
    cls = build_classifier(4, latent_norm=True)
    assert {"norm.mean", "norm.std"} <= set(cls.state_dict())
    assert build_regressor(4, latent_norm=True)(z).shape == (50, 100)
    assert "norm.mean" not in build_classifier(4).state_dict()


def test_target_norm_learns_in_standard_units_and_returns_raw_kappa():
    from training.learn.nets import build_regressor_loss

    torch.manual_seed(0)
    kappa = torch.cat([0.01 * torch.randn(50, 96), torch.rand(50, 4)], dim=1)  # tiny dP, large alphas
    reg = build_regressor(4, target_norm=True)
    reg.fit_targets(kappa)
    torch.testing.assert_close(reg.mean, kappa.mean(0))
    z = torch.rand(3, 2048)
    torch.testing.assert_close(reg(z), reg.layers(z) * reg.std + reg.mean)
    loss = build_regressor_loss(reg)
    err = torch.zeros(1, 100)
    err[0, 0] = 0.01  # one dP value off by a dP spread costs as much as an alpha off by an alpha spread
    small = loss(kappa[:1] + err, kappa[:1])
    err = torch.zeros(1, 100)
    err[0, 99] = float(reg.std[99]) * 0.01 / float(reg.std[0])
    assert float(small) == pytest.approx(float(loss(kappa[:1] + err, kappa[:1])), rel=1e-4)
    plain = build_regressor(4)
    assert isinstance(build_regressor_loss(plain), torch.nn.MSELoss)
    assert "mean" not in plain.state_dict() and "mean" in reg.state_dict()
