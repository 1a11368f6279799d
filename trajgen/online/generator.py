r"""Online orientation generation: follow a target that may change every cycle, from any safe state, within
norm limits on the true angular velocity, acceleration and jerk, exactly on SO(3).

Each call of :meth:`trajgen.OnlineGenerator.step` advances one period :math:`h = 1/\text{rate}` with a
piecewise-constant world angular jerk :math:`u`, so :math:`α` is piecewise linear and :math:`ω` piecewise
quadratic in time, both continuous (no jumps, whatever the target does). The orientation is integrated
from :math:`\dot q = \tfrac12 ω ⊗ q` by the Magnus expansion of the polynomial ω over each piece (Iserles &
Nørsett 1999),

.. math:: q_{k+1} = \exp\!\big(\tfrac12 Ω\big) ⊗ q_k,\qquad
          Ω = ω h + α \tfrac{h^2}2 + u \tfrac{h^3}6
              - \tfrac{h^3}{12}\, ω × α - \tfrac{h^4}{24}\, ω × u - \tfrac{h^5}{120}\, α × u,

the exact first two Magnus terms (the integral of ω and half the double integral of its commutators) of a
piece of duration h; over a cycle of several pieces their sum plus half the commutators between pieces,
:math:`\tfrac12 \sum_{i>k} W_i × W_k` (:math:`W_i` the integral of ω over piece i), one exponential a cycle.
The rest is :math:`O(h^5 |ω|^2 |α|)` per period — below 1e-12 rad at 500 Hz, 5 rad/s and 40 rad/s². So the reported ω, α and jerk
*are* the rates of the sampled orientation; the limits are held on them (:mod:`trajgen.online.laws`: every
cycle's pieces keep them on their Bézier control points, which bounds |ω|, |α| and |jerk| everywhere in
between, and end in the safe set, from which braking keeps them), not on a
chart's rates.

Choice of the jerk, recomputed every cycle from the state (model-predictive; nothing stored between cycles):

1. the error :math:`e = \log(q_T ⊗ q^{-1})`, the world rotation vector from the output to the target, of
   angle at most π (the short way; the same for :math:`q_T` and :math:`-q_T`, and never a turn more), and
   the relative rate :math:`ν = ω - ω_T`;
2. a stop under way along a straight line (ν ∥ α ∥ e) that ends on the target within two cycles is followed
   exactly, its switches inside the cycle;
3. on a straight line towards a target at rest (ν ∥ α ∥ ê, as from rest along a geodesic) the one-axis
   time-optimal motion, followed exactly: the time-optimal way to full speed until the instant where the
   time-optimal stop would end on the target, then that stop, all switches inside the cycle; the instant from
   the root of the stop end point's cubic Hermite interpolant, then Newton's iteration with its exact slope
   (:func:`trajgen.online.laws.stop_endpoint`). A rest-to-rest geodesic move is the continuous-time double-S
   optimum, rounded up to whole periods;
4. else, if the three-cycle dead-beat jerks landing :math:`(-e, ν, α)` on zero keep every limit, the first of
   them — the exact landing (:mod:`trajgen.online.laws`); the least-squares landings over 5 and 8 cycles
   where the line law is not following its stop (none tried beyond their reach);
5. else, where braking would still drift sideways by more than 30 % of |e| (the error direction would turn
   faster than the line law follows, and could orbit the target), the relative rate is first brought to
   rest;
6. else along :math:`\hat e` the same one-axis law with full jerk, and across :math:`\hat e` a jerk braking the
   sideways rate ν⊥ on its time-optimal curve; a plan whose pieces leave the limits or end outside the safe
   set goes through the safety filter, starts the stop at the cycle's start, or falls back to one filtered
   jerk. Every jerk that is not a checked plan goes through the safety filter of :mod:`trajgen.online.laws`.

A target given with a rate ω_T moves on at that rate (``exp(½ ω_T t) ⊗ q_T``) until the next
:meth:`~trajgen.OnlineGenerator.set_target`; the generator catches it and moves with it. With a wrist it is
held where it is (``target_held``) once moving on would bring it within the output's stopping distance of the
singularity margin or of a joint range's end, so the output stops outside both.

With a ``wrist`` every target is checked by the wrist's inverse kinematics before it is accepted (inside the
joint ranges and outside ``singularity_margin``, and its geodesic from the output nowhere inside the margin;
:class:`~trajgen.errors.UnreachableError` otherwise, the previous target kept), every cycle's limits are
lowered so that the joint velocity, acceleration and jerk limits hold (:mod:`trajgen.online.wrist_limits`),
and every sample carries the joint angles (continuous from the previous sample) and their exact velocity,
acceleration and jerk (:mod:`trajgen.robot.sample_kinematics`, the scalar form of
:func:`trajgen.robot.kinematics.joint_rates` for one sample).
"""

from __future__ import annotations

import math
import sys

from trajgen.errors import InputError, UnreachableError
from trajgen.io.validation import is_real, shown
from trajgen.online import laws, wrist_limits
from trajgen.online.rotations import exp_rotvec, log_short, multiply, normalized

#: the target counts as reached when the error angle, relative rate and acceleration are below these
REACHED_ANGLE = 1e-9       # rad
REACHED_RATE = 1e-9        # rad/s
REACHED_ACCELERATION = 1e-7  # rad/s²: the landing's SO(3) remainder (|e| |ν| h) is of this order
UNIT_TOL = 1e-6            # a target quaternion's norm may differ from 1 by this much (then it is normalised)
BLEND_STEPS = 6            # regula falsi steps of the safety filter's blend towards braking
SWITCH_STEPS = 12          # at most this many Newton steps for the switching instant (2–3 suffice)
DEADBEAT_CYCLES = (3, 5, 8)  # landings tried, shortest first
PLAN_SLACK = 10 * laws.REL_TOL
ORBIT_FRACTION = 0.3       # stop first when braking would drift sideways by more than this share of |e|
LANDING_TOL = 1e-12        # rad: a straight stop may end this far from the target (then reached at once)
PLAN_SHARE = 0.8           # with a wrist, the laws plan with this share of the limits that keep its joint limits
E_NOISE = 1e-12            # rad: the output off the line of a long straight move by rounding (and e's own)
CREEP = (1.0 + 1e-9) ** 2  # a squared norm up to this over its limit is rounding (put back on the limit)
RATE_NOISE = 1e-13         # the rounding of ω and α, relative to their limits (with margin: the SO(3) coupling)
#: the rate and the limits that the cycle's arithmetic can carry in float64: its largest terms are products of
#: seven of them or their reciprocals (the Magnus term h⁵ α × u: h = 1/rate five times, |α| and |u|), so each
#: within tiny^(1/7) … tiny^(-1/7) (tiny the smallest normal float64) keeps every term finite and normal
VALUE_RANGE = (sys.float_info.min ** (1 / 7), sys.float_info.min ** (-1 / 7))


