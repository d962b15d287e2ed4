"""Background removal before the shared preprocessing (the paper's networks saw white backgrounds).

Modes:

- ``none``: the image as it is; ``preprocess`` then takes the non-white pixels as the object (inside
  the client's box, when one is given).
- ``grabcut``: OpenCV GrabCut on a working copy of bounded size (``work_side`` pixels on its
  longer side, whatever the photo's size: GrabCut's cost grows faster than the pixel count), in
  colour where the photo has it, the mask scaled back to the image with bilinear interpolation.
  Where GrabCut starts from:

  * the client's box, when given: GrabCut runs on the box grown by ``box_margin`` of its size on
    each side, initialised with the box itself, and nothing outside that region is object. When
    that keeps nothing (or an implausible part), it runs once more with the centre of the box
    (an ellipse of ``box_core`` of its size) marked as sure object: on a dark car in a dark
    street the rectangle alone lets the background colours win;
  * otherwise the ``init`` of ``BackgroundParams``: ``inset`` (the default: a rectangle
    ``rect_margin`` inside each side of the image) or ``contrast``: the pixels whose colour is far
    from every colour of the image border (k-means clusters of the border strip, Otsu's threshold
    on the distance), their most central large connected region giving GrabCut's rectangle.
    benchmarks/bench_cutout.py compares them: ``contrast`` wins on rendered models pasted on photo
    crops (mask IoU median 0.59 against 0.40), ``inset`` on the real photos (the cut-out's box
    against the object's, mean IoU 0.29 against 0.17), so ``inset`` is the default; neither is
    reliable on a cluttered scene, where the client's box is (0.82 on the composites).
- ``auto``: ``none`` when no box is given and the image border is already near-white (at least
  ``white_border_fraction`` of the border pixels at ``white_level`` or above), else ``grabcut``.

Where the bundle ships a learned cut-out (``service.imaging.segment``, a ``segmenter`` here),
``grabcut`` (and ``auto`` where it would run GrabCut) asks it first, on the same region (inside the
client's box, when one is given); GrabCut runs as above only where its mask is implausible (under
``min_fraction`` or over ``max_fraction`` of the region).

A client mask (``mask_cutout``) or an alpha channel (``alpha_cutout``) replaces all of this.

The result is a ``Cutout``: the grey image with the background set to white, the object mask, the
object's box and area fraction, and a warning when the cut-out is implausible: empty, a sliver
(under ``min_fraction`` of the region), or nearly the whole region (over ``max_fraction``). Then
the image is used as it is (mask ``None``), or inside the client's box when there is one: the
service says so instead of silently using the whole photo.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

BackgroundMode = Literal["auto", "grabcut", "none"]
BACKGROUND_MODES: tuple[BackgroundMode, ...] = ("auto", "grabcut", "none")
GrabCutInit = Literal["inset", "contrast"]
#: (x0, y0, x1, y1) in pixels of the image, x1 and y1 exclusive
Box = tuple[int, int, int, int]
CutoutMethod = Literal["none", "white-border", "grabcut", "grabcut-empty", "grabcut-implausible", "too-small",
                       "mask", "alpha", "segmenter"]
#: a learned cut-out: (h, w[, 3]) uint8 region -> (h, w) bool object mask (``service.imaging.segment``)
SegmentFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BackgroundParams:
    """Tolerances of background removal, in one place."""

    white_level: int = 240
    white_border_fraction: float = 0.95
    border_width: float = 0.02  # of the shorter side, at least one pixel
    iterations: int = 3
    rect_margin: float = 0.05  # of each side, at least one pixel (the ``inset`` initialisation)
    work_side: int = 96  # GrabCut's working image, longer side in pixels
    box_margin: float = 0.15  # the region around a client box, of the box's size on each side
    box_core: float = 0.2  # semi-axes of the sure-object ellipse of the second try, of the box's size
    init: GrabCutInit = "inset"
    contrast_clusters: int = 6  # k-means colours of the border strip (``contrast``)
    contrast_min_rect: float = 0.1  # a smaller ``contrast`` rectangle (of the image) falls back to ``inset``
    min_side: int = 8  # images smaller than this are not cut at all
    min_fraction: float = 0.01  # a cut-out smaller than this of its region is a sliver
    max_fraction: float = 0.97  # a cut-out larger than this of its region removed nothing


DEFAULT_PARAMS = BackgroundParams()


@dataclass(frozen=True)
class Cutout:
    """What background removal produced.

    image : (H, W) uint8, the grey image with the background white
    mask : (H, W) bool or None (no removal ran, or it failed and the image is used as it is)
    method : how the mask was made
    box : the object's box (the mask's bounding box, or the client's), None without a mask
    fraction : the object's share of the image's pixels (1 without a mask)
    warning : why the cut-out was not used, or None
    """

    image: np.ndarray
    mask: np.ndarray | None
    method: CutoutMethod
    box: Box | None = None
    fraction: float = 1.0
    warning: str | None = None


def border_is_white(gray: np.ndarray, params: BackgroundParams = DEFAULT_PARAMS) -> bool:
    """Whether the border strip of ``gray`` (H, W) uint8 is near-white (see the module docstring)."""
    border = _border_pixels(gray, params.border_width)
    return bool(np.mean(border >= params.white_level) >= params.white_border_fraction)


def _border_pixels(image: np.ndarray, width: float) -> np.ndarray:
    """(n, ...) the pixels of the border strip of ``image`` (H, W[, C])."""
    h, w = image.shape[:2]
    b = max(1, int(round(min(h, w) * width)))
    strips = [image[:b], image[-b:], image[b:-b, :b], image[b:-b, -b:]]
    return np.concatenate([s.reshape(-1, *image.shape[2:]) for s in strips])


def mask_box(mask: np.ndarray) -> Box | None:
    """The bounding box of a (H, W) bool mask, None when it is empty."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return None
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def box_mask(shape: tuple[int, ...], box: Box) -> np.ndarray:
    """(H, W) bool, true inside ``box``."""
    inside = np.zeros(shape[:2], bool)
    inside[box[1]:box[3], box[0]:box[2]] = True
    return inside


