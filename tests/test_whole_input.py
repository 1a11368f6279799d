"""Properties of plans over the whole input space and the whole path, ends included.

Inputs come from random generators (tests/walks.py): coarse taught poses (5-140° steps), fine walks, rough
teleoperation-like walks, micro-steps (1e-6-1e-3 rad), steps just short of a half turn, random quaternion
signs, timed dwells; timed at chord, uniform, irregular and burst times on any clock origin (0, 10⁴ s, a Unix
timestamp, negative), or untimed from limits with dwells; 2 to 10⁴ waypoints.

Tolerances (h = 1 / rate; sup-norms over the whole motion):

* **Waypoints at their times.** The exact recursion starts every segment at its waypoint (x₀ = z_i), and the
  spline's local times are computed from the caller's times exactly as its knots were, so q(t_i) = z_i to
  rounding (a few ε of a unit vector, ×2 for a rotation angle). The fast evaluator the samples use is within
  10⁻¹² of the recursion (trajgen.curves.polynomial), so 2·10⁻¹² more for it.
* **ω from the sampled q.** The central difference of q has error ≤ h²/6 · sup|q⃛| (Taylor with integral
  remainder; q is C² with bounded q⃛, knots included), ω = 2 vec(q̇ ⊗ q*) doubles it; the samples' own
  error (10⁻¹² in q, so 10⁻¹²/h in the difference, and 10⁻⁹ of |q̇| in ω) is added.
* **α from the sampled q.** The second difference has error ≤ h/3 · sup|q⃛| (same remainder, both sides),
  doubled for α = 2 vec(q̈ ⊗ q*) (exact: q̇ ⊗ q̇* is real), plus 4·10⁻¹²/h² and 10⁻⁹ of |q̈|.
* **The jerk from the sampled α.** Away from knots and time-law breakpoints (where the jerk may jump: the
  motion is C², not C³), the central difference of α has error ≤ h²/6 · sup|α⃛|; sup|α⃛| is estimated by
  second divided differences of the sampled jerk over the same stencils, with a factor 3 for that estimate.
* sup|q⃛| is read off the exact third derivative at the samples and half-way between them, doubled for what
  lies between (q⃛ is piecewise smooth with jumps only at knots).
* **C² across knots.** One-sided values at δ = 10⁻⁷ s either side of every knot and breakpoint, from the exact
  recursion: |Δq̈| ≤ 2δ · sup|q⃛| · 2 plus rounding (10⁻¹⁰ of sup|q̈|).
* **Limits** of plans from limits hold on every sample: the planner checks them there (ratios ≤ 1).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, RotationSpline

import trajgen
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat

from walks import (
    burst_times,
    coarse_cases,
    coarse_walk,
    flip_signs,
    half_turn_walk,
    micro_walk,
    polygon_stray,
    random_walk_quats,
    rough_walk,
    waypoint_times,
    with_dwells,
)

RATE = 200.0
EPS = np.finfo(float).eps
#: the fast evaluator against the exact recursion (trajgen.curves.polynomial): positions, derivatives (relative)
FAST_POS, FAST_REL = 1e-12, 1e-9
ORIGINS = (0.0, 1e4, 1.7e9, -50.0)
WALKS = ("coarse", "fine", "rough", "micro", "half_turn")
TIMES = ("chord", "uniform", "irregular", "bursts")
PROPERTY = settings(derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------------------------------------ inputs
def walk(rng, kind, count):
    """Waypoint quaternions (count, 4) of one kind, random signs."""
    if kind == "coarse":
        q = coarse_walk(rng, count)
    elif kind == "fine":
        q = coarse_walk(rng, count, 0.5, 5.0)
    elif kind == "rough":
        q = rough_walk(int(rng.integers(1 << 30)), count)[0]
    elif kind == "micro":
        q = micro_walk(rng, count)
    else:
        q = half_turn_walk(rng, count)
    return flip_signs(rng, q)


def timed_input(seed, kind, times, count, origin, dwells):
    """(quaternions, times on the clock ``origin``) for a timed plan."""
    rng = np.random.default_rng(seed)
    q = walk(rng, kind, count)
    t = burst_times(rng, count) if times == "bursts" else waypoint_times(rng, q, times)
    if dwells:
        q, t = with_dwells(rng, q, t, dwells)
    return q, origin + t


# ------------------------------------------------------------------------------------------------ checks
def along(spline, local=(), per=8):
    """Local times that see every piece of the motion: ``per`` per knot interval and per time-law interval
    (a motion may last less than one control period), the knots, and the given ones."""
    cuts = breakpoints(spline)
    frac = np.linspace(0.0, 1.0, per, endpoint=False)
    inner = (cuts[:-1, None] + np.diff(cuts)[:, None] * frac).ravel()
    return np.concatenate([inner, cuts, np.asarray(local, float)])


def sup_derivatives(spline, local=()):
    """2 × the largest |q|, |q̇|, |q̈|, |q⃛| over :func:`along` and the local times given, half-way between them
    included (the fast evaluator: these are sizes for tolerances; factor 2 for what lies between)."""
    local = np.asarray(local, float)
    t = along(spline, np.concatenate([local, 0.5 * (local[1:] + local[:-1])]) if len(local) else ())
    return [2.0 * np.linalg.norm(d, axis=1).max() for d in spline.evaluator.derivatives(t, 3)]


def breakpoints(spline):
    """Local times where the motion is only C²: knots and, timed from limits, the time laws' breakpoints."""
    inner = spline.spline
    points = [np.asarray(inner.knots, float)]
    if hasattr(inner, "breakpoints"):
        points.append(np.asarray(inner.breakpoints(), float))
    return np.unique(np.concatenate(points))


def assert_time_base(traj, t0, duration, rate=RATE):
    """t_k = t₀ + k / rate exactly as documented, from the first waypoint through the first sample at or
    after the last."""
    k = np.arange(len(traj))
    np.testing.assert_array_equal(traj.t, t0 + k / rate if t0 else k / rate)
    assert traj.t[0] == t0
    last = (len(traj) - 1) / rate
    assert last >= duration - 1e-9 / rate and (len(traj) < 2 or (len(traj) - 2) / rate < duration)