class _Cycle:
    """One cycle's geometry for the laws of :meth:`OnlineGenerator._pieces` (slots: read many times a cycle)."""

    __slots__ = ("d", "nn", "s", "line", "v", "a", "sideways", "stop_end", "on_stop", "straight", "near")

    def __init__(self, d, nn, s, line, v, a, sideways, stop_end, on_stop, straight, near):
        self.d, self.nn, self.s = d, nn, s      # |e|, |ν|, and |ν⊥|: the relative rate across the line
        self.line, self.v, self.a = line, v, a  # the one-axis law's direction; ν and α along it
        self.sideways = sideways                # the jerk braking ν⊥ on its time-optimal curve
        self.stop_end = stop_end                # laws.stop_endpoint(v, a) now: its end point and slope terms
        self.on_stop = on_stop                  # the stop from now reaches the target
        self.straight = straight                # ν ∥ α ∥ ê towards a target at rest
        self.near = near                        # a landing within DEADBEAT_CYCLES could reach the target


def _advance(q, w, a, plan):
    """``(q, ω, α)`` after the pieces ``plan`` (``(duration, jerk)``) from ``(q, ω, α)``: exact polynomials for
    the rates; for the orientation one Magnus step over the whole cycle (module docstring): the second Magnus
    term of a piecewise-polynomial ω is each piece's own plus half the commutators between pieces,
    ``½ Σ_{i>k} W_i × W_k`` with ``W_i`` the integral of ω over piece i."""
    wx, wy, wz = w
    ax, ay, az = a
    ox = oy = oz = 0.0                  # Ω
    sx = sy = sz = 0.0                  # Σ W of the pieces so far
    for h, (ux, uy, uz) in plan:
        h2, h3 = h * h, h * h * h
        c1, c2, c3 = h3 / 12.0, h2 * h2 / 24.0, h2 * h3 / 120.0
        px, py, pz = wx * h + ax * h2 / 2 + ux * h3 / 6, wy * h + ay * h2 / 2 + uy * h3 / 6, wz * h + az * h2 / 2 + uz * h3 / 6
        ox += (px - c1 * (wy * az - wz * ay) - c2 * (wy * uz - wz * uy) - c3 * (ay * uz - az * uy)
               + 0.5 * (py * sz - pz * sy))
        oy += (py - c1 * (wz * ax - wx * az) - c2 * (wz * ux - wx * uz) - c3 * (az * ux - ax * uz)
               + 0.5 * (pz * sx - px * sz))
        oz += (pz - c1 * (wx * ay - wy * ax) - c2 * (wx * uy - wy * ux) - c3 * (ax * uy - ay * ux)
               + 0.5 * (px * sy - py * sx))
        sx, sy, sz = sx + px, sy + py, sz + pz
        wx, wy, wz = wx + ax * h + ux * h2 / 2, wy + ay * h + uy * h2 / 2, wz + az * h + uz * h2 / 2
        ax, ay, az = ax + ux * h, ay + uy * h, az + uz * h
    # exp_rotvec(Ω) ⊗ q, inlined (rotations.exp_rotvec, rotations.multiply): the hot path of every cycle
    n2 = ox * ox + oy * oy + oz * oz
    if n2 < 1e-8:
        s = 0.5 - n2 / 48.0 + n2 * n2 / 3840.0
        pw = 1.0 - n2 / 8.0 + n2 * n2 / 384.0
    else:
        n = math.sqrt(n2)
        s = math.sin(0.5 * n) / n
        pw = math.cos(0.5 * n)
    px, py, pz = s * ox, s * oy, s * oz
    qw, qx, qy, qz = q
    return ((pw * qw - px * qx - py * qy - pz * qz,
             pw * qx + px * qw + py * qz - pz * qy,
             pw * qy - px * qz + py * qw + pz * qx,
             pw * qz + px * qy - py * qx + pz * qw),
            (wx, wy, wz), (ax, ay, az))


def _stop_plan(pieces, dx, dy, dz, px, py, pz, limit):
    """The pieces ``(duration, j)`` of a one-axis stop along ``d``, with the sideways jerk ``p`` added and each
    jerk cut to norm ``limit``, as ``[(duration, (ux, uy, uz)), ...]``."""
    plan = []
    for tau, j in pieces:
        x, y, z = j * dx + px, j * dy + py, j * dz + pz
        n = math.sqrt(x * x + y * y + z * z)
        if n <= limit:
            plan.append((tau, (x, y, z)))
        else:
            f = limit / n
            plan.append((tau, (x * f, y * f, z * f)))
    return plan


def _norm_cross(ax, ay, az, bx, by, bz):
    return math.sqrt((ay * bz - az * by) ** 2 + (az * bx - ax * bz) ** 2 + (ax * by - ay * bx) ** 2)


class OnlineSample:
    """One output sample: time ``t`` (s since :meth:`trajgen.OnlineGenerator.reset`), orientation ``q``
    (w, x, y, z), world-frame ``omega``, ``alpha``, ``jerk`` (the jerk held over the period that ended here) as tuples,
    ``reached``; with a wrist also ``joints``, ``joint_velocity``, ``joint_acceleration``, ``joint_jerk``
    (tuples, rad and its rates), else None."""

    __slots__ = ("t", "q", "omega", "alpha", "jerk", "reached", "joints", "joint_velocity",
                 "joint_acceleration", "joint_jerk")

    def __init__(self, t, q, omega, alpha, jerk, reached, joints=None, joint_velocity=None,
                 joint_acceleration=None, joint_jerk=None):
        self.t, self.q, self.omega, self.alpha, self.jerk, self.reached = t, q, omega, alpha, jerk, reached
        self.joints, self.joint_velocity = joints, joint_velocity
        self.joint_acceleration, self.joint_jerk = joint_acceleration, joint_jerk

    def __repr__(self) -> str:
        return (f"OnlineSample(t={self.t:.6g}, q={self.q}, omega={self.omega}, alpha={self.alpha}, "
                f"jerk={self.jerk}, reached={self.reached})")


