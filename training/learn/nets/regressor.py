"""The shape-parameter regressor of paper section 3.5: latent (N, 2048) -> kappa (N, 96 + K).

One hidden layer of 1500 units with ReLU, a linear output trained with MSE against kappa:
``kappa[:, :96]`` the symmetric FFD displacements dP (32 x 3, row-major), ``kappa[:, 96:]`` the
blend weights alpha over all K nodes (``service.geometry.blend``).

``target_norm`` (beyond the paper): the linear output is in standardised units and the module
maps it back, ``kappa = out * std + mean`` with the training split's statistics as buffers (the
exported ONNX still returns raw kappa), and ``build_regressor_loss`` weighs each value's squared
error by ``1 / std^2``. Without it the alphas (variance ~0.015 on the built-in sets) swamp the dP
values (~6e-5) in the plain MSE: the bicycle regressor's dP came out 4x worse than predicting
zero, so applying the predicted FFD made the reconstruction worse than the bare template.
"""
from __future__ import annotations

import torch
from torch import nn

from .cae import LATENT_SIZE
from .latent_norm import LatentStandardizer, standard_stats

HIDDEN = 1500
N_DP = 96


class KappaRegressor(nn.Module):
    """latent (N, 2048) float32 -> kappa (N, 96 + K) float32."""

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False,
                 target_norm: bool = False) -> None:
        super().__init__()
        if n_nodes < 2:
            raise ValueError(f"a regressor needs at least 2 nodes, got {n_nodes}")
        self.n_nodes, self.target_norm = n_nodes, target_norm
        self.norm: nn.Module = LatentStandardizer() if latent_norm else nn.Identity()
        self.layers = nn.Sequential(nn.Linear(LATENT_SIZE, hidden), nn.ReLU(), nn.Linear(hidden, N_DP + n_nodes))
        if target_norm:  # buffers only with the option: the paper's regressor keeps its state dict
            self.register_buffer("mean", torch.zeros(N_DP + n_nodes))
            self.register_buffer("std", torch.ones(N_DP + n_nodes))

    @torch.no_grad()
    def fit_targets(self, kappa: torch.Tensor) -> None:
        """Take the statistics of the training kappas (n, 96 + K) (``latent_norm.standard_stats``)."""
        mean, std = standard_stats(kappa)
        self.mean.copy_(mean)
        self.std.copy_(std)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        out = self.layers(self.norm(latent))
        return out * self.std + self.mean if self.target_norm else out


class StandardisedMSELoss(nn.Module):
    """Mean of ``((pred - target) / std)^2`` with the regressor's own ``std``."""

    def __init__(self, regressor: KappaRegressor) -> None:
        super().__init__()
        self.regressor = [regressor]  # a list: not a sub-module (its parameters are not the loss's)

    def forward(self, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        return (((pred - target) / self.regressor[0].std) ** 2).mean()


def build_regressor(n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False,
                    target_norm: bool = False) -> KappaRegressor:
    """The paper's regressor for a graph of ``n_nodes`` nodes.

    ``latent_norm``: standardise the latent first (``latent_norm.py``, beyond the paper);
    ``target_norm``: learn kappa in standardised units (module docstring, beyond the paper).
    """
    return KappaRegressor(n_nodes, hidden, latent_norm, target_norm)


def build_regressor_loss(regressor: KappaRegressor) -> nn.Module:
    """The regressor's loss: the paper's MSE, or the standardised one with ``target_norm``."""
    return StandardisedMSELoss(regressor) if regressor.target_norm else nn.MSELoss()
