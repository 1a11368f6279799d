"""Exact orientation kinematics of the 3-DOF wrist: forward, inverse, Jacobian, joint rates, singularity.

Both wrist families of :mod:`trajgen.robot.families` — Tait–Bryan (three orthogonal axes) and proper Euler (first
and third axes parallel at zero) — share everything here except how the Euler angles are read.

Forward kinematics (product of exponentials, orientation part, :mod:`trajgen.robot.wrist`):

.. math:: R(q) = R_\\text{base} R_1 R_2 R_3 R_\\text{tool},\\qquad R_k = \\operatorname{Rot}(w_k, q_k).

Inverse kinematics by change of basis: :math:`M = B^T R_\\text{base}^T R R_\\text{tool}^T B` is an x–y–z
(Tait–Bryan) or x–y–x (proper Euler) Euler rotation of angles :math:`(q_1, q_2, s q_3)`, read exactly with
``atan2``; each family has two branches and each angle is defined modulo :math:`2\\pi`. Along a trajectory the
branch and the turn are chosen nearest the previous sample, so the joint path is continuous and unwrapped. At
an exactly singular sample only :math:`\\sigma = q_1 + \\kappa s q_3` is determined; the point of that family
nearest the previous sample (or ``previous`` for the first) is taken. Axes up to 1e-6 rad off their family (a
model written with 6–7 digits) are accepted: two Newton steps on the exact product of exponentials,
:math:`q \\mathrel{+}= J^{-1} e` with :math:`e` the world rotation vector to the target, polish the closed-form
angles to rounding.

World-frame angular Jacobian: joint ``k`` turns about its current world axis
:math:`u_k = R_\\text{base} R_1 \\cdots R_{k-1} w_k`, so :math:`\\omega = J \\dot q` with :math:`J = [u_1\\;u_2\\;u_3]`.
Differentiating, :math:`\\dot u_1 = 0`, :math:`\\dot u_2 = (\\dot q_1 u_1) \\times u_2`,
:math:`\\dot u_3 = (\\dot q_1 u_1 + \\dot q_2 u_2) \\times u_3` — each axis is carried by the angular velocity of
the bodies before it. Hence :math:`\\dot q = J^{-1}\\omega`, :math:`\\ddot q = J^{-1}(\\alpha - \\dot J \\dot q)`.

Singularity: :math:`\\det J = \\det[w_1, w_2, R_2 w_3]`, :math:`\\pm\\cos q_2` (Tait–Bryan: middle joint at ±90°) or
:math:`\\pm\\sin q_2` (proper Euler: middle joint at 0 or 180°, the zero pose); in both the first and third axes
line up. :func:`singularity_distance` is :math:`\\arcsin|\\det J|`, the middle joint's angle from its nearest
singular value, computed from the angle. Joint speeds grow like :math:`|\\omega| / |\\det J|` near it; exactly
at it the rates are the minimum-norm least-squares solution :math:`J^+\\omega` (exact when ω lies in the span of
the axes, e.g. at rest), never NaN. :func:`annotate` refuses paths within the wrist's ``singularity_margin``,
naming the first offending sample; outside the margin the planner's timing keeps the joints within their
velocity, acceleration and jerk limits, so it slows down as the path nears the singularity.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError, UnreachableError
from trajgen.geometry.quaternion import multiply as _qmul
from trajgen.robot import families
from trajgen.robot.families import basis, euler_angles, wrap
from trajgen.robot.wrist import Wrist
from trajgen.samples.trajectory import Trajectory

TWO_PI = 2.0 * np.pi


# ------------------------------------------------------------------------------------------ quaternion helpers
def _axis_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def _joints_array(joints, name="joints") -> np.ndarray:
    arr = np.asarray(joints, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3) (one column per wrist joint), got {arr.shape}")
    return arr


# ------------------------------------------------------------------------------------------ forward
def forward_kinematics(wrist: Wrist, joints) -> np.ndarray:
    """Tool orientations (N, 4), scalar-first, with non-negative scalar part:
    ``q = q_base ⊗ q1 ⊗ q2 ⊗ q3 ⊗ q_tool``."""
    j = _joints_array(joints)
    q = wrist.tool_quat[None, :]
    for k in (2, 1, 0):
        q = _qmul(_axis_quat(wrist.axes[k], j[:, k]), q)
    q = _qmul(wrist.base_quat[None, :], q)
    return np.where(q[:, :1] < 0, -q, q)


# ------------------------------------------------------------------------------------------ inverse
def _principal(wrist: Wrist, q: np.ndarray):
    """Both IK branches (N, 2, 3) as joint values in (−π, π], the conditioning |det J|-like ``cond``, and
    for exactly singular samples the determined ``sigma`` = q1 + kappa·s·q3 (see :mod:`trajgen.robot.families`)."""
    B, s = basis(wrist.axes, wrist.family)
    R = _quat_to_mat(wrist.base_quat).T @ _quat_to_mat(q) @ _quat_to_mat(wrist.tool_quat).T
    C, cond, sigma, kappa = euler_angles(B.T @ R @ B, wrist.family)
    C[..., 2] *= s
    return C, cond, sigma, kappa, s


def _nearest_on_singular(x: np.ndarray, prev: np.ndarray, sigma: float, kappa: float, s: float) -> np.ndarray:
    """At a singular sample only a + κc = σ is determined (a = q1, c = s·q3): the point of that line nearest
    ``prev``, a = a_p + r/2, c = c_p + κ r/2 with r = wrap(σ − a_p − κ c_p) (orientation error ≤ 1e-12)."""
    ap, cp = prev[0], s * prev[2]
    r = wrap(sigma - ap - kappa * cp)
    out = x.copy()
    out[0], out[2] = wrap(ap + 0.5 * r), wrap(s * (cp + kappa * 0.5 * r))
    return out


def _where(k: int, times) -> str:
    return f"sample {k}" + (f" (t = {_seconds(float(times[k]))} s)" if times is not None else "")


def _seconds(t: float) -> str:
    """A time for a message: four significant digits, or milliseconds on a clock far from 0 (a timestamp)."""
    return f"{t:.4g}" if abs(t) < 1e4 else f"{t:.3f}"


def _unit_quats(q, times) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 4 or len(q) == 0:
        raise InputError(f"orientations must have shape (N, 4), scalar-first, got {q.shape}")
    norms = np.linalg.norm(q, axis=1)
    bad = ~np.isfinite(norms) | (np.abs(norms - 1) > 1e-6)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InputError(f"orientation in {_where(k, times)} is not a unit quaternion (norm {norms[k]:.6g})")
    return q / norms[:, None]


def _first_sample(wrist: Wrist, C0: np.ndarray, ref: np.ndarray, times) -> tuple[np.ndarray, int]:
    """Of both branches and every turn n in −3..3 inside the joint ranges, the one nearest ``ref``."""
    lo, hi = wrist.ranges[:, 0], wrist.ranges[:, 1]
    n = np.arange(-3, 4)
    grid = TWO_PI * np.stack(np.meshgrid(n, n, n, indexing="ij"), -1).reshape(-1, 3)
    best, best_d, beta0 = None, np.inf, 0
    for beta in (0, 1):
        cand = C0[beta] + grid
        cand = cand[np.all((cand >= lo) & (cand <= hi), axis=1)]
        if len(cand):
            d = np.linalg.norm(cand - ref, axis=1)
            i = int(np.argmin(d))
            if d[i] < best_d:
                best, best_d, beta0 = cand[i], d[i], beta
    if best is None:
        raise UnreachableError(f"orientation in {_where(0, times)} needs joint angles {np.degrees(C0[0]).round(2)}"
                               f" deg outside the wrist's ranges: move the waypoint or widen range_deg")
    return best, beta0


def _branches(C: np.ndarray, beta0: int) -> np.ndarray:
    """Branch per sample, greedy nearest-to-previous; only samples where some branch would switch matter."""
    N = len(C)
    beta = np.full(N, beta0, dtype=int)
    if N < 2:
        return beta
    d = np.linalg.norm(wrap(C[1:, None, :, :] - C[:-1, :, None, :]), axis=-1)   # (N-1, from, to)
    switch = d[:, [0, 1], [1, 0]] < d[:, [0, 1], [0, 1]]                         # (N-1, from)
    cur, start = beta0, 1
    for e in np.flatnonzero(switch.any(axis=1)):                 # few: only close to the singularity
        beta[start:e + 1] = cur
        if switch[e, cur]:
            cur = 1 - cur
        beta[e + 1] = cur
        start = e + 1
    beta[start:] = cur
    return beta


def inverse_kinematics(wrist: Wrist, q, previous=None, *, times=None) -> np.ndarray:
    """Joint angles (N, 3) reaching tool orientations ``q`` (N, 4), continuous along the samples.

    The first sample takes the solution inside the joint ranges nearest ``previous`` (default: the wrist's
    ``home_joints``); every later sample the branch and turn nearest its predecessor, so angles are unwrapped
    across ±180°. Raises :class:`~trajgen.errors.UnreachableError` naming the first sample (and its time, if ``times`` is given)
    whose continuous solution leaves the joint ranges. Exact to rounding (≈1e-15 rad away from the
    singularity, where the first and third angles are ill-conditioned like eps / |det J|).
    """
    q = _unit_quats(q, times)
    C, cond, sigma, kappa, s = _principal(wrist, q)              # (N, 2, 3)
    ref = wrist.home_joints if previous is None else np.asarray(previous, dtype=float).reshape(3)
    singular = cond < 1e-12
    if singular[0]:
        C[0] = [_nearest_on_singular(C[0, b], ref, sigma[0], kappa[0], s) for b in (0, 1)]
    best, beta0 = _first_sample(wrist, C[0], ref, times)
    X = C[np.arange(len(q)), _branches(C, beta0)]               # (N, 3) principal values
    for k in np.flatnonzero(singular[1:]) + 1:
        X[k] = _nearest_on_singular(X[k], X[k - 1], sigma[k], kappa[k], s)
    approx = best + np.vstack([np.zeros(3), np.cumsum(wrap(np.diff(X, axis=0)), axis=0)])
    joints = X + TWO_PI * np.round((approx - X) / TWO_PI)      # exact principal value + whole turns
    joints[0] = best
    if families.defect(wrist.axes, wrist.family) > 1e-14:
        _polish(wrist, q, joints)
    lo, hi = wrist.ranges[:, 0] - 1e-12, wrist.ranges[:, 1] + 1e-12
    bad = np.any((joints < lo) | (joints > hi), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        j = int(np.argmax((joints[k] < lo) | (joints[k] > hi)))
        raise UnreachableError(
            f"{_where(k, times)}: joint {wrist.joint_names[j]!r} would reach {np.degrees(joints[k, j]):.2f} deg, "
            f"outside its range [{np.degrees(lo[j]):.1f}, {np.degrees(hi[j]):.1f}] deg: "
            "change the path or the joint range")
    return joints


def _polish(wrist: Wrist, q: np.ndarray, joints: np.ndarray, steps: int = 2) -> None:
    """Newton steps on the exact kinematics, in place: the closed form assumes exactly orthogonal / parallel
    axes, so axes off by δ (≤ 1e-6 rad) leave an orientation error ~δ; with e the world rotation vector from
    FK(q) to the target, ``q += J⁻¹ e`` converges quadratically (error ~δ² after one step, rounding after two).
    Samples near the singularity (|det J| ≤ 1e-6), where the step would be ill-conditioned, are left as they are."""
    for _ in range(steps):
        d = _qmul(q, forward_kinematics(wrist, joints) * np.array([1.0, -1.0, -1.0, -1.0]))
        e = 2.0 * np.where(d[:, :1] < 0, -d[:, 1:], d[:, 1:])   # rotation vector to first order (|e| ≲ 1e-6)
        J = _world_axes(wrist, joints)
        ok = np.abs(np.linalg.det(J)) > 1e-6
        joints[ok] += np.linalg.solve(J[ok], e[ok][..., None])[..., 0]


# ------------------------------------------------------------------------------------------ rates
# Per-sample 3-vectors are held as (3, N) component rows here: numpy's cross, solve and det carry a fixed
# overhead per call and per tiny matrix that dominates at these sizes; component arithmetic does not.
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of (3, N) component rows (either may be a (3, 1) constant)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _rodrigues(axis: np.ndarray, angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v c + (a × v) s + a (a · v)(1 − c): ``v`` (3, N) or a (3, 1) constant rotated about unit ``axis`` (3, 1)."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + _cross(axis, v) * s + axis * (_dot(axis, v) * (1 - c))


def _axes_rows(wrist: Wrist, j: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The current world axes u_1 (3, 1), u_2, u_3 (3, N) as component rows."""
    rb = _quat_to_mat(wrist.base_quat)
    w0, w1, w2 = (np.asarray(w, float)[:, None] for w in wrist.axes)
    u2 = _rodrigues(w0, j[:, 0], w1)
    u3 = _rodrigues(w0, j[:, 0], _rodrigues(w1, j[:, 1], w2))
    return rb @ w0, rb @ u2, rb @ u3


