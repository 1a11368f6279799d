"""Quaternions (scalar-first) against scipy's Rotation: products, double cover, rates, input forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat

unit_quats = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: np.asarray(v) / np.linalg.norm(v))


@settings(max_examples=100, deadline=None)
@given(unit_quats, unit_quats)
def test_multiply_is_scipy_composition(p, q):
    ours = quat.multiply(p, q)
    ref = (Rotation.from_quat(p, scalar_first=True) * Rotation.from_quat(q, scalar_first=True))
    assert quat.rotation_angle(ours, ref.as_quat(scalar_first=True)) <= 1e-7
    np.testing.assert_allclose(np.linalg.norm(ours), 1, atol=1e-14)
    np.testing.assert_allclose(quat.multiply(q, quat.conjugate(q)), [1, 0, 0, 0], atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(unit_quats, unit_quats)
def test_rotation_angle_is_scipy_magnitude_and_sign_blind(p, q):
    ref = (Rotation.from_quat(q, scalar_first=True) * Rotation.from_quat(p, scalar_first=True).inv()).magnitude()
    got = quat.rotation_angle(p, q)
    # arccos-based magnitude loses precision near 0 and π; 1e-7 is far above that, far below any error
    assert got == pytest.approx(ref, abs=1e-7)
    assert quat.rotation_angle(-p, q) == got
    assert 0 <= got <= np.pi


@settings(max_examples=50, deadline=None)
@given(st.lists(unit_quats, min_size=2, max_size=30), st.lists(st.booleans(), min_size=30, max_size=30))
def test_align_signs(qs, flips):
    q = np.array(qs)
    signed = q * np.where(np.array(flips[:len(q)]), -1.0, 1.0)[:, None]
    a = quat.align_signs(signed)
    np.testing.assert_array_equal(a[0], signed[0])  # first keeps its sign
    assert np.all(np.einsum("ij,ij->i", a[1:], a[:-1]) >= 0)
    # same rotations, each only flipped
    assert np.all(np.isclose(np.abs(np.einsum("ij,ij->i", a, signed)), 1.0))
    # every aligned step is the short way: S³ distance = half the rotation angle ≤ π/2
    d = 2 * np.arctan2(np.linalg.norm(a[1:] - a[:-1], axis=1), np.linalg.norm(a[1:] + a[:-1], axis=1))
    np.testing.assert_allclose(2 * d, quat.rotation_angle(a[:-1], a[1:]), atol=1e-12)


def test_align_signs_175_degrees():
    r = Rotation.from_rotvec(np.outer(np.arange(6), [0, 0, np.deg2rad(175)]))
    q = r.as_quat(scalar_first=True) * np.array([1, -1, 1, -1, 1, -1])[:, None]
    a = quat.align_signs(q)
    steps = quat.multiply(a[1:], quat.conjugate(a[:-1]))
    # w ≥ 0: a 175° rotation, not the −185° long way; axis +z
    assert np.all(steps[:, 0] > 0)
    np.testing.assert_allclose(2 * np.arccos(steps[:, 0]), np.deg2rad(175), atol=1e-12)
    np.testing.assert_allclose(steps[:, 1:3], 0, atol=1e-15)
    assert np.all(steps[:, 3] > 0)


@settings(max_examples=60, deadline=None)
@given(unit_quats, st.lists(st.floats(-3, 3), min_size=3, max_size=3),
       st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_rates_round_trip_and_world_frame(q, w, a):
    w, a = np.array(w), np.array(a)
    qd, qdd = quat.derivatives_from_rates(q, w, a)
    np.testing.assert_allclose(quat.angular_velocity(q, qd), w, atol=1e-12)
    np.testing.assert_allclose(quat.angular_acceleration(q, qdd), a, atol=1e-12)
    # tangency (|q| = 1 preserved): ⟨q, q̇⟩ = 0, ⟨q, q̈⟩ = −|q̇|²
    assert abs(np.dot(q, qd)) <= 1e-13
    assert np.dot(q, qdd) == pytest.approx(-np.dot(qd, qd), abs=1e-12)
    # world frame: q(t) = exp(ω t) ⊗ q₀ (rotation applied after q₀)
    h = 1e-6
    plus = (Rotation.from_rotvec(w * h) * Rotation.from_quat(q, scalar_first=True)).as_quat(scalar_first=True)
    minus = (Rotation.from_rotvec(-w * h) * Rotation.from_quat(q, scalar_first=True)).as_quat(scalar_first=True)
    plus *= np.sign(np.dot(plus, q))
    minus *= np.sign(np.dot(minus, q))
    # FD error h²|ω|³/48 + rounding ε/h ≈ 1e-10
    np.testing.assert_allclose((plus - minus) / (2 * h), qd, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40))
def test_sampler_rates_are_the_vector_part_of_full_products(seed, n):
    """world_rates_into (the sampler's in-place form) against the full products with the conjugate:
    ω = 2 vec(q̇ q*), α = 2 vec(q̈ q*), jerk = 2 vec(q⃛ q* + q̈ q̇*), on component-major (strided) inputs."""
    rng = np.random.default_rng(seed)
    q, qd, qdd, qddd = (rng.normal(size=(4, n)).T for _ in range(4))  # (n, 4) views, as the evaluators give
    out = [np.full((n, 3), np.nan) for _ in range(3)]
    quat.world_rates_into(out, q, qd, qdd, qddd)
    vec = lambda a, b: quat.multiply(a, quat.conjugate(b))[:, 1:]  # noqa: E731
    scale = np.abs(np.stack([q, qd, qdd, qddd])).max() ** 2
    np.testing.assert_allclose(out[0], 2 * vec(qd, q), rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(out[1], 2 * vec(qdd, q), rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(out[2], 2 * (vec(qddd, q) + vec(qdd, qd)), rtol=0, atol=2e-14 * scale)
    np.testing.assert_array_equal(out[0], quat.angular_velocity(q, qd))
    np.testing.assert_array_equal(out[2], quat.angular_jerk(q, qd, qdd, qddd))


def test_as_quaternions_forms():
    r = Rotation.from_rotvec([[0.1, 0.2, 0.3], [-1.0, 0.5, 2.0], [0, 0, 3.0]])
    wxyz = r.as_quat(scalar_first=True)
    np.testing.assert_allclose(quat.as_quaternions(wxyz), wxyz, atol=1e-15)
    np.testing.assert_allclose(quat.as_quaternions(r.as_quat(), scalar_first=False), wxyz, atol=1e-15)
    np.testing.assert_allclose(quat.as_quaternions(r), wxyz, atol=1e-15)
    m = quat.as_quaternions(r.as_matrix())
    assert np.all(quat.rotation_angle(m, wxyz) <= 1e-12)
    np.testing.assert_allclose(quat.as_quaternions(2.5 * wxyz, normalize=True), wxyz, atol=1e-15)
    assert quat.as_quaternions(Rotation.from_rotvec([0, 0, 1.0])).shape == (1, 4)


def test_non_unit_norm_shown():
    with pytest.raises(InputError, match=r"waypoint 1: quaternion norm is 1\.1, not 1"):
        quat.as_quaternions([[1, 0, 0, 0], [1.1, 0, 0, 0]])
    # within 1e-6 is accepted and normalised
    q = quat.as_quaternions([[1 + 5e-7, 0, 0, 0], [0, 1, 0, 0]])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)


@pytest.mark.parametrize("data, match", [
    ([[1, 0, 0, 0], [0, 0, 0, 0]], "waypoint 1: quaternion is zero"),
    ([[1, 0, 0, 0], [np.nan, 0, 0, 0]], "waypoint 1: quaternion has a non-finite"),
    ([[1, 0, 0, 0], [np.inf, 0, 0, 0]], "non-finite"),
    ([[1, 0, 0], [0, 1, 0]], r"\(N, 4\)"),
    ([1, 0, 0, 0], r"\(N, 4\)"),
])
def test_bad_quaternions(data, match):
    with pytest.raises(InputError, match=match):
        quat.as_quaternions(data)
    with pytest.raises(InputError, match=match):
        quat.as_quaternions(data, normalize=True)


def test_zero_rejected_even_with_normalize():
    with pytest.raises(InputError, match="zero"):
        quat.as_quaternions([[0, 0, 0, 0], [1, 0, 0, 0]], normalize=True)


@pytest.mark.parametrize("m, match", [
    (np.diag([1.0, 1.0, -1.0]), "not a rotation"),
    (np.diag([1.0, 2.0, 1.0]), "not a rotation"),
    (np.full((3, 3), np.nan), "non-finite"),
])
def test_bad_matrices(m, match):
    with pytest.raises(InputError, match=match):
        quat.as_quaternions(np.stack([np.eye(3), m]))


@settings(max_examples=300, deadline=None)
@given(unit_quats, st.lists(st.floats(-10, 10), min_size=9, max_size=9))
def test_body_rates_are_scipys_inverse_rotation_and_the_rates_of_the_body_frame(q, v):
    """ω_b = Rᵀω, α_b = Rᵀα and α̇_b = Rᵀα̇ − ω_b × α_b, against scipy's rotation and against the body rates
    computed from the quaternion derivatives directly: ω_b = 2 vec(q* ⊗ q̇), α_b = 2 vec(q* ⊗ q̈),
    α̇_b = 2 vec(q* ⊗ q⃛ + q̇* ⊗ q̈)."""
    q = np.asarray(q) / np.linalg.norm(q)
    omega, alpha, jerk = np.reshape(v, (3, 3))
    wb, ab, jb = quat.body_rates(q, omega, alpha, jerk)
    R = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose(wb, R.inv().apply(omega), atol=1e-12)
    np.testing.assert_allclose(ab, R.inv().apply(alpha), atol=1e-12)
    # quaternion derivatives of these world rates (q̇ = ½ ω ⊗ q, differentiated twice), then the body form
    pure = [np.concatenate([[0.0], x]) for x in (omega, alpha, jerk)]
    qd = 0.5 * quat.multiply(pure[0], q)
    qdd = 0.5 * (quat.multiply(pure[1], q) + quat.multiply(pure[0], qd))
    qddd = 0.5 * (quat.multiply(pure[2], q) + 2 * quat.multiply(pure[1], qd) + quat.multiply(pure[0], qdd))
    c = quat.conjugate(q)
    np.testing.assert_allclose(wb, 2 * quat.multiply(c, qd)[1:], atol=1e-11)
    np.testing.assert_allclose(ab, 2 * quat.multiply(c, qdd)[1:], atol=1e-10)
    np.testing.assert_allclose(jb, 2 * (quat.multiply(c, qddd) + quat.multiply(quat.conjugate(qd), qdd))[1:],
                               atol=1e-9)
