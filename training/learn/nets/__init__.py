"""The paper's networks (section 3.3-3.5): a convolutional autoencoder and two heads on its latent.

- ``cae``: encoder 220^2 -> 72^2 -> 24^2 -> 8^2 (32 channels, latent 2048), decoder back to 220^2.
- ``classifier``: latent 2048 -> 1050 -> K logits of the graph node (an integer label).
- ``regressor``: latent 2048 -> 1500 -> 96 + K, the shape parameters kappa.
- ``latent_norm``: an option beyond the paper, the latent standardised at the heads' input.

Each module has its ``build_*`` factory; the training loop lives in ``training.learn.engine``.
"""
from __future__ import annotations

from .cae import LATENT_SIZE, ConvAutoencoder, Decoder, Encoder, build_cae
from .classifier import IndexClassifier, build_classifier, build_classifier_loss
from .latent_norm import LatentStandardizer
from .regressor import KappaRegressor, build_regressor, build_regressor_loss

__all__ = ["LATENT_SIZE", "ConvAutoencoder", "Decoder", "Encoder", "IndexClassifier", "KappaRegressor",
           "LatentStandardizer",
           "build_cae", "build_classifier", "build_classifier_loss", "build_regressor", "build_regressor_loss"]