def assert_whole_path(traj, rate=RATE, *, at_rest=True):
    """No NaN; unit q; ω, α and the jerk agree with finite differences of the samples (module docstring);
    at rest at both ends when ``at_rest``."""
    arr = traj.as_array()
    assert np.all(np.isfinite(arr)), "non-finite samples"
    np.testing.assert_allclose(np.linalg.norm(traj.q, axis=1), 1.0, atol=1e-12)
    spline, h = traj.spline, 1.0 / rate
    local = np.arange(len(traj)) / rate
    if at_rest:
        peak = max(np.abs(traj.omega).max(), np.abs(traj.alpha).max(), 1.0)
        for k in (0, -1):
            assert np.abs(traj.omega[k]).max() <= FAST_REL * peak and np.abs(traj.alpha[k]).max() <= FAST_REL * peak
    # past the last knot the orientation holds still: with a moving end the stencils stop at the end
    inside = len(traj) if at_rest else int(np.searchsorted(local, spline.duration, side="right"))
    if inside < 5:
        return
    local = local[:inside]
    q3 = sup_derivatives(spline, local)[3]
    q, omega, alpha, jerk = (x[:inside] for x in (traj.q, traj.omega, traj.alpha, traj.jerk))
    qd_fd = (q[2:] - q[:-2]) / (2 * h)
    qdd_fd = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    w_fd = quat.angular_velocity(q[1:-1], qd_fd)
    a_fd = quat.angular_acceleration(q[1:-1], qdd_fd)
    speed, acc = np.linalg.norm(omega, axis=1).max(), np.linalg.norm(alpha, axis=1).max()
    tol_w = 2 * (h**2 / 6 * q3 + FAST_POS / h) + FAST_REL * speed + 8 * EPS
    tol_a = 2 * (h / 3 * q3 + 4 * FAST_POS / h**2) + FAST_REL * (acc + speed**2) + 8 * EPS
    err_w = np.linalg.norm(w_fd - omega[1:-1], axis=1)
    err_a = np.linalg.norm(a_fd - alpha[1:-1], axis=1)
    assert err_w.max() <= tol_w, f"ω departs from the sampled q by {err_w.max():.3g} (allowed {tol_w:.3g})"
    assert err_a.max() <= tol_a, f"α departs from the sampled q by {err_a.max():.3g} (allowed {tol_a:.3g})"
    # the jerk, on stencils of five samples clear of every knot and breakpoint
    cuts = np.searchsorted(local, breakpoints(spline))
    clear = np.ones(inside, dtype=bool)
    for d in range(-2, 3):
        clear[np.clip(cuts + d, 0, inside - 1)] = False
    clear[:2] = clear[-2:] = False
    k = np.flatnonzero(clear)
    if not len(k):
        return
    j_fd = (alpha[k + 1] - alpha[k - 1]) / (2 * h)
    j3 = np.linalg.norm(jerk[k + 1] - 2 * jerk[k] + jerk[k - 1], axis=1) / h**2
    size = np.linalg.norm(jerk, axis=1).max()
    tol_j = 3 * h**2 / 6 * j3 + 2 * FAST_REL * (acc + speed**2) / h + FAST_REL * size + 8 * EPS
    err_j = np.linalg.norm(j_fd - jerk[k], axis=1)
    bad = int(np.argmax(err_j - tol_j))
    assert err_j[bad] <= tol_j[bad], f"jerk departs from the sampled α by {err_j[bad]:.3g} (allowed {tol_j[bad]:.3g})"


def assert_c2(spline, delta=1e-7):
    """q, q̇, q̈ continuous across every knot and breakpoint (exact recursion, module docstring)."""
    inner = spline.spline
    cuts = breakpoints(spline)
    cuts = cuts[(cuts > inner.knots[0] + delta) & (cuts < inner.knots[-1] - delta)]
    if not len(cuts):
        return
    left, right = inner.derivatives(cuts - delta, 3), inner.derivatives(cuts + delta, 3)
    sizes = sup_derivatives(spline, np.concatenate([cuts - delta, cuts + delta]))
    for order in range(3):
        jump = np.linalg.norm(right[order] - left[order], axis=1).max()
        allowed = 2 * delta * sizes[order + 1] + 1e-10 * max(sizes[order], 1.0)
        assert jump <= allowed, f"derivative {order} jumps by {jump:.3g} at a knot (allowed {allowed:.3g})"


def assert_waypoints_hit(spline, quats, times):
    """q at the waypoint times is the waypoint, through the exact recursion and through the samples' evaluator."""
    for exact, tol in ((True, 16 * EPS), (False, 2 * FAST_POS + 16 * EPS)):
        got = spline.quaternions(np.asarray(times, float), exact=exact)
        err = quat.rotation_angle(got, quats)
        i = int(np.argmax(err))
        assert err[i] <= tol, f"waypoint {i} missed by {err[i]:.3g} rad at t = {times[i]!r} (exact={exact})"


# ------------------------------------------------------------------------------------------------ timed
@settings(PROPERTY, max_examples=200)
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(WALKS), times=st.sampled_from(TIMES),
       count=st.integers(2, 24), origin=st.sampled_from(ORIGINS), dwells=st.integers(0, 2))
def test_timed_plans_hold_on_the_whole_path(seed, kind, times, count, origin, dwells):
    q, t = timed_input(seed, kind, times, count, origin, dwells)
    traj = trajgen.plan(q, t, rate=RATE)
    assert traj.info["waypoint_times"] == t.tolist()
    assert traj.spline.start_time == t[0] and traj.info["start_time"] == t[0]
    assert_time_base(traj, t[0], float(t[-1] - t[0]))
    assert_whole_path(traj)
    assert_waypoints_hit(traj.spline, q, t)
    assert_c2(traj.spline)