def _world_axes(wrist: Wrist, j: np.ndarray) -> np.ndarray:
    """Current world axes u_k (N, 3, 3), one per column."""
    u1, u2, u3 = _axes_rows(wrist, j)
    return np.stack([np.broadcast_to(u1, u2.shape), u2, u3]).transpose(2, 1, 0)


class _Inverse:
    """``J⁻¹ rhs`` per sample for J = [u_1 u_2 u_3], one J for several right-hand sides: LU (LAPACK, as
    ``np.linalg.solve``); at exactly singular J (|det J| ≤ 1e-12, det J = u_1 · (u_2 × u_3)) the minimum-norm
    least-squares J⁺ rhs instead (see the module docstring)."""

    def __init__(self, u1, u2, u3):
        self.J = np.stack([np.broadcast_to(u1, u2.shape), u2, u3]).transpose(2, 1, 0)
        self.ok = np.abs(_dot(u1, _cross(u2, u3))) > 1e-12
        self.all_ok = bool(self.ok.all())
        if not self.all_ok:
            self.pinv = np.linalg.pinv(self.J[~self.ok])
            self.J_ok = self.J[self.ok]

    def __call__(self, rhs: np.ndarray) -> np.ndarray:
        """J⁻¹ rhs for rhs (3, N) rows, as rows."""
        rhs = rhs.T
        if self.all_ok:
            return np.linalg.solve(self.J, rhs[..., None])[..., 0].T
        out = np.empty(rhs.shape)
        if len(self.J_ok):
            out[self.ok] = np.linalg.solve(self.J_ok, rhs[self.ok][..., None])[..., 0]
        out[~self.ok] = np.einsum("nij,nj->ni", self.pinv, rhs[~self.ok])
        return out.T


