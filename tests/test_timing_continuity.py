"""Timing from limits is a function of the path: the same under a change of frame, continuous to the last
bit of the input, and without a jerk limit α steps at the control rate by at most a tenth of its limit.

A change of frame q ↦ R ⊗ q ⊗ S (R, S unit quaternions) is an isometry of S³ that carries the waypoints, the
spline through them and |ω|, |α|, |jerk| along unchanged, so the optimal duration is the same: any spread is
the method's, not the problem's. All inputs are random (walks and moves drawn here), none chosen.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.planning.planner import plan, plan_spline
from trajgen.planning.timing import ALPHA_STEP

from jerk_optimum import optimal_duration
from walks import coarse_walk, one_ulp, random_walk_quats, reframed


def random_limits(rng, jerk=True):
    v, a = 10 ** rng.uniform(-0.5, 0.7), 10 ** rng.uniform(0.0, 1.5)
    return {"max_angular_velocity": v, "max_angular_acceleration": a,
            "max_angular_jerk": 10 ** rng.uniform(0.5, 3.0) if jerk else None}


def duration(q, limits, rate=500.0):
    return plan_spline(q, None, rate=rate, **limits).duration


# --------------------------------------------------------------------------- start frames
def test_single_moves_take_the_same_time_from_any_start_frame():
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(10):
        q = random_walk_quats(2, seed=int(rng.integers(1 << 30)), lo_deg=0.5, hi_deg=179)[0]
        limits = random_limits(rng, jerk=bool(rng.integers(2)))
        d = [duration(reframed(q, rng), limits) for _ in range(20)]
        worst = max(worst, max(d) / min(d) - 1)
    assert worst <= 1e-9  # closed form: rounding only (the bound promised is 0.5 %)


@pytest.mark.parametrize("seed", [0, 1])
def test_walks_take_the_same_time_from_any_start_frame(seed):
    rng = np.random.default_rng(20 + seed)
    q = coarse_walk(rng, int(rng.integers(3, 5)), lo_deg=5, hi_deg=60)
    limits = random_limits(rng, jerk=seed == 0)
    d = [duration(reframed(q, rng), limits, rate=200.0) for _ in range(8)]
    assert max(d) / min(d) - 1 <= 1e-6  # rounding only (the bound promised is 0.5 %)


# --------------------------------------------------------------------------- one ulp
@pytest.mark.parametrize("seed", range(3))
def test_one_ulp_moves_no_duration_by_more_than_a_thousandth(seed):
    rng = np.random.default_rng(40 + seed)
    bad = []
    for case in range(3):
        q = coarse_walk(rng, int(rng.integers(2, 6)), lo_deg=3, hi_deg=90)
        limits = random_limits(rng, jerk=bool(case % 2))
        d0, d1 = duration(q, limits, rate=200.0), duration(one_ulp(q, rng), limits, rate=200.0)
        if abs(d1 / d0 - 1) > 1e-3:
            bad.append((case, len(q), limits, d0, d1))
    assert not bad, bad


# --------------------------------------------------------------------------- along a geodesic
def test_steps_along_one_geodesic_are_within_one_percent_of_the_optimum():
    """2–8 waypoint steps on one great circle, random limits: the averaged law of the general path against
    the independent optimum of the total angle (no path through the same angle is faster)."""
    rng = np.random.default_rng(60)
    bad = []
    for case in range(8):
        phi, steps = np.radians(rng.uniform(2, 175)), int(rng.integers(2, 9))
        axis = rng.normal(size=3)
        start = Rotation.random(random_state=rng)
        q = (Rotation.from_rotvec(np.outer(np.linspace(0, phi, steps + 1), axis / np.linalg.norm(axis)))
             * start).as_quat(scalar_first=True)
        limits = random_limits(rng)
        ratio = duration(q, limits) / optimal_duration(phi, *limits.values())
        if not 1 - 1e-9 <= ratio <= 1.01:
            bad.append((case, np.degrees(phi), steps, limits, ratio))
    assert not bad, bad


# --------------------------------------------------------------------------- α at the control rate
@pytest.mark.parametrize("seed", range(3))
def test_without_a_jerk_limit_alpha_steps_by_at_most_a_tenth_of_its_limit(seed):
    """Between any two consecutive samples, ends included, |Δα| ≤ ALPHA_STEP · α_max: random walks and
    single moves at random rates, and every limit held on the samples."""
    rng = np.random.default_rng(80 + seed)
    assert ALPHA_STEP == 0.1
    bad = []
    for case in range(4):
        q = coarse_walk(rng, 2 if case == 0 else int(rng.integers(3, 8)), lo_deg=5, hi_deg=90)
        limits = random_limits(rng, jerk=False)
        rate = float(10 ** rng.uniform(1.7, 3.0))
        traj = plan(q, None, rate=rate, **limits)
        a_max, w_max = limits["max_angular_acceleration"], limits["max_angular_velocity"]
        step = np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() / a_max
        peak = max(np.linalg.norm(traj.omega, axis=1).max() / w_max, np.linalg.norm(traj.alpha, axis=1).max() / a_max)
        rest = max(np.abs(traj.omega[[0, -1]]).max(), np.abs(traj.alpha[[0, -1]]).max())
        if step > ALPHA_STEP or peak > 1 + 1e-12 or rest > 1e-12:
            bad.append((case, len(q), rate, step, peak, rest))
    assert not bad, bad


def test_without_a_joint_jerk_limit_joint_accelerations_step_by_at_most_a_tenth():
    """The shipped wrist without its joint-jerk limit: each joint's acceleration steps by at most
    ALPHA_STEP of its limit between consecutive samples, as the tool's α does."""
    import dataclasses

    from trajgen.robot.wrist import load_wrist

    wrist = dataclasses.replace(load_wrist(), max_joint_jerk=None)
    rng = np.random.default_rng(90)
    rv = np.cumsum(rng.uniform(-0.35, 0.35, size=(5, 3)), axis=0)  # near home, where the wrist reaches
    q = Rotation.from_rotvec(np.vstack([np.zeros(3), rv])).as_quat(scalar_first=True)
    traj = plan(q, None, rate=250, max_angular_velocity=3.0, max_angular_acceleration=30.0, wrist=wrist)
    step = np.abs(np.diff(traj.joint_acceleration, axis=0)).max(axis=0) / wrist.max_joint_acceleration
    assert step.max() <= ALPHA_STEP
    assert np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() <= ALPHA_STEP * 30.0
