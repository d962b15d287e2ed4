import numpy as np
import pytest

from service.imaging.background import BackgroundParams, border_is_white, grabcut_mask, remove_background
from tests.service.helpers import drawn_gray


def photo(h: int = 192, w: int = 256, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A dark ellipse (the object) on a textured mid-grey background; returns (image, true mask)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[:h, :w]
    truth = ((yy - h / 2) / (h * 0.3)) ** 2 + ((xx - w / 2) / (w * 0.3)) ** 2 <= 1
    img = np.clip(170 + 25 * np.sin(xx / 7.0) + rng.normal(0, 8, (h, w)), 0, 255)
    img[truth] = np.clip(50 + rng.normal(0, 8, truth.sum()), 0, 255)
    return img.astype(np.uint8), truth


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def test_border_white_or_not():
    assert border_is_white(drawn_gray())
    assert not border_is_white(photo()[0])


def test_grabcut_finds_the_object_and_whitens_the_rest():
    img, truth = photo()
    cut = remove_background(img, "grabcut")
    assert cut.method == "grabcut" and cut.mask is not None and cut.mask.shape == img.shape
    assert iou(cut.mask, truth) > 0.9
    assert (cut.image[~cut.mask] == 255).all()
    np.testing.assert_array_equal(cut.image[cut.mask], img[cut.mask])


def test_the_bounded_working_size_agrees_with_full_resolution():
    img, truth = photo(seed=1)
    small = grabcut_mask(img, BackgroundParams(work_side=96))
    full = grabcut_mask(img, BackgroundParams(work_side=max(img.shape)))
    assert small.shape == full.shape == img.shape
    assert iou(small, full) > 0.93 and iou(small, truth) > 0.9


def test_auto_skips_grabcut_on_a_white_border_and_runs_it_otherwise():
    white = remove_background(drawn_gray(), "auto")
    assert white.method == "white-border" and white.mask is None
    np.testing.assert_array_equal(white.image, drawn_gray())
    assert remove_background(photo()[0], "auto").method == "grabcut"


def test_none_leaves_the_image_alone():
    img, _ = photo()
    cut = remove_background(img, "none")
    assert cut.method == "none" and cut.mask is None and cut.image is img


def test_grabcut_is_deterministic():
    img, _ = photo(seed=2)
    np.testing.assert_array_equal(grabcut_mask(img), grabcut_mask(img))


def test_tiny_images_and_unknown_modes():
    assert remove_background(np.zeros((4, 4), np.uint8), "grabcut").method == "too-small"
    with pytest.raises(ValueError, match="sideways"):
        remove_background(drawn_gray(), "sideways")  # type: ignore[arg-type]
