r"""The tool-space limits under which a 3-joint wrist keeps its joint velocity, acceleration and jerk limits,
from how far its middle joint is from the singularity.

The wrist's world joint axes :math:`u_1` (fixed), :math:`u_2` (turned by joint 1), :math:`u_3` (turned by
joints 1 and 2) are the columns of the Jacobian, :math:`ω = J \dot q`; differentiating,

.. math:: \ddot q = J^{-1}(α - \dot J \dot q),\qquad
          \dddot q = J^{-1}(\dot α - 2 \dot J \ddot q - \ddot J \dot q),

with :math:`\dot u_2 = \dot q_1\, u_1 × u_2` and :math:`\dot u_3 = (u_1 \dot q_1 + u_2 \dot q_2) × u_3`
(:func:`trajgen.robot.kinematics.joint_rates`). For both wrist families two of the axis pairs stay at right
angles and the third pair's sine is :math:`|\det J| = \sin δ`, δ the middle joint's distance from its
singular value, so the rows of :math:`J^{-1}` have norms :math:`r = (1/\sin δ,\ 1,\ 1/\sin δ)`. Bounding
every term by norms, with :math:`b_i = r_i v` (joint speeds under :math:`|ω| ≤ v`) and :math:`c_i` the joint
accelerations' bounds,

.. math:: |\dot q_i| ≤ r_i v,\qquad |\ddot q_i| ≤ r_i (a + Γ_1),\qquad |\dddot q_i| ≤ r_i (j + 2Γ_2 + Γ_3),

.. math:: Γ_1 = b_1 b_2 + b_3 (b_1 + b_2),\quad Γ_2 = b_1 c_2 + c_3 (b_1 + b_2),\quad
          Γ_3 = b_2 (c_1 + b_1^2) + b_3 \big(c_1 + c_2 + b_1 b_2 + (b_1 + b_2)^2\big),

so tool limits (v, a, j) with :math:`r_i v ≤ \dot q_{\max,i}`, :math:`r_i (a + Γ_1) ≤ \ddot q_{\max,i}` and
:math:`r_i (j + 2Γ_2 + Γ_3) ≤ \dddot q_{\max,i}` keep every joint limit wherever the distance is at least δ —
conservative (norm bounds), but exact. :func:`tool_limits` takes δ as the distance now less the most the
middle joint can turn before the output stops (:math:`|\dot q_2| ≤ |ω|`), and leaves half of each joint
acceleration and jerk limit to α and jerk, taking the speed down until it fits; near the singularity the
limits shrink and the output slows.
"""

from __future__ import annotations

import math

#: the distance δ used is never taken below this share of the wrist's singularity margin
FLOOR_SHARE = 0.5


def tool_limits(wrist, distance: float, speed: float, v: float, a: float, j: float, h: float):
    """``(v, a, j)``: the given tool limits, lowered so that ``wrist``'s joint limits hold anywhere the
    middle joint can reach from singularity distance ``distance`` (rad) at tool speed ``speed`` (rad/s)
    before it stops (see module)."""
    travel = speed * (speed / a + a / j + 2.0 * h) + h * v
    s = math.sin(max(distance - travel, FLOOR_SHARE * wrist.singularity_margin, 1e-6))
    r = (1.0 / s, 1.0, 1.0 / s)
    qv, qa = wrist.max_joint_velocity, wrist.max_joint_acceleration
    qj = wrist.max_joint_jerk
    g1 = r[0] * r[1] + r[2] * (r[0] + r[1])                 # Γ₁ = g₁ v²
    acc_room = min(float(qa[i]) / r[i] for i in range(3))
    v = min(v, min(float(qv[i]) / r[i] for i in range(3)), math.sqrt(0.5 * acc_room / g1))
    while True:
        b1, b2, b3 = r[0] * v, r[1] * v, r[2] * v
        gamma1 = b1 * b2 + b3 * (b1 + b2)
        ak = min(a, acc_room - gamma1)
        if qj is None:
            return v, ak, j
        c1, c2, c3 = (min(float(qa[i]), r[i] * (ak + gamma1)) for i in range(3))
        gamma2 = b1 * c2 + c3 * (b1 + b2)
        gamma3 = b2 * (c1 + b1 * b1) + b3 * (c1 + c2 + b1 * b2 + (b1 + b2) ** 2)
        jerk_room = min(float(qj[i]) / r[i] for i in range(3))
        if 2.0 * gamma2 + gamma3 <= 0.5 * jerk_room:
            return v, ak, min(j, jerk_room - 2.0 * gamma2 - gamma3)
        v *= 0.8                            # the joints' own motion leaves too little jerk: go slower
        a = min(a, 0.8 * ak)
