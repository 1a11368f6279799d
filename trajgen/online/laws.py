r"""The control laws of the online generator, on plain floats: the safe set that keeps the norm limits, the
one-axis stopping displacement, and the three-cycle dead-beat landing.

Model. Over one period :math:`h` the angular jerk :math:`u` (world frame) is constant, so

.. math:: α(t) = α_k + u t,\qquad ω(t) = ω_k + α_k t + \tfrac12 u t^2,\qquad t ∈ [0, h].

**Norm limits inside a cycle.** :math:`|u| ≤ j_\max` by choice. α is affine in t, so :math:`|α(t)| ≤ a_\max`
when it holds at both ends. ω is a quadratic Bézier curve with control points :math:`ω_k`,
:math:`ω_k + \tfrac h2 α_k`, :math:`ω_{k+1}`; it lies in their convex hull, so :math:`|ω(t)| ≤ v_\max` when the
three points lie in the ball.

**Safe set.** Braking, :math:`u = -\hat α \min(j_\max, |α|/h)`, turns α down to zero along its own direction
while ω moves along the same line. With :math:`B(a) = a^2/(2 j_\max) + a h/2` (at least the area under the
braking |α|, by one full step :math:`B(a) - B(a - j_\max h) = a h` against the step's area
:math:`a h - j_\max h^2/2`, and by the last, partial step :math:`B(a) ≥ a h / 2`) define

.. math:: S = \{(ω, α):\ |α| ≤ a_\max,\ |ω| ≤ v_\max,\ |ω + \hat α\,B(|α|)| ≤ v_\max\}.

From a state in S one braking step stays in S: its ω and its "end point" :math:`ω + \hat α B` move along the
segment from ω to the old end point, which lies in the (convex) ball. The middle control point
:math:`ω_k + \tfrac h2 α_k` lies on the same segment (:math:`B(a) ≥ a h/2`). Hence a cycle whose start and end
states lie in S keeps all three limits everywhere inside it, and braking is always available: the generator
takes the wanted jerk when its next state lies in S and otherwise the largest blend towards it from braking
that does (regula falsi; braking itself always qualifies). Every state the generator visits lies in S.

**Stopping displacement.** One axis, speed v and acceleration a towards a point at distance d: the
time-optimal stop ramps the acceleration to :math:`-a_p` at :math:`-j_\max`, holds it (only if
:math:`a_p = a_\max`), ramps it back to zero at :math:`+j_\max`, arriving at rest; the speed balance gives
:math:`a_p^2 = j_\max v + a^2/2` (capped at :math:`a_\max^2`, the rest held). The displacement is the sum of
the three constant-jerk pieces (Biagiotti & Melchiorri 2008, §3.4, from a non-zero start); a state whose stop
would reverse (:math:`v + a|a|/(2 j_\max) < 0`) is the mirror image.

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


def stop_displacement(v: float, a: float, jm: float, am: float) -> float:
    """Signed displacement of the time-optimal stop from speed ``v``, acceleration ``a`` (see module)."""
    sign = 1.0
    if v + a * abs(a) / (2.0 * jm) < 0.0:
        v, a, sign = -v, -a, -1.0
    ap2 = jm * v + 0.5 * a * a
    hold = 0.0
    if ap2 > am * am:
        hold = (ap2 - am * am) / (am * jm)
        ap = am
    else:
        ap = math.sqrt(ap2)
    t1 = (a + ap) / jm
    s = t1 * (v + t1 * (0.5 * a - jm * t1 / 6.0))
    v1 = v + t1 * (a - 0.5 * jm * t1)
    if hold:
        s += hold * (v1 - 0.5 * ap * hold)
        v1 -= ap * hold
    t3 = ap / jm
    return sign * (s + t3 * (v1 + t3 * (-0.5 * ap + jm * t3 / 6.0)))


def braking_reach(wx, wy, wz, ax, ay, az, jm: float, h: float) -> float:
    """``|ω + α̂ B(|α|)|``: where braking from (ω, α) leaves the angular velocity, at most (see module)."""
    a = math.sqrt(ax * ax + ay * ay + az * az)
    c = a / (2.0 * jm) + 0.5 * h
    return math.sqrt((wx + c * ax) ** 2 + (wy + c * ay) ** 2 + (wz + c * az) ** 2)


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
