"""The wrist's kinematics of one sample in scalar arithmetic: the joint angles of one orientation nearest given
joints, their velocity, acceleration and jerk, and the singularity distance — for a live loop, where one
sample is computed per cycle and numpy's fixed cost per call would dominate.

The same mathematics as :mod:`trajgen.robot.kinematics` (see its module docstring and
:mod:`trajgen.robot.families`), on Python floats, with the same choices:

* angles: :math:`M = P R Q` with :math:`P = B^T R_\\text{base}^T`, :math:`Q = R_\\text{tool}^T B` fixed per wrist,
  read as Euler angles of the family, both branches; of both branches and every turn
  :math:`n \\in \\{-3, \\dots, 3\\}` inside the joint ranges, the one nearest the reference (squared distances
  add per joint, so each joint takes its nearest turn); at an exactly singular sample (``cond < 1e-12``) the
  point of the determined line :math:`a + \\kappa c = \\sigma` nearest the reference; two Newton steps when the
  axes are off their family;
* rates: :math:`\\dot q = J^{-1}\\omega`, :math:`\\ddot q = J^{-1}(\\alpha - \\dot J \\dot q)`,
  :math:`\\dddot q = J^{-1}(\\dot\\alpha - 2\\dot J \\ddot q - \\ddot J \\dot q)` with
  :math:`J^{-1} = [u_2 \\times u_3,\\ u_3 \\times u_1,\\ u_1 \\times u_2]^T / \\det J` (the adjugate); at an exactly
  singular J (:math:`|\\det J| \\le 10^{-12}`) the batched routine's pseudo-inverse, never NaN;
* singularity distance of an orientation without its angles: the middle angle's distance from its singular
  value is the same on both branches and every turn, :math:`\\operatorname{atan2}(\\sqrt{M_{00}^2 + M_{01}^2},
  |M_{02}|)` (Tait–Bryan) or :math:`\\operatorname{atan2}(\\sqrt{M_{01}^2 + M_{02}^2}, |M_{00}|)` (proper Euler):
  with :math:`P^T e_0 = u_1` (the first joint's world axis) and :math:`v = R\\,Q e_2` (Tait–Bryan) or
  :math:`R\\,Q e_0` (proper Euler) — the third axis's direction as the tool carries it — it is the angle between
  the lines of :math:`u_1` and :math:`v`, zero where the first and third axes line up. Along a geodesic v turns
  on a cone and the least angle has a closed form (:func:`geodesic_singularity_distance`). With axes off their
  family (by at most 1e-6 rad) this reading is off by as much.

Failures (a sample outside the joint ranges) are raised by the batched routine itself, so the message is the same.
"""

from __future__ import annotations

import dataclasses
import math

from scipy.spatial.transform import Rotation

from trajgen.robot import families, kinematics
from trajgen.robot.wrist import Wrist

PI = math.pi
TWO_PI = 2.0 * math.pi
TURNS = range(-3, 4)
SINGULAR_COND = 1e-12          # as kinematics.inverse_kinematics
SINGULAR_DET = 1e-12           # as kinematics._Inverse
POLISH_DEFECT = 1e-14          # as kinematics.inverse_kinematics
POLISH_DET = 1e-6              # as kinematics._polish


@dataclasses.dataclass(frozen=True)
class SampleWrist:
    """A wrist's constants as Python floats: ``P``, ``Q`` (quaternions), the world axes at zero, ranges, home,
    and the limits (the fields of :class:`~trajgen.robot.wrist.Wrist` of the same names, as tuples)."""

    wrist: Wrist
    tait_bryan: bool
    s: float
    P: tuple                    # quaternion of P = Bᵀ R_baseᵀ
    Q: tuple                    # quaternion of Q = R_toolᵀ B
    axes: tuple                 # world axes at zero: R_base w_k
    base_axes: tuple            # axes in the base frame, for the forward kinematics of the Newton steps
    base_quat: tuple
    tool_quat: tuple
    lo: tuple
    hi: tuple
    home: tuple
    carried: tuple              # Q e_2 (Tait–Bryan) or Q e_0 (proper Euler): the tool-carried third axis
    polish: bool
    singularity_margin: float
    max_joint_velocity: tuple
    max_joint_acceleration: tuple
    max_joint_jerk: tuple | None