def _axis_rates(u1, u2, u3, qd):
    """u̇_2 = w_1 × u_2, u̇_3 = w_2 × u_3 with w_1 = q̇_1 u_1, w_2 = w_1 + q̇_2 u_2 (rows; qd (3, N))."""
    w1 = qd[0] * u1
    w2 = w1 + qd[1] * u2
    return w1, w2, _cross(w1, u2), _cross(w2, u3)


def _axis_accelerations(u1, u2, u3, qd, qdd, rates):
    """ü_2 = ẇ_1 × u_2 + w_1 × u̇_2, ü_3 = ẇ_2 × u_3 + w_2 × u̇_3, ẇ_1 = q̈_1 u_1, ẇ_2 = ẇ_1 + q̈_2 u_2 + q̇_2 u̇_2;
    ``rates`` are :func:`_axis_rates` of the same axes and q̇."""
    w1, w2, u2d, u3d = rates
    w1d = qdd[0] * u1
    w2d = w1d + qdd[1] * u2 + qd[1] * u2d
    return _cross(w1d, u2) + _cross(w1, u2d), _cross(w2d, u3) + _cross(w2, u3d)


def _columns(c2: np.ndarray, c3: np.ndarray) -> np.ndarray:
    """(N, 3, 3) with columns 0, c2, c3 (rows (3, N))."""
    return np.stack([np.zeros_like(c2), c2, c3]).transpose(2, 1, 0)


