"""Coarse waypoints (a few taught poses, tens of degrees apart): the whole path stays with its waypoints, ends
included, against scipy's RotationSpline at the same times; and the ambient curve the construction follows
(trajgen.splines.ambient_curve) against independent computations.

The stray of a path is the largest rotation angle of any of its samples from the geodesic polygon of the
waypoints (tests/walks.polygon_stray, its own closed form). Both curves are sampled at the same times, so a
missed peak between samples affects both alike; 64 samples per segment resolve a segment's bulge to
≈ (π/64)²/8 of its size, far below the bounds' margins.
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_interp_spline
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

import trajgen
from trajgen.geometry import quaternion as quat
from trajgen.geometry import sphere
from trajgen.splines import ambient_curve as ac
from trajgen.splines import hermite_spline
from trajgen.splines.hermite_spline import JERK_TOL, ambient_spline, normalised_jet, spherical_spline

from jerk_optimum import optimal_duration
from walks import (
    coarse_cases,
    coarse_walk,
    polygon_stray,
    proper_euler_middle_distance,
    rotation_steps,
    waypoint_times,
    world_rate_by_differences,
)

PER_SEGMENT = 64
#: the bounds: median ratio, worst ratio or absolute excess, peak |ω| ratio
MEDIAN, WORST, EXCESS, OMEGA = 1.1, 1.5, np.radians(3.0), 2.0


def _sampled(t, per=PER_SEGMENT):
    return np.linspace(t[0], t[-1], per * (len(t) - 1) + 1)


@pytest.fixture(scope="module")
def coarse():
    """120 coarse walks (4–16 waypoints, 5–140° steps), chord-length and uniform times: our stray and peak
    |ω| (central differences of the sampled rotations) and RotationSpline's, on the same samples."""
    rows = []
    for q, t, _ in coarse_cases(np.random.default_rng(2024), 120):
        tt = _sampled(t)
        ours = Rotation.from_quat(spherical_spline(quat.align_signs(q), t).evaluate(tt), scalar_first=True)
        theirs = RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(tt)
        dt = tt[1] - tt[0]
        rows.append([polygon_stray(r.as_quat(scalar_first=True), q) for r in (ours, theirs)]
                    + [np.linalg.norm(world_rate_by_differences(r, dt), axis=1).max() for r in (ours, theirs)])
    return np.array(rows)


def test_coarse_walks_stray_no_more_than_rotation_spline(coarse):
    ours, theirs = coarse[:, 0], coarse[:, 1]
    ratio = ours / theirs
    assert np.median(ratio) <= MEDIAN, np.median(ratio)
    bound = np.maximum(WORST * theirs, theirs + EXCESS)
    worst = int(np.argmax(ours - bound))
    assert np.all(ours <= bound), (f"case {worst}: {np.degrees(ours[worst]):.1f}° against RotationSpline's "
                                   f"{np.degrees(theirs[worst]):.1f}°")


def test_three_taught_poses_stray_no_more_than_rotation_spline():
    """Three poses (start, one via, end) have one interior knot, and it takes the local choice like any
    other: 300 sets (5–140° steps) at chord-length, uniform and irregular times, the same bounds as the
    longer walks (a clamped quintic there, without the choice, strays up to 5.8× RotationSpline's)."""
    rows = []
    for q, t, _ in coarse_cases(np.random.default_rng(3), 300, 3, 3, kinds=("chord", "uniform", "irregular")):
        tt = _sampled(t)
        rows.append([polygon_stray(spherical_spline(quat.align_signs(q), t).evaluate(tt), q),
                     polygon_stray(RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(tt)
                                   .as_quat(scalar_first=True), q)])
    ours, theirs = np.array(rows).T
    assert np.median(ours / theirs) <= MEDIAN, np.median(ours / theirs)
    assert np.all(ours <= np.maximum(WORST * theirs, theirs + EXCESS)), np.max(ours / theirs)


