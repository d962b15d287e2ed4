"""What a client may say about where the object is: a box, or a mask.

Both are in pixels of the image as displayed at full resolution (after EXIF orientation), the
coordinates a client sees. They are checked against the image's size, then mapped onto the
working image of ``service.imaging.decode.Photo`` (``Photo.scale``). Errors are ``InvalidField``
naming the form field (``box`` or ``mask``), so the API answers 422 and says which.

- box: ``x0,y0,x1,y1``, integers, ``0 <= x0 < x1 <= width`` and ``0 <= y0 < y1 <= height``
  (x1 and y1 exclusive, as a pixel grid's slice).
- mask: an image of exactly the image's size (PNG, or any format the image may have); a pixel is
  object where it is non-zero and opaque.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from service.errors import ImageTooLarge, InvalidField, UndecodableImage, UnsupportedMediaType
from service.imaging.background import Box
from service.imaging.decode import Photo, decode_photo


def parse_box(text: str) -> Box:
    """``(x0, y0, x1, y1)`` from ``"x0,y0,x1,y1"``; ``InvalidField('box')`` when it is not four integers
    in order."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 4 or not all(p.lstrip("-").isdigit() for p in parts):
        raise InvalidField("box", f"want four integers x0,y0,x1,y1, got {text!r}")
    x0, y0, x1, y1 = (int(p) for p in parts)
    if not (x0 < x1 and y0 < y1):
        raise InvalidField("box", f"want x0 < x1 and y0 < y1, got {x0},{y0},{x1},{y1}")
    return x0, y0, x1, y1


def work_box(box: Box, photo: Photo) -> Box:
    """The client's ``box`` (displayed pixels) checked against the image and mapped onto the
    working image (its smallest enclosing box there, at least one pixel)."""
    x0, y0, x1, y1 = box
    width, height = photo.size
    if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
        raise InvalidField("box", f"{x0},{y0},{x1},{y1} is not inside the image of {width} x {height} pixels")
    h, w = photo.gray.shape
    s = photo.scale
    bx0, by0 = min(int(math.floor(x0 * s)), w - 1), min(int(math.floor(y0 * s)), h - 1)
    return bx0, by0, max(bx0 + 1, min(w, int(math.ceil(x1 * s)))), max(by0 + 1, min(h, int(math.ceil(y1 * s))))


def decode_mask(data: bytes, photo: Photo, *, max_bytes: int, max_pixels: int) -> np.ndarray:
    """(h, w) bool object mask of the working image from the client's mask file."""
    try:
        m = decode_photo(data, max_bytes=max_bytes, max_pixels=max_pixels, max_side=None)
    except (UndecodableImage, UnsupportedMediaType, ImageTooLarge) as e:
        raise InvalidField("mask", str(e)) from None
    if m.size != photo.size:
        raise InvalidField("mask", f"the mask is {m.size[0]} x {m.size[1]} pixels, the image "
                                   f"{photo.size[0]} x {photo.size[1]}")
    # any non-zero channel counts, not only the luma: a pure-blue mask is object too
    obj = m.rgb.max(axis=2) > 0
    if m.alpha is not None:
        obj &= m.alpha
    h, w = photo.gray.shape
    if obj.shape != (h, w):
        obj = cv2.resize(obj.astype(np.uint8) * 255, (w, h), interpolation=cv2.INTER_AREA) >= 128
    return obj