def jacobian(wrist: Wrist, joints) -> np.ndarray:
    """World-frame angular Jacobian (N, 3, 3): ``omega = J @ qdot``, columns the current joint axes."""
    return _world_axes(wrist, _joints_array(joints))


def jacobian_dot(wrist: Wrist, joints, joint_velocity) -> np.ndarray:
    """Time derivative of :func:`jacobian` (N, 3, 3): columns ``0``, ``(q̇1 u1) × u2``, ``(q̇1 u1 + q̇2 u2) × u3``."""
    j = _joints_array(joints)
    qd = _joints_array(joint_velocity, "joint_velocity").T
    return _columns(*_axis_rates(*_axes_rows(wrist, j), qd)[2:])


def jacobian_ddot(wrist: Wrist, joints, joint_velocity, joint_acceleration) -> np.ndarray:
    """Second time derivative of :func:`jacobian` (N, 3, 3).

    With w₁ = q̇₁u₁, w₂ = w₁ + q̇₂u₂ (the angular velocities carrying u₂ and u₃): u̇₂ = w₁ × u₂,
    u̇₃ = w₂ × u₃, hence ü₂ = ẇ₁ × u₂ + w₁ × u̇₂ and ü₃ = ẇ₂ × u₃ + w₂ × u̇₃ with ẇ₁ = q̈₁u₁ and
    ẇ₂ = ẇ₁ + q̈₂u₂ + q̇₂u̇₂ (u₁ is fixed).
    """
    j = _joints_array(joints)
    qd = _joints_array(joint_velocity, "joint_velocity").T
    qdd = _joints_array(joint_acceleration, "joint_acceleration").T
    u = _axes_rows(wrist, j)
    return _columns(*_axis_accelerations(*u, qd, qdd, _axis_rates(*u, qd)))


