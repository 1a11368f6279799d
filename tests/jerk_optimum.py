"""The time-optimal jerk-limited rest-to-rest move in one degree of freedom, derived from its structure (an
independent reference for trajgen's double_s formula, for the tests and the bench).

A move under |v| ≤ V, |a| ≤ A, |j| ≤ J reaches a peak speed w by an S-ramp lasting r(w) = w/A + A/J (when
w ≥ A²/J: the acceleration saturates) or 2√(w/J) (it does not), and brakes symmetrically, covering w·r(w).
If the speed limit can be reached within the angle Φ the move cruises, T = Φ/V + r(V); otherwise w solves
w·r(w) = Φ (increasing in w: bisection) and T = 2 r(w).
"""

import numpy as np


def ramp_time(w, a, j):
    """Time of an S-ramp from rest to speed w (and back to zero acceleration)."""
    return w / a + a / j if w >= a * a / j else 2.0 * np.sqrt(w / j)


def optimal_peak_speed(phi, v, a, j):
    """The optimal move's peak speed: V if it can be reached within Φ, else the root of w·r(w) = Φ."""
    if v * ramp_time(v, a, j) <= phi:
        return v
    lo, hi = 0.0, v
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid * ramp_time(mid, a, j) < phi else (lo, mid)
    return 0.5 * (lo + hi)


def optimal_duration(phi, v, a, j):
    """The time-optimal rest-to-rest duration through angle ``phi``: Φ/w + r(w) (= 2 r(w) with no cruise)."""
    w = optimal_peak_speed(phi, v, a, j)
    return phi / w + ramp_time(w, a, j)
