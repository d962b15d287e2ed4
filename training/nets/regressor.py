"""The shape-parameter regressor of paper section 3.5: latent (N, 2048) -> kappa (N, 96 + K).

One hidden layer of 1500 units with ReLU, a linear output trained with MSE against kappa:
``kappa[:, :96]`` the symmetric FFD displacements dP (32 x 3, row-major), ``kappa[:, 96:]`` the
blend weights alpha over all K nodes (``service.geometry.blend``).
"""
from __future__ import annotations

import torch
from torch import nn

from .cae import LATENT_SIZE
from .latent_norm import LatentStandardizer

HIDDEN = 1500
N_DP = 96


class KappaRegressor(nn.Module):
    """latent (N, 2048) float32 -> kappa (N, 96 + K) float32."""

    def __init__(self, n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False) -> None:
        super().__init__()
        if n_nodes < 2:
            raise ValueError(f"a regressor needs at least 2 nodes, got {n_nodes}")
        self.n_nodes = n_nodes
        self.norm: nn.Module = LatentStandardizer() if latent_norm else nn.Identity()
        self.layers = nn.Sequential(nn.Linear(LATENT_SIZE, hidden), nn.ReLU(), nn.Linear(hidden, N_DP + n_nodes))

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.layers(self.norm(latent))


def build_regressor(n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False) -> KappaRegressor:
    """The paper's regressor for a graph of ``n_nodes`` nodes.

    ``latent_norm``: standardise the latent first (``latent_norm.py``, beyond the paper).
    """
    return KappaRegressor(n_nodes, hidden, latent_norm)
