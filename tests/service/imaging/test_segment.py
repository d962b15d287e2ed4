"""The learned cut-out: what the network reads and how its mask goes back to the picture, and how
background removal asks it before GrabCut (inside the client's box, GrabCut where its mask is
implausible)."""
import numpy as np

from service.imaging.background import remove_background
from service.imaging.segment import INPUT_HEIGHT, INPUT_WIDTH, network_input, region_mask


def _photo():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 90, (120, 160, 3)).astype(np.uint8)
    rgb[30:90, 40:120] = (230, 200, 40)  # a yellow object on dark clutter
    return rgb, rgb.mean(axis=2).astype(np.uint8)


def test_the_network_reads_the_region_squeezed_to_its_size_in_rgb_and_answers_at_the_region_s_size():
    rgb, gray = _photo()
    x = network_input(rgb[10:100, 20:60])  # any region, any aspect
    assert x.shape == (1, 3, INPUT_HEIGHT, INPUT_WIDTH) and x.dtype == np.float32
    assert -0.5 <= x.min() and x.max() <= 0.5
    assert network_input(gray).shape == (1, 3, INPUT_HEIGHT, INPUT_WIDTH)  # grey: three equal channels
    np.testing.assert_array_equal(network_input(gray)[0, 0], network_input(gray)[0, 2])
    logits = np.full((INPUT_HEIGHT, INPUT_WIDTH), -1.0, np.float32)
    logits[:, : INPUT_WIDTH // 2] = 1.0
    mask = region_mask(logits, (50, 30))
    assert mask.shape == (50, 30) and mask[:, :14].all() and not mask[:, 16:].any()


def test_background_removal_asks_the_learned_cut_out_first():
    rgb, gray = _photo()
    seen = []

    def segmenter(region):
        seen.append(region.shape)
        out = np.zeros(region.shape[:2], bool)
        out[5:-5, 5:-5] = True  # not GrabCut's answer: a frame inside the region
        return out

    cut = remove_background(gray, "grabcut", colour=rgb, segmenter=segmenter)
    assert cut.method == "segmenter" and seen == [(120, 160, 3)] and cut.warning is None
    assert cut.mask[5:-5, 5:-5].all() and not cut.mask[:5].any()
    assert (cut.image[~cut.mask] == 255).all()
    auto = remove_background(gray, "auto", colour=rgb, segmenter=segmenter)  # auto runs it where GrabCut would run
    assert auto.method == "segmenter"
    white = np.full_like(gray, 255)
    assert remove_background(white, "auto", segmenter=segmenter).method == "white-border"
    assert remove_background(gray, "none", segmenter=segmenter).method == "none"


def test_inside_a_box_nothing_outside_it_is_object():
    rgb, gray = _photo()

    def everything(region):
        return np.ones(region.shape[:2], bool)

    box = (40, 30, 120, 90)
    cut = remove_background(gray, "grabcut", colour=rgb, box=box, segmenter=everything)
    assert cut.method == "segmenter" and cut.box == box
    assert cut.mask[30:90, 40:120].all() and cut.mask.sum() == 60 * 80


def test_an_implausible_learned_mask_falls_back_to_grabcut():
    rgb, gray = _photo()
    grabcut = remove_background(gray, "grabcut", colour=rgb)
    for answer in (np.zeros, np.ones):
        cut = remove_background(gray, "grabcut", colour=rgb, segmenter=lambda r, a=answer: a(r.shape[:2], bool))
        assert cut.method == grabcut.method == "grabcut"
        np.testing.assert_array_equal(cut.mask, grabcut.mask)
