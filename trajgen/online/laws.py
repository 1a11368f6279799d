r"""The control laws of the online generator, on plain floats: the safe set that keeps the norm limits, the
one-axis time-optimal stop (its displacement, the exact rate at which its end point moves, its pieces), and
the three-cycle dead-beat landing.

Model. Over one period :math:`h` the angular jerk :math:`u` (world frame) is piecewise constant — one value, or
a few pieces where a law switches inside the cycle — so on a piece of duration τ

.. math:: α(t) = α_k + u t,\qquad ω(t) = ω_k + α_k t + \tfrac12 u t^2,\qquad t ∈ [0, τ].

**Norm limits inside a piece.** :math:`|u| ≤ j_\max` by choice. α is affine in t, so :math:`|α(t)| ≤ a_\max`
when it holds at both ends. ω is a quadratic Bézier curve with control points :math:`ω_k`,
:math:`ω_k + \tfrac τ2 α_k`, :math:`ω_{k+1}`; it lies in their convex hull, so :math:`|ω(t)| ≤ v_\max` when the
three points lie in the ball. A plan is checked piece by piece on exactly these points
(:func:`plan_excess`).

**Safe set.** Braking — jerk :math:`-j_\max \hat α` for :math:`|α|/j_\max` (switching off inside the cycle),
then none — turns α to zero along its own direction while ω moves along the same line by
:math:`|α|^2/(2 j_\max)`, monotonically. Define

.. math:: S = \{(ω, α):\ |α| ≤ a_\max,\ |ω| ≤ v_\max,\ |ω + α\,|α|/(2 j_\max)| ≤ v_\max\}.

Braking from a state in S keeps ω on the segment from ω to the end point :math:`ω + α|α|/2j_\max`, which
stays fixed; both lie in the (convex) ball, so every state braking passes through lies in S and its ω in
the ball, and its middle control points too (:math:`\tfrac τ2 |α| ≤ |α|^2/2j_\max` for
:math:`τ ≤ |α|/j_\max`). Hence a cycle whose pieces keep the limits and end in S leaves braking available
next cycle, and the generator only takes such cycles: the wanted jerk when it qualifies, otherwise the
largest blend towards it from braking that does (regula falsi; braking itself always qualifies). S is the
largest set from which the speed limit can be kept at all (along one axis :math:`v + a|a|/2j_\max ≤ v_\max`
is exactly the states that can still stop accelerating in time), so it costs the time-optimal law nothing.

**Stop.** One axis, speed v and acceleration a towards a point: the time-optimal stop ramps the acceleration
to :math:`-a_p` at :math:`-j_\max`, holds it (only if :math:`a_p = a_\max`), ramps it back to zero at
:math:`+j_\max`, arriving at rest; the speed balance gives :math:`a_p^2 = j_\max v + a^2/2` (capped at
:math:`a_\max^2`, the rest held). Its displacement S(v, a) is the sum of the three constant-jerk pieces
(Biagiotti & Melchiorri 2008, §3.4, from a non-zero start); a state whose stop would reverse
(:math:`v + a|a|/(2 j_\max) < 0`) is the mirror image. The same profile with v replaced by
:math:`v - v_\max` is the time-optimal way to reach the speed :math:`v_\max` at zero acceleration.

*Its end point's rate.* Moving with jerk u, the stop's end point :math:`E = x + S(v, a)` moves at
:math:`\dot E = v + S_v a + S_a u`. The stop itself (:math:`u = -j_\max`) keeps E fixed, so
:math:`v + S_v a = j_\max S_a` and :math:`\dot E = S_a (u + j_\max)`, with

.. math:: S_a = \frac{(2 a_p + a)(a_p + a)}{2 j_\max^2}\quad\text{(no hold)},\qquad
          S_a = \frac{a_\max^2 + (a + a_\max)^2 + a a_\max}{2 j_\max^2} + \frac{(a + a_\max)\, t_h}{j_\max}
          \quad\text{(hold } t_h\text{)},

(differentiating the pieces: the first piece's end speed is :math:`a_p^2/2j_\max`, the last piece covers
:math:`a_p^3/6j_\max^2`). The switching instant of the time-optimal law — where E reaches the target — is
found by Newton's iteration on E, convex along a piece of constant jerk, from the piece's end (safeguarded
inside its bracket): two or three evaluations.

**Dead-beat landing.** The triple integrator :math:`s = (x, ν, α)` steps as :math:`s_{k+1} = A s_k + b u_k`;
three cycles reach :math:`s = 0` exactly with the unique jerks :math:`u = -[A^2 b, A b, b]^{-1} A^3 s_0` (the
same 3 × 3 gains for each component of the 3-D error). Applied receding — the first jerk each cycle — it is
the same sequence (the state after one cycle is landed by the plan's remaining two jerks, and the three-step
solution is unique), so no plan is stored. Where three cycles would need more than the limits (a coarse
period against a large jerk limit), the least-squares landings over more cycles are tried; applied receding
they shrink the state until the three-cycle landing fits.
"""

