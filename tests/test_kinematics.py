"""Wrist kinematics: exact IK, Jacobian and joint rates, checked against independent derivatives and MuJoCo."""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # headless GL must be chosen before mujoco is imported
    os.environ.setdefault("MUJOCO_GL", "egl")

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trajgen.errors import InputError, UnreachableError
from trajgen.io.trajectory import Trajectory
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

WRIST = load_wrist()
# a non-default wrist: other axis order, a left-handed axis triple, a rotated tool frame
ODD = Wrist(joint_names=("a", "b", "c"), axes=[[1, 0, 0], [0, 0, -1], [0, 1, 0]],
            ranges=np.radians([[-200, 200], [-95, 95], [-200, 200]]), max_joint_velocity=4.0, max_joint_acceleration=40.0,
            tool_quat=[0.9, 0.1, -0.3, 0.2])


def _joint_sets(max_pitch_deg=85.0):
    lim = math.radians(max_pitch_deg)
    return st.tuples(st.floats(-3.4, 3.4), st.floats(-lim, lim), st.floats(-3.4, 3.4))


def _same_rotation(qa, qb):
    """|q_a · q_b| = 1 iff same rotation; returns the deviation."""
    return np.abs(np.abs(np.sum(qa * qb, axis=1)) - 1.0)


@settings(max_examples=200, deadline=None)
@given(_joint_sets(), st.sampled_from([WRIST, ODD]))
def test_fk_ik_round_trip_is_exact(j, wrist):
    j = np.array(j)
    q = forward_kinematics(wrist, j)
    back = inverse_kinematics(wrist, q, previous=j)
    assert np.max(np.abs(back[0] - j)) <= 1e-12
    assert np.max(np.abs(forward_kinematics(wrist, back) - q)) <= 1e-14 * 10


def test_ik_of_random_orientations_reproduces_them():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for wrist in (WRIST, ODD):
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


@settings(max_examples=60, deadline=None)
@given(_joint_sets(80.0), st.tuples(*[st.floats(-3, 3)] * 3), st.tuples(*[st.floats(-30, 30)] * 3),
       st.sampled_from([WRIST, ODD]))
def test_jacobian_and_joint_rates_match_fk_derivatives(j, qd, qdd, wrist):
    j, qd, qdd = map(np.array, (j, qd, qdd))
    omega_fd, alpha_fd = _fd_derivatives(wrist, j, qd, qdd)
    J = jacobian(wrist, j)[0]
    Jd = jacobian_dot(wrist, j, qd)[0]
    # 5-point stencils, h = 1e-3: truncation ~h⁴·|q⁽⁵⁾| ≲ 1e-10, rounding ~eps/h² ≈ 3e-10 for α
    assert np.allclose(J @ qd, omega_fd, atol=1e-9)
    assert np.allclose(J @ qdd + Jd @ qd, alpha_fd, atol=1e-6)
    got_qd, got_qdd = joint_rates(wrist, j, omega_fd, alpha_fd)
    cond = 1.0 / abs(math.cos(j[1]))       # |J⁻¹| grows like 1/cos q2
    assert np.allclose(got_qd[0], qd, atol=1e-9 * cond)
    assert np.allclose(got_qdd[0], qdd, atol=1e-5 * cond ** 2)
    # exact inverse relation on exact data
    e_qd, e_qdd = joint_rates(wrist, j, J @ qd, J @ qdd + Jd @ qd)
    assert np.allclose(e_qd[0], qd, atol=1e-12 * cond) and np.allclose(e_qdd[0], qdd, atol=1e-11 * cond ** 2)


def test_singularity_distance_is_middle_joint_angle_from_90_deg():
    pitch = np.radians(np.linspace(-99, 99, 41))
    j = np.column_stack([np.full_like(pitch, 0.7), pitch, np.full_like(pitch, -1.1)])
    for wrist in (WRIST, ODD):
        assert np.allclose(singularity_distance(wrist, j), np.abs(np.pi / 2 - np.abs(pitch)), atol=1e-7)


def test_path_across_yaw_180_is_unwrapped():
    t = np.linspace(0, 1, 400)
    truth = np.column_stack([np.radians(150 + 80 * t), 0.3 * np.sin(2 * t), np.radians(-170 - 40 * t)])
    got = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth), previous=truth[0])
    assert np.max(np.abs(got - truth)) <= 1e-12
    assert np.max(np.abs(np.diff(got, axis=0))) < 0.01      # no 2π jumps
    # started from home, yaw 150° is reached as +150° (nearest), and the path stays continuous
    got0 = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth))
    assert np.max(np.abs(got0 - truth)) <= 1e-12


