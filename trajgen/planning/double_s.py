r"""Lower bounds for rest-to-rest motion through a total angle Φ: the trapezoid and the double-S optimum.

Trapezoid (|ω| ≤ v, |α| ≤ a): bang-coast-bang,
T = Φ/v + v/a if Φ ≥ v²/a, else 2√(Φ/a).

Double-S, seven segments (|ω| ≤ v, |α| ≤ a, |jerk| ≤ j; Biagiotti & Melchiorri, *Trajectory Planning for
Automatic Machines and Robots*, 2008, §3.4), the time-optimal jerk-limited rest-to-rest motion in one degree
of freedom (what ruckig returns for one DoF). Each half ramps the acceleration up over T_j, holds, ramps down:

* speed limit reached: T_j = a/j and T_a = T_j + v/a if v j ≥ a², else T_j = √(v/j), T_a = 2T_j; then
  T = Φ/v + T_a if that leaves a cruise (Φ ≥ v T_a);
* otherwise no cruise, with acceleration limit reached: T_j = a/j, T_a = T_j/2 + √(T_j²/4 + Φ/a) if
  T_a ≥ 2T_j; else T_j = ∛(Φ/(2j)), T_a = 2T_j; and T = 2T_a.

A curved path through the same total angle cannot beat either bound.
"""

from __future__ import annotations

import dataclasses
import math


def trapezoid_duration(total_angle, max_velocity, max_acceleration) -> float:
    """Duration of the fastest rest-to-rest motion through ``total_angle`` rad under speed/acceleration limits."""
    w, a = max_velocity, max_acceleration
    if total_angle >= w * w / a:
        return total_angle / w + w / a
    return 2.0 * math.sqrt(total_angle / a)


@dataclasses.dataclass(frozen=True)
class DoubleS:
    """The double-S profile through ``angle``: duration, jerk time T_j, half time T_a, peak speed and acceleration."""

    angle: float
    duration: float
    jerk_time: float
    accel_time: float
    peak_velocity: float
    peak_acceleration: float


def double_s(total_angle, max_velocity, max_acceleration, max_jerk) -> DoubleS:
    """The time-optimal rest-to-rest double-S profile (see the module docstring)."""
    phi, v, a, j = float(total_angle), float(max_velocity), float(max_acceleration), float(max_jerk)
    if phi <= 0:
        return DoubleS(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    tj, ta = (a / j, a / j + v / a) if v * j >= a * a else (math.sqrt(v / j), 2 * math.sqrt(v / j))
    if phi >= v * ta:
        return DoubleS(phi, phi / v + ta, tj, ta, v, j * tj)
    tj = a / j
    ta = tj / 2 + math.sqrt(tj * tj / 4 + phi / a)
    if ta < 2 * tj:
        tj = (phi / (2 * j)) ** (1 / 3)
        ta = 2 * tj
    peak_acc = j * tj
    return DoubleS(phi, 2 * ta, tj, ta, peak_acc * (ta - tj), peak_acc)


def double_s_duration(total_angle, max_velocity, max_acceleration, max_jerk) -> float:
    """Duration of :func:`double_s`."""
    return double_s(total_angle, max_velocity, max_acceleration, max_jerk).duration