@settings(PROPERTY, max_examples=30)
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(WALKS), count=st.integers(2, 12))
def test_given_boundary_rates_are_met_at_the_end_samples(seed, kind, count):
    rng = np.random.default_rng(seed)
    q = walk(rng, kind, count)
    t = 1.7e9 + waypoint_times(rng, q, "chord")
    w0, w1, a0, a1 = rng.normal(size=(4, 3)) * 0.3
    traj = trajgen.plan(q, t, rate=RATE, start_velocity=w0, end_velocity=w1, start_acceleration=a0,
                        end_acceleration=a1)
    ends = traj.spline.evaluate(t[[0, -1]], 1, exact=True), traj.spline.evaluate(t[[0, -1]], 2, exact=True)
    # the end segments' control points are unit vectors stored to ε; a k-th time derivative combines them
    # scaled by 1/h^k (h the end segment's duration), so its rounding is ≈ 64 ε / h^k (as tests' assert_c2)
    knots = traj.spline.spline.knots
    h = np.array([knots[1] - knots[0], knots[-1] - knots[-2]])[:, None]
    scale = 1 + np.abs(traj.omega).max() + np.abs(traj.alpha).max()
    assert np.all(np.abs(ends[0] - [w0, w1]) <= 1e-12 * scale + 64 * EPS / h)
    assert np.all(np.abs(ends[1] - [a0, a1]) <= 1e-12 * scale + 64 * EPS / h**2)
    np.testing.assert_allclose(traj.omega[0], w0, atol=FAST_REL * scale)
    assert_whole_path(traj, at_rest=False)


@pytest.mark.parametrize("kind", ["coarse-10000", "rough-2000"])
def test_thousands_of_timed_waypoints(kind):
    if kind == "coarse-10000":  # the bench's speed case: 1-40° steps at 0.1 s, here on a Unix clock
        q = random_walk_quats(10_000, 3, 1.0, 40.0)[0]
        t = 1.7e9 + 0.1 * np.arange(10_000)
    else:
        q, t = rough_walk(5, 2000)
    traj = trajgen.plan(q, t, rate=50.0)
    assert_time_base(traj, t[0], float(t[-1] - t[0]), rate=50.0)
    assert_whole_path(traj, rate=50.0)
    assert_waypoints_hit(traj.spline, q, t)


# ------------------------------------------------------------------------------------------------ untimed
@settings(PROPERTY, max_examples=25)
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(WALKS), count=st.integers(2, 10),
       jerk=st.booleans(), dwell=st.booleans(), start=st.sampled_from((None, 1.7e9)))
def test_plans_from_limits_hold_on_the_whole_path(seed, kind, count, jerk, dwell, start):
    rng = np.random.default_rng(seed)
    q = walk(rng, kind, count)
    vmax, amax = rng.uniform(0.5, 4.0), rng.uniform(1.0, 20.0)
    jmax = rng.uniform(10.0, 200.0) if jerk else None
    holds = {int(i): float(rng.uniform(0.1, 1.0)) for i in rng.choice(count, size=min(2, count), replace=False)} \
        if dwell else None
    traj = trajgen.plan(q, rate=RATE, max_angular_velocity=vmax, max_angular_acceleration=amax,
                        max_angular_jerk=jmax, dwell=holds, start_time=start)
    t0 = 0.0 if start is None else start
    assert_time_base(traj, t0, traj.spline.duration)
    assert_whole_path(traj)
    # the limits on every sample, ends included
    assert np.linalg.norm(traj.omega, axis=1).max() <= vmax * (1 + 1e-12)
    assert np.linalg.norm(traj.alpha, axis=1).max() <= amax * (1 + 1e-12)
    if jmax is not None:
        assert np.linalg.norm(traj.jerk, axis=1).max() <= jmax * (1 + 1e-12)
    # the waypoints at the times the plan reports (a held one twice: arrival and departure); the reported time
    # comes from inverting the time law by bisection, which leaves u (and so q) off by rounding: 1e-9 rad
    # covers paths of 10³ rad at the law's 2ε·T/τ relative rounding, τ ≥ 0.2 % of T
    index = np.concatenate([[i, i] if i in (holds or {}) else [i] for i in range(count)]).astype(int)
    # and on a clock far from 0 the reported time itself is rounded to its float64 spacing
    got = traj.spline.quaternions(np.asarray(traj.info["waypoint_times"]), exact=True)
    clock = np.spacing(t0) * np.linalg.norm(traj.omega, axis=1).max() if t0 else 0.0
    assert quat.rotation_angle(got, q[index]).max() <= 1e-9 + clock
    assert_c2(traj.spline)


def test_two_hundred_waypoints_from_limits():
    q = random_walk_quats(200, 11, 1.0, 40.0)[0]
    traj = trajgen.plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0)
    assert_whole_path(traj)
    assert np.linalg.norm(traj.omega, axis=1).max() <= 2.0 * (1 + 1e-12)
    assert np.linalg.norm(traj.alpha, axis=1).max() <= 8.0 * (1 + 1e-12)