def test_pitch_through_90_keeps_the_continuous_branch():
    t = np.linspace(0, 1, 300)
    truth = np.column_stack([0.2 + 0 * t, np.radians(60 + 39 * t), -0.4 + 0 * t])
    got = inverse_kinematics(WRIST, forward_kinematics(WRIST, truth), previous=truth[0])
    assert np.max(np.abs(got - truth)) < 1e-6   # ill-conditioned only at the one sample nearest 90°
    assert np.degrees(got[-1, 1]) == pytest.approx(99.0, abs=1e-9)


def test_leaving_joint_range_names_sample_and_time():
    t = np.linspace(0, 1, 101)
    path = np.column_stack([0 * t, np.radians(80 + 30 * t), 0 * t])     # pitch range is ±100°
    with pytest.raises(UnreachableError, match=r"sample 67 \(t = 0\.67 s\).*'pitch'"):
        inverse_kinematics(WRIST, forward_kinematics(WRIST, path), previous=path[0], times=t)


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
    assert np.max(np.abs(out.joint_vel - ref.joint_vel)) <= 1e-11
    assert np.max(np.abs(out.joint_acc - ref.joint_acc)) <= 1e-10
    assert out.info["min_singularity_distance_deg"] == pytest.approx(30.0, abs=1e-6)


def test_annotate_refuses_near_singular_path():
    ref = _trajectory(WRIST, 88.0)          # margin is 5°: closest approach 2°
    bare = Trajectory(t=ref.t, q=ref.q, omega=ref.omega, alpha=ref.alpha)
    with pytest.raises(UnreachableError, match=r"t = 1 s\).*2\.00 deg from its singularity"):
        annotate(bare, WRIST)


def test_annotate_check_rates():
    ref = _trajectory(WRIST, 30.0, T=0.5)
    with pytest.raises(UnreachableError, match="speed"):
        annotate(ref, WRIST, check_rates=True)


# ------------------------------------------------------------------------------------------ against MuJoCo


@pytest.mark.parametrize("wrist", [WRIST, ODD], ids=["default", "odd"])
def test_fk_and_jacobian_match_mujoco(wrist):
    from sim.model import build_model

    m = build_model(wrist)
    d = mujoco.MjData(m)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    rng = np.random.default_rng(7)
    j = rng.uniform(wrist.ranges[:, 0], wrist.ranges[:, 1], size=(50, 3))
    q = forward_kinematics(wrist, j)
    J = jacobian(wrist, j)
    jacr = np.zeros((3, m.nv))
    for k in range(len(j)):
        d.qpos[:] = j[k]
        mujoco.mj_forward(m, d)
        assert _same_rotation(d.site_xquat[sid][None], q[k:k + 1])[0] <= 1e-12
        assert np.max(np.abs(np.abs(d.site_xquat[sid] @ q[k]) - 1)) <= 1e-9
        mujoco.mj_jacSite(m, d, None, jacr, sid)
        assert np.max(np.abs(jacr - J[k])) <= 1e-12


# ------------------------------------------------------------------------------------------ config
def test_shipped_wrist_config():
    w = load_wrist()
    assert w.joint_names == ("yaw", "pitch", "roll")
    assert np.allclose(w.axes, [[0, 0, 1], [0, 1, 0], [1, 0, 0]])
    assert w.max_joint_velocity.tolist() == [4.0] * 3 and w.family == "tait_bryan"
    assert w.ranges[1, 1] > math.pi / 2             # pitch reaches ±90°: all orientations within 90° of home


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("\ntool:", "\ntool:\n  pos_m: [0, 0, 0]"), "unknown key 'pos_m'"),
    (lambda s: s.replace("singularity_margin_deg: 5.0", "singularity_margin_deg: 5.0\nbogus: 1"),
     "unknown key 'bogus'"),
    (lambda s: s.replace("axis: [0, 1, 0]", "axis: [0, 1, 1]"), "fit neither wrist family"),
    (lambda s: s.replace("range_deg: [-100, 100]", "range_deg: [100, -100]"), "low < high"),
    (lambda s: s.replace("axis: [0, 0, 1]", "axis: [0, 0]"), r"joints\[0\]\.axis"),
])
def test_bad_wrist_config_is_one_clear_line(tmp_path, edit, match):
    from trajgen.io.configs import config_path

    path = tmp_path / "w.yaml"
    path.write_text(edit(config_path("wrist.yaml").read_text()))
    with pytest.raises(InputError, match=match) as exc:
        load_wrist(path)
    assert "\n" not in str(exc.value)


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
