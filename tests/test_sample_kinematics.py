"""The scalar one-sample kinematics against the batched routine and closed forms: random wrists of both
families on random base and tool frames, random orientations, orientations at the singularity margin, exactly
singular ones, joint-range ends and ±180° wraps; rates recovered from their closed-form Jacobian products; the
geodesic's least singularity distance against a dense sampling."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trajgen.errors import UnreachableError
from trajgen.geometry.quaternion import multiply
from trajgen.robot import kinematics
from trajgen.robot import sample_kinematics as sk
from trajgen.robot.wrist import Wrist


def _wrist(rng, family, off=0.0):
    """A random wrist: the family's axes turned by a random rotation (either handedness, a reversed third axis),
    random base and tool frames, random ranges; ``off`` tilts the third axis off its family (rad)."""
    R = Rotation.random(random_state=rng).as_matrix()
    w1, w2 = R[:, 0], R[:, 1] * rng.choice([-1, 1])
    w3 = (R[:, 2] if family == "tait_bryan" else w1) * rng.choice([-1, 1])
    w3 = w3 + off * R[:, 1 - (family == "tait_bryan")]
    mid = math.radians(rng.uniform(80, 100) if family == "tait_bryan" else rng.uniform(150, 180))
    outer = [math.radians(rng.uniform(150, 270)) for _ in range(2)]
    return Wrist(joint_names=("a", "b", "c"), axes=[w1, w2, w3 / np.linalg.norm(w3)],
                 ranges=[[-outer[0], outer[0]], [-mid, mid], [-outer[1], outer[1]]], max_joint_velocity=4.0,
                 max_joint_acceleration=40.0, base_quat=Rotation.random(random_state=rng).as_quat(scalar_first=True),
                 tool_quat=Rotation.random(random_state=rng).as_quat(scalar_first=True),
                 home_joints=rng.uniform(-1, 1, 3))


def _singular_middle(family, rng):
    return (math.pi / 2 if family == "tait_bryan" else 0.0) + math.pi * rng.integers(-1, 2)


def _orientations(wrist, rng, n):
    """Random orientations, a third of them from joints at the singularity margin (±1e-9 rad), a tenth exactly
    singular, a tenth 1e-11 to 1e-6 rad from it, a tenth at joint-range ends (to 1e-13 rad) and a tenth at ±180°
    on the outer joints."""
    out = list(Rotation.random(n, random_state=rng).as_quat(scalar_first=True))
    for k in range(n):
        j = rng.uniform(-3, 3, 3)
        kind = k % 10
        if kind < 3:
            j[1] = _singular_middle(wrist.family, rng) + rng.choice([-1, 1]) * (wrist.singularity_margin
                                                                              + rng.uniform(-1e-9, 1e-9))
        elif kind == 3:
            j[1] = _singular_middle(wrist.family, rng)
        elif kind == 4:
            i = rng.integers(3)
            j[i] = wrist.ranges[i, rng.integers(2)] * (1 - 1e-13 * rng.uniform())
        elif kind == 6:
            j[1] = _singular_middle(wrist.family, rng) + rng.choice([-1, 1]) * 10 ** rng.uniform(-11, -6)
        elif kind == 5:
            j[[0, 2]] = rng.choice([-math.pi, math.pi], 2) * (1 + rng.uniform(-1e-12, 1e-12, 2))
        else:
            continue
        out[k] = kinematics.forward_kinematics(wrist, [j])[0]
    return out


def _angle(qa, qb) -> float:
    """The angle (rad) of the rotation between unit quaternions, exact for small angles."""
    d = multiply(np.asarray(qa) * [1, -1, -1, -1], np.asarray(qb))
    return 2.0 * math.asin(min(1.0, float(np.linalg.norm(d[1:]))))


def _close_joints(a, b, wrist):
    """The same joints to rounding: 1e-12 rad, the outer ones at a singular sample only on the determined line
    (they are ill-conditioned like eps / |det J| there), which the orientations' agreement holds."""
    a, b = np.asarray(a), np.asarray(b)
    d = float(kinematics.singularity_distance(wrist, [b])[0])
    tol = 1e-12 + 4e-16 / max(math.sin(d), 1e-300)
    qa, qb = kinematics.forward_kinematics(wrist, [a, b])
    return abs(a[1] - b[1]) <= 1e-12 and np.all(np.abs(a - b) <= tol) or (d < 1e-6 and _angle(qa, qb) <= 1e-14)


