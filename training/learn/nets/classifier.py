"""The index classifier of paper section 3.4: latent (N, 2048) -> logits (N, K).

One hidden layer of 1050 units with ReLU. The paper treats node selection as multi-label
classification of the one-hot index, trained with ``MultiLabelSoftMarginLoss`` (a sigmoid
cross-entropy per node, averaged over the K nodes); the label stays an integer node index
(N,) int64 end to end and is one-hot encoded only inside the loss. The predicted node is
``argmax(logits)``. ``loss="cross_entropy"`` (softmax over the nodes) is an option beyond the
paper, for comparison only.
"""
from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from .cae import LATENT_SIZE
from .latent_norm import LatentStandardizer

HIDDEN = 1050
LOSSES = ("multilabel_soft_margin", "cross_entropy")


class IndexClassifier(nn.Module):
    """latent (N, 2048) float32 -> logits (N, K) float32."""

    def __init__(self, n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False) -> None:
        super().__init__()
        if n_nodes < 2:
            raise ValueError(f"a classifier needs at least 2 nodes, got {n_nodes}")
        self.n_nodes = n_nodes
        self.norm: nn.Module = LatentStandardizer() if latent_norm else nn.Identity()
        self.layers = nn.Sequential(nn.Linear(LATENT_SIZE, hidden), nn.ReLU(), nn.Linear(hidden, n_nodes))

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.layers(self.norm(latent))


class OneHotSoftMarginLoss(nn.Module):
    """``MultiLabelSoftMarginLoss`` of logits (N, K) against integer labels (N,) int64."""

    def __init__(self) -> None:
        super().__init__()
        self.loss = nn.MultiLabelSoftMarginLoss()

    def forward(self, logits: torch.Tensor, label: torch.Tensor) -> torch.Tensor:
        target = F.one_hot(label, num_classes=logits.shape[1]).to(logits.dtype)
        return self.loss(logits, target)


def build_classifier(n_nodes: int, hidden: int = HIDDEN, latent_norm: bool = False) -> IndexClassifier:
    """The paper's classifier for a graph of ``n_nodes`` nodes.

    ``latent_norm``: standardise the latent first (``latent_norm.py``, beyond the paper).
    """
    return IndexClassifier(n_nodes, hidden, latent_norm)


def build_classifier_loss(name: str = "multilabel_soft_margin") -> nn.Module:
    """The classifier's loss: ``(logits (N, K), label (N,) int64) -> scalar``."""
    if name == "multilabel_soft_margin":
        return OneHotSoftMarginLoss()
    if name == "cross_entropy":
        return nn.CrossEntropyLoss()
    raise ValueError(f"unknown classifier loss {name!r}; expected one of {', '.join(LOSSES)}")
