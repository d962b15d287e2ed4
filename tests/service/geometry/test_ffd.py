import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from service.geometry import ffd

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, width=64)


@st.composite
def point_clouds(draw, min_points=1, max_points=200):
    n = draw(st.integers(min_points, max_points))
    pts = draw(arrays(np.float64, (n, 3), elements=st.floats(-1, 1, width=64)))
    scale = draw(st.floats(1e-2, 1e2))
    offset = draw(arrays(np.float64, 3, elements=st.floats(-10, 10, width=64)))
    return pts * scale + offset


@st.composite
def free_displacements(draw):
    return draw(arrays(np.float64, (32, 3), elements=st.floats(-0.5, 0.5, width=64)))


def lattice_for(points):
    lo, hi = ffd.lattice_box(points)
    return ffd.control_points(lo, hi)


@settings(max_examples=60, deadline=None)
@given(point_clouds())
def test_bernstein_reproduces_vertices(points):
    P = lattice_for(points)
    B = ffd.bernstein_matrix(points, P)
    assert B.shape == (len(points), 64)
    scale = max(1.0, float(np.abs(points).max()))
    np.testing.assert_allclose(B @ P, points, atol=1e-9 * scale, rtol=0)


@settings(max_examples=60, deadline=None)
@given(point_clouds())
def test_bernstein_rows_sum_to_one_and_are_nonnegative(points):
    B = ffd.bernstein_matrix(points, lattice_for(points))
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-12, rtol=0)
    assert (B >= -1e-15).all()


@settings(max_examples=30, deadline=None)
@given(point_clouds())
def test_zero_displacement_is_identity(points):
    P = lattice_for(points)
    B = ffd.bernstein_matrix(points, P)
    scale = max(1.0, float(np.abs(points).max()))
    np.testing.assert_allclose(ffd.deform(B, P, np.zeros((32, 3))), points, atol=1e-9 * scale, rtol=0)


@settings(max_examples=60, deadline=None)
@given(point_clouds(max_points=100), free_displacements())
def test_symmetric_mesh_stays_symmetric(half, dP):
    half = half - [0, 0, 0]
    mirror = half * np.array([-1.0, 1.0, 1.0])
    points = np.concatenate([half, mirror])
    P = lattice_for(points)
    deformed = ffd.deform(ffd.bernstein_matrix(points, P), P, dP)
    n = len(half)
    scale = max(1.0, float(np.abs(points).max()))
    np.testing.assert_allclose(deformed[n:], deformed[:n] * np.array([-1.0, 1.0, 1.0]), atol=1e-9 * scale, rtol=0)


def test_lattice_is_symmetric_in_x_and_padded():
    pts = np.array([[0.1, 0.0, 0.0], [0.4, 1.0, 2.0]])
    lo, hi = ffd.lattice_box(pts)
    assert lo[0] == -hi[0]
    assert (lo < pts.min(0)).all() and (hi > pts.max(0)).all()
    P = ffd.control_points(lo, hi)
    np.testing.assert_allclose(P[ffd.MIRROR_POINTS], P * np.array([-1.0, 1.0, 1.0]), atol=1e-12)


def test_free_points_are_the_positive_half_in_documented_order():
    assert ffd.FREE_POINTS.shape == (32,)
    assert (ffd.LATTICE_IJK[ffd.FREE_POINTS, 0] >= 2).all()
    np.testing.assert_array_equal(ffd.FREE_POINTS, np.arange(32, 64))
    # the mirror is an involution without fixed points on an even lattice
    np.testing.assert_array_equal(ffd.MIRROR_POINTS[ffd.MIRROR_POINTS], np.arange(64))
    assert not np.any(ffd.MIRROR_POINTS == np.arange(64))


@settings(max_examples=30, deadline=None)
@given(free_displacements())
def test_symmetry_matrix_matches_expansion(dP):
    full = ffd.expand_symmetric(dP)
    np.testing.assert_allclose((ffd.symmetry_matrix() @ dP.ravel()).reshape(64, 3), full, atol=1e-15)
    phi_x, phi_yz = ffd.symmetry_columns()
    np.testing.assert_allclose(phi_x @ dP[:, 0], full[:, 0], atol=1e-15)
    np.testing.assert_allclose(phi_yz @ dP[:, 1:], full[:, 1:], atol=1e-15)
    np.testing.assert_allclose(full[ffd.FREE_POINTS], dP, atol=0)


def test_a_displacement_moves_points_near_its_control_point():
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, (500, 3))
    P = lattice_for(pts)
    B = ffd.bernstein_matrix(pts, P)
    dP = np.zeros((32, 3))
    dP[-1] = [0.0, 0.3, 0.0]  # free point (3, 3, 3): the +x, +y, +z corner
    moved = ffd.deform(B, P, dP) - pts
    corner = (pts[:, 0] > 0.3) & (pts[:, 1] > 0.3) & (pts[:, 2] > 0.3)
    far = (pts[:, 1] < -0.3) & (pts[:, 2] < -0.3)
    assert moved[corner, 1].mean() > 10 * np.abs(moved[far, 1]).mean()


def test_factored_deformation_is_the_matrix_one() -> None:
    """``deform_factored`` (what serving runs, a sixteenth of B's memory) gives ``deform``'s mesh."""
    rng = np.random.default_rng(3)
    points = rng.normal(0, 1, (500, 3)) * [1.0, 0.6, 2.0]
    P = ffd.control_points(*ffd.lattice_box(points))
    dP = rng.normal(0, 0.05, (32, 3))
    factors = ffd.bernstein_factors(points, P)
    assert factors.shape == (3, 500, 4)
    B = ffd.bernstein_matrix(points, P)
    np.testing.assert_allclose(np.einsum("ia,ib,ic->iabc", *factors).reshape(500, 64), B, atol=1e-15)
    np.testing.assert_allclose(ffd.deform_factored(factors, P, dP), ffd.deform(B, P, dP), atol=1e-12)
    np.testing.assert_allclose(ffd.deform_factored(factors, P, np.zeros((32, 3))), points, atol=1e-9)
