"""Background removal before the shared preprocessing (the paper's networks saw white backgrounds).

Modes:

- ``none``: the image as it is; ``preprocess`` then takes the non-white pixels as the object.
- ``grabcut``: OpenCV GrabCut, initialised with a rectangle inset ``rect_margin`` of each side,
  run on a half-resolution 3-channel 8-bit copy (GrabCut wants 3 channels; at half resolution it
  is ~5x faster and its mask, upsampled, agrees with the full-resolution one to IoU ~0.99, see
  FINDINGS.md), the mask upsampled to the full image.
- ``auto``: ``none`` when the image border is already near-white (at least
  ``white_border_fraction`` of the border pixels at ``white_level`` or above), else ``grabcut``.

The result is a ``Cutout``: the image with the background set to white, and the object mask
(``None`` where no removal ran, or where GrabCut kept nothing and the image is used as it is).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

BackgroundMode = Literal["auto", "grabcut", "none"]
BACKGROUND_MODES: tuple[BackgroundMode, ...] = ("auto", "grabcut", "none")


@dataclass(frozen=True)
class BackgroundParams:
    """Tolerances of background removal, in one place."""

    white_level: int = 240
    white_border_fraction: float = 0.95
    border_width: float = 0.02  # of the shorter side, at least one pixel
    iterations: int = 5
    rect_margin: float = 0.05  # of each side, at least one pixel
    work_scale: float = 0.5  # GrabCut resolution relative to the image
    min_work_side: int = 32  # images smaller than this at work scale run at full resolution
    min_side: int = 8  # images smaller than this are not cut at all


DEFAULT_PARAMS = BackgroundParams()


@dataclass(frozen=True)
class Cutout:
    """image (H, W) uint8 with the background white; mask (H, W) bool or None; method used."""

    image: np.ndarray
    mask: np.ndarray | None
    method: Literal["none", "white-border", "grabcut", "grabcut-empty", "too-small"]


def border_is_white(gray: np.ndarray, params: BackgroundParams = DEFAULT_PARAMS) -> bool:
    """Whether the border strip of ``gray`` (H, W) uint8 is near-white (see the module docstring)."""
    h, w = gray.shape
    b = max(1, int(round(min(h, w) * params.border_width)))
    strips = [gray[:b].ravel(), gray[-b:].ravel(), gray[b:-b, :b].ravel(), gray[b:-b, -b:].ravel()]
    border = np.concatenate(strips)
    return bool(np.mean(border >= params.white_level) >= params.white_border_fraction)


def grabcut_mask(gray: np.ndarray, params: BackgroundParams = DEFAULT_PARAMS) -> np.ndarray:
    """(H, W) bool foreground of ``gray`` (H, W) uint8 by GrabCut at reduced resolution."""
    h, w = gray.shape
    scale = params.work_scale if min(h, w) * params.work_scale >= params.min_work_side else 1.0
    work = gray
    if scale != 1.0:
        work = cv2.resize(gray, (max(1, round(w * scale)), max(1, round(h * scale))), interpolation=cv2.INTER_AREA)
    wh, ww = work.shape
    mx, my = max(1, int(ww * params.rect_margin)), max(1, int(wh * params.rect_margin))
    rect = (mx, my, ww - 2 * mx, wh - 2 * my)
    mask = np.zeros((wh, ww), np.uint8)
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    cv2.setRNGSeed(0)  # GrabCut's GMM initialisation draws from OpenCV's (thread-local) RNG
    cv2.grabCut(cv2.cvtColor(work, cv2.COLOR_GRAY2BGR), mask, rect, bgd, fgd, params.iterations,
                cv2.GC_INIT_WITH_RECT)
    fg = ((mask == cv2.GC_FGD) | (mask == cv2.GC_PR_FGD)).astype(np.uint8)
    if scale != 1.0:
        fg = cv2.resize(fg * 255, (w, h), interpolation=cv2.INTER_LINEAR) >= 128
    return fg.astype(bool)


def remove_background(gray: np.ndarray, mode: BackgroundMode,
                      params: BackgroundParams = DEFAULT_PARAMS) -> Cutout:
    """The ``Cutout`` of ``gray`` (H, W) uint8 for ``mode`` (see the module docstring)."""
    if mode not in BACKGROUND_MODES:
        raise ValueError(f"background mode {mode!r} is not one of {BACKGROUND_MODES}")
    if mode == "none":
        return Cutout(gray, None, "none")
    if mode == "auto" and border_is_white(gray, params):
        return Cutout(gray, None, "white-border")
    if min(gray.shape) < params.min_side:
        return Cutout(gray, None, "too-small")
    mask = grabcut_mask(gray, params)
    if not mask.any():
        return Cutout(gray, None, "grabcut-empty")
    return Cutout(np.where(mask, gray, np.uint8(255)).astype(np.uint8), mask, "grabcut")