@pytest.mark.parametrize("timed", [True, False])
def test_exact_half_turns(timed):
    """Steps of exactly 180° (90° on S³, where the sign rule has no shortest direction and keeps the one
    given): a plan through them, on the whole path."""
    rng = np.random.default_rng(21)
    axes = rng.normal(size=(5, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    q = [Rotation.random(random_state=rng).as_quat(scalar_first=True)]
    for axis in axes:
        q.append(quat.multiply(np.concatenate([[0.0], axis]), q[-1]))
    q = np.array(q)
    if timed:
        t = waypoint_times(rng, q, "chord")
        traj = trajgen.plan(q, t, rate=RATE)
        assert_waypoints_hit(traj.spline, q, t)
        assert_c2(traj.spline)
    else:
        traj = trajgen.plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0)
        assert np.linalg.norm(traj.omega, axis=1).max() <= 2.0 * (1 + 1e-12)
    assert_whole_path(traj)


# ------------------------------------------------------------------------------------------------ time base
#: the process's own peak resident memory: VmHWM belongs to its address space, made afresh at exec (getrusage's
#: ru_maxrss keeps the peak of the process image it was forked from, here the whole pytest process)
PEAK_MB = """
def peak_mb():
    try:
        with open("/proc/self/status") as fh:
            return next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) / 1024
    except (OSError, StopIteration):
        import resource
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
"""
BIG_PLAN = PEAK_MB + """
import json, sys, time
import numpy as np
import trajgen
q = np.array({q})
start = time.perf_counter()
traj = trajgen.plan(q, {t0} + np.array([0.0, 1.0, 2.0, 3.0]), rate=1000.0)
elapsed = time.perf_counter() - start
print(json.dumps({{"samples": len(traj), "t0": traj.t[0], "t1": traj.t[-1], "seconds": elapsed,
                   "peak_mb": peak_mb()}}))
"""


@pytest.mark.parametrize("t0", [1e4, 1.7e9])
def test_a_motion_at_a_unix_timestamp_plans_like_one_at_zero(t0):
    """A 3 s motion at 10⁴ s or at a Unix timestamp: 3001 samples on the given clock, in a process whose peak
    memory (interpreter, numpy and scipy included) stays below 400 MB (before: 640 MB at 10⁴ s, MemoryError at
    1.7·10⁹ s). Its time is the bench's to report, not asserted here."""
    q = coarse_walk(np.random.default_rng(2), 4).tolist()
    out = subprocess.run([sys.executable, "-c", BIG_PLAN.format(q=q, t0=repr(t0))], capture_output=True,
                         text=True, check=True, timeout=300)
    res = json.loads(out.stdout)
    assert res["samples"] == 3001 and res["t0"] == t0 and res["t1"] == t0 + 3.0
    assert res["peak_mb"] < 400


@pytest.mark.parametrize("t0", [1e4, 1.7e9, -12.5])
def test_samples_on_an_offset_clock_are_those_at_zero(t0):
    """The samples are taken at the exact local times: q, ω, α, jerk are bit for bit those of the same motion
    at 0, however coarse the float64 clock at t₀ (2.4·10⁻⁷ s at 1.7·10⁹ s)."""
    rng = np.random.default_rng(9)
    q = coarse_walk(rng, 6)
    local = np.round(waypoint_times(rng, q, "irregular") * 1024) / 1024  # exact on each clock: same knots
    at_zero, there = trajgen.plan(q, local, rate=500.0), trajgen.plan(q, t0 + local, rate=500.0)
    for name in ("q", "omega", "alpha", "jerk"):
        np.testing.assert_array_equal(getattr(there, name), getattr(at_zero, name))
    np.testing.assert_array_equal(there.t, t0 + at_zero.t)
    # and through the continuous spline at the caller's times, to the clock's resolution
    probe = t0 + np.linspace(0, local[-1], 7)
    res = np.spacing(abs(t0)) * np.linalg.norm(at_zero.omega, axis=1).max() * 2 + 1e-15
    assert quat.rotation_angle(there.spline.quaternions(probe), at_zero.spline.quaternions(probe - t0)).max() <= res


def test_the_last_sample_is_the_final_state_however_the_clock_rounds_the_end():
    """Times on an offset clock round their span (10⁴ + 0.003 s minus 10⁴ is 0.0030000000006 s), so the last
    sample, the first at or after the end to within 10⁻⁹ of a period, can fall a hair before it: it is still
    the motion's final state, on the last waypoint and at rest (α there ~10⁻⁹ of its peak if taken before)."""
    rng = np.random.default_rng(4)
    for t0 in (1e4, 1e4 + 0.25, 1.7e9, -50.0, 123.456):
        for _ in range(6):
            q = coarse_walk(rng, int(rng.integers(2, 6)), 0.5, 30.0)
            t = t0 + 0.001 * np.arange(len(q)) * int(rng.integers(1, 4))
            traj = trajgen.plan(q, t, rate=1000.0)
            assert quat.rotation_angle(traj.q[-1:], q[-1:])[0] <= 2 * FAST_POS + 16 * EPS
            dense = np.linspace(t[0], t[-1], 2001)  # the peaks of the motion, not of its few samples
            for name, peak in (("omega", traj.spline.angular_velocity(dense)),
                               ("alpha", traj.spline.angular_acceleration(dense))):
                last, peak = np.linalg.norm(getattr(traj, name)[-1]), np.linalg.norm(peak, axis=1).max()
                assert last <= 1e-12 * peak, (t0, name, last / peak)


def test_nanosecond_timestamps_are_refused_before_any_allocation():
    """Times in nanoseconds (a pandas or ROS habit) make a 3 s motion last 3·10⁹ s: 3·10¹² samples at 1 kHz.
    Refused in one line that says why, instead of a MemoryError (or a machine brought to its knees)."""
    q = coarse_walk(np.random.default_rng(6), 4)
    t = 1_700_000_000_000_000_000 + np.array([0, 1, 2, 3]) * 1_000_000_000
    with pytest.raises(InputError, match="check that the times are in seconds"):
        trajgen.plan(q, t, rate=1000.0)


def test_untimed_start_time_and_its_misuse():
    q = coarse_walk(np.random.default_rng(4), 3)
    a = trajgen.plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=4.0)
    b = trajgen.plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=4.0, start_time=1.7e9)
    np.testing.assert_array_equal(b.q, a.q)
    np.testing.assert_array_equal(b.t, 1.7e9 + a.t)
    assert b.info["waypoint_times"] == (1.7e9 + np.asarray(a.info["waypoint_times"])).tolist()
    with pytest.raises(InputError, match="start_time is for untimed"):
        trajgen.plan(q, [0.0, 1.0, 2.0], rate=RATE, start_time=5.0)
    with pytest.raises(InputError, match="start_time must be a finite"):
        trajgen.plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=4.0, start_time=np.nan)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_files_keep_the_time_base(tmp_path, suffix):
    q = coarse_walk(np.random.default_rng(5), 4)
    t = 1.7e9 + waypoint_times(np.random.default_rng(5), q, "chord")
    traj = trajgen.plan(q, t, rate=RATE)
    back = trajgen.Trajectory.load(traj.save(tmp_path / f"t{suffix}"))
    np.testing.assert_array_equal(back.t, traj.t)
    np.testing.assert_array_equal(back.q, traj.q)
    assert back.duration == traj.duration and abs(back.rate - RATE) <= RATE * 1e-6