def _positive(value, name: str) -> float:
    """``value`` as a positive finite float within :data:`VALUE_RANGE`, or an InputError naming it (numpy
    scalars accepted, booleans and text not, as :func:`trajgen.plan` takes them)."""
    v = float(value) if is_real(value) else float("nan")
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be a positive finite number, got {shown(value)}")
    lo, hi = VALUE_RANGE
    if not lo <= v <= hi:
        raise InputError(f"{name} = {v:g} is beyond what a cycle can compute in float64: give a value from "
                         f"{lo:.3g} to {hi:.3g}")
    return v


def _vector(value, name: str) -> tuple[float, float, float]:
    if value is None:
        return (0.0, 0.0, 0.0)
    try:
        x, y, z = (float(c) for c in value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be 3 numbers (x, y, z) in rad/s or rad/s², got {shown(value)}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise InputError(f"{name} must be finite, got {shown(value)}")
    return (x, y, z)


def unit_quaternion(value, name: str = "target") -> tuple[float, float, float, float]:
    """``value`` as a unit quaternion tuple (w, x, y, z); InputError unless 4 finite numbers of norm 1 ± 1e-6
    or a single scipy ``Rotation``."""
    if hasattr(value, "as_quat"):  # a scipy Rotation: its quaternion, scalar-first
        if not getattr(value, "single", False):
            raise InputError(f"{name} must be one rotation, got a stack of {len(value)} scipy Rotations: "
                             "index it (r[k])")
        value = value.as_quat(scalar_first=True)
    try:
        w, x, y, z = value
        w, x, y, z = float(w), float(x), float(y), float(z)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be 4 numbers [w, x, y, z] or a scipy Rotation, got {shown(value)}") from None
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (math.isfinite(n) and abs(n - 1.0) <= UNIT_TOL):
        raise InputError(f"{name} must be a unit quaternion [w, x, y, z] (norm {n:.6g}); normalise it")
    return (w / n, x / n, y / n, z / n)


class OnlineGenerator:
    """Jerk-limited online orientation generator at ``rate`` Hz (see the module docstring).

    ``max_angular_velocity``, ``max_angular_acceleration`` and ``max_angular_jerk`` bound the norms of the
    world-frame ω, α and jerk of the output. Call :meth:`reset` with the present state, :meth:`set_target`
    whenever a target arrives, and :meth:`step` once per period. ``last_law`` names the law that chose the
    last cycle's jerk (``landing``, ``dead-beat``, ``stopping``, ``line``, ``switch``, ``stop``, ``early stop``,
    ``fallback``, ``recovery`` (with a wrist) or ``rest``; see the module docstring), for diagnostics.
    """

    def __init__(self, rate, *, max_angular_velocity, max_angular_acceleration, max_angular_jerk, wrist=None):
        self.rate = _positive(rate, "rate")
        self.max_angular_velocity = _positive(max_angular_velocity, "max_angular_velocity")
        self.max_angular_acceleration = _positive(max_angular_acceleration, "max_angular_acceleration")
        self.max_angular_jerk = _positive(max_angular_jerk, "max_angular_jerk")
        # the limits the laws hold this cycle: these, or lower ones keeping a wrist's joint limits
        self._set_limits(self.max_angular_velocity, self.max_angular_acceleration, self.max_angular_jerk)
        self.period = 1.0 / self.rate
        gains = tuple(laws.deadbeat_gains(self.period, n) for n in DEADBEAT_CYCLES)
        self._gains_first, self._gains_rest = gains[:1], gains[1:]
        self.wrist = wrist
        if wrist is None:
            self.reset((1.0, 0.0, 0.0, 0.0))
            return
        from trajgen.robot import sample_kinematics
        from trajgen.robot.kinematics import forward_kinematics

        self._kin = sample_kinematics.sample_wrist(wrist)
        # at rest at the wrist's home, its joints as given (the identity may be out of its reach, and a home
        # may lie inside the singularity margin, which only targets and reset states must keep out of)
        joints = tuple(float(c) for c in wrist.home_joints)
        self._start(tuple(float(c) for c in forward_kinematics(wrist, [joints])[0]), (0.0,) * 3, (0.0,) * 3, joints)

    # ------------------------------------------------------------------ state and target
    def reset(self, q, omega=None, alpha=None, *, joints=None) -> None:
        """Start from orientation ``q`` (w, x, y, z, or a single scipy ``Rotation``) with world rates ``omega``
        (rad/s) and ``alpha`` (rad/s²), default rest; the target becomes ``q`` itself. With a wrist, ``joints``
        (its present angles) picks the inverse kinematics branch and turn the joint path starts from (default:
        the wrist's home). The state must lie in the safe set (braking at full jerk keeps |ω| within its limit;
        :mod:`trajgen.online.laws`), else InputError."""
        q = unit_quaternion(q, "reset orientation")
        w = _vector(omega, "reset omega")
        a = _vector(alpha, "reset alpha")
        V, A, J = self.max_angular_velocity, self.max_angular_acceleration, self.max_angular_jerk
        slack = 1.0 + laws.REL_TOL
        na, nw = math.sqrt(sum(c * c for c in a)), math.sqrt(sum(c * c for c in w))
        reach = laws.braking_reach(*w, *a, J)
        if na > A * slack or nw > V * slack or reach > V * slack:
            raise InputError(f"reset state |omega| = {nw:.6g} rad/s, |alpha| = {na:.6g} rad/s² cannot be kept "
                             f"within the limits ({V:g} rad/s, {A:g} rad/s², {J:g} rad/s³): braking at full jerk "
                             f"would reach {reach:.6g} rad/s; start slower or raise max_angular_jerk")
        if self.wrist is not None:
            joints = self._ik(q, None if joints is None else tuple(float(c) for c in joints))
        self._start(q, w, a, joints)

    def _start(self, q, w, a, joints) -> None:
        """The state (q, ω, α) with the target on it at rest; ``joints`` the wrist's angles there (None without)."""
        self.t = 0.0
        self.last_law = "rest"          # which law chose the last cycle's jerk (diagnostics)
        self._q, self._w, self._a, self._u = q, w, a, (0.0, 0.0, 0.0)
        self._target, self._target_w = q, (0.0, 0.0, 0.0)
        self._joints = self._target_joints = joints
        #: True once a moving target was held where it was, short of the singularity margin or a joint range
        self.target_held = False
        self._reached = all(c == 0.0 for c in w) and all(c == 0.0 for c in a)

    def set_target(self, q, omega=None) -> None:
        """Follow orientation ``q`` (w, x, y, z, or a single scipy ``Rotation``; ``q`` and ``−q`` are the same
        target), moving on at world rate ``omega`` (rad/s, default at rest). Refused with InputError
        (UnreachableError with a wrist whose kinematics cannot reach it) without changing the current target."""
        q = unit_quaternion(q)
        if omega is None:
            w = (0.0, 0.0, 0.0)
        else:
            w = _vector(omega, "target omega")
            if w[0] * w[0] + w[1] * w[1] + w[2] * w[2] > self.max_angular_velocity ** 2:
                raise InputError(f"target omega {w} exceeds max_angular_velocity {self.max_angular_velocity:g} rad/s")
        joints = None
        if self.wrist is not None:
            joints = self._ik(q, self._joints)           # raises UnreachableError
            self._check_path(q)
        self._target, self._target_w, self._target_joints = q, w, joints
        self.target_held = False
        self._reached = False

    @property
    def target(self):
        """The target now (moved on at its rate since it was set), (w, x, y, z)."""
        return self._target

    @property
    def target_omega(self):
        """The target's world rate (rad/s), (0, 0, 0) for a target at rest."""
        return self._target_w

    @property
    def reached(self) -> bool:
        """True once the output sits on the target: error ≤ 1e-9 rad, relative rate ≤ 1e-9 rad/s and
        acceleration ≤ 1e-7 rad/s² (then, for a target at rest, exactly at rest from the next sample on)."""
        return self._reached

    @property
    def state(self):
        """``(q, omega, alpha)`` of the last sample."""
        return self._q, self._w, self._a

    # ------------------------------------------------------------------ one period
    def step(self) -> OnlineSample:
        """Advance one period and return the new sample (see the module docstring for the law)."""
        h = self.period
        q, (wx, wy, wz), (ax, ay, az) = self._q, self._w, self._a
        tx, ty, tz = self._target_w
        if self._reached and tx == 0.0 and ty == 0.0 and tz == 0.0:
            self.last_law = "rest"
            self.t += h
            self._u = (0.0, 0.0, 0.0)
            return self._sample()
        ex, ey, ez = log_short(multiply(self._target, (q[0], -q[1], -q[2], -q[3])))
        nx, ny, nz = wx - tx, wy - ty, wz - tz
        if self.wrist is not None:
            self._wrist_limits()
        if self.wrist is not None and self._excess(((0.0, (0.0, 0.0, 0.0)),)) > 0.0:
            pieces = self._recovery()
        else:
            pieces = self._pieces(ex, ey, ez, nx, ny, nz, tx == 0.0 and ty == 0.0 and tz == 0.0)
        q, w, a = _advance(q, self._w, self._a, pieces)
        u = pieces[-1][1]
        # a state held at a limit (a stop's hold at −α_max, a cruise at ω_max) creeps over it by rounding
        # over many cycles; put it back on the limit (a change of ~1e-16 relative a cycle)
        A2 = self._am * self._am
        a2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
        if A2 < a2 <= A2 * CREEP:
            f = self._am / math.sqrt(a2)
            a = (a[0] * f, a[1] * f, a[2] * f)
        w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
        if self._vm * self._vm < w2 <= self._vm * self._vm * CREEP:
            f = self._vm / math.sqrt(w2)
            w = (w[0] * f, w[1] * f, w[2] * f)
        self._q, self._w, self._a, self._u = normalized(q), w, a, u
        if tx != 0.0 or ty != 0.0 or tz != 0.0:
            self._move_target(normalized(multiply(exp_rotvec(tx * h, ty * h, tz * h), self._target)))
        self.t += h
        J = self._jm
        reach = h * (abs(nx) + abs(ny) + abs(nz) + h * (abs(ax) + abs(ay) + abs(az) + h * J))
        # within reach of the target this cycle (L1 ≤ √3 |e|: a sound bound), else it cannot have landed
        self._reached = (abs(ex) + abs(ey) + abs(ez) <= 2.0 * (reach + REACHED_ANGLE)
                         and self._landed(ex, ey, ez, nx, ny, nz, ax, ay, az, pieces))
        if self._reached and tx == 0.0 and ty == 0.0 and tz == 0.0:
            self._w = self._a = (0.0, 0.0, 0.0)        # at rest: below 1e-9, exactly zero from here on
        return self._sample()

    # ------------------------------------------------------------------ the laws
    def _landed(self, ex, ey, ez, nx, ny, nz, bx, by, bz, pieces) -> bool:
        """Whether the state after this cycle's ``pieces`` (predicted by the linear relative model, exact to
        O(|e| |ν| h) — far below the tolerance at these sizes) is on the target. :meth:`step` calls it only
        within reach of the target."""
        px, py, pz, vx, vy, vz = -ex, -ey, -ez, nx, ny, nz
        for tau, (ux, uy, uz) in pieces:
            px += tau * (vx + tau * (bx / 2 + tau * ux / 6))
            py += tau * (vy + tau * (by / 2 + tau * uy / 6))
            pz += tau * (vz + tau * (bz / 2 + tau * uz / 6))
            vx, vy, vz = vx + tau * (bx + tau * ux / 2), vy + tau * (by + tau * uy / 2), vz + tau * (bz + tau * uz / 2)
            bx, by, bz = bx + tau * ux, by + tau * uy, bz + tau * uz
        if px * px + py * py + pz * pz > REACHED_ANGLE ** 2:
            return False
        return (vx * vx + vy * vy + vz * vz <= REACHED_RATE ** 2
                and bx * bx + by * by + bz * bz <= REACHED_ACCELERATION ** 2)

    def _last_stop(self, ex, ey, ez, nx, ny, nz, d):
        """The stop that ends within two cycles along a straight line (ν ∥ α ∥ e to rounding), as pieces; the
        dead-beat lands in three cycles and would need more than the jerk limit to match it. None otherwise.
        The line is ν's: near the end |e| is so small that its direction is rounding noise."""
        h, J, A = self.period, self._jm, self._am
        ax, ay, az = self._a
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn == 0.0:
            return None
        na = math.sqrt(ax * ax + ay * ay + az * az)
        if (_norm_cross(nx, ny, nz, ax, ay, az) > (1e-9 * nn + RATE_NOISE * self._vm) * na
                or _norm_cross(ex, ey, ez, nx, ny, nz) > (1e-9 * d + E_NOISE) * nn):
            return None
        dx, dy, dz = nx / nn, ny / nn, nz / nn
        a = ax * dx + ay * dy + az * dz
        if laws.stop_duration(nn, a, J, A) > 2.0 * h:
            return None
        d_line = ex * dx + ey * dy + ez * dz
        if abs(laws.stop_displacement(nn, a, J, A) - d_line) > 1e-5 * d + LANDING_TOL:
            return None                     # this stop would not end on the target
        return tuple((tau, (j * dx, j * dy, j * dz)) for tau, j in laws.stop_pieces(nn, a, J, A, h))

    def _deadbeat(self, ex, ey, ez, nx, ny, nz, landings):
        """The first jerk of the shortest of ``landings`` (gains, :data:`DEADBEAT_CYCLES`) that keeps every
        limit, else None."""
        ax, ay, az = self._a
        J = self._jm
        J2 = (J * (1.0 + laws.REL_TOL)) ** 2
        h = self.period
        for gains in landings:
            gx, gv, ga = gains[0]
            ux, uy, uz = -gx * ex + gv * nx + ga * ax, -gx * ey + gv * ny + ga * ay, -gx * ez + gv * nz + ga * az
            if ux * ux + uy * uy + uz * uz > J2:
                continue
            plan = [(h, (ux, uy, uz))]
            for gx, gv, ga in gains[1:]:
                u = (-gx * ex + gv * nx + ga * ax, -gx * ey + gv * ny + ga * ay, -gx * ez + gv * nz + ga * az)
                if u[0] * u[0] + u[1] * u[1] + u[2] * u[2] > J2:
                    break
                plan.append((h, u))
            else:                           # the whole landing within the limits, every state safe
                if self._excess(plan) <= 0.0:
                    return plan[0][1]
        return None

    def _excess(self, plan) -> float:
        """:func:`trajgen.online.laws.plan_excess` of ``plan`` from the present state, the limits widened by
        the filter's relative rounding slack."""
        V, A = self._filter_limits
        return laws.plan_excess(self._w, self._a, plan, V, A, self._jm)

    def _set_limits(self, v, a, j) -> None:
        """The limits the laws hold this cycle, and their widened forms for the checks."""
        self._vm, self._am, self._jm = v, a, j
        self._filter_limits = (v * (1.0 + laws.REL_TOL), a * (1.0 + laws.REL_TOL))
        self._plan_limits = (v * (1.0 + PLAN_SLACK), a * (1.0 + PLAN_SLACK), (j * (1.0 + laws.REL_TOL)) ** 2)

    def _direction(self, ex, ey, ez, nx, ny, nz, d, nn):
        """The line of the one-axis law: ê, or ν's line when e lies on it to within its rounding (|e| carries
        an absolute error of ~1e-16 rad, so near the end its own direction is noise), or −α̂ at the target."""
        if nn > 0.0 and math.sqrt((ey * nz - ez * ny) ** 2 + (ez * nx - ex * nz) ** 2
                                  + (ex * ny - ey * nx) ** 2) <= (1e-9 * d + E_NOISE) * nn:   # |e × ν|
            f = (1.0 if ex * nx + ey * ny + ez * nz >= 0.0 else -1.0) / nn
            return f * nx, f * ny, f * nz
        if d > 0.0:
            return ex / d, ey / d, ez / d
        ax, ay, az = self._a
        n = math.sqrt(ax * ax + ay * ay + az * az) or 1.0
        return -ax / n, -ay / n, -az / n

    def _pieces(self, ex, ey, ez, nx, ny, nz, still):
        """This cycle's jerk, as ``((duration, jerk), ...)`` (see the module docstring): on a straight line
        (``still`` target, ν ∥ α ∥ ê) the one-axis time-optimal motion, followed exactly; else the dead-beat
        landing when it keeps the limits, and along ê the one-axis law through the safety filter, across ê a
        jerk turning the sideways rate ν⊥ to zero. A plan whose pieces leave the safe set starts the stop at
        the cycle's start, or falls back to one filtered jerk. ``last_law`` names the law taken."""
        error = (ex, ey, ez, nx, ny, nz)
        cycle = self._cycle(*error, still)
        if cycle.stop_end[0] >= cycle.d * (1.0 - 1e-5) - LANDING_TOL:
            landing = self._last_stop(*error, cycle.d)
            if landing is not None and self._plan_safe(landing):
                return self._taken("landing", landing)
        if not cycle.straight:
            chosen = self._off_the_line(error, cycle)
            if chosen is not None:
                return chosen
        law, plan = self._line_plan(cycle)
        if law is not None:
            return self._taken(law, plan)
        return self._checked(error, cycle, plan)

    def _taken(self, law, pieces):
        """``pieces``, with ``last_law`` set to ``law``."""
        self.last_law = law
        return pieces

    def _cycle(self, ex, ey, ez, nx, ny, nz, still) -> _Cycle:
        """This cycle's :class:`_Cycle` from the error e and the relative rate ν."""
        h, J, A = self.period, self._jm, self._am
        ax, ay, az = self._a
        d = math.sqrt(ex * ex + ey * ey + ez * ez)
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        dx, dy, dz = self._direction(ex, ey, ez, nx, ny, nz, d, nn)
        v = nx * dx + ny * dy + nz * dz
        a = ax * dx + ay * dy + az * dz
        # across ê: the sideways rate ν⊥ as a position, α⊥ as its rate, jerk as its acceleration, on the
        # time-optimal braking curve α⊥ = −ν̂⊥ (√(J²h²/4 + 2J|ν⊥|) − Jh/2)
        sx, sy, sz = nx - v * dx, ny - v * dy, nz - v * dz
        bx, by, bz = ax - a * dx, ay - a * dy, az - a * dz
        s = math.sqrt(sx * sx + sy * sy + sz * sz)
        g = min(A, math.sqrt(0.25 * J * J * h * h + 2.0 * J * s) - 0.5 * J * h) / s if s > 0.0 else 0.0
        stop_end = laws.stop_endpoint(v, a, J, A)
        # on a straight line (ν ∥ α ∥ ê, as from rest) the line law is the one-axis time-optimal motion,
        # its switches inside the cycle: no landing is faster, and switching to one would lose cycles
        straight = (still and s <= 1e-9 * nn + RATE_NOISE * self._vm
                    and bx * bx + by * by + bz * bz
                    <= (1e-9 * math.sqrt(ax * ax + ay * ay + az * az) + RATE_NOISE * A) ** 2)
        # a landing over at most 8 cycles cannot cover more than this (|ν| T + |α| T²/2 + j T³/6)
        t8 = DEADBEAT_CYCLES[-1] * h
        near = d <= t8 * (nn + t8 * (0.5 * math.sqrt(ax * ax + ay * ay + az * az) + t8 * J / 6.0))
        return _Cycle(d, nn, s, (dx, dy, dz), v, a, ((-g * sx - bx) / h, (-g * sy - by) / h, (-g * sz - bz) / h),
                      stop_end, stop_end[0] >= d * (1.0 - 1e-12) - 1e-15, straight, near)

    def _off_the_line(self, error, cycle):
        """Off a straight line: the dead-beat landing where it keeps the limits (the longer landings only
        where the line law is not simply following its stop: they are slower), or the stop of the relative
        rate where braking would still drift sideways by a good part of the distance; else None."""
        u = self._deadbeat(*error, self._gains_first) if cycle.near else None
        if u is None and cycle.near and not cycle.on_stop:
            u = self._deadbeat(*error, self._gains_rest)
        if u is not None:
            return self._taken("dead-beat", ((self.period, u),))
        s, nn, A = cycle.s, cycle.nn, self._am
        if s > 1e-6 * nn and s * (nn / A + A / self._jm + self.period) > ORBIT_FRACTION * cycle.d:
            # the error direction would turn faster than the line law can follow (and could orbit the
            # target): stop first
            return self._taken("stopping", self._filtered(self._stopping(*error[3:])))
        return None

    def _line_plan(self, cycle):
        """The one-axis law along the line, as ``(law, pieces)``: the stop where it reaches the target, else
        the wanted motion up to the switch — on a straight line the time-optimal way to full speed, exactly;
        else full jerk along ê with the sideways jerk. A switch plan is checked whole, so the filter is needed
        only where there is no switch in this cycle or the plan fails. ``law`` is None for a plan still to
        be checked (:meth:`_checked`)."""
        J, A, h = self._jm, self._am, self.period
        (dx, dy, dz), (px, py, pz), v, a = cycle.line, cycle.sideways, cycle.v, cycle.a
        if cycle.on_stop:
            return None, _stop_plan(laws.stop_pieces(v, a, J, A, h), dx, dy, dz, px, py, pz, J)
        want = (J * dx + px, J * dy + py, J * dz + pz)
        if cycle.straight:
            raw = [(tau, (j * dx, j * dy, j * dz)) for tau, j in laws.stop_pieces(v - self._vm, a, J, A, h)]
        else:
            raw = [(h, _cut(want, J))]
        plan = self._switch(raw, v, a, cycle.d, cycle.stop_end, dx, dy, dz, px, py, pz)
        if plan is not None and self._plan_safe(plan):
            return "switch", plan
        if plan is None and cycle.straight and self._plan_safe(raw):
            return "line", raw
        accel = self._filtered(want)
        if plan is None or list(accel) != raw:
            plan = self._switch(accel, v, a, cycle.d, cycle.stop_end, dx, dy, dz, px, py, pz)
        if plan is None:
            return "line", accel
        return None, plan

    def _checked(self, error, cycle, plan):
        """``plan`` where it keeps the limits and ends in the safe set; else the stop started at the cycle's
        start, a dead-beat landing, or the first jerk of the last plan tried, filtered."""
        if self._plan_safe(plan):
            return self._taken("stop" if cycle.on_stop else "switch", plan)
        J, A, h = self._jm, self._am, self.period
        if not cycle.on_stop:               # the switch inside the cycle left the safe set: stop from now
            plan = _stop_plan(laws.stop_pieces(cycle.v, cycle.a, J, A, h), *cycle.line, *cycle.sideways, J)
            if self._plan_safe(plan):
                return self._taken("early stop", plan)
        u = self._deadbeat(*error, self._gains_first) if cycle.straight and cycle.near else None
        if u is None and cycle.on_stop and cycle.near:
            u = self._deadbeat(*error, self._gains_rest)
        if u is not None:
            return self._taken("dead-beat", ((h, u),))
        return self._taken("fallback", self._filtered(plan[0][1]))

    def _switch(self, accel, v, a, d, end0, dx, dy, dz, px, py, pz):
        """``accel`` up to the instant where the time-optimal stop would end on the target, then that stop
        (sideways jerk ``p`` added), as pieces; None when the stop from the end of ``accel`` still ends
        short. ``end0`` is :func:`trajgen.online.laws.stop_endpoint` now. The instant is the root of the stop's
        end point E(t) − d: from the root of E's cubic Hermite interpolant over the piece where it crosses
        (its ends and slopes are exact), Newton's iteration with the exact slope, kept inside the bracket —
        one or two evaluations."""
        J, A, h = self._jm, self._am, self.period
        x0, v0, a0, t0 = 0.0, v, a, 0.0
        f0, k, m = end0
        f0 -= d
        for i, (tau, u) in enumerate(accel):  # noqa: B007 (i and the piece are used after the loop)
            up = u[0] * dx + u[1] * dy + u[2] * dz
            s0 = k * (up + m)
            x1 = x0 + tau * (v0 + tau * (0.5 * a0 + tau * up / 6.0))
            v1, a1 = v0 + tau * (a0 + 0.5 * tau * up), a0 + tau * up
            stop, k, m = laws.stop_endpoint(v1, a1, J, A)
            f1 = x1 + stop - d
            if f1 > 0.0:
                break
            x0, v0, a0, t0, f0 = x1, v1, a1, t0 + tau, f1
        else:
            return None
        s1 = k * (up + m)
        # the Hermite cubic's root, by Newton on the cubic from the secant point (arithmetic only)
        c1, c2 = (3.0 * (f1 - f0) - tau * (2.0 * s0 + s1)) / tau ** 2, (tau * (s0 + s1) - 2.0 * (f1 - f0)) / tau ** 3
        t = -f0 * tau / (f1 - f0)
        for _ in range(3):
            slope = s0 + t * (2.0 * c1 + 3.0 * c2 * t)
            if slope <= 0.0:
                break
            t = min(tau, max(0.0, t - (f0 + t * (s0 + t * (c1 + c2 * t))) / slope))
        lo, hi, flo, fhi = 0.0, tau, f0, f1
        for _ in range(SWITCH_STEPS):
            stop, k, m = laws.stop_endpoint(v0 + t * (a0 + 0.5 * t * up), a0 + t * up, J, A)
            f = t * (v0 + t * (0.5 * a0 + t * up / 6.0)) + x0 + stop - d
            if f > 0.0:
                hi, fhi = t, f
            elif f < 0.0:
                lo, flo = t, f
            else:
                break
            slope = k * (up + m)
            tn = t - f / slope if slope > 0.0 else lo
            if not lo < tn < hi:            # outside the bracket: regula falsi instead
                tn = (lo * fhi - hi * flo) / (fhi - flo)
            elif abs(tn - t) <= 1e-9 * h:   # Newton's next error is of the square of this step: rounding
                t = tn
                break
            t = tn
            if hi - lo <= 1e-15 * h:
                break
        vs, as_ = v0 + t * (a0 + 0.5 * t * up), a0 + t * up
        return (list(accel[:i]) + [(t, u)]
                + _stop_plan(laws.stop_pieces(vs, as_, J, A, h - t0 - t), dx, dy, dz, px, py, pz, J))

    def _plan_safe(self, plan) -> bool:
        """Every piece within the jerk limit and the limits, its end in the safe set. A plan of pieces is
        checked with ten times the filter's rounding slack: the filter keeps states within that slack, and a
        stop from a state at the limit must not be refused for its rounding."""
        V, A, J2 = self._plan_limits
        return laws.plan_excess(self._w, self._a, plan, V, A, self._jm, J2) <= 0.0

    def _stopping(self, nx, ny, nz):
        """The jerk bringing the relative rate ν and α to rest: in rate space ν is a position and α its rate,
        braked along ν̂ on the time-optimal curve, α across ν̂ turned to zero."""
        h, J, A = self.period, self._jm, self._am
        ax, ay, az = self._a
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn == 0.0:
            return (-ax / h, -ay / h, -az / h)
        kx, ky, kz = nx / nn, ny / nn, nz / nn
        a = ax * kx + ay * ky + az * kz
        want = -min(A, math.sqrt(0.25 * J * J * h * h + 2.0 * J * nn) - 0.5 * J * h)
        uk = (want - a) / h
        return (uk * kx - (ax - a * kx) / h, uk * ky - (ay - a * ky) / h, uk * kz - (az - a * kz) / h)

    def _filtered(self, want):
        """``want`` cut to the jerk limit and the acceleration ball, then blended towards braking until the
        cycle keeps the limits and ends in the safe set (:mod:`trajgen.online.laws`), as pieces."""
        h, J = self.period, self._jm
        ax, ay, az = self._a
        n = math.sqrt(want[0] * want[0] + want[1] * want[1] + want[2] * want[2])
        ux, uy, uz = self._within_limits(want)
        plan = ((h, (ux, uy, uz)),)
        hi_ex = self._excess(plan)
        if hi_ex <= 0.0:
            return plan
        wx, wy, wz = self._w
        nw = math.sqrt(wx * wx + wy * wy + wz * wz)
        if nw > 0.0:
            # near the speed limit: keep the turn, and replace the push outwards by the pull inwards that
            # the turn needs to keep |ω| (a turn alone would grow it at second order, and never qualify)
            r = (ux * wx + uy * wy + uz * wz) / nw
            tx, ty, tz = ux - r * wx / nw, uy - r * wy / nw, uz - r * wz / nw
            c = 0.5 * h * h * (1.0 + n / J) + h * math.sqrt(ax * ax + ay * ay + az * az) / J
            r = min(r, -2.0 * c * (tx * tx + ty * ty + tz * tz) / nw)
            ux, uy, uz = tx + r * wx / nw, ty + r * wy / nw, tz + r * wz / nw
            ux, uy, uz = _cut((ux, uy, uz), J)
            plan = ((h, (ux, uy, uz)),)
            hi_ex = self._excess(plan)
            if hi_ex <= 0.0:
                return plan
        brake = laws.braking_plan(ax, ay, az, J, h)     # safe from a safe state

        def blend(x):
            return tuple((tau, (kx + x * (ux - kx), ky + x * (uy - ky), kz + x * (uz - kz)))
                         for tau, (kx, ky, kz) in brake)

        lo, hi, flo, fhi = 0.0, 1.0, min(self._excess(brake), -1e-300), hi_ex
        side = 0
        for _ in range(BLEND_STEPS):        # Illinois regula falsi on the blend, bisection as its guard; ``lo`` stays safe
            x = (lo * fhi - hi * flo) / (fhi - flo)
            if not lo + 0.01 * (hi - lo) < x < hi - 0.01 * (hi - lo):
                x = 0.5 * (lo + hi)         # regula falsi stalls where braking sits on the boundary
            fx = self._excess(blend(x))
            if fx <= 0.0:
                lo, flo = x, fx
                if side == -1:
                    fhi *= 0.5
                side = -1
            else:
                hi, fhi = x, fx
                if side == 1:
                    flo *= 0.5
                side = 1
        return blend(lo)

    # ------------------------------------------------------------------ samples and the wrist
    def _sample(self) -> OnlineSample:
        if self.wrist is None:
            return OnlineSample(self.t, self._q, self._w, self._a, self._u, self._reached)

        from trajgen.robot import sample_kinematics

        # the path between targets is not checked against the ranges here: the joints stay continuous and
        # the caller (e.g. the servo follower) holds its own limits
        self._joints = sample_kinematics.joints_nearest(self._kin, self._q, self._joints, bounded=False)
        qd, qdd, qddd = sample_kinematics.joint_rates(self._kin, self._joints, self._w, self._a, self._u)
        return OnlineSample(self.t, self._q, self._w, self._a, self._u, self._reached, self._joints, qd, qdd, qddd)

    def _recovery(self):
        """With a wrist whose limits shrank below the state (it neared its singularity): slow ω towards rest
        (:meth:`_stopping` of ω itself), the jerk and α within this cycle's limits."""
        self.last_law = "recovery"
        return ((self.period, self._within_limits(self._stopping(*self._w))),)

    def _within_limits(self, jerk):
        """``jerk`` cut to the jerk limit, then projected radially so that this cycle's α ends in the α ball,
        and cut again: inside the ball that projection never lengthens the jerk, but where the wrist's limits
        shrank below the state (:meth:`_recovery`) α can lie outside it."""
        h, J, A = self.period, self._jm, self._am
        ax, ay, az = self._a
        ux, uy, uz = _cut(jerk, J)
        bx, by, bz = ax + ux * h, ay + uy * h, az + uz * h
        nb = math.sqrt(bx * bx + by * by + bz * bz)
        if nb <= A:
            return ux, uy, uz
        f = A / nb
        return _cut(((bx * f - ax) / h, (by * f - ay) / h, (bz * f - az) / h), J)

    def _wrist_limits(self) -> None:
        """This cycle's tool limits: the given ones, lowered where the wrist's joint limits need it
        (:mod:`trajgen.online.wrist_limits`)."""
        from trajgen.robot import sample_kinematics

        V, A, J = self.max_angular_velocity, self.max_angular_acceleration, self.max_angular_jerk
        dist = sample_kinematics.singularity_distance(self._kin, self._joints[1])
        wx, wy, wz = self._w
        speed = math.sqrt(wx * wx + wy * wy + wz * wz)
        v, a, j = wrist_limits.tool_limits(self._kin, dist, speed, V, A, J, self.period)
        # once more with the stop under these limits (longer than under the given ones)
        v, a, j = wrist_limits.tool_limits(self._kin, dist, speed, v, a, j, self.period)
        # plan with a share of them: where they shrink as the wrist nears its singularity, the output
        # slows (:meth:`_recovery`) within the rest
        self._set_limits(min(V, PLAN_SHARE * v), min(A, PLAN_SHARE * a), min(J, PLAN_SHARE * j))

    def _move_target(self, q) -> None:
        """The moving target on to ``q``; with a wrist, held where it is instead (at rest, ``target_held``) once
        moving on would bring it within the output's stopping distance of the singularity margin or of a
        joint range's end, so that the output, following, stops outside them.

        The stopping distance is the time-optimal stop's (:func:`trajgen.online.laws.stop_displacement`) from
        the output's speed and |α| (the worst case: accelerating along its motion), under the tool limits the
        wrist allows at the margin (the lowest on the way there, :mod:`trajgen.online.wrist_limits`), and one
        period more; a joint's share of it is that distance times its rate bound per unit of tool rate (1/sin δ
        for the first and third, 1 for the middle, as in :mod:`trajgen.online.wrist_limits`)."""
        if self.wrist is None:
            self._target = q
            return
        from trajgen.robot import sample_kinematics

        kin, margin = self._kin, self.wrist.singularity_margin
        joints = sample_kinematics.joints_nearest(kin, q, self._target_joints, bounded=False)
        dist = sample_kinematics.singularity_distance(kin, joints[1])
        before = sample_kinematics.singularity_distance(kin, self._target_joints[1])
        (wx, wy, wz), (ax, ay, az) = self._w, self._a
        speed = math.sqrt(wx * wx + wy * wy + wz * wz)
        v, a, j = wrist_limits.tool_limits(kin, margin, speed, self.max_angular_velocity,
                                           self.max_angular_acceleration, self.max_angular_jerk, self.period)
        reach = laws.stop_displacement(speed, math.sqrt(ax * ax + ay * ay + az * az), j, a) + speed * self.period
        inside = dist < before and dist - reach < margin
        if not inside:
            outer = reach / math.sin(max(dist - reach, 0.5 * margin))
            for k, share in enumerate((outer, reach, outer)):
                step = joints[k] - self._target_joints[k]
                if (step > 0.0 and joints[k] + share > kin.hi[k]) or (step < 0.0 and joints[k] - share < kin.lo[k]):
                    inside = True
        if inside:
            self._target_w, self.target_held = (0.0, 0.0, 0.0), True
            self._reached = False
            return
        self._target, self._target_joints = q, joints

    def _check_path(self, q) -> None:
        """UnreachableError if the geodesic from the output to ``q`` passes the wrist closer to its
        singularity than its margin (its least distance in closed form,
        :func:`trajgen.robot.sample_kinematics.geodesic_singularity_distance`)."""
        from trajgen.robot import sample_kinematics

        qw, qx, qy, qz = self._q
        rotvec = log_short(multiply(q, (qw, -qx, -qy, -qz)))
        dist = sample_kinematics.geodesic_singularity_distance(self._kin, self._q, rotvec)
        if dist < self.wrist.singularity_margin:
            raise UnreachableError(f"the way to target {tuple(round(c, 6) for c in q)} passes the wrist "
                                   f"{math.degrees(dist):.2f} deg from its singularity, inside the margin "
                                   f"{math.degrees(self.wrist.singularity_margin):.1f} deg: go round it by a "
                                   "target beside it first")

    def _ik(self, q, previous):
        """Joint angles of ``q`` nearest ``previous`` (home when None), inside the ranges and the singularity
        margin; UnreachableError otherwise."""
        from trajgen.robot import sample_kinematics

        joints = sample_kinematics.joints_nearest(self._kin, q, previous)
        dist = sample_kinematics.singularity_distance(self._kin, joints[1])
        if dist < self.wrist.singularity_margin:
            raise UnreachableError(f"target {tuple(round(c, 6) for c in q)} puts the wrist {math.degrees(dist):.2f} "
                                   f"deg from its singularity, inside the margin "
                                   f"{math.degrees(self.wrist.singularity_margin):.1f} deg")
        return joints


def _cut(u, limit):
    """The vector ``u`` (a 3-tuple) shortened to length ``limit`` if longer."""
    ux, uy, uz = u
    n = math.sqrt(ux * ux + uy * uy + uz * uz)
    if n > limit:
        return ux * limit / n, uy * limit / n, uz * limit / n
    return ux, uy, uz


__all__ = ["OnlineGenerator", "OnlineSample", "unit_quaternion"]
