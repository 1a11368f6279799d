r"""The time-optimal jerk-limited move along one geodesic, in closed form: a single rest-to-rest step.

Between two orientations q₀, q₁ (aligned, q₀ · q₁ ≥ 0) the shortest path is the great-circle arc

.. math::  γ(s) = \cos\tfrac s2\, q_0 + \sin\tfrac s2\, p,\qquad p = (0, n) ⊗ q_0,\qquad s ∈ [0, Φ],

parametrised by the rotation angle s (Φ = 2 atan2(|q₁ − (q₀·q₁) q₀|, q₀·q₁), n the world-frame axis). Along it
ω = n ṡ, α = n s̈ and dα/dt = n s⃛ exactly (the axis is fixed), so the tool limits on |ω|, |α|, |dα/dt| are
limits on ṡ, s̈, s⃛, and the fastest rest-to-rest motion is the one-degree-of-freedom double-S
(:func:`trajgen.planning.double_s.double_s`) through Φ. The derivatives are
γ′ = ½ (−sin(s/2) q₀ + cos(s/2) p), γ″ = −¼ γ, γ‴ = −¼ γ′.

The double-S law is built as the :class:`~trajgen.planning.time_law.TimeLaw` it is: the trapezoid with the
double-S peaks v′, a′ (accelerate for v′/a′, cruise, brake) averaged over the window τ = T_j = a′/j, whose
duration is T* + τ = Φ/v′ + v′/a′ + a′/j — Biagiotti & Melchiorri's three moving-average filters of lengths
Φ/v′, v′/a′, a′/j, of which the speed profile already applies two. So a single move composes with the same
machinery (:class:`~trajgen.planning.retimed.RetimedSpline`) as a timed path, and its duration is the
optimum, a smooth function of Φ and the limits: no grid, no search.

Joint limits of a wrist are not limits on s alone (θ(s) is curved in joint space); a move with a wrist is
timed by :func:`trajgen.planning.timing.time_path` instead.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trajgen.planning.double_s import DoubleS, double_s, trapezoid_duration
from trajgen.planning.retimed import RetimedSpline
from trajgen.planning.time_law import TimeLaw


@dataclasses.dataclass(frozen=True)
class GeodesicPath:
    """γ(s) from ``start`` towards ``ortho`` (unit, ⟂ start), s in radians of rotation, for s ∈ [0, angle]."""

    start: np.ndarray
    ortho: np.ndarray
    angle: float

    @classmethod
    def between(cls, q0, q1) -> GeodesicPath:
        q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
        c = float(q0 @ q1)
        if c < 0:
            q1, c = -q1, -c
        perp = q1 - c * q0
        s = float(np.linalg.norm(perp))
        if not s > 0:
            raise ValueError("a geodesic move needs two different orientations")
        return cls(q0, perp / s, 2.0 * math.atan2(s, c))

    @property
    def knots(self) -> np.ndarray:
        return np.array([0.0, self.angle])

    @property
    def control_points(self) -> np.ndarray:
        """The arc as a degree-1 spherical Bézier curve (a geodesic): its two ends, (1, 2, 4)."""
        end = self.derivatives(np.array([self.angle]), 0)[0][0]
        return np.stack([self.start, end])[None]

    def derivatives(self, s, order=2):
        """[γ, γ′, γ″, γ‴][: order + 1] at angles s, exact."""
        half = 0.5 * np.asarray(s, float)[..., None]
        c, sn = np.cos(half), np.sin(half)
        out = [c * self.start + sn * self.ortho]
        if order >= 1:
            out.append(0.5 * (c * self.ortho - sn * self.start))
        if order >= 2:
            out.append(-0.25 * out[0])
        if order >= 3:
            out.append(-0.25 * out[1])
        return out

    def evaluate(self, s, order=0):
        return self.derivatives(s, order)[order]


def double_s_law(ds: DoubleS) -> TimeLaw:
    """The double-S through ``ds.angle`` as a :class:`TimeLaw`: its trapezoid (peaks v′, a′) averaged over
    τ = T_j. Accelerating lasts T_a − T_j and cruising Φ/v′ − T_a + T_j ≥ T_j: all three pieces are proper."""
    v, a, tau = ds.peak_velocity, ds.peak_acceleration, ds.jerk_time
    ramp = ds.accel_time - ds.jerk_time
    cruise = ds.duration - tau - 2.0 * ramp
    dt = np.array([ramp, cruise, ramp])
    breaks = np.concatenate([[0.0], np.cumsum(dt)])
    gained = 0.5 * a * ramp * ramp
    u = np.array([0.0, gained, ds.angle - gained, ds.angle])
    speed = np.array([0.0, v, v, 0.0])
    acc = np.array([a, 0.0, -a])
    area = np.concatenate([[0.0], np.cumsum(u[:-1] * dt + speed[:-1] * dt**2 / 2 + acc * dt**3 / 6)])
    return TimeLaw(breaks, u, speed, acc, area, float(tau))


def time_geodesic(q0, q1, max_velocity, max_acceleration, max_jerk):
    """The optimal rest-to-rest move from q₀ to q₁ under |ω| ≤ v, |α| ≤ a, |dα/dt| ≤ j, and its info."""
    path = GeodesicPath.between(q0, q1)
    ds = double_s(path.angle, max_velocity, max_acceleration, max_jerk)
    spline = RetimedSpline(path, double_s_law(ds), path.knots)
    # the bang-bang floor of the same path without the jerk limit, as time_path reports it
    info = {"time_optimal": trapezoid_duration(path.angle, max_velocity, max_acceleration), "window": ds.jerk_time, "path_angle": path.angle,
            "search_ratio": 1.0, "grid_points": 0, "closed_form": "double-S along the geodesic"}
    return spline, info
