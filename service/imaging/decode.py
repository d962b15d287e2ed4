"""Image bytes -> grayscale uint8 array (H, W), with limits and clear errors.

Takes PNG, JPEG, WebP and BMP (sniffed from the bytes, never from a file name or a declared
content type). EXIF orientation is applied, so a phone photo comes out the way it is shown.
Transparent pixels are composited onto white, the background the networks were trained on, so a
cut-out PNG needs no background removal. 16-bit and float images are scaled to 0..255.

Errors: ``ImageTooLarge`` over ``max_bytes`` or ``max_pixels`` (checked from the header, before
the pixels are decoded), ``UnsupportedMediaType`` for an image of another format (GIF, TIFF...),
``UndecodableImage`` for anything else that does not decode.
"""
from __future__ import annotations

import io
import warnings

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


def decode_image(data: bytes, *, max_bytes: int, max_pixels: int) -> np.ndarray:
    """(H, W) uint8 grayscale image from encoded ``data``; see the module docstring for errors."""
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
                img.load()
                oriented = ImageOps.exif_transpose(img)
                return _to_gray(oriented if oriented is not None else img)
            except (Image.DecompressionBombError, Image.DecompressionBombWarning):
                raise ImageTooLarge("the image has too many pixels", max_pixels) from None
            except (OSError, ValueError, SyntaxError) as e:  # truncated or corrupt pixel data
                raise UndecodableImage(f"the {img.format} image is damaged ({e})") from None


def _to_gray(img: Image.Image) -> np.ndarray:
    """(H, W) uint8 from a loaded PIL image of any mode; transparency becomes white."""
    if img.mode in ("I;16", "I;16B", "I;16L", "I", "F"):
        a = np.asarray(img, dtype=np.float64)
        top = 65535.0 if img.mode.startswith("I;16") or a.max(initial=0) > 255 else 255.0
        return np.clip(np.rint(a / top * 255.0), 0, 255).astype(np.uint8)
    if img.mode == "P" and "transparency" in img.info:
        img = img.convert("RGBA")
    if img.mode in ("RGBA", "LA", "PA", "La", "RGBa"):
        rgba = img.convert("RGBA")
        white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
        img = Image.alpha_composite(white, rgba)
    return np.asarray(img.convert("L"), dtype=np.uint8).copy()
