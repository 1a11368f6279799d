"""Input validation of point sets (trajgen.geometry.points.as_points)."""

import numpy as np
import pytest

from trajgen.errors import InputError
from trajgen.geometry.points import DUPLICATE_TOL, NORM_TOL, as_points

GOOD = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])


def test_good_points_pass_and_copy():
    out = as_points(GOOD.tolist())
    assert out.dtype == float and out.shape == (3, 3)
    np.testing.assert_array_equal(out, GOOD)
    assert out is not GOOD
    assert issubclass(InputError, ValueError)


def test_non_finite_names_index():
    bad = GOOD.copy()
    bad[1, 2] = np.inf
    with pytest.raises(InputError, match=r"points\[1\] has a non-finite"):
        as_points(bad)
    bad[1, 2] = np.nan
    with pytest.raises(InputError, match=r"points\[1\]"):
        as_points(bad)


def test_mixed_dimensions_names_index():
    with pytest.raises(InputError, match=r"points\[2\] has 2 coordinates"):
        as_points([[1, 0, 0], [0, 1, 0], [0, 1]])


def test_wrong_shape():
    with pytest.raises(InputError, match="2-D"):
        as_points(np.ones((2, 2, 2)))
    with pytest.raises(InputError, match="m\\+1 ≥ 2"):
        as_points([[1.0], [1.0]])


def test_fewer_than_two():
    with pytest.raises(InputError, match="at least two"):
        as_points([[1.0, 0, 0]])


def test_norm_off_shows_norm_and_fix():
    bad = GOOD.copy()
    bad[2] *= 1 + 10 * NORM_TOL
    with pytest.raises(InputError, match=r"points\[2\] has norm 1\.00001.*normalize=True"):
        as_points(bad)
    out = as_points(bad, normalize=True)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, atol=1e-15)
    # within tolerance: accepted untouched
    ok = GOOD.copy()
    ok[0] *= 1 + 0.5 * NORM_TOL
    np.testing.assert_array_equal(as_points(ok), ok)


def test_zero_vector_with_normalize():
    with pytest.raises(InputError, match=r"points\[1\] is \(nearly\) the zero vector"):
        as_points([[1, 0, 0], [0, 0, 0]], normalize=True)


def test_consecutive_duplicates():
    with pytest.raises(InputError, match=r"points\[2\] duplicates points\[1\]"):
        as_points([[1, 0, 0], [0, 1, 0], [0, 1, 0]])
    # just above the threshold is accepted (non-consecutive repeats are fine too)
    e = 10 * DUPLICATE_TOL
    as_points([[1, 0, 0], [np.cos(e), np.sin(e), 0], [1, 0, 0]])


def test_antipodal_neighbours():
    with pytest.raises(InputError, match=r"points\[0\] and points\[1\] are antipodal"):
        as_points([[1, 0, 0], [-1, 0, 0]])
    d = np.pi - 1e-10
    with pytest.raises(InputError, match="antipodal"):
        as_points([[1, 0, 0], [np.cos(d), np.sin(d), 0]])
    d = np.pi - 1e-6
    as_points([[1, 0, 0], [np.cos(d), np.sin(d), 0]])


def test_custom_name():
    with pytest.raises(InputError, match=r"waypoints\[1\]"):
        as_points([[1, 0], [np.nan, 0]], name="waypoints")


def test_not_numeric():
    with pytest.raises(InputError):
        as_points([["a", "b"], ["c", "d"]])
