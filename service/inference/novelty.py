"""How far a network image is from the training images, through the autoencoder's decoder.

Two kinds of raw error per image, both computed from the image (network units, ``x / 127.5 - 1``)
and the decoder's drawing of its latent:

- ``pixels``: the mean square difference (the paper's CAE loss). Right for a decoder trained to
  redraw its input.
- ``silhouette``: 1 - IoU of the object's silhouettes, each the pixels darker than
  ``SILHOUETTE_LEVEL``. A decoder trained on clean-render targets (``training.learn.train``
  ``cae_target="clean"``) draws the object grey on white whatever the photo's colours, so its
  pixels differ from a photo's by design, while the silhouette it draws still has to match the
  cut-out's: an image the autoencoder does not understand gets a shape that does not fit.

The score is the raw error over the bundle's reference (its mean on the synthetic test images,
``manifest.novelty``): about 1 for an image like the training set's, larger is farther.
"""
from __future__ import annotations

import numpy as np

from service.bundle.manifest import NOVELTY_KINDS

#: network units (white is 1); the service's object pixels are darker than 250 of 255 (0.96)
SILHOUETTE_LEVEL = 0.9


def raw_errors(kind: str, images: np.ndarray, reconstructions: np.ndarray) -> np.ndarray:
    """(N,) float64 raw errors of network images (N, 1, H, W) against the decoder's (N, 1, H, W)."""
    x = np.asarray(images).reshape(len(images), -1)
    r = np.asarray(reconstructions).reshape(len(reconstructions), -1)
    if kind == "pixels":  # the differences in the images' own float32, summed in float64
        d = r - x
        return np.einsum("ij,ij->i", d, d, dtype=np.float64) / d.shape[1]
    if kind == "silhouette":
        a, b = x < SILHOUETTE_LEVEL, r < SILHOUETTE_LEVEL
        union = (a | b).sum(axis=1)
        inter = (a & b).sum(axis=1)
        return np.where(union > 0, 1.0 - inter / np.maximum(union, 1), 0.0)
    raise ValueError(f"unknown novelty kind {kind!r}; known: {', '.join(NOVELTY_KINDS)}")
