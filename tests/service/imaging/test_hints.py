"""The client's box and mask, and the bounded working image they are mapped onto."""
import io
from dataclasses import replace

import numpy as np
import pytest
from PIL import Image

from service.errors import InvalidField
from service.imaging.background import DEFAULT_PARAMS, remove_background
from service.imaging.decode import decode_photo
from service.imaging.hints import decode_mask, parse_box, work_box
from tests.service.helpers import encode

BIG = 10**9


def street(h: int = 300, w: int = 400, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RGB (h, w, 3): two dark-red cars on a green-grey textured street; (image, left car, right car)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[:h, :w]
    img = np.stack([90 + 30 * np.sin(xx / 9.0), 120 + 20 * np.cos(yy / 7.0), 90 + 0 * xx], axis=2)
    img = img + rng.normal(0, 6, img.shape)
    left = ((yy - 180) / 40.0) ** 2 + ((xx - 100) / 70.0) ** 2 <= 1
    right = ((yy - 150) / 50.0) ** 2 + ((xx - 300) / 80.0) ** 2 <= 1
    for car in (left, right):
        img[car] = (170, 30, 35) + rng.normal(0, 6, (car.sum(), 3))
    return np.clip(img, 0, 255).astype(np.uint8), left, right


def iou(a, b):
    return float((a & b).sum() / (a | b).sum())


@pytest.mark.parametrize("text, want", [("1,2,3,4", (1, 2, 3, 4)), (" 0, 0 ,10,20", (0, 0, 10, 20))])
def test_parse_box(text, want):
    assert parse_box(text) == want


@pytest.mark.parametrize("text", ["1,2,3", "a,b,c,d", "1.5,2,3,4", "5,2,3,4", "1,4,3,4", ""])
def test_bad_boxes_name_the_field(text):
    with pytest.raises(InvalidField) as e:
        parse_box(text)
    assert e.value.field == "box"


def test_a_box_outside_the_image_is_refused_and_one_inside_maps_onto_the_working_image():
    photo = decode_photo(encode(np.zeros((2000, 3000, 3), np.uint8), "JPEG"), max_bytes=BIG, max_pixels=BIG,
                         max_side=600)
    assert photo.size == (3000, 2000) and photo.gray.shape == (400, 600) and photo.scale == pytest.approx(0.2)
    assert work_box((300, 500, 1500, 1000), photo) == (60, 100, 300, 200)
    with pytest.raises(InvalidField, match="3000 x 2000"):
        work_box((0, 0, 3001, 10), photo)


def test_a_large_jpeg_is_decoded_small_inside_the_decoder(monkeypatch):
    big = encode(np.full((4032, 3024, 3), 128, np.uint8), "JPEG", quality=80)
    loaded = []
    real_load = Image.Image.load

    def load(self):  # the size the decoder really produced, before any resize
        out = real_load(self)
        loaded.append(self.size)
        return out

    monkeypatch.setattr(Image.Image, "load", load)
    photo = decode_photo(big, max_bytes=BIG, max_pixels=BIG, max_side=768)
    assert max(photo.gray.shape) == 768 and photo.size == (3024, 4032)
    assert photo.rgb.shape == photo.gray.shape + (3,)
    assert (756, 1008) in loaded and (3024, 4032) not in loaded  # 1/4 inside the decoder, never whole


def test_exif_rotation_swaps_the_displayed_size_before_the_box_is_checked():
    img = Image.fromarray(np.zeros((40, 60, 3), np.uint8))
    exif = Image.Exif()
    exif[0x0112] = 6
    buf = io.BytesIO()
    img.save(buf, format="JPEG", exif=exif)
    photo = decode_photo(buf.getvalue(), max_bytes=BIG, max_pixels=BIG)
    assert photo.size == (40, 60) and photo.gray.shape == (60, 40)
    assert work_box((0, 0, 40, 60), photo) == (0, 0, 40, 60)


def test_the_box_picks_the_object_among_several():
    img, left, right = street()
    photo = decode_photo(encode(img), max_bytes=BIG, max_pixels=BIG)
    box = (200, 90, 390, 210)  # around the right car
    cut = remove_background(photo.gray, "grabcut", colour=photo.rgb, box=work_box(box, photo))
    assert cut.method == "grabcut" and cut.mask is not None
    assert iou(cut.mask, right) > 0.85 and (cut.mask & left).sum() == 0


def test_a_mask_must_have_the_image_size_and_nonzero_is_object():
    img, left, _ = street()
    photo = decode_photo(encode(img), max_bytes=BIG, max_pixels=BIG)
    mask = decode_mask(encode(left.astype(np.uint8) * 255), photo, max_bytes=BIG, max_pixels=BIG)
    np.testing.assert_array_equal(mask, left)
    with pytest.raises(InvalidField, match="the mask is 10 x 10") as e:
        decode_mask(encode(np.zeros((10, 10), np.uint8)), photo, max_bytes=BIG, max_pixels=BIG)
    assert e.value.field == "mask"
    with pytest.raises(InvalidField) as e:
        decode_mask(b"not an image", photo, max_bytes=BIG, max_pixels=BIG)
    assert e.value.field == "mask"


def test_an_empty_cut_out_says_so_instead_of_passing_silently():
    flat = np.full((120, 160), 128, np.uint8)
    cut = remove_background(flat, "grabcut")
    assert cut.mask is None and cut.method in ("grabcut-empty", "grabcut-implausible") and cut.warning


def low_contrast(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """RGB (300, 400, 3): a dark ellipse on a barely lighter noisy ground with blobs of its own colour
    around it (a dark car in a dark street); (image, true mask)."""
    rng = np.random.default_rng(seed)
    h, w = 300, 400
    yy, xx = np.mgrid[:h, :w]
    img = 60 + rng.normal(0, 20, (h, w, 3))
    obj = ((yy - 150) / 60.0) ** 2 + ((xx - 200) / 90.0) ** 2 <= 1
    img[obj] = 40 + rng.normal(0, 20, (obj.sum(), 3))
    for _ in range(6):
        cy, cx, r = rng.integers(0, h), rng.integers(0, w), rng.integers(10, 30)
        blob = ((yy - cy) ** 2 + (xx - cx) ** 2 <= r * r) & ~obj
        img[blob] = 40 + rng.normal(0, 20, (blob.sum(), 3))
    return np.clip(img, 0, 255).astype(np.uint8), obj


def test_when_the_box_rectangle_keeps_nothing_its_centre_is_taken_as_object():
    img, obj = low_contrast()
    gray = img.mean(axis=2).astype(np.uint8)
    box = (105, 85, 295, 215)
    plain = remove_background(gray, "grabcut", replace(DEFAULT_PARAMS, box_core=0.0), colour=img, box=box)
    assert plain.method == "grabcut-empty"  # the rectangle alone: the background colours win
    cut = remove_background(gray, "grabcut", colour=img, box=box)
    assert cut.method == "grabcut" and cut.warning is None and iou(cut.mask, obj) > 0.9