from __future__ import annotations

import math

import numpy as np

#: a state is taken as within a limit up to this relative rounding
REL_TOL = 1e-12


def deadbeat_gains(h: float, cycles: int = 3) -> tuple[tuple[float, float, float], ...]:
    """Rows ``(g_x, g_ν, g_α)`` of the jerks landing ``(x, ν, α)`` at rest in ``cycles`` periods ``h``:
    ``u_i = g_x x + g_ν ν + g_α α``. Three cycles: the unique solution; more: the least-squares (smallest)
    jerks."""
    A = np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    b = np.array([h ** 3 / 6, h * h / 2, h])
    M = np.column_stack([np.linalg.matrix_power(A, cycles - 1 - i) @ b for i in range(cycles)])
    K = -np.linalg.pinv(M) @ np.linalg.matrix_power(A, cycles)
    return tuple(tuple(float(v) for v in row) for row in K)


def stop_endpoint(v: float, a: float, jm: float, am: float) -> tuple[float, float, float]:
    r"""``(S, k, m)``: the signed displacement S of the time-optimal stop from speed ``v``, acceleration ``a``,
    and its end point's rate under a jerk u, :math:`\dot E = k (u + m)` (see module; ``m = ±jm``, the sign
    of the stop's first jerk reversed)."""
    if v + a * abs(a) / (2.0 * jm) < 0.0:            # the mirror image: E = −E(−v, −a) moves at k (u − jm)
        s, k, m = stop_endpoint(-v, -a, jm, am)
        return -s, k, -m
    ap2 = jm * v + 0.5 * a * a
    if ap2 < 0.0:                           # ≥ 0 but for rounding where v + a|a|/2j = 0
        ap2 = 0.0
    if ap2 > am * am:
        hold = (ap2 - am * am) / (am * jm)
        ap = am
    else:
        hold, ap = 0.0, math.sqrt(ap2)
    t1 = (a + ap) / jm
    s = t1 * (v + t1 * (0.5 * a - jm * t1 / 6.0))
    v1 = v + t1 * (a - 0.5 * jm * t1)
    if hold:
        s += hold * (v1 - 0.5 * ap * hold)
        v1 -= ap * hold
        k = (am * am + t1 * t1 * jm * jm + a * am) / (2.0 * jm * jm) + t1 * hold
    else:
        k = (2.0 * ap + a) * t1 / (2.0 * jm)
    t3 = ap / jm
    return s + t3 * (v1 + t3 * (-0.5 * ap + jm * t3 / 6.0)), k, jm


def stop_displacement(v: float, a: float, jm: float, am: float) -> float:
    """Signed displacement of the time-optimal stop from speed ``v``, acceleration ``a`` (see module)."""
    return stop_endpoint(v, a, jm, am)[0]


def braking_reach(wx, wy, wz, ax, ay, az, jm: float) -> float:
    """``|ω + α |α|/(2 j_max)|``: where braking from (ω, α) leaves the angular velocity (see module)."""
    c = math.sqrt(ax * ax + ay * ay + az * az) / (2.0 * jm)
    return math.sqrt((wx + c * ax) ** 2 + (wy + c * ay) ** 2 + (wz + c * az) ** 2)


