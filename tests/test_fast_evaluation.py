"""The polynomial form of a spline (BezierSpline.fast()) against the exact de Casteljau recursion.

Bounds (per segment, world frame): q within 1e-12; ω within 1e-9 of the segment's peak |ω|; α within
1e-9 of its peak |α| + |ω|² (the size of q̈ that the fit controls); the angular jerk within 1e-7 of
|jerk| + |ω||α| + |ω|³; C² at every knot to rounding.
"""

import threading

import numpy as np
import pytest
from fast_data import CASES, bursts_and_long_steps, rough_walk

from trajgen.curves import casteljau, polynomial
from trajgen.curves.polynomial import PolynomialSpline
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    spline = CASES[request.param]()
    return spline, spline.fast()


def _random_times(spline, per_segment, seed):
    rng = np.random.default_rng(seed)
    seg = np.repeat(np.arange(spline.segments), per_segment)
    u = spline.knots[seg] + rng.uniform(0, 1, len(seg)) * np.diff(spline.knots)[seg]
    return seg, u


def _segment_peak(values, seg, count):
    peak = np.zeros(count)
    np.maximum.at(peak, seg, np.linalg.norm(values, axis=1))
    return peak[seg]


def test_matches_the_exact_recursion_at_random_times(case):
    spline, fast = case
    _assert_within_bounds(spline, fast, seed=7)


def _assert_within_bounds(spline, fast, seed):
    seg, u = _random_times(spline, 20, seed=seed)
    exact, approx = spline.derivatives(u, 3), fast.derivatives(u, 3)
    assert np.abs(approx[0] - exact[0]).max() <= 1e-12
    rates = [quat.angular_velocity(*r[:2]) for r in (exact, approx)]
    accs = [quat.angular_acceleration(r[0], r[2]) for r in (exact, approx)]
    jerks = [quat.angular_jerk(*r) for r in (exact, approx)]
    w, a, j = (_segment_peak(v[0], seg, spline.segments) for v in (rates, accs, jerks))
    tiny = 1e-20  # dwell segments: both are zero to rounding
    for (ex, ap), scale, bound in (((rates), w, 1e-9), (accs, a + w**2, 1e-9), (jerks, j + w * a + w**3, 1e-7)):
        err = np.linalg.norm(ap - ex, axis=1)
        assert np.all(err <= bound * scale + tiny), (err / np.maximum(scale, tiny)).max()


def test_c2_at_every_knot_by_one_sided_limits(case):
    spline, fast = case
    knots = spline.knots[1:-1]
    left = fast.derivatives(np.nextafter(knots, -np.inf), 2)
    right = fast.derivatives(knots, 2)
    h = np.minimum(np.diff(spline.knots)[:-1], np.diff(spline.knots)[1:])
    for order, (lo, hi) in enumerate(zip(left, right, strict=True)):
        # a step of one ulp in u moves the j-th derivative by ~ulp·|next derivative|: far below this
        scale = np.linalg.norm(hi, axis=1) + h ** (-order)
        assert np.all(np.linalg.norm(lo - hi, axis=1) <= 1e-12 * scale)
    # and the one-sided values are the exact curve's own
    exact_left = spline.derivatives(np.nextafter(knots, -np.inf), 2)
    np.testing.assert_allclose(left[0], exact_left[0], atol=1e-12)


def test_rough_segments_are_halved_and_smooth_ones_are_not():
    rough, smooth = bursts_and_long_steps(), CASES["smooth uniform"]()
    assert rough.fast().info["pieces"] > rough.segments
    assert smooth.fast().info["pieces"] == smooth.segments
    assert rough.fast().info["exact_pieces"] == 0


def test_evaluation_order_shape_and_clipping():
    spline = bursts_and_long_steps(60)
    fast = spline.fast()
    rng = np.random.default_rng(3)
    u = rng.uniform(spline.knots[0], spline.knots[-1], (7, 5))
    res = fast.derivatives(u, 2)
    assert [r.shape for r in res] == [(7, 5, 4)] * 3
    flat = fast.derivatives(np.sort(u.ravel()), 2)
    order = np.argsort(u.ravel())
    for r, f in zip(res, flat, strict=True):
        np.testing.assert_allclose(r.reshape(-1, 4)[order], f, rtol=0, atol=1e-15 * np.abs(f).max())
    assert fast.evaluate(1.0).shape == (4,)
    # outside the knots: the end values (like BezierSpline.locate)
    np.testing.assert_allclose(fast.evaluate(spline.knots[-1] + 5.0), spline.evaluate(spline.knots[-1]), atol=1e-12)
    with pytest.raises(InputError):
        fast.derivatives(u, 4)