def test_coarse_walks_have_no_loops(coarse):
    """Peak |ω| (the whole path, rest ends included) at most twice RotationSpline's on the same times."""
    ratio = coarse[:, 2] / coarse[:, 3]
    assert ratio.max() <= OMEGA, ratio.max()


def test_untimed_coarse_plans_follow_the_same_geometry():
    """Plans from limits (through densify and geometric_path) stray no more than the bound above against
    RotationSpline at chord-length times, and keep their limits on the samples."""
    for q, t, _ in coarse_cases(np.random.default_rng(7), 6, kinds=("chord",)):
        traj = trajgen.plan(q, None, rate=200, max_angular_velocity=2.0, max_angular_acceleration=8.0)
        theirs = polygon_stray(RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(_sampled(t))
                               .as_quat(scalar_first=True), q)
        ours = polygon_stray(traj.q, q)
        assert ours <= max(WORST * theirs, theirs + EXCESS), (np.degrees(ours), np.degrees(theirs))
        assert np.linalg.norm(traj.omega, axis=1).max() <= 2.0 * (1 + 1e-9)


def test_untimed_coarse_plans_are_no_slower_than_stop_and_go():
    """Plans from limits on 150 coarse walks (3–6 waypoints, random limits, half with a jerk limit, half with
    the one the control rate implies, as reported): no longer than stopping at every waypoint along the
    geodesics, each step the optimal rest-to-rest move (tests/jerk_optimum, its own derivation) under the same
    limits, up to the rounding margin the limits' re-check on the samples adds (< 1e-12 · 16^rounds); every
    limit on every sample; at rest at both ends and at every stop the plan reports; every waypoint at its
    reported time; and where it stops, on the polygon itself."""
    rng = np.random.default_rng(17)
    stopped = 0
    for case in range(150):
        q = coarse_walk(rng, int(rng.integers(3, 7)))
        v, a = rng.uniform(0.5, 3.0), rng.uniform(2.0, 10.0)
        j = rng.uniform(10.0, 100.0) if case % 2 else None
        traj = trajgen.plan(q, rate=100.0, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        timing = traj.info["timing"]
        jerk = j if j is not None else timing["implied_limits"]["max_angular_jerk"]
        floor = sum(optimal_duration(s, v, a, jerk) for s in rotation_steps(q))
        assert traj.info["duration"] <= floor * (1 + 1e-8), (case, traj.info["duration"] / floor)
        for x, limit in ((traj.omega, v), (traj.alpha, a), (traj.jerk, jerk)):
            assert np.linalg.norm(x, axis=1).max() <= limit * (1 + 1e-12), case
        at = np.asarray(traj.info["waypoint_times"])
        assert quat.rotation_angle(traj.spline.quaternions(at, exact=True), q).max() <= 1e-9, case
        rest = traj.spline.spline.derivatives(np.array([0.0, *(at[timing["stops"]] - at[0]), traj.spline.duration]), 1)[1]
        assert np.abs(rest).max() <= 1e-12 * max(v, 1.0), case
        if timing["stops"]:
            stopped += 1
            assert timing["stops"] == list(range(1, len(q) - 1))
            # on the polygon, to the resolution of the stray's arccos near 1 (2√(2ε) ≈ 4e-8 rad)
            assert polygon_stray(traj.q, q) <= 1e-7, case
    assert stopped >= 10  # the comparison is exercised: short walks under a high jerk limit often stop


def test_stop_and_go_with_a_wrist_keeps_its_joint_limits():
    """With the shipped wrist (joint speed, acceleration and jerk limits), coarse walks whose plan stops at
    every waypoint (stopping being faster than the smooth path under the joint limits) keep every joint and
    tool limit on every sample, follow the polygon itself and rest at each stop, joints included."""
    wrist = trajgen.load_wrist()
    rng = np.random.default_rng(3)
    stopped = 0
    for case in range(5):
        q = coarse_walk(rng, int(rng.integers(3, 6)), 5.0, 40.0)
        traj = trajgen.plan(q, rate=200.0, max_angular_velocity=3.0, max_angular_acceleration=30.0, wrist=wrist)
        for x, limit in ((traj.joint_velocity, wrist.max_joint_velocity),
                         (traj.joint_acceleration, wrist.max_joint_acceleration)):
            assert np.all(np.abs(x) <= np.asarray(limit) * (1 + 1e-12)), case
        assert np.linalg.norm(traj.omega, axis=1).max() <= 3.0 * (1 + 1e-12)
        stops = traj.info["timing"]["stops"]
        if stops:
            stopped += 1
            assert polygon_stray(traj.q, q) <= 1e-7, case
            at = np.asarray(traj.info["waypoint_times"])[stops] - traj.info["start_time"]
            assert np.abs(traj.spline.spline.derivatives(at, 1)[1]).max() <= 1e-12, case
    assert stopped >= 2


def test_two_waypoints_give_the_geodesic():
    """Every sample lies in the plane of the two waypoints (its residual from their span, least squares) and
    between them."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        z = quat.align_signs(coarse_walk(rng, 2, 1.0, 170.0))
        t = np.sort(rng.uniform(0, 10, 2))
        x = spherical_spline(z, t).evaluate(np.linspace(t[0], t[1], 501))
        coef, *_ = np.linalg.lstsq(z.T, x.T, rcond=None)
        assert np.abs(z.T @ coef - x.T).max() <= 1e-14
        assert np.all(coef >= -1e-14)


# --------------------------------------------------------------------------- ends
def test_the_followed_curve_satisfies_the_end_conditions():
    """The ambient curve is at rest at rest ends (p/|p| with zero q̇, q̈ there) and takes given end data
    exactly; the spline's jerk at both end knots is within JERK_TOL of the curve's (the ends are refined
    like the interior), on coarse walks of 3–16 waypoints."""
    for q, t, _ in coarse_cases(np.random.default_rng(5), 30, 3):
        z = quat.align_signs(q)
        curve = ambient_spline(z, t)
        jet = normalised_jet(curve, t[[0, -1]])
        assert np.abs(jet[1]).max() <= 1e-12 and np.abs(jet[2]).max() <= 1e-12 * np.abs(jet[3]).max()
        spline = spherical_spline(z, t)
        ends = spline.derivatives(t[[0, -1]], 3)  # one-sided: the last knot belongs to the last segment
        # the refinement's scale: the larger |q⃛| at the end segment's two ends and middle, at least the
        # median over the waypoints of the larger one-sided |q⃛|
        sides = hermite_spline._knot_jets(curve)[2:]
        floor = np.median(np.maximum(*(np.linalg.norm(j, axis=0) for j in sides)))
        k = spline.knots
        for end, (lo, hi) in enumerate(((k[0], k[1]), (k[-2], k[-1]))):
            local = np.linalg.norm(normalised_jet(curve, np.array([lo, 0.5 * (lo + hi), hi]))[3], axis=1).max()
            error = np.linalg.norm(ends[3][end] - jet[3][end])
            assert error <= JERK_TOL * max(local, floor) * (1 + 1e-9), (error, local, floor)
        assert np.abs(ends[1]).max() <= 1e-12 and np.abs(ends[2]).max() <= 1e-9
    v0 = sphere.project_tangent(z[0], np.array([0.3, -0.1, 0.2, 0.4]))
    curve = ambient_spline(z, t, start=(v0, None))
    np.testing.assert_allclose(curve(t[0], 1), v0, atol=1e-15)
    np.testing.assert_allclose(curve(t[0], 2), -np.dot(v0, v0) * z[0], atol=1e-15)


def test_few_smooth_waypoints_get_no_extra_knots():
    """2–5 waypoints on a smooth path (≤ 30° apart) need no knots beyond the waypoints: the ambient curve is
    a quintic for any count. Over 300 random sets at most one knot is inserted in any (measured: in one, where
    the jerk differs by 5.8 % at a knot), and none in ≥ 98 % of them."""
    def path(t):
        t = np.asarray(t)[:, None]
        return Rotation.from_rotvec(np.hstack([0.9 * np.sin(0.7 * t), 0.7 * np.sin(1.1 * t + 0.3),
                                               0.8 * np.sin(0.5 * t + 2.0)]))

    rng = np.random.default_rng(0)
    inserted = []
    for _ in range(300):
        n = int(rng.integers(2, 6))
        t = rng.uniform(0, 5) + np.concatenate([[0], np.cumsum(rng.uniform(0.1, 0.4, n - 1))])
        inserted.append(spherical_spline(path(t), t).info["inserted_knots"])
    inserted = np.array(inserted)
    assert inserted.max() <= 1 and np.mean(inserted == 0) >= 0.98


# --------------------------------------------------------------------------- a roll–pitch–roll wrist
def test_roll_pitch_roll_wrist_keeps_away_from_its_singularity():
    """300 random taught sets whose waypoints and geodesics keep the middle joint of an x–y–x wrist ≥ 15° from
    its singularity (closed form, walks.proper_euler_middle_distance): the timed path at chord-length and
    uniform times comes no closer to it than RotationSpline's on the same times less 2°, but on one set,
    which comes 2.08° closer in its first piece: there the path rests at the first waypoint and
    RotationSpline does not, and the cubic's resting end piece (what the construction takes there) is itself
    2.08° closer."""
    rng = np.random.default_rng(11)
    closer = []
    while len(closer) < 300:
        n = int(rng.integers(4, 11))
        q = coarse_walk(rng, n, 5.0, 90.0)
        rot = Rotation.from_quat(q, scalar_first=True)
        geodesics = Slerp(np.arange(n), rot)(np.linspace(0, n - 1, 60 * (n - 1) + 1))
        if proper_euler_middle_distance(geodesics).min() < np.radians(15):
            continue
        t = waypoint_times(rng, q, ("chord", "uniform")[len(closer) % 2])
        tt = _sampled(t, 100)
        ours = Rotation.from_quat(spherical_spline(quat.align_signs(q), t).evaluate(tt), scalar_first=True)
        closer.append(proper_euler_middle_distance(RotationSpline(t, rot)(tt)).min()
                      - proper_euler_middle_distance(ours).min())
    closer = np.degrees(closer)
    assert np.median(closer) <= 0.5
    assert np.sum(closer > 2.0) <= 1 and closer.max() <= 2.1, np.sort(closer)[-3:]


# --------------------------------------------------------------------------- the ambient curve's parts
@st.composite
def knot_data(draw, lo=2):
    n = draw(st.integers(lo, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    z = rng.normal(size=(n, 4))
    t = draw(st.floats(0, 100)) + np.concatenate([[0], np.cumsum(rng.uniform(0.04, 1.5, n - 1))])
    return z, t, rng.normal(size=(4, 4))


def _agree(curve, ref, t, orders=5):
    tt = np.linspace(t[0], t[-1], 301)
    for k in range(orders):
        want = ref(tt, k)
        # banded LU on rows scaled per knot: rounding ~1e-16 times the conditioning of uneven steps (≤ 40⁴)
        np.testing.assert_allclose(curve(tt, k), want, rtol=0, atol=1e-8 * np.abs(want).max())


@settings(max_examples=60, deadline=None)
@given(knot_data())
def test_quintic_matches_scipy_interpolating_splines(data):
    """The Hermite-form quintic against ``make_interp_spline(k=5)`` with the same end conditions."""
    z, t, (v0, a0, v1, a1) = data
    n = len(z)
    given_ends = np.zeros(n, dtype=bool)
    given_ends[[0, -1]] = True
    vel, acc = np.zeros_like(z), np.zeros_like(z)
    vel[0], acc[0], vel[-1], acc[-1] = v0, a0, v1, a1
    zero = np.zeros(4)
    cases = [(("given", "given"), ([(1, v0), (2, a0)], [(1, v1), (2, a1)]))]
    if n >= 4:
        cases += [(("natural", "natural"), ([(3, zero), (4, zero)], [(3, zero), (4, zero)])),
                  (("given", "natural"), ([(1, v0), (2, a0)], [(3, zero), (4, zero)]))]
    if n >= 6:
        cases.append((("not-a-knot", "not-a-knot"), None))
    for ends, bc in cases:
        v, a = ac.quintic_knot_derivatives(z, t, given_ends, vel, acc, ends)
        _agree(ac.AmbientCurve(t, z, v, a, np.zeros(n, bool)), make_interp_spline(t, z, k=5, bc_type=bc), t)


@settings(max_examples=100, deadline=None)
@given(st.integers(4, 40), st.sampled_from(["given", "natural", "not-a-knot"]),
       st.sampled_from(["given", "natural", "not-a-knot"]), st.integers(0, 2**32 - 1))
def test_resolve_with_more_given_knots_is_the_whole_solve(n, start, end, seed):
    """A given knot decouples the quintic's system: solving again only the stretches that newly given knots
    cut (QuinticRows.resolve) gives the knot data of a solve of the whole system, to rounding."""
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 4))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    t = np.cumsum(rng.uniform(0.01, 2.0, n))
    vel, acc = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
    before = rng.random(n) < rng.uniform(0.0, 0.5)
    before[[0, -1]] = True
    after = before | (rng.random(n) < 0.3)
    rows = ac.QuinticRows(z, t)
    ends = (start, end)
    whole = rows.solve(after, vel, acc, ends)
    again = rows.resolve(after, vel, acc, ends, before, rows.solve(before, vel, acc, ends))
    for got, want in zip(again, whole, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


@settings(max_examples=60, deadline=None)
@given(knot_data(lo=3))
def test_cubic_matches_scipy_interpolating_splines(data):
    z, t, (v0, _, v1, _) = data
    for ends, bc in (((v0, v1), ([(1, v0)], [(1, v1)])), ((None, None), "natural"), ((v0, None), ([(1, v0)], [(2, np.zeros(4))]))):
        v, a = ac.cubic_knot_derivatives(z, t, *ends)
        ref = make_interp_spline(t, z, k=3, bc_type=bc)
        np.testing.assert_allclose(v, ref(t, 1), rtol=0, atol=1e-9 * np.abs(v).max())
        np.testing.assert_allclose(a, ref(t, 2), rtol=0, atol=1e-9 * np.abs(a).max())
        # the quintic Hermite pieces with the cubic's data are the cubic itself
        _agree(ac.AmbientCurve(t, z, v, a, np.ones(len(z), bool)), ref, t, orders=4)  # p⁗ = 0 both


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 9), st.integers(0, 2**32 - 1))
def test_labels_are_the_optimum_of_every_labelling(count, seed):
    """choose_labels (min-plus prefix scans) against all 2^K labellings."""
    rng = np.random.default_rng(seed)
    cost = rng.exponential(size=(count - 1, 2, 2)) * (rng.random((count - 1, 2, 2)) < 0.7)
    penalty = np.stack([np.zeros(count), rng.uniform(0, 0.3, count)], axis=1)
    penalty[[0, -1], 1] = np.inf

    def total(labels):
        return penalty[np.arange(count), labels].sum() + cost[np.arange(count - 1), labels[:-1], labels[1:]].sum()

    best = min(total(np.array(lab)) for lab in itertools.product((0, 1), repeat=count))
    assert total(ac.choose_labels(cost, penalty)) <= best + 1e-12


@settings(max_examples=60, deadline=None)
@given(knot_data(lo=3))
def test_piece_stray_is_the_distance_from_the_arc(data):
    """piece_stray's chordal distance at its samples against tests/walks.polygon_stray of the same points
    (rotation angle 2d from a one-arc polygon: chordal 2 sin(d/2))."""
    _, t, _ = data
    rng = np.random.default_rng(int(t[-1] * 1e3) % 2**32)
    n = len(t)
    z = np.array([Rotation.random(random_state=rng).as_quat(scalar_first=True)])
    for _ in range(n - 1):
        step = Rotation.from_rotvec(rng.normal(size=3) * 0.4).as_quat(scalar_first=True)
        z = np.vstack([z, quat.multiply(step, z[-1])])
    z = quat.align_signs(z)
    v, a = ac.cubic_knot_derivatives(z, t)
    curve = ac.AmbientCurve(t, z, v, a, np.ones(n, bool))
    h = np.diff(t)[:, None]
    got = ac.piece_stray(z[:-1], z[1:], np.stack([h * v[:-1], h * h * a[:-1]], 1), np.stack([h * v[1:], h * h * a[1:]], 1))
    for i in range(n - 1):
        x = curve(t[i] + ac.STRAY_SAMPLES * h[i])
        d = polygon_stray(x, z[i:i + 2]) / 2.0
        # both lose digits near the arc: arccos r and √(2 − 2r) at r ≈ 1 − d²/2 are good to ≈ ε/d
        assert got[i] == pytest.approx(2.0 * np.sin(d / 2.0), abs=1e-12 + 4 * np.finfo(float).eps / max(d, 1e-12))


@settings(max_examples=80, deadline=None)
@given(st.integers(2, 12), st.floats(0.005, 2.5), st.sampled_from(["even", "bursts"]),
       st.sampled_from(["curve", "random"]), st.integers(0, 2**32 - 1))
def test_radius_floor_is_below_the_curve_everywhere(n, step, timing, knots, seed):
    """AmbientCurve.radius_floor (a bound from the Hermite basis) against |p| sampled
    densely by scipy's PPoly of the same pieces, on fine to half-turn steps, even and burst times, with the
    construction's knot data and with arbitrary ones (large, so that |p| dips far inside the sphere): the
    refinement skips evaluating |p| only where this floor keeps it above MIN_RADIUS."""
    rng = np.random.default_rng(seed)
    z = np.array([Rotation.random(random_state=rng).as_quat(scalar_first=True)])
    for _ in range(n - 1):
        turn = Rotation.from_rotvec(rng.normal(size=3) * step / np.sqrt(3)).as_quat(scalar_first=True)
        z = np.vstack([z, quat.multiply(turn, z[-1])])
    z = quat.align_signs(z)
    dt = rng.uniform(0.05, 1.0, n - 1) * (rng.choice([0.03, 1.0], n - 1) if timing == "bursts" else 1.0)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    if knots == "curve":
        curve = ambient_spline(z, t)
    else:
        v, a = rng.normal(size=(2, n, 4)) * rng.uniform(0.1, 30.0)
        curve = ac.AmbientCurve(t, z, v, a, np.zeros(n, bool))
    floor = curve.radius_floor(np.arange(n - 1))
    tt = np.linspace(t[:-1], t[1:], 257)  # (samples, pieces), ends included
    radius = np.linalg.norm(curve(tt.ravel()), axis=1).reshape(tt.shape)
    # the samples are exact to rounding (|p| ≤ 1 + the data's size), the floor a bound with a cushion
    assert np.all(radius >= floor - 1e-12 * (1 + np.abs(radius)))


def test_basis_bounds_hold_the_hermite_basis_tightly():
    """BASIS_BOUNDS against the quintic Hermite basis built by scipy (BPoly.from_derivatives, independent of
    the module's matrix), less the chord's weights, on a dense grid: each bound holds and is within 15 % of
    the largest value (the grid's derivative term and the cushion)."""
    from scipy.interpolate import BPoly

    s = np.linspace(0.0, 1.0, 100001)
    chord = {0: 1.0 - s, 3: s}
    for j in range(6):
        ends = np.zeros((2, 3))
        ends[j // 3, j % 3] = 1.0
        basis = BPoly.from_derivatives([0.0, 1.0], ends)(s)
        peak = np.abs(basis - chord.get(j, 0.0)).max()
        assert peak <= ac.BASIS_BOUNDS[j] <= 1.15 * peak
