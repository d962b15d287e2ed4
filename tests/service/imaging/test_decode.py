import io

import numpy as np
import pytest
from PIL import Image

from service.errors import ImageTooLarge, UndecodableImage, UnsupportedMediaType
from service.imaging.decode import decode_image
from tests.service.helpers import drawn_gray, encode

BIG = 10**9


def decode(data: bytes, max_bytes: int = BIG, max_pixels: int = BIG) -> np.ndarray:
    return decode_image(data, max_bytes=max_bytes, max_pixels=max_pixels)


@pytest.mark.parametrize("fmt, save, tol", [("PNG", {}, 0), ("BMP", {}, 0), ("WEBP", {"lossless": True}, 0),
                                            ("JPEG", {"quality": 95}, 8)])
def test_the_four_formats_decode_to_the_same_gray_image(fmt, save, tol):
    gray = drawn_gray()
    out = decode(encode(gray, fmt, **save))
    assert out.dtype == np.uint8 and out.shape == gray.shape
    assert np.abs(out.astype(int) - gray).max() <= tol if tol == 0 else np.abs(out.astype(int) - gray).mean() < 2


def test_colour_becomes_luminance():
    rgb = np.zeros((10, 12, 3), np.uint8)
    rgb[..., 1] = 200  # pure green: L = 0.587 * 200
    np.testing.assert_allclose(decode(encode(rgb)), round(0.587 * 200), atol=1)


def test_exif_orientation_is_applied():
    gray = np.full((40, 60), 255, np.uint8)
    gray[:10, :10] = 0  # a dark top-left corner, landscape
    img = Image.fromarray(gray)
    exif = Image.Exif()
    exif[0x0112] = 6  # the camera was turned: show rotated 90 degrees clockwise
    buf = io.BytesIO()
    img.save(buf, format="JPEG", exif=exif, quality=95)
    out = decode(buf.getvalue())
    assert out.shape == (60, 40)  # portrait, as viewers show it
    assert out[:10, -10:].mean() < 60 and out[:10, :10].mean() > 200  # the corner moved to the top right


def test_transparent_pixels_become_white():
    rgba = np.zeros((20, 20, 4), np.uint8)
    rgba[5:15, 5:15] = (30, 30, 30, 255)  # an opaque dark square, the rest black but transparent
    out = decode(encode(rgba))
    assert out[0, 0] == 255 and out[10, 10] == 30


def test_sixteen_bit_png_is_scaled_not_clipped():
    a = np.full((8, 8), 65535, np.uint16)
    a[:4] = 32768
    out = decode(encode(a))
    assert out[0, 0] == 128 and out[-1, -1] == 255


@pytest.mark.parametrize("fmt", ["GIF", "TIFF"])
def test_other_image_formats_are_unsupported(fmt):
    with pytest.raises(UnsupportedMediaType, match=fmt):
        decode(encode(drawn_gray(), fmt))


@pytest.mark.parametrize("data", [b"", b"this is not an image", encode(drawn_gray())[:200]])
def test_garbage_empty_and_truncated_bytes_are_undecodable(data):
    with pytest.raises(UndecodableImage):
        decode(data)


def test_byte_limit():
    data = encode(drawn_gray())
    assert decode(data, max_bytes=len(data)).shape == (192, 256)
    with pytest.raises(ImageTooLarge, match="bytes"):
        decode(data, max_bytes=len(data) - 1)


def test_pixel_limit_is_checked_from_the_header():
    data = encode(np.full((3000, 4000), 255, np.uint8))  # compresses to a few kB
    assert len(data) < 100_000
    with pytest.raises(ImageTooLarge, match="3000"):
        decode(data, max_pixels=10_000_000)
    assert decode(data, max_pixels=12_000_000).shape == (3000, 4000)
