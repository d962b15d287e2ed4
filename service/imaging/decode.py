"""Image bytes -> a working image of bounded size (colour and grey), with limits and clear errors.

Takes PNG, JPEG, WebP and BMP (sniffed from the bytes, never from a file name or a declared
content type). EXIF orientation is applied, so a phone photo comes out the way it is shown.
Transparent pixels are composited onto white, the background the networks were trained on, so a
cut-out PNG needs no background removal. 16-bit and float images are scaled to 0..255.

Bounded cost: ``decode_photo(..., max_side=S)`` returns the image with its longer side at most S
pixels (``WORK_SIDE``, 768, for the service). A JPEG is decoded straight to the smallest of 1/1,
1/2, 1/4 or 1/8 scale that still has ``DRAFT_FRACTION`` S pixels on its longer side (Pillow's
``draft``: the scaling happens inside the decoder, so a 12-megapixel photo never exists at full
size), then area-averaged down to S where it is larger. Coordinates the client gives (a box, a
mask) are in pixels of the image as displayed at full size; ``Photo.scale`` maps them to the
working image.

Errors: ``ImageTooLarge`` over ``max_bytes`` or ``max_pixels`` (checked from the header, before
the pixels are decoded), ``UnsupportedMediaType`` for an image of another format (GIF, TIFF...),
``UndecodableImage`` for anything else that does not decode.
"""
from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

from service.errors import ImageTooLarge, UndecodableImage, UnsupportedMediaType

#: PIL format name -> media type of the formats the service takes
SUPPORTED_FORMATS: dict[str, str] = {
    "PNG": "image/png",
    "JPEG": "image/jpeg",
    "WEBP": "image/webp",
    "BMP": "image/bmp",
}


#: the longer side of the service's working image: a 220 x 220 crop of an object that fills a
#: third of a photo keeps its detail, and everything that follows stays cheap
WORK_SIDE = 768
#: a JPEG may be decoded down to this fraction of ``max_side`` (then it is used as it is): a 2 MP
#: photo (1632 px) decodes at 1/2 (816 px), not whole; a 12 MP one (4032 px) at 1/4 (1008 px)
DRAFT_FRACTION = 0.75

#: modes of more than 8 bits a channel, scaled to 0..255 rather than converted
_WIDE_MODES = ("I;16", "I;16B", "I;16L", "I", "F")

#: EXIF orientations that turn the stored image by 90 degrees (width and height swap)
_SWAPPING_ORIENTATIONS = {5, 6, 7, 8}


@dataclass(frozen=True)
class Photo:
    """A decoded image at working size.

    gray : (h, w) uint8, the networks' grey levels (Pillow's ITU-R 601 luma)
    colour : (H, W, 3) uint8, the same pixels in colour before any reduction to the working size,
        or None for a grey image (``rgb`` is the colour at working size)
    alpha : (h, w) bool or None, the opaque pixels where the file has transparency
    size : (width, height) of the image as displayed at full resolution (after EXIF orientation)
    scale : working pixels per displayed pixel (h / height), 1 when nothing was reduced
    """

    gray: np.ndarray
    colour: np.ndarray | None
    alpha: np.ndarray | None
    size: tuple[int, int]
    scale: float

    @cached_property
    def rgb(self) -> np.ndarray:
        """(h, w, 3) uint8 colour (for background removal): a grey image's grey in three channels.
        Made at the first use: only GrabCut needs it, and reducing a colour photo to the working
        size costs more than the rest of the decode (4 ms at 0.5 MP)."""
        if self.colour is None:
            return np.repeat(self.gray[..., None], 3, axis=2)
        h, w = self.gray.shape
        if self.colour.shape[:2] == (h, w):
            return self.colour
        return cv2.resize(self.colour, (w, h), interpolation=cv2.INTER_AREA)


def decode_image(data: bytes, *, max_bytes: int, max_pixels: int) -> np.ndarray:
    """(H, W) uint8 grayscale image at full resolution from encoded ``data`` (see ``decode_photo``)."""
    return decode_photo(data, max_bytes=max_bytes, max_pixels=max_pixels, max_side=None).gray