def contrast_rect(work: np.ndarray, params: BackgroundParams = DEFAULT_PARAMS) -> tuple[int, int, int, int] | None:
    """GrabCut's rectangle ``(x, y, w, h)`` on ``work`` (h, w, 3) uint8 BGR from the colour contrast
    with the image border (the ``contrast`` initialisation), None when nothing stands out."""
    h, w = work.shape[:2]
    lab = cv2.cvtColor(work, cv2.COLOR_BGR2LAB).astype(np.float32)
    border = _border_pixels(lab, 0.04)
    k = min(params.contrast_clusters, len(border))
    cv2.setRNGSeed(0)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 1.0)
    _, _, centres = cv2.kmeans(border, k, None, criteria, 2, cv2.KMEANS_PP_CENTERS)
    d = np.min(np.linalg.norm(lab.reshape(-1, 1, 3) - centres[None], axis=2), axis=1).reshape(h, w)
    if d.max() <= 1e-6:
        return None
    d8 = np.round(255 * d / d.max()).astype(np.uint8)
    _, fg = cv2.threshold(d8, 0, 1, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(fg, connectivity=8)
    if n <= 1:
        return None
    area = stats[1:, cv2.CC_STAT_AREA].astype(np.float64)
    off = np.hypot((centroids[1:, 0] - w / 2) / w, (centroids[1:, 1] - h / 2) / h)
    best = 1 + int(np.argmax(area * np.exp(-4.0 * off**2)))
    if area[best - 1] < params.min_fraction * h * w:
        return None
    x, y, bw, bh = (int(v) for v in stats[best, :4])
    mx, my = max(1, int(0.05 * w)), max(1, int(0.05 * h))
    x0, y0 = max(1, x - mx), max(1, y - my)
    x1, y1 = min(w - 1, x + bw + mx), min(h - 1, y + bh + my)
    if (x1 - x0) * (y1 - y0) < params.contrast_min_rect * h * w:
        return None  # a small salient patch, not the object: the inset rectangle does better
    return x0, y0, x1 - x0, y1 - y0


def grabcut_mask(image: np.ndarray, params: BackgroundParams = DEFAULT_PARAMS, *,
                 rect: Box | None = None, core: float = 0.0) -> np.ndarray:
    """(H, W) bool foreground of ``image`` ((H, W) grey or (H, W, 3) RGB, uint8) by GrabCut on a
    working copy at most ``params.work_side`` on its longer side.

    rect : GrabCut's initial rectangle in image pixels; None: the ``params.init`` one.
    core : with ``rect``, the semi-axes (of the rectangle's size) of a central ellipse that is
    sure object; 0: none, a plain rectangle initialisation."""
    h, w = image.shape[:2]
    scale = min(1.0, params.work_side / max(h, w))
    work = image if scale == 1.0 else cv2.resize(image, (max(1, round(w * scale)), max(1, round(h * scale))),
                                                 interpolation=cv2.INTER_AREA)
    work = cv2.cvtColor(work, cv2.COLOR_GRAY2BGR) if work.ndim == 2 else np.ascontiguousarray(work[..., ::-1])
    wh, ww = work.shape[:2]
    if rect is not None:
        x0, y0, x1, y1 = rect
        sx, sy = ww / w, wh / h
        gx0, gy0 = min(max(0, int(x0 * sx)), ww - 2), min(max(0, int(y0 * sy)), wh - 2)
        gx1, gy1 = max(gx0 + 2, min(ww, int(np.ceil(x1 * sx)))), max(gy0 + 2, min(wh, int(np.ceil(y1 * sy))))
        init = (gx0, gy0, gx1 - gx0, gy1 - gy0)
    else:
        found = contrast_rect(work, params) if params.init == "contrast" else None
        mx, my = max(1, int(ww * params.rect_margin)), max(1, int(wh * params.rect_margin))
        init = found or (mx, my, ww - 2 * mx, wh - 2 * my)
    mask = np.zeros((wh, ww), np.uint8)
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    cv2.setRNGSeed(0)  # GrabCut's GMM initialisation draws from OpenCV's (thread-local) RNG
    if core > 0 and rect is not None:
        x, y, bw, bh = init
        mask[:] = cv2.GC_BGD
        mask[y:y + bh, x:x + bw] = cv2.GC_PR_FGD
        yy, xx = np.mgrid[:wh, :ww]
        inner = ((xx - x - bw / 2) / max(core * bw, 0.5)) ** 2 + ((yy - y - bh / 2) / max(core * bh, 0.5)) ** 2 <= 1
        mask[inner] = cv2.GC_FGD
        cv2.grabCut(work, mask, init, bgd, fgd, params.iterations, cv2.GC_INIT_WITH_MASK)  # rect unused
    else:
        cv2.grabCut(work, mask, init, bgd, fgd, params.iterations, cv2.GC_INIT_WITH_RECT)
    fg = ((mask == cv2.GC_FGD) | (mask == cv2.GC_PR_FGD)).astype(np.float32)
    if scale != 1.0:
        fg = cv2.resize(fg, (w, h), interpolation=cv2.INTER_LINEAR)
    return fg >= 0.5


def box_region(box: Box, shape: tuple[int, ...], margin: float) -> Box:
    """The region background removal works on for a client's ``box``: the box grown by ``margin``
    of its size on each side, inside an image of ``shape``."""
    x0, y0, x1, y1 = box
    h, w = shape[:2]
    mx, my = round((x1 - x0) * margin), round((y1 - y0) * margin)
    return max(0, x0 - mx), max(0, y0 - my), min(w, x1 + mx), min(h, y1 + my)


def _masked(gray: np.ndarray, mask: np.ndarray, method: CutoutMethod, box: Box | None = None) -> Cutout:
    return Cutout(np.where(mask, gray, np.uint8(255)).astype(np.uint8), mask, method, box or mask_box(mask),
                  float(mask.mean()))


def remove_background(gray: np.ndarray, mode: BackgroundMode, params: BackgroundParams = DEFAULT_PARAMS, *,
                      colour: np.ndarray | None = None, box: Box | None = None,
                      segmenter: SegmentFn | None = None) -> Cutout:
    """The ``Cutout`` of ``gray`` (H, W) uint8 for ``mode`` (see the module docstring).

    colour : (H, W, 3) uint8 RGB of the same pixels, for GrabCut (grey is used without it)
    box : where the object is, in pixels of ``gray``
    segmenter : the bundle's learned cut-out, asked before GrabCut
    """
    if mode not in BACKGROUND_MODES:
        raise ValueError(f"background mode {mode!r} is not one of {BACKGROUND_MODES}")
    if mode == "none" or (mode == "auto" and box is None and border_is_white(gray, params)):
        method: CutoutMethod = "none" if mode == "none" else "white-border"
        if box is None:
            return Cutout(gray, None, method)
        inside = box_mask(gray.shape, box)
        dark = inside & (gray < params.white_level)
        return _masked(gray, dark, method) if dark.any() else _masked(gray, inside, method, box)
    if min(gray.shape) < params.min_side:
        return Cutout(gray, None, "too-small")
    source = gray if colour is None else colour
    h, w = gray.shape
    rx0, ry0, rx1, ry1 = box_region(box, gray.shape, params.box_margin) if box is not None else (0, 0, w, h)
    init = None if box is None else (box[0] - rx0, box[1] - ry0, box[2] - rx0, box[3] - ry0)
    region = source[ry0:ry1, rx0:rx1]
    if segmenter is not None:
        learned = np.asarray(segmenter(region), bool)
        if init is not None:  # nothing outside the client's box is object
            learned &= box_mask(learned.shape, init)
        if params.min_fraction <= float(learned.mean()) <= params.max_fraction:
            mask = np.zeros(gray.shape, bool)
            mask[ry0:ry1, rx0:rx1] = learned
            return _masked(gray, mask, "segmenter")
    part = grabcut_mask(region, params, rect=init)
    fraction = float(part.mean())
    if box is not None and not params.min_fraction <= fraction <= params.max_fraction and params.box_core > 0:
        part = grabcut_mask(region, params, rect=init, core=params.box_core)
        fraction = float(part.mean())
    if fraction < params.min_fraction or fraction > params.max_fraction:
        kind: CutoutMethod = "grabcut-empty" if not part.any() else "grabcut-implausible"
        what = "kept nothing" if not part.any() else (
            f"kept {100 * fraction:.1f} % of the {'box' if box else 'image'}, "
            f"{'a sliver' if fraction < params.min_fraction else 'nearly all of it'}")
        if box is None:
            return Cutout(gray, None, kind, warning=f"cutout: GrabCut {what}; the whole image was used")
        inside = box_mask(gray.shape, box)
        return Cutout(np.where(inside, gray, np.uint8(255)).astype(np.uint8), inside, kind, box, float(inside.mean()),
                      f"cutout: GrabCut {what}; the box was used as it is")
    mask = np.zeros(gray.shape, bool)
    mask[ry0:ry1, rx0:rx1] = part
    return _masked(gray, mask, "grabcut")


def mask_cutout(gray: np.ndarray, mask: np.ndarray, method: CutoutMethod = "mask") -> Cutout:
    """The ``Cutout`` of a given object mask (H, W) bool (the client's, or the alpha channel)."""
    if not mask.any():
        return Cutout(gray, None, method, warning=f"cutout: the {method} is empty; the whole image was used")
    return _masked(gray, mask, method)
