"""Wrist kinematics of both families: exact IK, Jacobian and joint rates, checked against independent derivatives
(MuJoCo's own kinematics: tests/test_wrist_models.py). Pure numpy: runs without MuJoCo."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trajgen.errors import InputError, UnreachableError
from trajgen.robot.kinematics import (
    annotate,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    jacobian_dot,
    joint_rates,
    singularity_distance,
    trajectory_from_joints,
)
from trajgen.robot.wrist import Wrist, load_wrist
from trajgen.samples.trajectory import Trajectory

WRIST = load_wrist()
# a non-default wrist: other axis order, a left-handed axis triple, a rotated tool frame
ODD = Wrist(joint_names=("a", "b", "c"), axes=[[1, 0, 0], [0, 0, -1], [0, 1, 0]],
            ranges=np.radians([[-200, 200], [-95, 95], [-200, 200]]), max_joint_velocity=4.0, max_joint_acceleration=40.0,
            tool_quat=[0.9, 0.1, -0.3, 0.2])
# proper-Euler wrists: roll–pitch–roll on a tilted base, and z–x–z with the third axis reversed
RPR = Wrist(joint_names=("forearm_roll", "wrist_angle", "wrist_rotate"), axes=[[1, 0, 0], [0, 1, 0], [1, 0, 0]],
            ranges=np.radians([[-270, 270], [-180, 180], [-270, 270]]), max_joint_velocity=4.0,
            max_joint_acceleration=40.0, base_quat=[0.8, 0.1, 0.3, -0.2], tool_quat=[0.9, 0.2, 0.0, 0.1])
ZXZ = Wrist(joint_names=("a", "b", "c"), axes=[[0, 0, 1], [1, 0, 0], [0, 0, -1]],
            ranges=np.radians([[-200, 200], [-180, 180], [-200, 200]]), max_joint_velocity=4.0,
            max_joint_acceleration=40.0, tool_quat=[0.5, 0.5, 0.5, 0.5])
ALL = [WRIST, ODD, RPR, ZXZ]
# axes 1e-7 off their family, as a model written with 7 digits gives: the closed form is polished to rounding
NEAR = [Wrist(joint_names=("a", "b", "c"), axes=axes, ranges=[[-4, 4], [-3.14, 3.14], [-4, 4]], max_joint_velocity=1,
              max_joint_acceleration=1, tool_quat=[0.9, 0.1, 0.2, 0.3], base_quat=[0.7, 0.1, 0, 0.7])
        for axes in ([[1, 0, 0], [0, 1, 0], [1, 3e-7, -4e-7]], [[0, 0, 1], [2e-7, 1, 0], [1, 0, 5e-7]])]


def _joint_sets(max_pitch_deg=85.0):
    lim = math.radians(max_pitch_deg)
    return st.tuples(st.floats(-3.4, 3.4), st.floats(-lim, lim), st.floats(-3.4, 3.4))


@st.composite
def _wrist_and_joints(draw, margin_deg=5.0):
    """A wrist of either family and joint angles at least ``margin_deg`` from its singularity, inside its ranges."""
    wrist = draw(st.sampled_from(ALL + NEAR))
    lo, hi = np.degrees(wrist.ranges[1])
    if wrist.family == "tait_bryan":
        mid = draw(st.floats(-90 + margin_deg, 90 - margin_deg))
    else:
        mid = draw(st.floats(margin_deg, min(hi, 180 - margin_deg))) * draw(st.sampled_from([-1, 1]))
    return wrist, np.array([draw(st.floats(-3.4, 3.4)), math.radians(mid), draw(st.floats(-3.4, 3.4))])


def _cond(wrist, j):
    """1 / |det J|: how much the rates amplify near the singularity."""
    return 1.0 / math.sin(singularity_distance(wrist, j)[0])


def _same_rotation(qa, qb):
    """|q_a · q_b| = 1 iff same rotation; returns the deviation."""
    return np.abs(np.abs(np.sum(qa * qb, axis=1)) - 1.0)


@settings(max_examples=300, deadline=None)
@given(_wrist_and_joints())
def test_fk_ik_round_trip_is_exact(wj):
    wrist, j = wj
    q = forward_kinematics(wrist, j)
    back = inverse_kinematics(wrist, q, previous=j)
    assert np.max(np.abs(back[0] - j)) <= 1e-12
    assert np.max(np.abs(forward_kinematics(wrist, back) - q)) <= 1e-14 * 10


def test_ik_of_random_orientations_reproduces_them():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for wrist in ALL:
        for k in range(0, 500, 25):  # separate samples, no continuity between random rotations
            j = inverse_kinematics(wrist, q[k])
            assert _same_rotation(forward_kinematics(wrist, j), q[k:k + 1])[0] <= 1e-14
            assert np.all((j >= wrist.ranges[:, 0]) & (j <= wrist.ranges[:, 1]))


def _fd_derivatives(wrist, j0, qd, qdd, h=1e-3):
    """ω and α of the joint path j(t) = j0 + qd t + ½ qdd t² at t = 0, from FK alone (test-only finite
    differences, 5-point stencils): ω = vec(2 q̇ ⊗ q*), α = vec(2 q̈ ⊗ q*) (the scalar part of q̇ ⊗ q̇* drops)."""
    ts = np.array([-2, -1, 0, 1, 2]) * h
    qs = forward_kinematics(wrist, j0 + qd * ts[:, None] + 0.5 * qdd * ts[:, None] ** 2)
    qs *= np.sign(qs @ qs[2])[:, None]          # one hemisphere
    dq = (qs[0] - 8 * qs[1] + 8 * qs[3] - qs[4]) / (12 * h)
    ddq = (-qs[0] + 16 * qs[1] - 30 * qs[2] + 16 * qs[3] - qs[4]) / (12 * h * h)
    conj = qs[2] * np.array([1, -1, -1, -1])

    def vec_mul(a, b):
        return a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])

    return 2 * vec_mul(dq, conj), 2 * vec_mul(ddq, conj)


@settings(max_examples=80, deadline=None)
@given(_wrist_and_joints(10.0), st.tuples(*[st.floats(-3, 3)] * 3), st.tuples(*[st.floats(-30, 30)] * 3))
def test_jacobian_and_joint_rates_match_fk_derivatives(wj, qd, qdd):
    wrist, j = wj
    qd, qdd = map(np.array, (qd, qdd))
    omega_fd, alpha_fd = _fd_derivatives(wrist, j, qd, qdd)
    J = jacobian(wrist, j)[0]
    Jd = jacobian_dot(wrist, j, qd)[0]
    # 5-point stencils, h = 1e-3: truncation ~h⁴·|q⁽⁵⁾| ≲ 1e-10, rounding ~eps/h² ≈ 3e-10 for α
    assert np.allclose(J @ qd, omega_fd, atol=1e-9)
    assert np.allclose(J @ qdd + Jd @ qd, alpha_fd, atol=1e-6)
    got_qd, got_qdd = joint_rates(wrist, j, omega_fd, alpha_fd)
    cond = _cond(wrist, j)                 # |J⁻¹| grows like 1/|det J|
    assert np.allclose(got_qd[0], qd, atol=1e-9 * cond)
    assert np.allclose(got_qdd[0], qdd, atol=1e-5 * cond ** 2)
    # exact inverse relation on exact data
    e_qd, e_qdd = joint_rates(wrist, j, J @ qd, J @ qdd + Jd @ qd)
    assert np.allclose(e_qd[0], qd, atol=1e-12 * cond) and np.allclose(e_qdd[0], qdd, atol=1e-11 * cond ** 2)


def test_singularity_distance_is_arcsin_det_j_for_both_families():
    mid = np.radians(np.linspace(-179, 179, 73))
    j = np.column_stack([np.full_like(mid, 0.7), mid, np.full_like(mid, -1.1)])
    for wrist in ALL:
        det = np.abs(np.linalg.det(jacobian(wrist, j)))
        # arcsin is ill-conditioned near 1: |det| to eps gives the angle to ~sqrt(2 eps) ≈ 2e-8
        assert np.allclose(singularity_distance(wrist, j), np.arcsin(np.minimum(det, 1.0)), atol=1e-7)
    at = np.radians([[0, 0, 0], [0, 90, 0], [0, -179, 0], [0, 30, 0]])
    assert np.allclose(singularity_distance(WRIST, at), np.radians([90, 0, 89, 60]), atol=1e-15)
    assert np.allclose(singularity_distance(RPR, at), np.radians([0, 90, 1, 30]), atol=1e-15)


def test_path_across_yaw_180_is_unwrapped():
    t = np.linspace(0, 1, 400)
    truth = np.column_stack([np.radians(150 + 80 * t), 0.3 * np.sin(2 * t), np.radians(-170 - 40 * t)])
    got = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth), previous=truth[0])
    assert np.max(np.abs(got - truth)) <= 1e-12
    assert np.max(np.abs(np.diff(got, axis=0))) < 0.01      # no 2π jumps
    # started from home, yaw 150° is reached as +150° (nearest), and the path stays continuous
    got0 = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth))
    assert np.max(np.abs(got0 - truth)) <= 1e-12


def test_proper_euler_rolls_across_180_are_unwrapped():
    t = np.linspace(0, 1, 400)
    truth = np.column_stack([np.radians(150 + 45 * t), np.radians(-40 + 20 * np.sin(3 * t)),
                             np.radians(-170 - 25 * t)])
    for wrist in (RPR, ZXZ):
        got = inverse_kinematics(wrist, forward_kinematics(wrist, truth), previous=truth[0])
        assert np.max(np.abs(got - truth)) <= 1e-12


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(ALL), st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda v: np.linalg.norm(v) > 0.1),
       st.booleans())
def test_ik_reaches_every_orientation_even_at_the_singularity(wrist, v, singular):
    """Any unit quaternion — or one exactly on the singular set — is reached to rounding, never NaN."""
    q = np.array(v) / np.linalg.norm(v)
    if singular:              # move the middle joint onto its singular value: q = FK(q1, singular, q3)
        j = inverse_kinematics(wrist, q)[0]
        j[1] = 0.0 if wrist.family == "proper_euler" else np.pi / 2
        q = forward_kinematics(wrist, j)[0]
    got = inverse_kinematics(wrist, q)
    assert np.all(np.isfinite(got))
    fk = forward_kinematics(wrist, got)[0]
    assert np.max(np.abs(fk - np.sign(fk @ q) * q)) <= 1e-13     # ~40 roundings of products of unit numbers


def test_pitch_through_90_keeps_the_continuous_branch():
    t = np.linspace(0, 1, 300)
    truth = np.column_stack([0.2 + 0 * t, np.radians(60 + 39 * t), -0.4 + 0 * t])
    got = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth), previous=truth[0])
    # sample 230 is at 90° (to rounding): there q1 − q3 stays at the previous split, which is the truth here;
    # next to it the rolls are read along the exact σ, so they stay exact too
    assert np.max(np.abs(got - truth)) <= 1e-12
    assert np.degrees(got[-1, 1]) == pytest.approx(99.0, abs=1e-9)


def test_leaving_joint_range_names_sample_and_time():
    t = np.linspace(0, 1, 101)
    path = np.column_stack([0 * t, np.radians(80 + 30 * t), 0 * t])     # pitch range is ±100°
    with pytest.raises(UnreachableError, match=r"sample 67 \(t = 0\.67 s\).*'pitch'"):
        inverse_kinematics(WRIST, forward_kinematics(WRIST, path), previous=path[0], times=t)


def test_axes_fitting_neither_family_are_one_clear_error():
    for axes in ([[1, 0, 0], [0, 1, 0], [0, 1, 0]],            # middle parallel to the last
                 [[1, 0, 0], [1, 1, 0], [1, 0, 0]],            # middle not orthogonal
                 [[0, 0, 1], [0, 1, 0], [1, 0, 1]]):           # last neither orthogonal nor parallel
        with pytest.raises(InputError, match="fit neither wrist family") as exc:
            Wrist(joint_names=("a", "b", "c"), axes=axes, ranges=[[-3, 3]] * 3, max_joint_velocity=1,
                  max_joint_acceleration=1)
        assert "\n" not in str(exc.value)


def test_malformed_wrist_data_in_code_is_one_clear_error():
    good = dict(joint_names=("a", "b", "c"), axes=np.eye(3), ranges=[[-3, 3]] * 3, max_joint_velocity=1,
                max_joint_acceleration=1)
    for change, match in ((dict(axes=[1, 0, 0]), r"Wrist\.axes must be 3 × 3 numbers"),
                          (dict(max_joint_velocity=[1, 2]), r"Wrist\.max_joint_velocity must be 3 numbers"),
                          (dict(tool_quat=[1, 0]), r"tool quaternion must be 4 numbers"),
                          (dict(home_joints=[0, 4, 0]), r"home of joint 'b' \(229\.2 deg\) is outside its range")):
        with pytest.raises(InputError, match=match):
            Wrist(**{**good, **change})


def test_proper_euler_wrist_at_its_zero_pose_splits_the_roll_nearest_the_previous_pose():
    """At the singular zero pose only q1 + s·q3 is determined: IK takes the split nearest ``previous``."""
    q = forward_kinematics(RPR, [0.3, 0.0, 0.5])
    assert np.allclose(inverse_kinematics(RPR, q), [[0.4, 0.0, 0.4]], atol=1e-15)           # from home
    got = inverse_kinematics(RPR, q, previous=[1.0, 0.0, 0.0])
    assert np.allclose(got, [[0.9, 0.0, -0.1]], atol=1e-15)
    assert _same_rotation(forward_kinematics(RPR, got), q)[0] <= 1e-15
    zxz = inverse_kinematics(ZXZ, forward_kinematics(ZXZ, [0.3, 0.0, 0.5]))            # w3 = −w1: q1 − q3 fixed
    assert np.allclose(zxz, [[-0.1, 0.0, 0.1]], atol=1e-15)


def test_rates_at_an_exact_singularity_are_finite_and_exact_when_reachable():
    j = np.array([[0.3, 0.0, 0.5], [0.3, 0.0, 0.5]])
    J = jacobian(RPR, j)[0]
    omega = np.array([J @ [0.2, -0.7, 0.0], [0.0, 0.0, 0.0]])   # in the span of the axes; at rest
    qd, qdd, qddd = joint_rates(RPR, j, omega, np.zeros((2, 3)), np.zeros((2, 3)))
    assert np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd)) and np.all(np.isfinite(qddd))
    assert np.allclose(J @ qd[0], omega[0], atol=1e-14)        # reproduces ω exactly (minimum-norm rates)
    assert np.allclose(qd[0], [0.1, -0.7, 0.1], atol=1e-14) and np.all(qd[1] == 0)
    off = joint_rates(RPR, j[:1], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]])[0]   # not reachable: still finite
    assert np.all(np.isfinite(off))


def test_proper_euler_path_through_its_singularity_stays_continuous():
    """With no margin, a path whose middle joint crosses 0 is followed on the continuous branch; only at the
    exactly singular sample is the roll split ambiguous (there it is taken nearest the previous sample)."""
    free = dataclasses.replace(RPR, singularity_margin=0.0)
    t = np.linspace(0, 1, 201)
    truth = np.column_stack([0.2 + t, np.radians(30 - 60 * t), -0.4 + 0.5 * t])
    got = inverse_kinematics(free, forward_kinematics(free, truth), previous=truth[0])
    mid = 100                                                    # wrist_angle = 0 exactly
    others = np.arange(len(t)) != mid
    assert np.max(np.abs(got[others] - truth[others])) <= 1e-9
    assert np.all(np.sign(got[:mid, 1]) == 1) and np.all(np.sign(got[mid + 1:, 1]) == -1)
    step = np.max(np.abs(np.diff(truth, axis=0)))
    assert np.max(np.abs(np.diff(got, axis=0))) <= 1.5 * step    # no jump of the rolls at the singularity
    assert _same_rotation(forward_kinematics(free, got[mid]), forward_kinematics(free, truth[mid]))[0] <= 1e-15


def _trajectory(wrist, pitch_amp_deg, T=2.0, rate=200.0):
    t = np.arange(0, T + 1e-12, 1 / rate)
    w = 2 * np.pi / T
    a = np.radians(pitch_amp_deg)
    j = np.column_stack([0.5 * np.sin(w * t), a * np.sin(0.5 * w * t) ** 2, 0.3 * np.sin(2 * w * t)])
    jd = np.column_stack([0.5 * w * np.cos(w * t), a * 0.5 * w * np.sin(w * t), 0.6 * w * np.cos(2 * w * t)])
    jdd = np.column_stack([-0.5 * w * w * np.sin(w * t), a * 0.5 * w * w * np.cos(w * t),
                           -1.2 * w * w * np.sin(2 * w * t)])
    return trajectory_from_joints(wrist, t, j, jd, jdd)


def test_annotate_recovers_joint_path_and_rates():
    ref = _trajectory(WRIST, 60.0)
    bare = Trajectory(t=ref.t, q=ref.q, omega=ref.omega, alpha=ref.alpha)
    out = annotate(bare, WRIST)
    assert out is not bare and bare.joints is None
    assert np.max(np.abs(out.joints - ref.joints)) <= 1e-12
    assert np.max(np.abs(out.joint_velocity - ref.joint_velocity)) <= 1e-11
    assert np.max(np.abs(out.joint_acceleration - ref.joint_acceleration)) <= 1e-10
    assert out.info["least_singularity_distance_deg"] == pytest.approx(30.0, abs=1e-6)


def test_annotate_refuses_near_singular_path():
    ref = _trajectory(WRIST, 88.0)          # margin is 5°: closest approach 2°
    bare = Trajectory(t=ref.t, q=ref.q, omega=ref.omega, alpha=ref.alpha)
    with pytest.raises(UnreachableError, match=r"t = 1 s\).*2\.00 deg from its singularity"):
        annotate(bare, WRIST)


def test_annotate_refuses_path_near_the_proper_euler_singularity_naming_the_sample():
    """Documented behaviour: within the margin (5°) of middle joint = 0 the path is refused, one line."""
    t = np.arange(0, 2 + 1e-12, 1 / 200)
    s2 = np.sin(np.pi * t / 2) ** 2
    j = np.column_stack([0.4 * t, np.radians(40 - 37 * s2), -0.3 * t])
    jd = np.column_stack([0.4 + 0 * t, -np.radians(37) * np.pi / 2 * np.sin(np.pi * t), -0.3 + 0 * t])
    jdd = np.column_stack([0 * t, -np.radians(37) * np.pi ** 2 / 2 * np.cos(np.pi * t), 0 * t])
    ref = trajectory_from_joints(RPR, t, j, jd, jdd)
    with pytest.raises(UnreachableError, match=r"^sample 200 \(t = 1 s\): the wrist passes 3\.00 deg from its "
                       r"singularity \(joint 'wrist_angle' at 0 or ±180 deg\)") as exc:
        annotate(Trajectory(t=t, q=ref.q, omega=ref.omega, alpha=ref.alpha), RPR)
    assert "\n" not in str(exc.value)
    out = annotate(Trajectory(t=t, q=ref.q, omega=ref.omega, alpha=ref.alpha), dataclasses.replace(
        RPR, singularity_margin=math.radians(2.9)))
    assert out.info["least_singularity_distance_deg"] == pytest.approx(3.0, abs=1e-9)
    assert np.max(np.abs(out.joints - j)) <= 1e-12 and np.max(np.abs(out.joint_velocity - jd)) <= 1e-10


def test_planning_from_the_singular_zero_pose_of_a_proper_euler_wrist_is_refused_at_sample_0():
    """The timing runs through the exactly singular start (finite rates, no LinAlgError); the margin refuses it."""
    import trajgen

    q = np.vstack([RPR.home_quat, forward_kinematics(RPR, [0.3, 0.5, 0.2])])
    for times, limits in ((None, dict(max_angular_velocity=2.0, max_angular_acceleration=8.0)), ([0, 1.0], {})):
        with pytest.raises(UnreachableError, match=r"^sample 0 \(t = 0 s\): the wrist passes 0\.00 deg"):
            trajgen.plan(q, times, rate=200, wrist=RPR, **limits)


def test_annotate_check_rates():
    ref = _trajectory(WRIST, 30.0, T=0.5)
    with pytest.raises(UnreachableError, match="velocity .* exceeds its limit"):
        annotate(ref, WRIST, check_rates=True)


# ------------------------------------------------------------------------------------------ config
def test_shipped_wrist_config():
    w = load_wrist()
    assert w.joint_names == ("yaw", "pitch", "roll")
    assert np.allclose(w.axes, [[0, 0, 1], [0, 1, 0], [1, 0, 0]])
    assert w.max_joint_velocity.tolist() == [4.0] * 3 and w.family == "tait_bryan"
    assert w.ranges[1, 1] > math.pi / 2             # pitch reaches ±90°: all orientations within 90° of home


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("\ntool:", "\ntool:\n  pos: [0, 0, 0]"), "unknown key 'pos'"),
    (lambda s: s.replace("singularity_margin_deg: 5.0", "singularity_margin_deg: 5.0\nbogus: 1"),
     "unknown key 'bogus'"),
    (lambda s: s.replace("axis: [0, 1, 0]", "axis: [0, 1, 1]"), "fit neither wrist family"),
    (lambda s: s.replace("range_deg: [-100, 100]", "range_deg: [100, -100]"), "low < high"),
    (lambda s: s.replace("family: tait_bryan", "family: proper_euler"),
     "family is 'proper_euler' but the joint axes form a 'tait_bryan' wrist"),
    (lambda s: s.replace("family: tait_bryan", "family: gimbal"), "family must be one of tait_bryan, proper_euler"),
    (lambda s: s.replace("simulation:", "simulations:"), "unknown key 'simulations'"),
    (lambda s: s.replace("range_deg: [-100, 100]", "range_deg: [-100, 100]\n    home_deg: 120"),
     r"home of joint 'pitch' \(120 deg\) is outside its range"),
    (lambda s: s.replace("axis: [0, 0, 1]", "axis: [0, 0]"), r"joints\[0\]\.axis"),
])
def test_bad_wrist_config_is_one_clear_line(tmp_path, edit, match):
    from trajgen.io.configs import config_path

    path = tmp_path / "w.yaml"
    path.write_text(edit(config_path("wrist.yaml").read_text()))
    with pytest.raises(InputError, match=match) as exc:
        load_wrist(path)
    assert "\n" not in str(exc.value)


def test_a_proper_euler_wrist_yaml_with_a_bent_home(tmp_path):
    from trajgen.io.configs import config_path

    text = config_path("wrist.yaml").read_text().replace("family: tait_bryan", "family: proper_euler")
    text = text.replace("axis: [0, 0, 1]", "axis: [1, 0, 0]").replace("axis: [0, 1, 0]", "axis: [0, 1, 0]\n    home_deg: -20")
    path = tmp_path / "rpr.yaml"
    path.write_text(text)
    w = load_wrist(path)
    assert w.family == "proper_euler" and np.allclose(w.home_joints, [0, math.radians(-20), 0])
    q = forward_kinematics(w, [1.55, 0.5, 1.55])
    # nearest all zeros this very branch; nearest the bent home the other one, with the middle joint negative
    assert np.allclose(inverse_kinematics(dataclasses.replace(w, home_joints=np.zeros(3)), q), [[1.55, 0.5, 1.55]])
    assert np.allclose(inverse_kinematics(w, q), [[1.55 - math.pi, -0.5, 1.55 - math.pi]], atol=1e-12)


def test_joint_jerk_matches_the_derivative_of_joint_acceleration():
    """q⃛ from the angular jerk equals the time derivative of q̈ along an analytic joint path
    (central difference of the exact q̈, error O(h²) ≈ 1e-7 of the jerk scale)."""
    wrist = load_wrist()
    h = 1e-4
    t = np.array([0.3 - h, 0.3, 0.3 + h])
    j = np.stack([0.8 * np.sin(1.3 * t), 0.5 * np.sin(0.9 * t + 0.2), 1.1 * np.cos(1.7 * t)], axis=-1)
    jd = np.stack([1.04 * np.cos(1.3 * t), 0.45 * np.cos(0.9 * t + 0.2), -1.87 * np.sin(1.7 * t)], axis=-1)
    jdd = np.stack([-1.352 * np.sin(1.3 * t), -0.405 * np.sin(0.9 * t + 0.2), -3.179 * np.cos(1.7 * t)], axis=-1)
    jddd = np.stack([-1.7576 * np.cos(1.3 * t), -0.3645 * np.cos(0.9 * t + 0.2), 5.4043 * np.sin(1.7 * t)], axis=-1)
    J = jacobian(wrist, j)
    Jd = jacobian_dot(wrist, j, jd)
    omega = np.einsum("nij,nj->ni", J, jd)
    alpha = np.einsum("nij,nj->ni", J, jdd) + np.einsum("nij,nj->ni", Jd, jd)
    # the angular jerk by differentiating α: central difference of α at the middle sample
    jerk_mid = (alpha[2] - alpha[0]) / (2 * h)
    _, _, qddd = joint_rates(wrist, j[1:2], omega[1:2], alpha[1:2], jerk_mid[None])
    assert np.allclose(qddd[0], jddd[1], atol=1e-6 * np.abs(jddd).max())


def test_planner_slows_down_near_the_proper_euler_singularity_and_refuses_within_the_margin():
    """Documented behaviour: outside the margin the timing keeps every joint within its limits, so a path
    nearer the singularity takes longer; within the margin the plan is refused with one line naming the sample."""
    import trajgen

    w = Wrist(joint_names=("forearm_roll", "wrist_angle", "wrist_rotate"), axes=[[1, 0, 0], [0, 1, 0], [1, 0, 0]],
              ranges=np.radians([[-270, 270], [-180, 180], [-270, 270]]), max_joint_velocity=4.0,
              max_joint_acceleration=40.0)
    durations = []
    for mid in (0.6, 0.3, 0.15):                  # closest approach of wrist_angle to 0, rad
        q = forward_kinematics(w, [[0, 0.6, 0], [0.5, mid, -0.5], [1.0, 0.6, -1.0]])
        traj = trajgen.plan(q, rate=500, max_angular_velocity=3.0, max_angular_acceleration=20.0, wrist=w)
        assert np.all(np.abs(traj.joint_velocity) <= w.max_joint_velocity * (1 + 1e-6))
        assert np.all(np.abs(traj.joint_acceleration) <= w.max_joint_acceleration * (1 + 1e-6))
        assert traj.info["least_singularity_distance_deg"] >= 5.0
        durations.append(traj.duration)
    assert durations[0] < durations[1] < durations[2]
    q = forward_kinematics(w, [[0, 0.6, 0], [0.5, 0.03, -0.5], [1.0, 0.6, -1.0]])
    with pytest.raises(UnreachableError, match=r"^sample \d+ \(t = [\d.]+ s\): the wrist passes 1\.\d\d deg from its "
                       r"singularity \(joint 'wrist_angle' at 0 or ±180 deg\)") as exc:
        trajgen.plan(q, rate=500, max_angular_velocity=3.0, max_angular_acceleration=20.0, wrist=w)
    assert "\n" not in str(exc.value)