def decode_photo(data: bytes, *, max_bytes: int, max_pixels: int, max_side: int | None = WORK_SIDE) -> Photo:
    """The ``Photo`` of encoded ``data``, its longer side at most ``max_side`` (None: full size);
    see the module docstring for the errors."""
    if len(data) > max_bytes:
        raise ImageTooLarge(f"the image has {len(data)} bytes, more than the limit of {max_bytes}", max_bytes)
    if not data:
        raise UndecodableImage("the image is empty")
    with warnings.catch_warnings():
        warnings.simplefilter("error", Image.DecompressionBombWarning)
        try:
            img = Image.open(io.BytesIO(data))
        except UnidentifiedImageError:
            raise UndecodableImage("the bytes are not an image of a known format") from None
        except (Image.DecompressionBombError, Image.DecompressionBombWarning):
            raise ImageTooLarge("the image has too many pixels", max_pixels) from None
        except Exception as e:  # PIL raises many kinds on damaged headers
            raise UndecodableImage(f"the image header cannot be read ({type(e).__name__})") from None
        with img:
            if img.format not in SUPPORTED_FORMATS:
                raise UnsupportedMediaType(
                    f"{img.format} images are not supported; send PNG, JPEG, WebP or BMP")
            w, h = img.size
            if w * h > max_pixels:
                raise ImageTooLarge(f"the image has {w} x {h} pixels, more than the limit of {max_pixels}",
                                    max_pixels)
            if w == 0 or h == 0:
                raise UndecodableImage("the image has no pixels")
            try:
                orientation = img.getexif().get(0x0112, 1)
                size = (h, w) if orientation in _SWAPPING_ORIENTATIONS else (w, h)
                if max_side is not None and max(w, h) > max_side and img.format == "JPEG":
                    k = DRAFT_FRACTION * max_side / max(w, h)  # the decoder keeps at least this many pixels
                    img.draft(img.mode if img.mode in ("RGB", "L") else None, (math.ceil(w * k), math.ceil(h * k)))
                img.load()
                oriented = ImageOps.exif_transpose(img)
                return _photo(oriented if oriented is not None else img, size, max_side)
            except (Image.DecompressionBombError, Image.DecompressionBombWarning):
                raise ImageTooLarge("the image has too many pixels", max_pixels) from None
            except (OSError, ValueError, SyntaxError) as e:  # truncated or corrupt pixel data
                raise UndecodableImage(f"the {img.format} image is damaged ({e})") from None


def _photo(img: Image.Image, size: tuple[int, int], max_side: int | None) -> Photo:
    alpha = _opaque(img)
    rgb: np.ndarray | None
    if img.mode in _WIDE_MODES:
        gray, rgb = _wide_to_gray(img), None
    elif img.mode == "L":  # no colour to keep
        gray, rgb = np.array(img, dtype=np.uint8), None
    elif img.mode == "RGB":  # the same luma as through the array, without the copies
        gray, rgb = np.array(img.convert("L"), dtype=np.uint8), np.array(img, dtype=np.uint8)
    else:
        rgb = _to_rgb(img)
        gray = np.asarray(Image.fromarray(rgb).convert("L"), dtype=np.uint8).copy()  # Pillow's ITU-R 601 luma
    h, w = gray.shape
    if max_side is not None and max(h, w) > max_side:
        k = max_side / max(h, w)
        dsize = (max(1, round(w * k)), max(1, round(h * k)))
        gray = cv2.resize(gray, dsize, interpolation=cv2.INTER_AREA)
        if alpha is not None:
            alpha = cv2.resize(alpha.astype(np.uint8) * 255, dsize, interpolation=cv2.INTER_AREA) >= 128
    return Photo(gray=gray, colour=rgb, alpha=alpha, size=size, scale=gray.shape[0] / size[1])


def _opaque(img: Image.Image) -> np.ndarray | None:
    """(H, W) bool opaque pixels of an image with transparency, None for an opaque image."""
    if img.mode == "P" and "transparency" in img.info:
        img = img.convert("RGBA")
    if img.mode not in ("RGBA", "LA", "PA", "La", "RGBa"):
        return None
    a = np.asarray(img.getchannel("A")) >= 128
    return None if a.all() else a


def _to_rgb(img: Image.Image) -> np.ndarray:
    """(H, W, 3) uint8 colour of a loaded 8-bit PIL image of any mode; transparency becomes white."""
    if img.mode == "P" and "transparency" in img.info:
        img = img.convert("RGBA")
    if img.mode in ("RGBA", "LA", "PA", "La", "RGBa"):
        rgba = img.convert("RGBA")
        img = Image.alpha_composite(Image.new("RGBA", rgba.size, (255, 255, 255, 255)), rgba)
    return np.asarray(img.convert("RGB"), dtype=np.uint8).copy()


def _wide_to_gray(img: Image.Image) -> np.ndarray:
    """(H, W) uint8 of a 16-bit, 32-bit or float image, scaled to 0..255."""
    a = np.asarray(img, dtype=np.float64)
    top = 65535.0 if img.mode.startswith("I;16") or a.max(initial=0) > 255 else 255.0
    return np.clip(np.rint(a / top * 255.0), 0, 255).astype(np.uint8)