def sample_wrist(wrist: Wrist) -> SampleWrist:
    """The constants of :class:`SampleWrist` for ``wrist``."""
    B, s = families.basis(wrist.axes, wrist.family)
    rb = kinematics._quat_to_mat(wrist.base_quat)
    rt = kinematics._quat_to_mat(wrist.tool_quat)
    floats = lambda v: tuple(float(x) for x in v)   # noqa: E731
    rows = lambda m: tuple(floats(r) for r in m)   # noqa: E731
    quat = lambda m: tuple(Rotation.from_matrix(m).as_quat(scalar_first=True).tolist())   # noqa: E731
    return SampleWrist(
        wrist=wrist, tait_bryan=wrist.family == families.TAIT_BRYAN, s=float(s), P=quat(B.T @ rb.T),
        Q=quat(rt.T @ B), axes=rows(wrist.axes @ rb.T), base_axes=rows(wrist.axes),
        base_quat=tuple(float(x) for x in wrist.base_quat), tool_quat=tuple(float(x) for x in wrist.tool_quat),
        lo=tuple(float(x) for x in wrist.ranges[:, 0]), hi=tuple(float(x) for x in wrist.ranges[:, 1]),
        home=tuple(float(x) for x in wrist.home_joints),
        carried=tuple(float(x) for x in (rt.T @ B)[:, 2 if wrist.family == families.TAIT_BRYAN else 0]),
        polish=families.defect(wrist.axes, wrist.family) > POLISH_DEFECT,
        singularity_margin=float(wrist.singularity_margin), max_joint_velocity=floats(wrist.max_joint_velocity),
        max_joint_acceleration=floats(wrist.max_joint_acceleration),
        max_joint_jerk=None if wrist.max_joint_jerk is None else floats(wrist.max_joint_jerk))


# ------------------------------------------------------------------------------------------ small algebra
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _axpy(a, x, y):
    """a x + y."""
    return (a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2])


def _rodrigues(axis, angle, v):
    c, s = math.cos(angle), math.sin(angle)
    k = _dot(axis, v) * (1.0 - c)
    ax = _cross(axis, v)
    return (v[0] * c + ax[0] * s + axis[0] * k, v[1] * c + ax[1] * s + axis[1] * k,
            v[2] * c + ax[2] * s + axis[2] * k)


def _quat_mat(q):
    """The rotation matrix of unit quaternion ``q``, as rows."""
    w, x, y, z = q
    xx, yy, zz, xy, xz, yz, wx, wy, wz = x * x, y * y, z * z, x * y, x * z, y * z, w * x, w * y, w * z
    return ((1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)),
            (2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)),
            (2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)))


def _qmul(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw)


def wrap(x: float) -> float:
    """An angle into [−π, π) (as ``trajgen.robot.families.wrap``)."""
    return (x + PI) % TWO_PI - PI