@pytest.mark.parametrize("family", ["tait_bryan", "proper_euler"])
def test_joints_nearest_is_the_batched_inverse_kinematics(family):
    """1500 random cases per family: the same joints to rounding, or the same UnreachableError message."""
    rng = np.random.default_rng(5 if family == "tait_bryan" else 6)
    refused = 0
    for _ in range(25):
        wrist = _wrist(rng, family)
        sw = sk.sample_wrist(wrist)
        for q in _orientations(wrist, rng, 60):
            ref = None if rng.uniform() < 0.1 else tuple(rng.uniform(-4, 4, 3) + rng.choice([0, 2 * math.pi]))
            try:
                batched = kinematics.inverse_kinematics(wrist, [q], ref)[0]
            except UnreachableError as exc:
                with pytest.raises(UnreachableError) as mine:
                    sk.joints_nearest(sw, tuple(q), ref)
                assert str(mine.value) == str(exc)
                refused += 1
                continue
            mine = sk.joints_nearest(sw, tuple(q), ref)
            assert _close_joints(mine, batched, wrist)
            assert _angle(kinematics.forward_kinematics(wrist, [mine])[0], q) <= 1e-14
            free = dataclasses.replace(wrist, ranges=np.array([[-np.inf, np.inf]] * 3))
            assert _close_joints(sk.joints_nearest(sw, tuple(q), ref, bounded=False),
                                 kinematics.inverse_kinematics(free, [q], ref)[0], wrist)
    assert 0 < refused < 750


def test_joints_nearest_polishes_axes_off_their_family_as_the_batched_routine():
    rng = np.random.default_rng(7)
    for family in ("tait_bryan", "proper_euler"):
        for _ in range(4):
            wrist = _wrist(rng, family, off=rng.uniform(1e-8, 9e-7))
            sw = sk.sample_wrist(wrist)
            assert sw.polish
            for q in Rotation.random(50, random_state=rng).as_quat(scalar_first=True):
                free = dataclasses.replace(wrist, ranges=np.array([[-np.inf, np.inf]] * 3))
                j = sk.joints_nearest(sw, tuple(q), (0.1, 0.2, 0.3), bounded=False)
                assert _close_joints(j, kinematics.inverse_kinematics(free, [q], (0.1, 0.2, 0.3))[0], wrist)


@st.composite
def _state(draw):
    """A random wrist, joints at least the 5° margin from its singularity, and joint velocity, acceleration, jerk."""
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    family = draw(st.sampled_from(["tait_bryan", "proper_euler"]))
    wrist = _wrist(rng, family)
    dist = math.radians(draw(st.floats(5.0, 90.0)))
    mid = _singular_middle(family, rng) + draw(st.sampled_from([-1, 1])) * dist
    j = np.array([draw(st.floats(-4, 4)), mid, draw(st.floats(-4, 4))])
    rates = [np.array(draw(st.tuples(*[st.floats(-10 ** p, 10 ** p) for _ in range(3)]))) for p in (1, 2, 3)]
    return wrist, j, rates


@settings(max_examples=400, deadline=None)
@given(_state())
def test_joint_rates_invert_the_jacobian_closed_forms(state):
    """ω = J q̇, α = J q̈ + J̇ q̇, jerk = J q⃛ + 2 J̇ q̈ + J̈ q̇ (the batched closed forms): the scalar rates give back
    q̇, q̈, q⃛, to the rounding of ω, α, jerk amplified by up to three inverses (1 / sin δ each), and equal the
    batched joint_rates to the same."""
    wrist, j, (qd, qdd, qddd) = state
    J = kinematics.jacobian(wrist, [j])[0]
    Jd = kinematics.jacobian_dot(wrist, [j], [qd])[0]
    Jdd = kinematics.jacobian_ddot(wrist, [j], [qd], [qdd])[0]
    omega, alpha, jerk = J @ qd, J @ qdd + Jd @ qd, J @ qddd + 2 * Jd @ qdd + Jdd @ qd
    mine = sk.joint_rates(sk.sample_wrist(wrist), tuple(j), tuple(omega), tuple(alpha), tuple(jerk))
    batched = kinematics.joint_rates(wrist, [j], [omega], [alpha], [jerk])
    amp = 1.0 / math.sin(float(kinematics.singularity_distance(wrist, [j])[0]))
    scale = 1.0 + max(np.abs(qd).max(), np.abs(qdd).max(), np.abs(qddd).max()) ** 1.0 + np.abs(qd).max() ** 3
    for k, want in enumerate((qd, qdd, qddd)):
        tol = 1e-14 * scale * amp ** (k + 1) * (1 + np.abs(qd).max()) ** k
        assert np.all(np.abs(np.array(mine[k]) - want) <= tol)
        assert np.all(np.abs(np.array(mine[k]) - batched[k][0]) <= tol)


