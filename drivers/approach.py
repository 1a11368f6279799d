"""The move from the servos' present positions to the first sample: a rest-to-rest quintic within the limits.

Each joint follows ``p(u) = p_0 + Δ s(u)``, ``s(u) = 10u³ − 15u⁴ + 6u⁵``, ``u = t / T`` (minimum jerk). Its
peaks are ``max|s'| = 15/8`` (at u = 1/2), ``max|s''| = 10/√3`` (at u = (3 − √3)/6) and ``max|s'''| = 60`` (at
u = 0), so joint ``i`` keeps speed ``v``, acceleration ``a`` and jerk ``j`` when

.. math:: T \\ge \\max\\Big(\\tfrac{15}{8}\\tfrac{|Δ_i|}{v},\\;
          \\sqrt{\\tfrac{10}{\\sqrt3}\\tfrac{|Δ_i|}{a_i}},\\; \\sqrt[3]{60\\tfrac{|Δ_i|}{j_i}}\\Big);

``v`` is ``max_approach_velocity``, or the joint's velocity limit where that is lower. The move takes the longest
such ``T`` over the joints, rounded up to whole periods, so the limits hold for the sampled move too.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.limits import JointLimits

PEAK_SPEED = 15 / 8
PEAK_ACCELERATION = 10 / math.sqrt(3)
PEAK_JERK = 60.0


def approach_duration(distance_rad, speed: float, limits: JointLimits) -> float:
    """Shortest ``T`` (s) keeping all joints within ``speed`` and the acceleration and jerk limits."""
    d = np.abs(np.asarray(distance_rad, dtype=float))
    speed = np.minimum(speed, limits.max_joint_velocity)          # the wrist's limit may be the lower one
    t = [PEAK_SPEED * d / speed, np.sqrt(PEAK_ACCELERATION * d / limits.max_joint_acceleration)]
    if limits.max_joint_jerk is not None:
        t.append(np.cbrt(PEAK_JERK * d / limits.max_joint_jerk))
    return float(np.max(t)) if d.size else 0.0


def approach_plan(start_ticks, first_ticks, speed: float, limits: JointLimits, rate: float) -> np.ndarray:
    """Goals (float ticks, (n, k)) of the move at ``rate``, excluding the start and ending at ``first_ticks``."""
    start = np.asarray(start_ticks, dtype=float)
    goal = np.asarray(first_ticks, dtype=float)
    duration = approach_duration((goal - start) / limits.ticks_per_rad, speed, limits)
    n = int(math.ceil(duration * rate - 1e-9))
    if n <= 0:
        return np.empty((0, len(start)))
    u = np.arange(1, n + 1) / n
    s = u ** 3 * (10 - 15 * u + 6 * u ** 2)
    return start + (goal - start) * s[:, None]