def test_stream_plan_runs_from_the_first_sample_on_an_offset_clock():
    from drivers.motion import stream_plan, trajectory_joints
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist()
    q = Rotation.from_euler("ZYX", [[0, 0, 0], [20, 10, 5], [40, -10, 10]], degrees=True).as_quat(scalar_first=True)
    plans = [stream_plan(trajgen.plan(q, t0 + np.array([0.0, 1.0, 2.0]), rate=RATE, wrist=wrist).t,
                         *trajectory_joints(trajgen.plan(q, t0 + np.array([0.0, 1.0, 2.0]), rate=RATE, wrist=wrist),
                                            wrist))
             for t0 in (0.0, 1.7e9)]
    assert not plans[1].resampled and plans[1].rate == pytest.approx(RATE, rel=1e-6)
    np.testing.assert_array_equal(plans[1].t, plans[0].t)
    np.testing.assert_array_equal(plans[1].joints, plans[0].joints)
    np.testing.assert_allclose(plans[1].tau, plans[0].tau, atol=np.spacing(1.7e9))


@pytest.mark.parametrize("rate", [1000.0, 8000.0])
def test_a_fast_stream_on_a_unix_clock_is_evenly_spaced(rate):
    """At 8 kHz a period is 125 µs, and a Unix timestamp's rounding (2.4e-7 s) is 0.2 % of it: still the
    trajectory's own samples, streamed one per period, not a refusal as uneven."""
    from drivers.motion import stream_plan

    k = np.arange(4001)
    t = 1.7e9 + k / rate
    joints = np.zeros((len(t), 3))
    plan = stream_plan(t, joints, joints, joints)
    assert not plan.resampled and plan.rate == pytest.approx(rate, rel=1e-9)
    np.testing.assert_allclose(plan.t, k / rate, rtol=0, atol=1e-12)


def test_verify_and_compare_on_an_offset_clock():
    from sim.compare import compare
    from sim.verify import verify
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist()
    q = Rotation.from_euler("ZYX", [[0, 0, 0], [20, 10, 5], [40, -10, 10]], degrees=True).as_quat(scalar_first=True)
    reps = [verify(trajgen.plan(q, t0 + np.array([0.0, 0.5, 1.0]), rate=500.0, wrist=wrist), wrist)
            for t0 in (0.0, 1.7e9)]
    assert reps[1].passed == reps[0].passed
    assert reps[1].peak_orientation_error_deg == pytest.approx(reps[0].peak_orientation_error_deg, rel=1e-6, abs=1e-9)
    result = compare(q, 1.7e9 + np.array([0.0, 0.5, 1.0]), rate=500.0, wrist=wrist)
    for name, traj in result.trajectories.items():
        assert traj.t[0] == 1.7e9, name
        assert traj.t[-1] == pytest.approx(1.7e9 + 1.0, abs=1e-6), name