def test_joint_rates_at_an_exact_singularity_are_the_batched_pseudo_inverse():
    rng = np.random.default_rng(8)
    for family in ("tait_bryan", "proper_euler"):
        wrist = _wrist(rng, family)
        j = np.array([0.3, _singular_middle(family, rng), -0.7])
        if family == "tait_bryan":
            j[1] = math.pi / 2                   # cos(π/2) rounds to 6e-17: |det J| far below 1e-12
        w = [rng.normal(size=3) for _ in range(3)]
        mine = sk.joint_rates(sk.sample_wrist(wrist), tuple(j), *(tuple(x) for x in w))
        batched = kinematics.joint_rates(wrist, [j], *([x] for x in w))
        for k in range(3):
            assert np.all(np.isfinite(mine[k]))
            assert np.array_equal(mine[k], batched[k][0])


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from(["tait_bryan", "proper_euler"]), st.floats(0.0, math.pi))
def test_geodesic_singularity_distance_is_the_least_over_the_path(seed, family, angle):
    """Against the batched singularity distance of 2001 samples of the geodesic: never above their least, and
    below it by at most half a spacing (the distance turns no faster than the orientation)."""
    rng = np.random.default_rng(seed)
    wrist = _wrist(rng, family)
    q0 = Rotation.random(random_state=rng)
    axis = rng.normal(size=3)
    rotvec = angle * axis / np.linalg.norm(axis)
    path = (Rotation.from_rotvec(np.linspace(0, 1, 2001)[:, None] * rotvec) * q0).as_quat(scalar_first=True)
    free = dataclasses.replace(wrist, ranges=np.array([[-np.inf, np.inf]] * 3))
    dense = float(kinematics.singularity_distance(wrist, kinematics.inverse_kinematics(free, path)).min())
    mine = sk.geodesic_singularity_distance(sk.sample_wrist(wrist), tuple(q0.as_quat(scalar_first=True)),
                                            tuple(rotvec))
    assert dense - 0.5 * angle / 2000 - 1e-12 <= mine <= dense + 1e-12


@pytest.mark.parametrize("family", ["tait_bryan", "proper_euler"])
def test_online_samples_carry_the_batched_joints_and_rates(family):
    """Along online runs with a random wrist to random targets: every sample's joints are the batched inverse
    kinematics of its orientation nearest the previous sample's joints (unlimited ranges), and its joint
    velocity, acceleration and jerk the batched joint_rates of its ω, α, jerk — to rounding."""
    from trajgen import OnlineGenerator

    rng = np.random.default_rng(11 if family == "tait_bryan" else 12)
    checked = 0
    while checked < 4:
        wrist = _wrist(rng, family)
        free = dataclasses.replace(wrist, ranges=np.array([[-np.inf, np.inf]] * 3))
        start, goal = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        for j in (start, goal):              # inside the middle joint's range, 0.3–1.2 rad from a singular value
            j[1] = rng.choice([-1, 1]) * ((math.pi / 2 if family == "tait_bryan" else 0.0) - rng.uniform(0.3, 1.2))
        gen = OnlineGenerator(200, max_angular_velocity=2.0, max_angular_acceleration=10.0,
                              max_angular_jerk=100.0, wrist=wrist)
        q0 = kinematics.forward_kinematics(wrist, [start])[0]
        try:
            gen.reset(q0, joints=start)
            gen.set_target(kinematics.forward_kinematics(wrist, [goal])[0])
        except UnreachableError:
            continue
        checked += 1
        previous = kinematics.inverse_kinematics(wrist, [q0], start)[0]       # as reset takes them
        for _ in range(150):
            s = gen.step()
            joints = kinematics.inverse_kinematics(free, [s.q], previous)[0]
            assert np.all(np.abs(np.array(s.joints) - joints) <= 1e-12)
            rates = kinematics.joint_rates(wrist, [joints], [s.omega], [s.alpha], [s.jerk])
            for mine, batched in zip((s.joint_velocity, s.joint_acceleration, s.joint_jerk), rates, strict=True):
                assert np.all(np.abs(np.array(mine) - batched[0]) <= 1e-12 * (1 + np.abs(batched[0]).max()))
            previous = joints
