import numpy as np
import pytest

from service.geometry import frame


@pytest.mark.parametrize("up,front", [("+y", "-z"), ("+z", "-y"), ("-y", "+z"), ("+z", "+x"), ("+x", "-z"),
                                      ("-x", "+y")])
def test_axis_rotation_maps_up_and_front(up, front):
    R = frame.axis_rotation(up, front)
    np.testing.assert_allclose(R @ frame.parse_axis(up), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(R @ frame.parse_axis(front), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)  # a rotation: never turns a surface inside out


def test_bad_axes_are_refused():
    with pytest.raises(ValueError):
        frame.parse_axis("up")
    with pytest.raises(ValueError):
        frame.axis_rotation("+y", "-y")


def test_to_canonical_centres_and_scales():
    v = np.random.default_rng(0).uniform(0, 30, (100, 3)) + 1000
    c = frame.to_canonical(v, up="+z", front="-y")
    lo, hi = c.min(0), c.max(0)
    np.testing.assert_allclose((lo + hi) / 2, 0, atol=1e-12)
    assert np.linalg.norm(hi - lo) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        frame.bounding_box_normalisation(np.ones((4, 3)))
