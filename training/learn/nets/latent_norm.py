"""Standardisation of the latent, an option beyond the paper (``TrainConfig.latent_norm``).

The encoder's latent is a ReLU output of no particular scale (on the built-in cars: mean about
14, spread 8, up to 60), which the paper feeds to both heads as it is. With the option on, each
head starts with ``(z - mean) / std`` per feature, the statistics of the training split's
latents stored as buffers, so the exported ONNX head takes the raw latent as before.
"""
from __future__ import annotations

import torch
from torch import nn

from .cae import LATENT_SIZE


@torch.no_grad()
def standard_stats(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(mean, std) per column of x (n, d); columns that never vary keep a floor of a hundredth of
    the mean spread, so an unseen value cannot blow up (std 1 for a single row)."""
    std = x.std(dim=0) if len(x) > 1 else torch.ones(x.shape[1], dtype=x.dtype)
    return x.mean(dim=0), std.clamp_min(1e-2 * float(std.mean()) + 1e-12)


class LatentStandardizer(nn.Module):
    """latent (N, 2048) -> (latent - mean) / std; the identity until ``fit``."""

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, size: int = LATENT_SIZE) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("std", torch.ones(size))

    @torch.no_grad()
    def fit(self, latents: torch.Tensor) -> None:
        """Take the statistics of latents (n, 2048) (``standard_stats``)."""
        mean, std = standard_stats(latents)
        self.mean.copy_(mean)
        self.std.copy_(std)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return (latent - self.mean) / self.std