def joint_rates(wrist: Wrist, joints, omega, alpha, jerk=None):
    """Exact joint velocities, accelerations and, given the angular jerk, joint jerks.

    From ω = J q̇, α = J q̈ + J̇ q̇ and dα/dt = J q⃛ + 2 J̇ q̈ + J̈ q̇:
    ``qd = J⁻¹ω``, ``qdd = J⁻¹(α − J̇ qd)``, ``qddd = J⁻¹(jerk − 2 J̇ qdd − J̈ qd)``.
    Returns ``(qd, qdd)``, or ``(qd, qdd, qddd)`` when ``jerk`` is given. At an exactly singular sample
    ``J⁻¹`` is the pseudo-inverse (see the module docstring): finite, never NaN.
    """
    j = _joints_array(joints)
    omega = _joints_array(omega, "omega").T
    alpha = _joints_array(alpha, "alpha").T
    u = _axes_rows(wrist, j)
    inverse = _Inverse(*u)
    qd = inverse(omega)
    rates = _axis_rates(*u, qd)
    u2d, u3d = rates[2:]
    qdd = inverse(alpha - (qd[1] * u2d + qd[2] * u3d))        # J̇ q̇: J̇'s first column is zero
    if jerk is None:
        return qd.T, qdd.T
    jerk = _joints_array(jerk, "jerk").T
    u2dd, u3dd = _axis_accelerations(*u, qd, qdd, rates)
    rhs = jerk - 2.0 * (qdd[1] * u2d + qdd[2] * u3d) - (qd[1] * u2dd + qd[2] * u3dd)
    return qd.T, qdd.T, inverse(rhs).T


def singularity_distance(wrist: Wrist, joints) -> np.ndarray:
    """``arcsin|det J|`` (N,), rad: the middle joint's angle from its nearest singular value (±90° for a
    Tait–Bryan wrist, 0 or 180° for a proper-Euler wrist), computed exactly from the angle."""
    return families.singularity_distance(_joints_array(joints)[:, 1], wrist.family)


