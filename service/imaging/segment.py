"""A learned cut-out (beyond the paper): a bundle's ``segmenter.onnx`` draws the object's mask.

Why: GrabCut models the object and the background as two colour mixtures inside a rectangle. A
thin object (a bicycle's frame and wheels, a chair's legs) covers a few per cent of its rectangle,
so its colour model is mostly background: on photo-like renders of bicycles GrabCut loses the
object (mask IoU under 0.5) in about two thirds of the pictures, and the networks then read
clutter. A small convolutional network that learnt the category's shapes on photo-like renders
with their true masks (``training.learn.segmenter``) keeps the frame and drops what shows through
it.

The network reads the region GrabCut would work on (the whole picture, or the client's box grown
by ``BackgroundParams.box_margin``), resized to ``INPUT_WIDTH`` x ``INPUT_HEIGHT`` whatever its
aspect (it learnt such regions, squeezed alike), RGB scaled to [-0.5, 0.5]; it answers a logit a
pixel, which is resized back to the region (bilinear) and thresholded at 0 (probability 0.5).
``service.imaging.background.remove_background`` uses it in place of GrabCut where the bundle
ships one, and falls back to GrabCut where its mask is implausible.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

#: the network's input and output size, (height, width) = 96 x 128 (GrabCut's working side is 96)
INPUT_HEIGHT, INPUT_WIDTH = 96, 128


def network_input(rgb: np.ndarray) -> np.ndarray:
    """(1, 3, INPUT_HEIGHT, INPUT_WIDTH) float32 of an (h, w, 3) uint8 RGB region (or (h, w)
    grey, repeated to three channels): resized by area, scaled to [-0.5, 0.5]."""
    if rgb.ndim == 2:
        rgb = np.repeat(rgb[..., None], 3, axis=2)
    small = cv2.resize(rgb, (INPUT_WIDTH, INPUT_HEIGHT), interpolation=cv2.INTER_AREA)
    return (small.astype(np.float32) / 255.0 - 0.5).transpose(2, 0, 1)[None]


def region_mask(logits: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """(h, w) bool: the network's (INPUT_HEIGHT, INPUT_WIDTH) logits resized to ``shape`` and
    thresholded at 0."""
    h, w = shape[:2]
    return cv2.resize(np.asarray(logits, np.float32), (w, h), interpolation=cv2.INTER_LINEAR) > 0


@dataclass
class Segmenter:
    """An ONNX session of a ``segmenter.onnx`` (input ``image`` [N, 3, 96, 128], output
    ``logits`` [N, 1, 96, 128])."""

    session: Any

    @classmethod
    def load(cls, path: Path, threads: int | None = 1) -> Segmenter:
        import onnxruntime as ort

        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        return cls(ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"]))

    def mask(self, region: np.ndarray) -> np.ndarray:
        """(h, w) bool: the object in ``region`` ((h, w, 3) uint8 RGB or (h, w) grey)."""
        logits = self.session.run(["logits"], {"image": network_input(region)})[0]
        return region_mask(logits[0, 0], region.shape)
