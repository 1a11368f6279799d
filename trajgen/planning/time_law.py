r"""A C² time law u(t) shaped after the time-optimal speed profile: the bang-bang law, box-averaged.

The time-optimal profile (:mod:`trajgen.planning.speed_profile`) has ü constant on each grid interval, so
its law u*(t) is piecewise quadratic in t with breakpoints T_0 = 0 < … < T_N = T* and ü* jumps between
them. Averaging u* over a sliding window of τ seconds,

.. math::  u(t) = \frac1τ \int_{t−τ}^{t} u^*(s)\,ds,\qquad \dot u(t) = \frac{u^*(t) − u^*(t−τ)}{τ},\qquad
           \ddot u(t) = \frac{\dot u^*(t) − \dot u^*(t−τ)}{τ},\qquad
           \dddot u(t) = \frac{\ddot u^*(t) − \ddot u^*(t−τ)}{τ}

(u* extended by 0 before T = 0 and by u*(T*) after T*) gives a law that is

* piecewise **cubic** in t (breakpoints T_j and T_j + τ), with ü continuous: exactly C²;
* jerk-bounded: |u⃛| ≤ (max ü* − min ü*) / τ, piecewise constant;
* rest to rest: u̇ = ü = 0 at t = 0 and t = T* + τ, and it covers the same path, u(T* + τ) = u*(T*);
* within the speed and acceleration ranges of u*: averages of u̇* and ü*.

For rest-to-rest motion along a geodesic parametrised by its angle the optimal profile is the trapezoid, and
its τ-average is the double-S (seven-segment) profile with jerk α_max / τ; with the trapezoid's speed and
acceleration set to the double-S optimum's peaks this is exactly the time-optimal jerk-limited motion
(:func:`trajgen.planning.double_s.double_s_duration`).

A uniform time scaling t ↦ k t (``scale``) keeps the path and divides u̇, ü, u⃛ by k, k², k³.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.planning.speed_profile import SpeedProfile


@dataclasses.dataclass(frozen=True)
class TimeLaw:
    """u(t) for t ∈ [0, duration]: the τ-average of the bang-bang law, time-scaled by ``scale``."""

    breaks: np.ndarray     # (N+1,) T_j of the bang-bang law, from 0
    u: np.ndarray          # (N+1,) u*(T_j)
    speed: np.ndarray      # (N+1,) u̇*(T_j)
    acc: np.ndarray        # (N,) ü* on [T_j, T_{j+1})
    area: np.ndarray       # (N+1,) ∫_0^{T_j} u* dt
    window: float          # τ, s (before scaling)
    scale: float = 1.0

    @classmethod
    def from_profile(cls, profile: SpeedProfile, window: float) -> TimeLaw:
        if not window > 0:
            raise ValueError(f"the averaging window must be positive, got {window}")
        dt = profile.interval_times
        breaks = np.concatenate([[0.0], np.cumsum(dt)])
        u, v, a = profile.u - profile.u[0], profile.speed, profile.acc
        area = np.concatenate([[0.0], np.cumsum(u[:-1] * dt + v[:-1] * dt**2 / 2 + a * dt**3 / 6)])
        return cls(breaks, u, v, a, area, float(window))

    @property
    def optimal_duration(self) -> float:
        """T*: the bang-bang law's own duration (unscaled)."""
        return float(self.breaks[-1])

    @property
    def duration(self) -> float:
        return self.scale * (self.optimal_duration + self.window)

    @property
    def length(self) -> float:
        """Total Δu covered."""
        return float(self.u[-1])

    def scaled(self, k: float) -> TimeLaw:
        """The same law run k times slower (k > 1) or faster."""
        return dataclasses.replace(self, scale=self.scale * float(k))

    def breakpoints(self) -> np.ndarray:
        """Times where the cubic pieces join (scaled): T_j and T_j + τ, sorted, each once. Both runs are
        sorted, so a stable sort (a merge of the two) and a pass for repeats give their union in linear time."""
        b = np.concatenate([self.breaks, self.breaks + self.window])
        b.sort(kind="stable")
        return self.scale * b[np.concatenate([[True], b[1:] != b[:-1]])]

    def bang_bang(self, s, order):
        """[∫u*, u*, u̇*, ü*][: order + 1] at unscaled times s (extended as rest before 0 and after T*)."""
        end = self.breaks[-1]
        inside = np.clip(s, 0.0, end)
        j = np.minimum(np.searchsorted(self.breaks, inside, side="right") - 1, len(self.acc) - 1)
        d = inside - self.breaks[j]
        u0, v0, a = self.u[j], self.speed[j], self.acc[j]
        before = s < 0
        dd = d * d  # and dd · d, not d**3: numpy raises to a third power by pow(), several times slower
        out = [np.where(before, 0.0, self.area[j] + u0 * d + v0 * dd / 2 + a * (dd * d) / 6
                        + self.u[-1] * np.maximum(s - end, 0.0))]
        if order >= 1:
            out.append(np.where(before, 0.0, u0 + v0 * d + a * dd / 2))
        moving = (s >= 0) & (s < end)
        if order >= 2:
            out.append(np.where(moving, v0 + a * d, 0.0))
        if order >= 3:
            out.append(np.where(moving, a, 0.0))
        return out

    def derivatives(self, t, order=2):
        """[u, u̇, ü, u⃛][: order + 1] at times t (rest outside [0, duration]), exact."""
        s = np.asarray(t, float) / self.scale
        now, then = self.bang_bang(s, order), self.bang_bang(s - self.window, order)
        res = [(a - b) / self.window for a, b in zip(now, then, strict=True)]
        # the ends exactly: the path's first and last point
        res[0] = np.where(s >= self.optimal_duration + self.window, self.length, np.where(s <= 0, 0.0, res[0]))
        if s.ndim == 1 and len(s) > 1 and not (s[1:] < s[:-1]).any():
            # u is nondecreasing, its rounding need not be (near rest the difference of the two areas steps
            # back by an ulp of them): the running maximum moves no value by more than that rounding, and
            # samples in time order stay in path order for the path's evaluator
            np.maximum.accumulate(res[0], out=res[0])
        for k in range(1, order + 1):
            res[k] = res[k] / self.scale**k
        return res

    def inverse(self, u) -> np.ndarray:
        """Times t with u(t) = u (u strictly increasing inside), by bisection to rounding."""
        u = np.asarray(u, float)
        lo, hi = np.zeros_like(u), np.full_like(u, self.duration)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            below = self.derivatives(mid, 0)[0] < u
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return np.where(u <= 0, 0.0, np.where(u >= self.length, self.duration, 0.5 * (lo + hi)))