# ------------------------------------------------------------------------------------------ annotate
def annotate(trajectory: Trajectory, wrist: Wrist, *, previous=None, check_rates: bool = False) -> Trajectory:
    """A copy of ``trajectory`` with ``joints``, ``joint_velocity``, ``joint_acceleration`` for ``wrist``.

    The first sample starts nearest ``previous`` (default: the trajectory's own first joint row if it has
    one, else ``wrist.home_joints``). Raises :class:`~trajgen.errors.UnreachableError` naming the sample and time if the path breaks a joint
    range, or comes closer to the singularity than ``wrist.singularity_margin`` (joint speeds would grow
    without bound there). With ``check_rates`` also when a joint exceeds ``max_joint_velocity``,
    ``max_joint_acceleration`` or ``max_joint_jerk``. ``info["least_singularity_distance_deg"]`` records the
    closest approach; ``joint_names`` are the wrist's.
    """
    t = trajectory.t
    if previous is None and trajectory.joints is not None and trajectory.joints.shape[1] == 3:
        previous = trajectory.joints[0]
    joints = inverse_kinematics(wrist, trajectory.q, previous, times=t)
    dist = singularity_distance(wrist, joints)
    k = int(np.argmin(dist))
    if dist[k] < wrist.singularity_margin:
        where = families.SINGULAR_TEXT[wrist.family]
        raise UnreachableError(
            f"{_where(k, t)}: the wrist passes {np.degrees(dist[k]):.2f} deg from its singularity "
            f"(joint {wrist.joint_names[1]!r} at {where}), closer than the margin "
            f"{np.degrees(wrist.singularity_margin):.1f} deg: keep {wrist.joint_names[1]} away from {where}, "
            "or plan from limits with max_deviation (--max-deviation-deg) to let the path bend around it")
    rates = joint_rates(wrist, joints, trajectory.omega, trajectory.alpha, trajectory.jerk)
    qd, qdd = rates[:2]
    qddd = rates[2] if len(rates) > 2 else None
    if check_rates:
        checks = [(qd, wrist.max_joint_velocity, "velocity", "rad/s"),
                  (qdd, wrist.max_joint_acceleration, "acceleration", "rad/s²")]
        if qddd is not None and wrist.max_joint_jerk is not None:
            checks.append((qddd, wrist.max_joint_jerk, "jerk", "rad/s³"))
        for arr, lim, what, unit in checks:
            over = np.abs(arr) > lim * (1 + 1e-9)
            if np.any(over):
                i = int(np.argmax(over.any(axis=1)))
                jn = int(np.argmax(over[i]))
                raise UnreachableError(
                    f"{_where(i, t)}: joint {wrist.joint_names[jn]!r} {what} {abs(arr[i, jn]):.3g} {unit} exceeds "
                    f"its limit {lim[jn]:.3g} {unit}: slow the trajectory down")
    info = dict(trajectory.info)
    info["least_singularity_distance_deg"] = float(np.degrees(dist[k]))
    return dataclasses.replace(trajectory, joints=joints, joint_velocity=qd, joint_acceleration=qdd, joint_jerk=qddd,
                               joint_names=tuple(wrist.joint_names), info=info)


def trajectory_from_joints(wrist: Wrist, t, joints, joint_velocity, joint_acceleration,
                           info: dict | None = None) -> Trajectory:
    """The orientation trajectory of a joint path: ``q = FK(j)``, ``ω = J q̇``, ``α = J q̈ + J̇ q̇`` (exact)."""
    j = _joints_array(joints)
    qd = _joints_array(joint_velocity, "joint_velocity")
    qdd = _joints_array(joint_acceleration, "joint_acceleration")
    J = _world_axes(wrist, j)
    omega = np.einsum("nij,nj->ni", J, qd)
    alpha = np.einsum("nij,nj->ni", J, qdd) + np.einsum("nij,nj->ni", jacobian_dot(wrist, j, qd), qd)
    return Trajectory(t=t, q=forward_kinematics(wrist, j), omega=omega, alpha=alpha, joints=j, joint_velocity=qd,
                      joint_acceleration=qdd, joint_names=tuple(wrist.joint_names), info=dict(info or {}))