def test_demo_timed_variant_stays_on_the_plan_clock():
    """The demo's timed variant (the plan's waypoints at their planned times without the hold, stretched until
    it keeps the limits) on a Unix clock: stretched about its first time, so it starts where the plan starts."""
    from trajgen.app.demo import planned_waypoints
    from trajgen.planning.timed_waypoints import stretch_to_limits, without_holds
    from trajgen.robot.wrist import load_wrist
    from trajgen.waypoints.waypoint_file import parse_waypoints

    doc = {"waypoints": [{"euler": e, "seq": "ZYX", "degrees": True, "time": 1.7e9 + t}
                         for e, t in (([0, 0, 0], 0.0), ([-60, 20, 0], 0.6), ([60, -10, 30], 1.0), ([0, 0, 0], 1.5))],
           "limits": {"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0}}
    wp, wrist = parse_waypoints(doc), load_wrist()
    traj = wp.plan(rate=250.0, wrist=wrist)
    points, times, labels = planned_waypoints(wp, np.asarray(traj.info["waypoint_times"]))
    tq, tt, _ = without_holds(points, times, labels)
    stretched, timed = stretch_to_limits(tq, tt, rate=250.0, wrist=wrist, **wp.limits)
    assert stretched[0] == timed.t[0] == traj.t[0] == 1.7e9
    assert "limit_violations" not in timed.info and timed.duration >= traj.duration


def test_cli_plan_writes_the_time_base(tmp_path, capsys):
    from trajgen.app.cli import main

    src = tmp_path / "w.yaml"
    src.write_text("waypoints:\n  - {quat: [1, 0, 0, 0], time: 1700000000.0}\n"
                   "  - {rotvec: [0, 0, 0.5], time: 1700000001.5}\n  - {rotvec: [0.3, 0, 0.5], time: 1700000003}\n")
    out = tmp_path / "t.csv"
    assert main(["plan", str(src), "--rate", "100", "--no-wrist", "-o", str(out)]) == 0
    assert "from t = 1700000000.000000 s" in capsys.readouterr().err
    traj = trajgen.Trajectory.load(out)
    assert traj.t[0] == 1.7e9 and len(traj) == 301 and traj.t[-1] == 1.7e9 + 3.0


# ------------------------------------------------------------------------------------------------ holds
@pytest.mark.parametrize("origin", [0.0, 1.7e9])
@pytest.mark.parametrize("count", [2, 5])
def test_a_constant_attitude_with_times_holds_for_them(origin, count):
    r = Rotation.from_rotvec([0.3, -0.2, 1.1])
    q = np.tile(r.as_quat(scalar_first=True), (count, 1)) * np.where(np.arange(count) % 2, -1.0, 1.0)[:, None]
    t = origin + np.linspace(0.0, 2.0, count)
    traj = trajgen.plan(q, t, rate=RATE)
    assert_time_base(traj, t[0], 2.0)
    assert len(traj) == 401
    assert quat.rotation_angle(traj.q, q[0]).max() == 0.0
    assert not np.any(traj.omega) and not np.any(traj.alpha) and not np.any(traj.jerk)
    assert traj.info["waypoint_times"] == t.tolist()
    at_rest = trajgen.plan(q, t, rate=RATE, start_velocity=[0.0, 0.0, 0.0])
    np.testing.assert_array_equal(at_rest.q, traj.q)
    with pytest.raises(InputError, match="all one attitude, a hold at rest"):
        trajgen.plan(q, t, rate=RATE, end_velocity=[0.0, 0.1, 0.0])


def test_a_constant_attitude_from_limits_is_one_sample_or_its_dwells():
    q = [Rotation.from_rotvec([0.0, 0.4, 0.0])] * 3
    limits = dict(max_angular_velocity=1.0, max_angular_acceleration=2.0)
    still = trajgen.plan(q, rate=RATE, **limits)
    assert len(still) == 1 and still.duration == 0.0 and still.t[0] == 0.0
    assert quat.rotation_angle(still.q[0], q[0].as_quat(scalar_first=True)) == 0.0
    assert still.info["timing"]["duration"] == 0.0 and still.info["peak_angular_velocity"] == 0.0
    held = trajgen.plan(q, rate=RATE, dwell={0: 0.25, 2: 0.5}, start_time=10.0, **limits)
    assert len(held) == 151 and held.t[0] == 10.0 and held.t[-1] == 10.75
    assert held.info["waypoint_times"] == [10.0, 10.25, 10.25, 10.25, 10.75]
    assert not np.any(held.omega)


def test_a_constant_attitude_with_a_wrist_and_through_the_cli(tmp_path):
    from trajgen.app.cli import main
    from trajgen.robot.wrist import load_wrist

    traj = trajgen.plan([[1.0, 0, 0, 0]] * 2, [0.0, 1.0], rate=RATE, wrist=load_wrist())
    assert traj.has_joints and not np.any(traj.joint_velocity)
    src = tmp_path / "hold.yaml"
    src.write_text("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [-1, 0, 0, 0], time: 1}\n")
    assert main(["plan", str(src), "--rate", "100", "-o", str(tmp_path / "h.csv")]) == 0
    assert len(trajgen.Trajectory.load(tmp_path / "h.csv")) == 101


# ------------------------------------------------------------------------------------------------ scipy inputs
def test_lists_and_tuples_of_rotations_are_waypoints():
    rots = Rotation.from_rotvec([[0, 0, 0], [0.4, 0, 0], [0.4, 0.5, 0], [0, 0.5, 0.3]])
    want = trajgen.plan(rots, [0.0, 1.0, 2.0, 3.0], rate=RATE)
    singles = [rots[i] for i in range(4)]
    for given_ in (singles, tuple(singles), [rots[:2], rots[2], rots[3:]], (rots,)):
        got = trajgen.plan(given_, [0.0, 1.0, 2.0, 3.0], rate=RATE)
        np.testing.assert_array_equal(got.q, want.q)
    np.testing.assert_array_equal(trajgen.plan(rots.as_matrix(), [0.0, 1.0, 2.0, 3.0], rate=RATE).q.shape, want.q.shape)
    with pytest.raises(InputError, match="among scipy Rotations"):
        trajgen.plan([rots[0], [1.0, 0, 0, 0]], [0.0, 1.0], rate=RATE)
    with pytest.raises(InputError, match="a single Rotation"):
        trajgen.plan(rots[0], [0.0], rate=RATE)


CONTAINERS = ("array", "list", "xyzw", "matrices", "stacked", "rotation-list", "rotation-tuple", "chunks")


@settings(PROPERTY, max_examples=1000)
@given(seed=st.integers(0, 2**31), count=st.integers(0, 9), container=st.sampled_from(CONTAINERS))
def test_every_container_of_rotations_reads_as_scipys_quaternions(seed, count, container):
    """However the rotations come (arrays, nested lists, scalar-last, matrices, a stacked Rotation, lists and
    tuples of single or stacked ones), they read as scipy's own quaternions, each up to its sign, exactly."""
    rng = np.random.default_rng(seed)
    rots = Rotation.random(count, random_state=rng) if count else Rotation.from_quat(np.empty((0, 4)))
    want = rots.as_quat(scalar_first=True).reshape(-1, 4)
    data, kw = {
        "array": lambda: (want * rng.choice([-1.0, 1.0], (count, 1)), {}),
        "list": lambda: (want.tolist(), {}),
        "xyzw": lambda: (rots.as_quat().reshape(-1, 4), {"scalar_first": False}),
        "matrices": lambda: (rots.as_matrix().reshape(-1, 3, 3), {}),
        "stacked": lambda: (rots, {}),
        "rotation-list": lambda: ([rots[i] for i in range(count)], {}),
        "rotation-tuple": lambda: (tuple(rots[i] for i in range(count)), {}),
        "chunks": lambda: ([rots[i:i + 2] for i in range(0, count, 2)], {}),
    }[container]()
    if container in ("rotation-list", "rotation-tuple", "chunks") and count == 0:
        data = []  # an empty list has no Rotations in it: it is an empty array
    try:
        got = quat.as_quaternions(data, **kw)
    except InputError as exc:  # only the empty inputs have no (N, 4) reading
        assert count == 0 and "\n" not in str(exc)
        return
    assert got.shape == (count, 4)
    sign = np.where(np.einsum("ij,ij->i", got, want) < 0, -1.0, 1.0)[:, None]
    tol = 4 * EPS if container != "matrices" else 1e-15 * 16
    np.testing.assert_allclose(got * sign, want, rtol=0, atol=tol)


BAD_WAYPOINTS = {
    "stack-2x3x4": (np.ones((2, 3, 4)), r"got shape \(2, 3, 4\)"),
    "rotvecs-Nx3": (np.zeros((5, 3)), r"shape \(5, 3\) \(rotation vectors"),
    "five-columns": (np.ones((4, 5)), r"shape \(4, 5\)"),
    "one-d": (np.ones(8), r"shape \(8,\)"),
    "one-quaternion": ([1.0, 0, 0, 0], r"shape \(4,\) \(one quaternion"),
    "one-matrix": (np.eye(3), r"shape \(3, 3\) \(one rotation matrix"),
    "empty": ([], r"shape \(0,\) \(no waypoints"),
    "empty-rows": (np.empty((0, 4)), "need at least two waypoints, got 0"),
    "single-row": ([[1.0, 0, 0, 0]], "need at least two waypoints, got 1"),
    "ragged": ([[1.0, 0, 0, 0], [1.0, 0, 0]], "ragged: waypoint 1 has 3 values, waypoint 0 has 4"),
    "strings": ([["1", "0", "0", "0"], ["1", "0", "0", "0"]], "must be real numbers"),
    "objects": ([[1.0, 0, 0, None], [1.0, 0, 0, 0]], "must be real numbers"),
    "complex": (np.ones((2, 4), complex), "must be real numbers"),
    "scalar": (3.0, r"shape \(\)"),
    "nan": ([[np.nan, 0, 0, 0], [1.0, 0, 0, 0]], "waypoint 0: quaternion has a non-finite value"),
    "inf": ([[1.0, 0, 0, 0], [np.inf, 0, 0, 0]], "waypoint 1: quaternion has a non-finite value"),
    "zero": ([[1.0, 0, 0, 0], [0.0, 0, 0, 0]], "waypoint 1: quaternion is zero"),
    "not-unit": ([[2.0, 0, 0, 0], [1.0, 0, 0, 0]], "waypoint 0: quaternion norm is 2"),
    "bad-matrix": (np.ones((2, 3, 3)), "waypoint 0: not a rotation matrix"),
}


@pytest.mark.parametrize("case", sorted(BAD_WAYPOINTS))
def test_bad_waypoint_shapes_are_one_input_error(case):
    data, message = BAD_WAYPOINTS[case]
    for times in ([0.0, 1.0], None):
        with pytest.raises(InputError, match=message) as err:
            trajgen.plan(data, times, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=1.0)
        assert "\n" not in str(err.value) and isinstance(err.value, ValueError)


BAD_OPTIONS = {
    "times-short": (dict(times=[0.0, 1.0]), r"times has shape \(2,\), expected \(3,\)"),
    "times-2d": (dict(times=[[0.0, 1.0, 2.0]]), r"times has shape \(1, 3\)"),
    "times-ragged": (dict(times=[0.0, [1.0, 2.0], 3.0]), "times must be 3 numbers"),
    "times-strings": (dict(times=["0", "1", "2"]), "times must be 3 numbers"),
    "times-nan": (dict(times=[0.0, np.nan, 2.0]), "time of waypoint 1 is nan"),
    "times-dates": (dict(times=np.array(["2026-12-19T20:00:00", "2026-12-19T20:00:01", "2026-12-19T20:00:02"],
                                        dtype="datetime64[s]")), "got dates; convert them to seconds"),
    "times-equal": (dict(times=[0.0, 1.0, 1.0]), "times must increase strictly: waypoint 2"),
    "rate-string": (dict(times=[0.0, 1.0, 2.0], rate="fast"), "rate must be a positive number"),
    "rate-bool": (dict(times=[0.0, 1.0, 2.0], rate=True), "rate must be a positive number"),
    "limit-string": (dict(max_angular_velocity="1", max_angular_acceleration=2.0), "max_angular_velocity must"),
    "limit-inf": (dict(max_angular_velocity=1.0, max_angular_acceleration=np.inf), "max_angular_acceleration must"),
    "jerk-zero": (dict(max_angular_velocity=1.0, max_angular_acceleration=1.0, max_angular_jerk=0), "max_angular_jerk"),
    "dwell-index": (dict(max_angular_velocity=1.0, max_angular_acceleration=1.0, dwell={7: 1.0}), "dwell names"),
    "boundary-shape": (dict(times=[0.0, 1.0, 2.0], start_velocity=[1.0, 0.0]), "boundary angular velocity"),
}


@pytest.mark.parametrize("case", sorted(BAD_OPTIONS))
def test_bad_times_rates_and_limits_are_one_input_error(case):
    options, message = BAD_OPTIONS[case]
    options = {"rate": RATE, **options}
    q = Rotation.from_rotvec([[0, 0, 0], [0.4, 0, 0], [0.4, 0.5, 0]])
    with pytest.raises(InputError, match=message) as err:
        trajgen.plan(q, options.pop("times", None), **options)
    assert "\n" not in str(err.value)


@PROPERTY
@given(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 3), st.none(),
                          st.text(max_size=2), st.lists(st.floats(-2, 2), max_size=5)), max_size=14),
       st.sampled_from([None, (2,), (-1, 4), (-1, 3), (-1, 2, 2)]))
