"""The convolutional autoencoder of paper section 3.3.

Encoder: three convolutions, 8 / 16 / 32 kernels of size 5 / 3 / 3, stride 3, no padding, each
followed by ReLU: (N, 1, 220, 220) -> (N, 8, 72, 72) -> (N, 16, 24, 24) -> (N, 32, 8, 8), flattened
to the latent z (N, 2048) (channel-major, ``torch.flatten`` order).

Decoder: three transposed convolutions, 16 / 8 / 1 kernels of size 3 / 3 / 5, stride 3:
8 -> (8 - 1) 3 + 3 = 24 -> (24 - 1) 3 + 3 = 72 -> (72 - 1) 3 + 5 = 218, so the last layer has
``output_padding=2`` to land on 220 (the paper's 220^2; output padding adds rows and columns at the
bottom and right, which only their bias and the last input row and column reach). ReLU after the
first two, Tanh after the last: the output is in [-1, 1], the range of
``service.imaging.preprocess.to_network_input``.

``channels`` widens the first two convolutions (an option beyond the paper, default the paper's
8 / 16 / 32); the third keeps 32 kernels, so the latent stays (32, 8, 8) = 2048 and the decoder
and the heads are unchanged. The layers are so small that a CPU step is bound by moving the
220^2 images, not by arithmetic: a training step of 32 images (encoder and decoder) took 216 ms
at 8 / 16 / 32 and 196 ms at 16 / 32 / 32, one thread, on a busy 2-core machine.
"""
from __future__ import annotations

import torch
from torch import nn

IMAGE_SIZE = 220
LATENT_SHAPE = (32, 8, 8)
LATENT_SIZE = 32 * 8 * 8  # 2048
PAPER_CHANNELS = (8, 16, 32)


class Encoder(nn.Module):
    """image (N, 1, 220, 220) float32 in [-1, 1] -> latent (N, 2048) float32, non-negative."""

    def __init__(self, channels: tuple[int, int, int] = PAPER_CHANNELS) -> None:
        super().__init__()
        c1, c2, c3 = (int(c) for c in channels)
        if c3 != LATENT_SHAPE[0] or min(c1, c2) < 1:
            raise ValueError(f"encoder channels must be (c1, c2, {LATENT_SHAPE[0]}) with c1, c2 >= 1, got {channels}")
        self.features = nn.Sequential(
            nn.Conv2d(1, c1, kernel_size=5, stride=3), nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=3, stride=3), nn.ReLU(),
            nn.Conv2d(c2, c3, kernel_size=3, stride=3), nn.ReLU(),
        )

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return torch.flatten(self.features(image), start_dim=1)


class Decoder(nn.Module):
    """latent (N, 2048) -> image (N, 1, 220, 220) in [-1, 1]."""

    def __init__(self) -> None:
        super().__init__()
        self.layers = nn.Sequential(
            nn.ConvTranspose2d(32, 16, kernel_size=3, stride=3), nn.ReLU(),
            nn.ConvTranspose2d(16, 8, kernel_size=3, stride=3), nn.ReLU(),
            nn.ConvTranspose2d(8, 1, kernel_size=5, stride=3, output_padding=2), nn.Tanh(),
        )

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.layers(latent.reshape(-1, *LATENT_SHAPE))


class ConvAutoencoder(nn.Module):
    """Encoder and decoder; ``forward`` returns the reconstruction (N, 1, 220, 220)."""

    def __init__(self, channels: tuple[int, int, int] = PAPER_CHANNELS) -> None:
        super().__init__()
        self.encoder = Encoder(channels)
        self.decoder = Decoder()

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(image))


def widen_encoder(encoder: Encoder, channels: tuple[int, int, int], seed: int = 0) -> Encoder:
    """``encoder`` with its first two convolutions widened to ``channels``, computing the same
    function (Net2WiderNet, Chen et al. 2016): each new kernel is a copy of one of the old (every
    old one kept, the rest drawn at random), and the next convolution's weights on the channels of
    one old kernel are split among its copies in random shares that sum to one. ReLU is taken of
    every copy alike, so the sum the next layer sees is unchanged; the random shares give the copies
    different gradients, so training can move them apart. The latent (third convolution) keeps its
    32 kernels."""
    old = tuple(int(encoder.features[k].out_channels) for k in (0, 2, 4))
    channels = tuple(int(c) for c in channels)
    if channels[2] != old[2] or any(c < o for c, o in zip(channels, old, strict=True)):
        raise ValueError(f"widen_encoder: {old} can widen to (c1 >= {old[0]}, c2 >= {old[1]}, {old[2]}), "
                         f"got {channels}")
    rng = torch.Generator().manual_seed(seed)
    wide = Encoder(channels)
    src = [encoder.features[k] for k in (0, 2, 4)]
    dst = [wide.features[k] for k in (0, 2, 4)]
    picks = []  # per widened layer: the old kernel each new one copies
    for n_old, n_new in zip(old[:2], channels[:2], strict=True):
        extra = torch.randint(0, n_old, (n_new - n_old,), generator=rng)
        picks.append(torch.cat([torch.arange(n_old), extra]))
    with torch.no_grad():
        for layer in range(3):
            w, b = src[layer].weight, src[layer].bias
            if layer > 0:  # split the inputs from the copies of each old kernel
                pick = picks[layer - 1]
                share = torch.rand(len(pick), generator=rng) + 0.5
                total = torch.zeros(int(pick.max()) + 1).index_add_(0, pick, share)
                w = w[:, pick] * (share / total[pick]).reshape(1, -1, 1, 1)
            if layer < 2:  # copy the kernels
                w, b = w[picks[layer]], b[picks[layer]]
            dst[layer].weight.copy_(w)
            dst[layer].bias.copy_(b)
    return wide


def build_cae(channels: tuple[int, int, int] = PAPER_CHANNELS) -> ConvAutoencoder:
    """The paper's autoencoder (``channels``: its encoder's widths), PyTorch's default
    initialisation (seed torch before calling)."""
    return ConvAutoencoder(channels)