def braking_plan(ax, ay, az, jm: float, h: float):
    """Braking from α over one period ``h``: ``[(duration, (ux, uy, uz)), ...]`` (see module)."""
    a = math.sqrt(ax * ax + ay * ay + az * az)
    if a == 0.0:
        return [(h, (0.0, 0.0, 0.0))]
    k = -jm / a
    u = (k * ax, k * ay, k * az)
    tau = a / jm
    return [(h, u)] if tau >= h else [(tau, u), (h - tau, (0.0, 0.0, 0.0))]


def plan_excess(w, a, plan, vm: float, am: float, jm: float, jerk2: float = math.inf) -> float:
    """How far the pieces ``plan`` from (ω, α) leave the limits or end outside the safe set, relative: > 0
    when they do (the largest of the control points' |ω|/v_max, the piece ends' |α|/a_max and the end's
    braking reach / v_max, minus 1; infinite for a jerk whose squared norm exceeds ``jerk2``). A piece is
    split where |α| is least (along one axis: where α = 0), so that its hull is tight."""
    wx, wy, wz = w
    ax, ay, az = a
    k2 = (vm * vm) / (am * am)
    worst = (ax * ax + ay * ay + az * az) * k2
    for tau, (ux, uy, uz) in plan:
        u2 = ux * ux + uy * uy + uz * uz
        if u2 > jerk2:
            return math.inf
        turn = -(ax * ux + ay * uy + az * uz) / u2 if u2 > 0.0 else 0.0
        if 0.0 < turn < tau:
            mx, my, mz = wx + 0.5 * turn * ax, wy + 0.5 * turn * ay, wz + 0.5 * turn * az
            m2 = mx * mx + my * my + mz * mz
            if m2 > worst:
                worst = m2
            wx, wy, wz = (wx + turn * (ax + 0.5 * turn * ux), wy + turn * (ay + 0.5 * turn * uy),
                          wz + turn * (az + 0.5 * turn * uz))
            ax, ay, az = ax + turn * ux, ay + turn * uy, az + turn * uz
            tau -= turn
        mx, my, mz = wx + 0.5 * tau * ax, wy + 0.5 * tau * ay, wz + 0.5 * tau * az
        m2 = mx * mx + my * my + mz * mz
        wx, wy, wz = wx + tau * (ax + 0.5 * tau * ux), wy + tau * (ay + 0.5 * tau * uy), wz + tau * (az + 0.5 * tau * uz)
        ax, ay, az = ax + tau * ux, ay + tau * uy, az + tau * uz
        w2 = wx * wx + wy * wy + wz * wz
        a2 = (ax * ax + ay * ay + az * az) * k2
        if m2 > worst:
            worst = m2
        if w2 > worst:
            worst = w2
        if a2 > worst:
            worst = a2
    c = math.sqrt(ax * ax + ay * ay + az * az) / (2.0 * jm)
    reach2 = (wx + c * ax) ** 2 + (wy + c * ay) ** 2 + (wz + c * az) ** 2
    return math.sqrt(reach2 if reach2 > worst else worst) / vm - 1.0


def stop_duration(v: float, a: float, jm: float, am: float) -> float:
    """Duration of the time-optimal stop from (v, a)."""
    return sum(dur for dur, _ in stop_pieces(v, a, jm, am, math.inf)[:-1])


def stop_pieces(v: float, a: float, jm: float, am: float, span: float):
    """The first ``span`` seconds of the time-optimal stop from (v, a): ``[(duration, jerk), ...]`` (signed
    like the stop; jerk 0 after it ends, so the durations add up to ``span``)."""
    sign = 1.0
    if v + a * abs(a) / (2.0 * jm) < 0.0:
        v, a, sign = -v, -a, -1.0
    ap2 = jm * v + 0.5 * a * a
    if ap2 < 0.0:                           # ≥ 0 but for rounding where v + a|a|/2j = 0
        ap2 = 0.0
    hold = 0.0
    if ap2 > am * am:
        hold = (ap2 - am * am) / (am * jm)
        ap = am
    else:
        ap = math.sqrt(ap2)
    out = []
    left = span
    for dur, jerk in (((a + ap) / jm, -jm), (hold, 0.0), (ap / jm, jm)):
        if dur <= 0.0:
            continue
        d = dur if dur < left else left
        out.append((d, sign * jerk))
        left -= d
        if left <= 0.0:
            return out
    out.append((left, 0.0))
    return out