def test_pieces_that_never_pass_are_left_to_the_exact_recursion(monkeypatch):
    spline = rough_walk(40)
    monkeypatch.setattr(polynomial, "TOL_VALUE", 0.0)
    monkeypatch.setattr(polynomial, "MAX_HALVINGS", 1)
    fast = PolynomialSpline.fit(spline)
    assert fast.exact.all() and fast.info["exact_pieces"] == fast.info["pieces"]
    _, u = _random_times(spline, 5, seed=1)
    for ex, ap in zip(spline.derivatives(u, 3), fast.derivatives(u, 3), strict=True):
        # the same recursion on a subset of the points (its blocks differ: rounding only, which the
        # derivatives' cancellations raise to ~1e-14 of the largest; measured ≤ 4e-14)
        np.testing.assert_allclose(ap, ex, rtol=1e-14, atol=1e-13 * np.abs(ex).max())


@pytest.mark.parametrize(("interior", "jet"), [(3, 2), (4, 2), (7, 1)])
def test_other_schemes_keep_the_bounds_by_halving(interior, jet):
    """Fewer nodes or lower jets at them: the same error control halves more pieces and the bounds still hold."""
    spline = CASES["rough walk"]()
    fast = PolynomialSpline.fit(spline, interior, jet)
    assert fast.info["degree"] == 5 + interior * (jet + 1)
    _assert_within_bounds(spline, fast, seed=11)
    if interior == 3:  # degree 14 is not enough for these segments: the error control must have halved them
        assert fast.info["pieces"] > PolynomialSpline.fit(spline).info["pieces"]


def test_block_runner_covers_every_block_and_runs_nested_calls_inline():
    """The evaluator's blocks run on a kept pool; a block that runs blocks itself must not wait on that pool."""
    seen = []

    def inner(lo):
        seen.append(("inner", lo))

    def outer(lo):
        casteljau.run_blocks(inner, range(lo, lo + 3))
        seen.append(("outer", lo))

    # on its own thread, so that a pool waiting on itself fails the test instead of hanging it
    runner = threading.Thread(target=casteljau.run_blocks, args=(outer, range(0, 40, 10)), daemon=True)
    runner.start()
    runner.join(timeout=60)
    assert not runner.is_alive()
    assert sorted(seen) == sorted([("outer", lo) for lo in range(0, 40, 10)]
                                  + [("inner", lo + i) for lo in range(0, 40, 10) for i in range(3)])

    def fails(lo):
        if lo == 2:
            raise ValueError(lo)

    with pytest.raises(ValueError):
        casteljau.run_blocks(fails, range(4))


def test_waypoints_of_a_very_fast_motion_are_their_own_values():
    """Half turns every 2 ms (≈ 1,500 rad/s on S³): at such speeds the rounding of the sample time alone,
    |u| ε ≈ 4e-15 s, moves q by ≈ 5e-12, so the fast form must place a knot at s = −1 exactly, as the
    recursion's local t is 0 there. At every waypoint time both give the waypoint to rounding."""
    from scipy.spatial.transform import Rotation

    from trajgen.splines.hermite_spline import spherical_spline

    rng = np.random.default_rng(7)
    axes = rng.normal(size=(40, 3))
    steps = Rotation.from_rotvec(0.9999 * np.pi * axes / np.linalg.norm(axes, axis=1, keepdims=True))
    q = [np.array([1.0, 0.0, 0.0, 0.0])]
    for s in steps.as_quat(scalar_first=True):
        q.append(quat.multiply(s, q[-1]))
    q = quat.align_signs(np.array(q))
    times = 16.0 + 0.002 * np.arange(len(q))       # far from 0, so that |u| ε is large against the steps
    spline = spherical_spline(q, times)
    fast = spline.fast()
    at = fast.derivatives(times, 0)[0]
    assert np.abs(at - spline.derivatives(times, 0)[0]).max() <= 1e-12
    assert np.abs(at - q).max() <= 1e-12
