"""The one preprocessing of an image into the network's input, for training and for serving.

``preprocess``: grayscale uint8 image (H, W) -> uint8 (220, 220):

1. the object mask: the given one (background removal), or the pixels darker than
   ``WHITE_LEVEL`` (images rendered or cut out on white);
2. everything outside the mask set to white (255);
3. a square crop centred on the mask's bounding box, its side the box's longer side plus
   ``MARGIN`` of it on each side, padded with white where it leaves the image;
4. resized to 220 x 220 (area interpolation when shrinking, bilinear when enlarging).

``silhouette``: the object of such an image as one flat grey on white, for a network that reads
the outline alone; ``encoder_input``: what an encoder that reads ``grey`` or ``silhouette``
(a bundle's ``inference.photo.input``) is given, in the service, the evaluation and training.

``to_network_input``: uint8 (N, 220, 220) -> float32 (N, 1, 220, 220) in [-1, 1]
(``x / 127.5 - 1``), the range of the autoencoder's Tanh output.

The data-set writer stores the uint8 result of ``preprocess``; the service runs both functions on
a request, so the network sees exactly what it was trained on.
"""
from __future__ import annotations

import cv2
import numpy as np

SIZE = 220
MARGIN = 0.08
WHITE_LEVEL = 250
#: the grey of the object in ``silhouette``: that of a mid-grey render
SILHOUETTE_GREY = 128


def object_mask(gray: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels darker than ``WHITE_LEVEL``."""
    return np.asarray(gray) < WHITE_LEVEL


def square_crop_box(mask: np.ndarray, margin: float = MARGIN) -> tuple[int, int, int]:
    """``(top, left, side)`` of the square crop around the mask (H, W) bool; the whole image when
    the mask is empty. The square may extend beyond the image."""
    h, w = mask.shape
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        top, bottom, left, right = 0, h, 0, w
    else:
        top, bottom, left, right = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    side = max(bottom - top, right - left)
    side = max(1, int(round(side * (1 + 2 * margin))))
    cy, cx = (top + bottom) / 2, (left + right) / 2
    return int(round(cy - side / 2)), int(round(cx - side / 2)), side


def preprocess(gray: np.ndarray, mask: np.ndarray | None = None, size: int = SIZE) -> np.ndarray:
    """(size, size) uint8 network image from a grayscale uint8 image (H, W) and an optional
    object mask (H, W) bool (see the module docstring)."""
    gray = np.asarray(gray)
    if gray.ndim != 2 or gray.dtype != np.uint8:
        raise ValueError(f"preprocess wants a 2-D uint8 grayscale image, got {gray.dtype} {gray.shape}")
    mask = object_mask(gray) if mask is None else np.asarray(mask, dtype=bool)
    if mask.shape != gray.shape:
        raise ValueError(f"mask {mask.shape} does not match the image {gray.shape}")
    clean = np.where(mask, gray, np.uint8(255)).astype(np.uint8)
    top, left, side = square_crop_box(mask)
    h, w = gray.shape
    canvas = np.full((side, side), 255, np.uint8)
    y0, x0 = max(top, 0), max(left, 0)
    y1, x1 = min(top + side, h), min(left + side, w)
    if y1 > y0 and x1 > x0:
        canvas[y0 - top:y1 - top, x0 - left:x1 - left] = clean[y0:y1, x0:x1]
    interp = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
    return cv2.resize(canvas, (size, size), interpolation=interp)


def silhouette(images: np.ndarray) -> np.ndarray:
    """uint8 images of the same shape: ``SILHOUETTE_GREY`` where a network image (``preprocess``'s
    output) is darker than ``WHITE_LEVEL``, white elsewhere."""
    x = np.asarray(images)
    return np.where(x < WHITE_LEVEL, np.uint8(SILHOUETTE_GREY), np.uint8(255)).astype(np.uint8)


def encoder_input(images: np.ndarray, reads: str) -> np.ndarray:
    """``images`` (``preprocess``'s output) as an encoder that reads ``reads`` takes them: as they
    are for "grey", their ``silhouette`` for "silhouette"."""
    return silhouette(images) if reads == "silhouette" else images


def to_network_input(images: np.ndarray) -> np.ndarray:
    """float32 (N, 1, 220, 220) in [-1, 1] from uint8 images (N, 220, 220) or one (220, 220)."""
    x = np.asarray(images)
    if x.ndim == 2:
        x = x[None]
    return (x.astype(np.float32) / np.float32(127.5) - np.float32(1.0))[:, None]