def test_fuzzed_waypoints_plan_or_raise_one_input_error(values, shape):
    """Arbitrary nested values as waypoints: a plan with finite samples, or an InputError; never another error."""
    data = values
    if shape is not None:
        try:
            data = np.asarray(values, dtype=float)
            data = data.reshape(shape) if data.size % int(np.prod([s for s in shape if s > 0])) == 0 else data
        except (TypeError, ValueError):
            data = values
    try:
        traj = trajgen.plan(data, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0, normalize=True)
    except InputError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert np.all(np.isfinite(traj.as_array()))


# ------------------------------------------------------------------------------------------------ continuity
def ulp_nudge(q, rng):
    """q with every component moved by one ulp up or down at random (normalised again by the planner)."""
    return np.where(rng.random(q.shape) < 0.5, np.nextafter(q, np.inf), np.nextafter(q, -np.inf))


@pytest.mark.parametrize("seed", range(6))
def test_timed_paths_move_by_rounding_under_an_ulp(seed):
    """Timed: the duration is the times' span exactly, and a one-ulp change of the waypoints moves the path by
    rounding, not by a different construction: at most 10⁻⁹ rad anywhere (the refinement's choices may flip at
    such a change, but both choices follow the same C⁴ curve to far better than that on these walks)."""
    rng = np.random.default_rng(seed)
    q = walk(rng, WALKS[seed % len(WALKS)], 8)
    t = waypoint_times(rng, q, "chord")
    a, b = trajgen.plan(q, t, rate=RATE), trajgen.plan(ulp_nudge(q, rng), t, rate=RATE, normalize=True)
    assert a.duration == b.duration == (len(a) - 1) / RATE
    assert quat.rotation_angle(a.q, b.q).max() <= 1e-9


