import numpy as np
import pytest

from service.imaging.preprocess import SIZE, preprocess, square_crop_box, to_network_input


def drawn(h=192, w=256, box=(50, 150, 80, 180), level=90):
    a = np.full((h, w), 255, np.uint8)
    a[box[0]:box[1], box[2]:box[3]] = level
    return a


def test_output_is_square_uint8_and_centred():
    out = preprocess(drawn())
    assert out.shape == (SIZE, SIZE) and out.dtype == np.uint8
    ys, xs = np.nonzero(out < 250)
    assert abs((ys.min() + ys.max()) / 2 - SIZE / 2) < 2 and abs((xs.min() + xs.max()) / 2 - SIZE / 2) < 2
    # the object fills the square up to the margin on its longer side, and the corners stay white
    assert out[0, 0] == 255 and out[-1, -1] == 255
    assert 0.8 * SIZE < xs.max() - xs.min() + 1 < 0.9 * SIZE


def test_translation_and_scale_do_not_change_the_result():
    a = preprocess(drawn(box=(20, 60, 20, 60)))
    b = preprocess(drawn(h=400, w=500, box=(200, 280, 300, 380)))
    # the same picture up to a pixel of resampling at the edges
    assert np.mean(np.abs(a.astype(float) - b)) < 8
    box = lambda im: [f(np.nonzero(im < 250)[k]) for k in (0, 1) for f in (np.min, np.max)]  # noqa: E731
    np.testing.assert_allclose(box(a), box(b), atol=4)  # half a source pixel, enlarged 4.8x


def test_object_at_the_border_is_padded_with_white():
    out = preprocess(drawn(box=(0, 100, 0, 30)))
    assert out.shape == (SIZE, SIZE)
    top, left, side = square_crop_box(drawn(box=(0, 100, 0, 30)) < 250)
    assert left < 0  # the square leaves the image on the left
    assert (out[:, :5] == 255).all()


def test_mask_whitens_the_background():
    img = drawn()
    img[:10] = 30  # dark clutter outside the object
    mask = drawn() < 250
    out = preprocess(img, mask)
    np.testing.assert_array_equal(out, preprocess(drawn()))


def test_blank_image_and_bad_inputs():
    assert (preprocess(np.full((50, 70), 255, np.uint8)) == 255).all()
    with pytest.raises(ValueError):
        preprocess(np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError):
        preprocess(np.zeros((4, 4), np.uint8), np.zeros((5, 4), bool))


def test_network_input_range_and_shape():
    x = to_network_input(preprocess(drawn()))
    assert x.shape == (1, 1, SIZE, SIZE) and x.dtype == np.float32
    assert x.min() >= -1 and x.max() == 1.0
    np.testing.assert_allclose(to_network_input(np.array([[0, 255]], np.uint8))[0, 0], [[-1, 1]], atol=1e-7)


def test_an_encoder_reads_the_picture_or_its_silhouette():
    from service.imaging.preprocess import SILHOUETTE_GREY, WHITE_LEVEL, encoder_input

    img = np.full((4, 220, 220), 255, np.uint8)
    img[:, 50:100, 60:120] = np.arange(50 * 60, dtype=np.int64).reshape(50, 60) % 200
    img[:, 0, 0] = WHITE_LEVEL  # at the white level: background
    assert encoder_input(img, "grey") is img
    outline = encoder_input(img, "silhouette")
    assert outline.dtype == np.uint8 and outline.shape == img.shape
    assert set(np.unique(outline)) == {SILHOUETTE_GREY, 255}
    np.testing.assert_array_equal(outline == SILHOUETTE_GREY, img < WHITE_LEVEL)
    np.testing.assert_array_equal(encoder_input(outline, "silhouette"), outline)