# ------------------------------------------------------------------------------------------ angles
def _wrist_matrix(sw: SampleWrist, q):
    """M = P R(q) Q, the canonical Euler rotation of orientation ``q`` (normalised here); P and Q are rotations,
    held as quaternions, so M is the matrix of one quaternion product."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return _quat_mat(_qmul(_qmul(sw.P, (q[0] / n, q[1] / n, q[2] / n, q[3] / n)), sw.Q))


def _euler_angles(M, tait_bryan: bool):
    """Both branches ``(first, second)`` in [−π, π), ``cond``, ``sigma``, ``kappa`` (as
    :func:`trajgen.robot.families.euler_angles` of one matrix)."""
    if tait_bryan:
        cond = math.hypot(M[0][0], M[0][1])
        a, b, c = math.atan2(-M[1][2], M[2][2]), math.atan2(M[0][2], cond), math.atan2(-M[0][1], M[0][0])
        kappa = -1.0 if M[0][2] < 0 else 1.0
        sigma = kappa * math.atan2(M[1][0] + kappa * M[2][1], M[1][1] - kappa * M[2][0])
        second_b = PI - b
    else:
        cond = math.hypot(M[0][1], M[0][2])
        a, b, c = math.atan2(M[1][0], -M[2][0]), math.atan2(cond, M[0][0]), math.atan2(M[0][1], M[0][2])
        kappa = -1.0 if M[0][0] < 0 else 1.0
        sigma = math.atan2(M[2][1] - kappa * M[1][2], M[1][1] + kappa * M[2][2])
        second_b = -b
    r = wrap(sigma - a - kappa * c)
    a, c = a + 0.5 * r, c + kappa * 0.5 * r
    return ((wrap(a), wrap(b), wrap(c)), (wrap(a + PI), wrap(second_b), wrap(c + PI))), cond, sigma, kappa


def _nearest_on_singular(x, ref, sigma: float, kappa: float, s: float):
    """The point of a + κc = σ nearest ``ref`` (as :func:`trajgen.robot.kinematics._nearest_on_singular`)."""
    ap, cp = ref[0], s * ref[2]
    r = wrap(sigma - ap - kappa * cp)
    return (wrap(ap + 0.5 * r), x[1], wrap(s * (cp + kappa * 0.5 * r)))


def _turn(c: float, ref: float) -> float:
    """Of c + 2πn, n in −3..3, the one nearest ``ref``."""
    return c + TWO_PI * min(3.0, max(-3.0, round((ref - c) / TWO_PI)))


def _nearest_turn(c: float, lo: float, hi: float, ref: float):
    """Of c + 2πn, n in −3..3, inside [lo, hi], the one nearest ``ref`` (the smallest n on a tie); None if none."""
    x = _turn(c, ref)
    if lo <= x <= hi:
        return x
    best = None
    for n in TURNS:
        x = c + TWO_PI * n
        if lo <= x <= hi and (best is None or abs(x - ref) < abs(best - ref)):
            best = x
    return best


def _nearest_branch(sw: SampleWrist, branches, ref, bounded: bool):
    """Of both branches and their turns (inside the ranges if ``bounded``), the joints nearest ``ref`` (branch 0
    on a tie); None if none fits."""
    lo, hi = sw.lo, sw.hi
    best, best_d = None, math.inf
    for a, b, c in branches:
        if bounded:
            x = (_nearest_turn(a, lo[0], hi[0], ref[0]), _nearest_turn(b, lo[1], hi[1], ref[1]),
                 _nearest_turn(c, lo[2], hi[2], ref[2]))
            if None in x:
                continue
        else:
            x = (_turn(a, ref[0]), _turn(b, ref[1]), _turn(c, ref[2]))
        d = math.sqrt((x[0] - ref[0]) ** 2 + (x[1] - ref[1]) ** 2 + (x[2] - ref[2]) ** 2)
        if d < best_d:
            best, best_d = x, d
    return best


def joints_nearest(sw: SampleWrist, q, reference=None, *, bounded: bool = True) -> tuple:
    """Joint angles reaching orientation ``q`` (4 floats, scalar-first) nearest ``reference`` (default the
    wrist's home): ``kinematics.inverse_kinematics(wrist, [q], reference)[0]`` as a tuple. ``bounded=False``
    ignores the joint ranges (a wrist with unlimited joints). Raises UnreachableError as the batched routine."""
    ref = sw.home if reference is None else reference
    branches, cond, sigma, kappa = _euler_angles(_wrist_matrix(sw, q), sw.tait_bryan)
    s = sw.s
    branches = [(a, b, s * c) for a, b, c in branches]
    if cond < SINGULAR_COND:
        branches = [_nearest_on_singular(C, ref, sigma, kappa, s) for C in branches]
    joints = _nearest_branch(sw, branches, ref, bounded)
    if joints is not None and sw.polish:
        joints = _polish(sw, q, joints)
    if joints is None or (bounded and not all(sw.lo[k] - 1e-12 <= joints[k] <= sw.hi[k] + 1e-12 for k in range(3))):
        kinematics.inverse_kinematics(sw.wrist, [q], reference)      # raises UnreachableError with its message
        raise AssertionError("the scalar and batched inverse kinematics disagree on reachability")
    return joints


def _forward(sw: SampleWrist, joints):
    """q_base ⊗ q_1 ⊗ q_2 ⊗ q_3 ⊗ q_tool, non-negative scalar part."""
    q = sw.tool_quat
    for k in (2, 1, 0):
        h = 0.5 * joints[k]
        sh = math.sin(h)
        w = sw.base_axes[k]
        q = _qmul((math.cos(h), sh * w[0], sh * w[1], sh * w[2]), q)
    q = _qmul(sw.base_quat, q)
    return q if q[0] >= 0 else (-q[0], -q[1], -q[2], -q[3])


def _polish(sw: SampleWrist, q, joints, steps: int = 2):
    """Newton steps q += J⁻¹ e on the exact kinematics (as :func:`trajgen.robot.kinematics._polish`)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q = (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
    for _ in range(steps):
        f = _forward(sw, joints)
        d = _qmul(q, (f[0], -f[1], -f[2], -f[3]))
        g = -2.0 if d[0] < 0 else 2.0
        u = world_axes(sw, joints)
        det = _dot(u[0], _cross(u[1], u[2]))
        if abs(det) > POLISH_DET:
            dq = _apply(_inverse(u, det), (g * d[1], g * d[2], g * d[3]))
            joints = (joints[0] + dq[0], joints[1] + dq[1], joints[2] + dq[2])
    return joints


# ------------------------------------------------------------------------------------------ rates
def world_axes(sw: SampleWrist, joints):
    """The current world joint axes (u_1, u_2, u_3), the columns of the Jacobian."""
    w0, w1, w2 = sw.axes
    return w0, _rodrigues(w0, joints[0], w1), _rodrigues(w0, joints[0], _rodrigues(w1, joints[1], w2))


def _inverse(u, det: float):
    """The rows of J⁻¹ for J = [u_1 u_2 u_3], its adjugate over det J: u_2 × u_3, u_3 × u_1, u_1 × u_2."""
    u1, u2, u3 = u
    f = 1.0 / det
    return tuple((c[0] * f, c[1] * f, c[2] * f) for c in (_cross(u2, u3), _cross(u3, u1), _cross(u1, u2)))


def _apply(rows, v):
    return (_dot(rows[0], v), _dot(rows[1], v), _dot(rows[2], v))


def joint_rates(sw: SampleWrist, joints, omega, alpha, jerk):
    """``(qd, qdd, qddd)`` of one sample as tuples: ``kinematics.joint_rates`` of one row (see module)."""
    u1, u2, u3 = u = world_axes(sw, joints)
    det = _dot(u1, _cross(u2, u3))
    if abs(det) <= SINGULAR_DET:                       # exactly singular: the batched pseudo-inverse
        rates = kinematics.joint_rates(sw.wrist, [joints], [omega], [alpha], [jerk])
        return tuple(tuple(float(x) for x in r[0]) for r in rates)
    inv = _inverse(u, det)
    qd = _apply(inv, omega)
    w1 = (qd[0] * u1[0], qd[0] * u1[1], qd[0] * u1[2])                # the angular velocities carrying u_2, u_3
    w2 = _axpy(qd[1], u2, w1)
    u2d, u3d = _cross(w1, u2), _cross(w2, u3)
    qdd = _apply(inv, _axpy(-qd[2], u3d, _axpy(-qd[1], u2d, alpha)))
    w1d = (qdd[0] * u1[0], qdd[0] * u1[1], qdd[0] * u1[2])
    w2d = _axpy(qd[1], u2d, _axpy(qdd[1], u2, w1d))
    u2dd = _axpy(1.0, _cross(w1d, u2), _cross(w1, u2d))
    u3dd = _axpy(1.0, _cross(w2d, u3), _cross(w2, u3d))
    rhs = _axpy(-qd[2], u3dd, _axpy(-qd[1], u2dd, _axpy(-2.0 * qdd[2], u3d, _axpy(-2.0 * qdd[1], u2d, jerk))))
    return qd, qdd, _apply(inv, rhs)


# ------------------------------------------------------------------------------------------ singularity
def singularity_distance(sw: SampleWrist, middle: float) -> float:
    """The middle joint's angle (rad) from its nearest singular value (as
    ``trajgen.robot.families.singularity_distance``)."""
    r = middle % PI
    return abs(r - 0.5 * PI) if sw.tait_bryan else min(r, PI - r)


def _line_distance(u, v) -> float:
    """The angle (rad) between the lines of unit vectors ``u`` and ``v``, in [0, π/2]."""
    return math.atan2(math.sqrt(sum(c * c for c in _cross(u, v))), abs(_dot(u, v)))


def geodesic_singularity_distance(sw: SampleWrist, q, rotvec) -> float:
    """The least singularity distance (rad) over the geodesic ``exp(t·rotvec) ⊗ q``, t in [0, 1] (see module):
    the angle between the first joint's world axis u_1 and the line of the tool-carried v(φ) = Rot(ê, φ) v_0,
    φ in [0, |rotvec|], whose cosine f(φ) = A + B cos φ + C sin φ, with A = (u_1·ê)(ê·v_0), B = u_1·v_0 − A and
    C = u_1·(ê × v_0), is largest in magnitude at an end or where f' = 0: φ = atan2(C, B) or that plus π."""
    u1 = sw.axes[0]
    v0 = _rotate(q, sw.carried)
    theta = math.sqrt(_dot(rotvec, rotvec))
    if theta == 0.0:
        return _line_distance(u1, v0)
    e = (rotvec[0] / theta, rotvec[1] / theta, rotvec[2] / theta)
    A = _dot(u1, e) * _dot(e, v0)
    stationary = math.atan2(_dot(u1, _cross(e, v0)), _dot(u1, v0) - A) % TWO_PI
    phis = [0.0, theta] + [x for x in (stationary, (stationary + PI) % TWO_PI) if x < theta]
    return min(_line_distance(u1, _rodrigues(e, phi, v0)) for phi in phis)


def _rotate(q, v):
    """R(q) v for a quaternion ``q`` (normalised here)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    R = _quat_mat((q[0] / n, q[1] / n, q[2] / n, q[3] / n))
    return (_dot(R[0], v), _dot(R[1], v), _dot(R[2], v))