# ------------------------------------------------------------------------------------------------ issue-17 floors
def rotation_spline_samples(q, t, rate=RATE):
    s = RotationSpline(t, Rotation.from_quat(q, scalar_first=True))
    ts = np.minimum(t[0] + np.arange(int(np.ceil((t[-1] - t[0]) * rate)) + 1) / rate, t[-1])
    return s(ts).as_quat(scalar_first=True), np.linalg.norm(s(ts, 1), axis=1).max()


def test_coarse_paths_stay_with_their_waypoints_like_rotation_spline():
    """40 taught-pose walks (4-16 waypoints, 5-140° steps) at chord and uniform times: the whole path's stray
    from the waypoints' geodesic polygon against RotationSpline's at the same times, and no loop (peak |ω|)."""
    ratios, worst = [], []
    for q, t, _ in coarse_cases(np.random.default_rng(1000), 40):
        ours = trajgen.plan(q, t, rate=RATE)
        ref, ref_speed = rotation_spline_samples(q, t)
        mine, theirs = polygon_stray(ours.q, q), polygon_stray(ref, q)
        ratios.append(mine / max(theirs, 1e-12))
        worst.append(mine <= max(1.5 * theirs, theirs + np.radians(3.0)))
        assert np.linalg.norm(ours.omega, axis=1).max() <= 2.0 * ref_speed
    assert np.median(ratios) <= 1.1
    assert all(worst)


@pytest.mark.parametrize("count", [4, 5])
def test_few_smooth_waypoints_get_no_extra_knots(count):
    t = np.linspace(0.0, 2.0, count)
    q = Rotation.from_rotvec(np.column_stack([0.3 * t, 0.2 * np.sin(t), 0.1 * t**2])).as_quat(scalar_first=True)
    spline = trajgen.plan_spline(q, t)
    assert spline.info["spline_info"]["inserted_knots"] == 0


def test_alpha_steps_at_most_a_tenth_of_its_limit_per_sample():
    for seed in range(4):
        rng = np.random.default_rng(300 + seed)
        q = coarse_walk(rng, 5)
        traj = trajgen.plan(q, rate=500.0, max_angular_velocity=2.0, max_angular_acceleration=10.0)
        step = np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max()
        assert step <= 0.1 * 10.0, f"seed {seed}: α steps by {step:.3g} rad/s² between samples"


def double_s_duration(angle, v, a, j):
    """Rest-to-rest time-optimal duration under |ω| ≤ v, |α| ≤ a, |dα/dt| ≤ j along one axis (closed form,
    written here from the seven-segment profile independently of trajgen.planning.double_s)."""
    ta = v / a + a / j if v * j >= a * a else 2.0 * np.sqrt(v / j)  # time to reach v from rest
    if angle >= v * ta:
        return angle / v + ta  # cruise: each ramp covers v·ta/2
    tj = a / j
    ta = 0.5 * (tj + np.sqrt(tj * tj + 4.0 * angle / a))  # a reached, no cruise: angle = a (ta − tj) ta
    if ta >= 2.0 * tj:
        return 2.0 * ta
    return 4.0 * (angle / (2.0 * j)) ** (1.0 / 3.0)  # neither: angle = 2 j tj³


def single_moves(n=12):
    rng = np.random.default_rng(77)
    for _ in range(n):
        angle = np.radians(rng.uniform(2.0, 170.0))
        v, a, j = rng.uniform(0.5, 4.0), rng.uniform(1.0, 20.0), rng.uniform(10.0, 400.0)
        start = Rotation.random(random_state=rng)
        axis = rng.normal(size=3)
        end = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)) * start
        yield Rotation.concatenate([start, end]), angle, (v, a, j), rng


def test_independent_double_s_formula_matches_trajgens():
    from trajgen.planning.double_s import double_s

    for _, angle, (v, a, j), _ in single_moves(200):
        assert double_s_duration(angle, v, a, j) == pytest.approx(double_s(angle, v, a, j).duration, rel=1e-12)


def test_single_jerk_limited_moves_within_one_percent_of_double_s():
    for rots, angle, (v, a, j), _ in single_moves():
        traj = trajgen.plan_spline(rots, rate=500.0, max_angular_velocity=v, max_angular_acceleration=a,
                                   max_angular_jerk=j)
        assert traj.duration <= 1.01 * double_s_duration(angle, v, a, j)


def test_the_same_move_from_twenty_start_frames_within_half_a_percent():
    rng = np.random.default_rng(5)
    move = Rotation.from_rotvec([0.0, 0.0, np.radians(11.0)])
    durations = []
    for _ in range(20):
        start = Rotation.random(random_state=rng)
        durations.append(trajgen.plan_spline(Rotation.concatenate([start, move * start]), rate=500.0,
                                             max_angular_velocity=1.0, max_angular_acceleration=4.0,
                                             max_angular_jerk=30.0).duration)
    assert max(durations) <= 1.005 * min(durations)


def test_durations_are_continuous_in_the_input():
    for seed in range(6):
        rng = np.random.default_rng(40 + seed)
        q = coarse_walk(rng, 4)
        limits = dict(max_angular_velocity=1.5, max_angular_acceleration=6.0, max_angular_jerk=50.0)
        a = trajgen.plan_spline(q, rate=500.0, **limits).duration
        b = trajgen.plan_spline(ulp_nudge(q, rng), rate=500.0, normalize=True, **limits).duration
        assert abs(b - a) <= 1e-3 * a, f"seed {seed}: {a:.6f} s became {b:.6f} s"


def test_untimed_coarse_plans_no_slower_than_stop_and_go():
    from trajgen.planning.double_s import trapezoid_duration

    for seed in range(6):
        rng = np.random.default_rng(500 + seed)
        q = coarse_walk(rng, int(rng.integers(4, 9)))
        steps = quat.rotation_angle(q[:-1], q[1:])
        stop_and_go = sum(trapezoid_duration(s, 2.0, 8.0) for s in steps)
        spline = trajgen.plan_spline(q, rate=500.0, max_angular_velocity=2.0, max_angular_acceleration=8.0)
        assert spline.duration <= stop_and_go, f"seed {seed}: {spline.duration:.3f} s > {stop_and_go:.3f} s"
