"""The online generator against independent computations: the limits on finite differences of the sampled
orientations (scipy's rotation vectors), the reported rates against those differences, the double-S optimum
from its closed form, the target reached and at rest, targets re-set every cycle, q / −q and the short way."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen import OnlineGenerator
from trajgen.errors import InputError, UnreachableError

from walks import geodesic_moves

REL = 1e-9          # limits hold to rounding (the generator's slack is 1e-11 relative)


def _random_limits(rng):
    """Limits and rate such that every state with |ω| ≤ 0.8 v, |α| ≤ 0.8 a can be kept within them (braking
    at full jerk from 0.8 a adds 0.32 a²/j + 0.4 a h to |ω|, which must fit in the remaining 0.2 v)."""
    while True:
        v, a, j = rng.uniform(0.5, 6.0), rng.uniform(2.0, 40.0), rng.uniform(20.0, 2000.0)
        rate = float(rng.choice([100.0, 200.0, 250.0, 500.0]))
        if 0.8 * v + 0.32 * a * a / j + 0.4 * a / rate <= v:
            return v, a, j, rate


def _run(gen, limit=20000):
    out = []
    while not gen.reached:
        out.append(gen.step())
        assert len(out) < limit, "target not reached"
    return out


def _finite_differences(q, h):
    """Cycle-mean ω from consecutive orientations (world frame: q_{k+1} q_k⁻¹), then α and jerk by differences."""
    r = Rotation.from_quat(np.asarray(q), scalar_first=True)
    w = (r[1:] * r[:-1].inv()).as_rotvec() / h
    a = np.diff(w, axis=0) / h
    return w, a, np.diff(a, axis=0) / h


def _check_samples(samples, q0, w0, a0, v, a, j, h):
    q = np.array([q0] + [s.q for s in samples])
    w = np.array([w0] + [s.omega for s in samples])
    al = np.array([a0] + [s.alpha for s in samples])
    jk = np.array([s.jerk for s in samples])
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(w)) and np.all(np.isfinite(al))
    # as reported
    assert np.linalg.norm(w, axis=1).max() <= v * (1 + REL)
    assert np.linalg.norm(al, axis=1).max() <= a * (1 + REL)
    assert np.linalg.norm(jk, axis=1).max() <= j * (1 + REL)
    # by finite differences of the sampled orientations: the cycle means of ω and their differences are
    # convex combinations of the true rates, up to the Magnus commutator term h²|ω||α|/12 and its changes
    wf, af, jf = _finite_differences(q, h)
    comm = h * h * v * a / 12
    assert np.linalg.norm(wf, axis=1).max() <= v * (1 + REL) + comm
    assert np.linalg.norm(af, axis=1).max() <= a * (1 + REL) + h * (a * a + v * j) / 6
    assert np.linalg.norm(jf, axis=1).max() <= j * (1 + REL) + h * v * j / 3 + (a * a + v * j) / 6
    # the reported rates are those of the sampled q: the cycle mean of ω is the end-corrected trapezoid
    # of the reported ω and α (exact for a constant jerk; a jerk switching inside the cycle adds ≤ h²·2j/12)
    mean = 0.5 * (w[1:] + w[:-1]) - h / 12 * (al[1:] - al[:-1])
    assert np.abs(wf - mean).max() <= h * h * 2 * j / 12 + comm + 1e-9


def test_300_random_states_to_random_targets_hold_the_limits_and_land_at_rest():
    rng = np.random.default_rng(20)
    for _ in range(300):
        v, a, j, rate = _random_limits(rng)
        h = 1.0 / rate
        w0 = rng.normal(size=3)
        w0 *= rng.uniform(0, 0.8) * v / np.linalg.norm(w0)
        a0 = rng.normal(size=3)
        a0 *= rng.uniform(0, 0.8) * a / np.linalg.norm(a0)
        q0, qt = Rotation.random(2, random_state=rng).as_quat(scalar_first=True)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0, w0, a0)
        gen.set_target(qt)
        samples = _run(gen)
        _check_samples(samples, q0, w0, a0, v, a, j, h)
        last = samples[-1]
        err = Rotation.from_quat(last.q, scalar_first=True) * Rotation.from_quat(qt, scalar_first=True).inv()
        assert err.magnitude() <= 1e-8
        assert np.linalg.norm(last.omega) <= 1e-8 and np.linalg.norm(last.alpha) <= 1e-8
        after = gen.step()                         # and it stays there
        assert after.q == last.q and after.omega == (0.0, 0.0, 0.0)


def _double_s_duration(phi, v, a, j):
    """Biagiotti & Melchiorri (2008) eq. 3.31–3.33: rest-to-rest time-optimal duration, written out here
    independently of trajgen.planning.double_s."""
    if v * j >= a * a:
        tj, ta = a / j, a / j + v / a
    else:
        tj = math.sqrt(v / j)
        ta = 2 * tj
    if phi >= v * ta:                               # the speed limit is reached: T = Φ/v + T_a
        return phi / v + ta
    if phi >= 2 * a ** 3 / j ** 2:                  # acceleration limit reached, no cruise
        tj = a / j
        ta = tj / 2 + math.sqrt((tj / 2) ** 2 + phi / a)
        return 2 * ta
    return 4 * (phi / (2 * j)) ** (1 / 3)           # pure jerk: T = 4 ∛(Φ / 2j)


def test_40_rest_to_rest_geodesic_moves_are_within_one_percent_of_the_double_s_optimum():
    rng = np.random.default_rng(7)
    for _ in range(40):
        rate = float(rng.choice([250.0, 500.0, 1000.0]))
        v, a = rng.uniform(0.5, 6.0), rng.uniform(2.0, 40.0)
        j = rng.uniform(20.0, a * rate)      # the jerk limit matters: ramping to a takes at least a period
        phi = rng.uniform(0.01, math.pi - 0.01)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q0 = Rotation.random(random_state=rng)
        qt = Rotation.from_rotvec(phi * axis) * q0
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0.as_quat(scalar_first=True))
        gen.set_target(qt.as_quat(scalar_first=True))
        samples = _run(gen)
        duration = len(samples) / rate
        assert duration <= 1.01 * _double_s_duration(phi, v, a, j) + 1.0 / rate
        # along the geodesic: every sample on the great circle, ω along the axis
        w = np.array([s.omega for s in samples])
        assert np.abs(np.cross(w, axis)).max() <= 1e-9 * v


def test_2000_geodesic_moves_over_the_whole_space_are_within_one_percent_of_the_optimum():
    """Angles from 1e-4 rad to 179°, limits and rates log-uniform over wide ranges (jerk phases from many
    periods down to a small part of one), against the optimum derived independently in jerk_optimum
    (walks.geodesic_moves). Moves of up to 60 periods here, to keep the suite fast; the bench runs 10⁴
    without that bound."""
    moves = geodesic_moves(np.random.default_rng(2026), max_periods=60)
    for _ in range(2000):
        rate, v, a, j, axis, q0, q1, optimum = next(moves)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0.as_quat(scalar_first=True))
        gen.set_target(q1.as_quat(scalar_first=True))
        samples = _run(gen, limit=200)
        assert len(samples) / rate <= 1.01 * optimum + 1.0 / rate
        w = np.array([s.omega for s in samples])
        assert np.linalg.norm(w, axis=1).max() <= v * (1 + REL)
        assert np.abs(np.cross(w, axis)).max() <= 1e-9 * v


def test_the_double_s_formula_in_this_test_agrees_with_the_planner_s():
    from trajgen.planning.double_s import double_s_duration

    rng = np.random.default_rng(1)
    for _ in range(200):
        phi, v, a, j = rng.uniform(1e-3, 4), rng.uniform(0.5, 6), rng.uniform(2, 40), rng.uniform(20, 2000)
        assert _double_s_duration(phi, v, a, j) == pytest.approx(double_s_duration(phi, v, a, j), rel=1e-12)


def test_target_reset_every_cycle_along_a_moving_path_with_jumps():
    rng = np.random.default_rng(3)
    v, a, j, rate = 2.0, 12.0, 150.0, 250.0
    h = 1 / rate
    gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
    q0 = Rotation.identity().as_quat(scalar_first=True)
    gen.reset(q0)
    samples = []
    jumps = set(rng.integers(50, 1400, 6).tolist())
    offset = Rotation.identity()
    for k in range(1500):
        t = k * h
        if k in jumps:
            offset = Rotation.from_rotvec(rng.normal(size=3) * 0.6) * offset
        target = Rotation.from_rotvec([0.8 * math.sin(1.3 * t), 0.5 * math.sin(0.7 * t), 0.3 * t]) * offset
        tq = target.as_quat(scalar_first=True)
        gen.set_target(tq if k % 2 else -tq)                 # q and −q alike
        samples.append(gen.step())
    _check_samples(samples, q0, (0, 0, 0), (0, 0, 0), v, a, j, h)
    samples += _run(gen)                                     # the last target is reached
    err = Rotation.from_quat(samples[-1].q, scalar_first=True) * target.inv()
    assert err.magnitude() <= 1e-8


def test_the_short_way_and_never_a_turn_more():
    rng = np.random.default_rng(11)
    for _ in range(30):
        q0 = Rotation.random(random_state=rng)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        phi = rng.uniform(math.pi / 2, math.pi - 1e-3)          # the long way round would be 2π − φ
        qt = (Rotation.from_rotvec(phi * axis) * q0).as_quat(scalar_first=True)
        gen = OnlineGenerator(200, max_angular_velocity=3, max_angular_acceleration=10, max_angular_jerk=100)
        gen.reset(q0.as_quat(scalar_first=True))
        gen.set_target(-qt if rng.random() < 0.5 else qt)
        samples = _run(gen)
        w = np.array([s.omega for s in samples])
        travelled = np.sum(np.linalg.norm(w, axis=1)) / 200
        assert travelled == pytest.approx(phi, rel=0.02)
        assert np.all(w @ axis >= -1e-3 * 3)                    # forwards (but for the landing's last touch)


def test_q_and_minus_q_give_the_same_motion():
    gens = [OnlineGenerator(500, max_angular_velocity=2, max_angular_acceleration=8, max_angular_jerk=80)
            for _ in range(2)]
    qt = Rotation.from_rotvec([0.3, -1.1, 0.4]).as_quat(scalar_first=True)
    for g, sign in zip(gens, (1, -1), strict=True):
        g.reset((0.0, 0.0, 0.0, 1.0))                          # a half-turn about z, as (w, x, y, z)
        g.set_target(sign * qt)
    for _ in range(400):
        s1, s2 = gens[0].step(), gens[1].step()
        assert s1.q == s2.q and s1.jerk == s2.jerk


def test_inputs_are_refused_with_one_clear_line():
    gen = OnlineGenerator(100, max_angular_velocity=1, max_angular_acceleration=5, max_angular_jerk=50)
    for bad in ([1, 0, 0], [2, 0, 0, 0], [float("nan"), 0, 0, 1], "abcd"):
        with pytest.raises(InputError):
            gen.set_target(bad)
    with pytest.raises(InputError, match="exceeds max_angular_velocity"):
        gen.set_target([1, 0, 0, 0], omega=[2, 0, 0])
    with pytest.raises(InputError, match="cannot be kept"):         # too fast to brake within |ω| ≤ 1
        gen.reset([1, 0, 0, 0], omega=[0.99, 0, 0], alpha=[4.9, 0, 0])
    for bad in (0, -1, float("inf"), "x"):
        with pytest.raises(InputError):
            OnlineGenerator(bad, max_angular_velocity=1, max_angular_acceleration=5, max_angular_jerk=50)
    before = gen.target
    with pytest.raises(InputError):
        gen.set_target([0, 0, 0, 0])
    assert gen.target == before                                      # a refused target changes nothing


def test_a_moving_target_is_caught_and_followed_at_its_rate():
    gen = OnlineGenerator(250, max_angular_velocity=2, max_angular_acceleration=10, max_angular_jerk=100)
    gen.reset((1.0, 0.0, 0.0, 0.0))
    rate_t = np.array([0.0, 0.0, 0.5])
    gen.set_target(Rotation.from_rotvec([0.4, 0, 0]).as_quat(scalar_first=True), omega=rate_t)
    samples = _run(gen)
    last = samples[-1]
    assert np.allclose(last.omega, rate_t, atol=1e-8)
    err = Rotation.from_quat(last.q, scalar_first=True) * Rotation.from_quat(gen.target, scalar_first=True).inv()
    assert err.magnitude() <= 1e-8
    s = gen.step()                                                    # and moves on with it
    assert np.allclose(s.omega, rate_t, atol=1e-8)


def test_with_a_wrist_targets_out_of_reach_are_refused_and_samples_carry_the_joints():
    from trajgen import load_wrist
    from trajgen.errors import UnreachableError
    from trajgen.robot.kinematics import forward_kinematics, jacobian

    wrist = load_wrist()
    gen = OnlineGenerator(200, max_angular_velocity=1.5, max_angular_acceleration=8, max_angular_jerk=80, wrist=wrist)
    home = forward_kinematics(wrist, [[0.1, 0.2, -0.1]])[0]
    gen.reset(home, joints=[0.1, 0.2, -0.1])
    singular = Rotation.from_euler("ZYX", [0.2, math.pi / 2, 0.1]).as_quat(scalar_first=True)
    with pytest.raises(UnreachableError, match="singularity"):
        gen.set_target(singular)
    assert gen.target == tuple(home)                                 # the previous target is kept
    goal = forward_kinematics(wrist, [[0.6, -0.4, 0.8]])[0]
    gen.set_target(goal)
    samples = _run(gen)
    joints = np.array([s.joints for s in samples])
    assert np.allclose(forward_kinematics(wrist, joints) * np.sign(forward_kinematics(wrist, joints)[:, :1]),
                       np.array([s.q for s in samples]) * np.sign(np.array([s.q for s in samples])[:, :1]),
                       atol=1e-9)
    J = jacobian(wrist, joints)                                      # ω = J q̇ (MuJoCo-free closed form)
    assert np.allclose(np.einsum("nij,nj->ni", J, np.array([s.joint_velocity for s in samples])),
                       np.array([s.omega for s in samples]), atol=1e-9)
    assert np.allclose(joints[-1], [0.6, -0.4, 0.8], atol=1e-7)


def test_with_a_wrist_a_moving_target_is_held_short_of_the_singularity_margin():
    """A target given a rate that carries it towards the singularity (about the middle joint's axis, tilted at
    random) is held where it is before the output, following, could not stop outside the margin: on random
    wrists of both families (random frames, ranges, home inside or outside the margin) with random limits and
    rates, the output never comes inside the margin (the closed-form distance of every sample's middle
    joint), stays inside the joint ranges and comes to rest on the held target."""
    from test_sample_kinematics import _wrist

    from trajgen.robot import kinematics
    from trajgen.robot import sample_kinematics as sk

    rng = np.random.default_rng(8)
    for family in ("tait_bryan", "proper_euler") * 10:
        wrist = _wrist(rng, family)
        kin, margin = sk.sample_wrist(wrist), wrist.singularity_margin
        s = rng.choice([-1, 1])
        singular, toward = (s * math.pi / 2, s) if family == "tait_bryan" else (0.0, -s)
        start = (rng.uniform(-1, 1), singular - toward * (margin + math.radians(rng.uniform(3, 40))), rng.uniform(-1, 1))
        v = rng.uniform(0.3, 3.0)
        rate = float(rng.choice([100.0, 250.0]))
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=rng.uniform(2, 30),
                              max_angular_jerk=rng.uniform(20, 800), wrist=wrist)
        q0 = kinematics.forward_kinematics(wrist, [start])[0]
        gen.reset(q0, joints=start)
        axis = toward * np.array(sk.world_axes(kin, start)[1]) + rng.normal(size=3) * rng.uniform(0, 0.2)
        gen.set_target(q0, omega=tuple(v * rng.uniform(0.1, 1.0) * axis / np.linalg.norm(axis)))
        closest = math.inf
        for _ in range(int(30 * rate)):
            sample = gen.step()
            closest = min(closest, sk.singularity_distance(kin, sample.joints[1]))
            assert all(kin.lo[k] - 1e-9 <= sample.joints[k] <= kin.hi[k] + 1e-9 for k in range(3))
            if gen.target_held and sample.reached:
                break
        assert gen.target_held and sample.reached and closest >= margin, (family, math.degrees(closest))
        assert gen.target_omega == (0.0, 0.0, 0.0)


def _wrist_case(rng, wrist):
    from trajgen.robot.kinematics import forward_kinematics

    rate = 100.0
    while True:                                                      # the joint limits bind (4, 40, 2000)
        v, a, j = rng.uniform(0.5, 8.0), rng.uniform(2.0, 80.0), rng.uniform(20.0, 4000.0)
        if 0.8 * v + 0.32 * a * a / j <= v:
            break
    start = np.array([rng.uniform(-2, 2), rng.uniform(-1.3, 1.3), rng.uniform(-2, 2)])
    goal = np.array([rng.uniform(-2, 2), rng.uniform(-1.3, 1.3), rng.uniform(-2, 2)])
    w0 = rng.normal(size=3)
    w0 *= rng.uniform(0, 0.3) / np.linalg.norm(w0)
    gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j, wrist=wrist)
    gen.reset(forward_kinematics(wrist, [start])[0], w0, joints=start)
    return gen, start, forward_kinematics(wrist, [goal])[0], 1.0 / rate


def test_with_a_wrist_every_sample_keeps_the_joint_limits():
    """Random states to random targets, the Cartesian limits above what the joints allow: every sample's
    joint velocity, acceleration and jerk within the wrist's limits, as reported (exact, from the Jacobian)
    and by finite differences of the sampled joint angles (means of the true rates over 1, 2, 3 periods).
    The bench runs hundreds of such cases."""
    from trajgen import load_wrist

    wrist = load_wrist()
    qv, qa, qj = wrist.max_joint_velocity, wrist.max_joint_acceleration, wrist.max_joint_jerk
    rng = np.random.default_rng(33)
    reached = 0
    for _ in range(15):                 # a wrist step costs its inverse kinematics: few cases here, more in the bench
        gen, start, goal, h = _wrist_case(rng, wrist)
        try:
            gen.set_target(goal)
        except UnreachableError:                                     # its way passes the singularity
            continue
        samples = _run(gen)
        reached += 1
        joints = np.array([start] + [s.joints for s in samples])
        for rates, limit in ((np.array([s.joint_velocity for s in samples]), qv),
                             (np.array([s.joint_acceleration for s in samples]), qa),
                             (np.array([s.joint_jerk for s in samples]), qj)):
            assert np.all(np.abs(rates) <= limit * (1 + REL))
        for order, limit in ((1, qv), (2, qa), (3, qj)):
            # the IK's rounding (1e-12 rad) amplified by the differences, far below these limits' scale
            fd = np.diff(joints, order, axis=0) / h ** order
            assert np.all(np.abs(fd) <= limit * (1 + REL) + 2 ** order * 1e-12 / h ** order)
    assert reached >= 10
