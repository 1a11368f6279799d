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
import functools

import numpy as np

from trajgen.planning.speed_profile import SpeedProfile

#: times per chunk of a law's evaluation: its temporaries stay in cache
CHUNK = 8192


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
        """[u*, u̇*, ü*][: order + 1] at unscaled times s (extended as rest before 0 and after T*)."""
        i = np.searchsorted(self.breaks, s, side="right")  # index into the padded arrays: 0 before, N+1 after
        start, u0, v0, a = (x[i] for x in self._padded[:4])
        d = s - start
        out = [u0 + v0 * d + a * (d * d) / 2]
        if order >= 1:
            out.append(v0 + a * d)
        if order >= 2:
            out.append(a)
        return out

    @functools.cached_property
    def _padded(self):
        """Per interval of the bang-bang law, with the rest before 0 (first) and after T* (last) as intervals
        of their own: start T, u*, u̇* there and ü* on it, and ∫_0^T u* (N+2 each)."""
        zero = np.zeros(1)
        return (np.concatenate([zero, self.breaks]), np.concatenate([zero, self.u]),
                np.concatenate([zero, self.speed[:-1], zero]), np.concatenate([zero, self.acc, zero]),
                np.concatenate([zero, self.area]))

    def derivatives(self, t, order=2):
        r"""[u, u̇, ü, u⃛][: order + 1] at times t (rest outside [0, duration]), exact.

        u, u̇ and ü are the means of u*, u̇* and ü* over the window [s − τ, s] (s = t / scale): the window's
        stretch in the interval of s − τ and the one in the interval of s, each its length times the mean
        there in closed form (on local times [d₀, d₁] of an interval)

        .. math::  \bar u^* = u_j + v_j \frac{d_0 + d_1}2 + a_j \frac{d_0^2 + d_0 d_1 + d_1^2}6,\qquad
                   \bar{\dot u}^* = v_j + a_j \frac{d_0 + d_1}2,\qquad \bar{\ddot u}^* = a_j,

        and the whole intervals between as differences of ∫u*, u* and u̇* at their ends. No difference of
        two running areas is divided by τ, so a window of any width, down to one below the clock's
        resolution, keeps the precision of u*. u⃛ = (ü*(s) − ü*(s − τ)) / τ. In chunks of :data:`CHUNK`
        times, whose temporaries stay in cache.
        """
        shape = np.shape(t)
        s = np.asarray(t, float).reshape(-1) / self.scale
        res = [np.empty(len(s)) for _ in range(order + 1)]
        for lo in range(0, len(s), CHUNK):
            part = slice(lo, lo + CHUNK)
            for r, x in zip(res, self._window_means(s[part], order), strict=True):
                r[part] = x
        if len(shape) == 1 and not (s[1:] < s[:-1]).any():
            # u is nondecreasing, its rounding need not be (near rest the means step back by an ulp of u*):
            # the running maximum moves no value by more than that rounding, and samples in time order stay
            # in path order for the path's evaluator
            np.maximum.accumulate(res[0], out=res[0])
        return [(r if k == 0 else r / self.scale**k).reshape(shape) for k, r in enumerate(res)]

    def _window_means(self, s, order):
        """:meth:`derivatives` (unscaled) at the unscaled times ``s`` (1-D)."""
        start, u0, v0, a, area = self._padded
        take = np.take
        lo = s - self.window
        i0 = np.searchsorted(self.breaks, lo, side="right")  # into the padded arrays: 0 before 0, N+1 after T*
        i1 = np.searchsorted(self.breaks, s, side="right")
        after = np.minimum(i0 + 1, len(start) - 1)  # the interval after lo's
        same = i0 == i1
        t0, t1, t_after = take(start, i0), take(start, i1), take(start, after)
        stop = np.where(same, s, t_after)  # the end of the first stretch
        d0, d1 = lo - t0, stop - t0
        d = s - t1  # the length of the last stretch, from the start of s's interval (none if the same)
        whole = t1 - t_after
        np.copyto(d, 0.0, where=same)
        np.copyto(whole, 0.0, where=same)
        width = (stop - lo) + whole + d  # τ as these times round it: the weights below sum to one
        inv = np.divide(1.0, width, out=np.zeros_like(width), where=width > 0)
        f = (stop - lo) * inv
        np.copyto(f, 1.0, where=width <= 0)  # a window below the clock's resolution: u* there
        g = d * inv
        np.copyto(inv, 0.0, where=same)  # from here the weight of the whole intervals: none inside one
        ua, va, aa = take(u0, i0), take(v0, i0), take(a, i0)
        ub, vb, ab = take(u0, i1), take(v0, i1), take(a, i1)
        mid, half = 0.5 * (d0 + d1), 0.5 * d
        out = [f * (ua + va * mid + aa * ((d0 * d0 + d0 * d1 + d1 * d1) / 6)) + g * (ub + vb * half + ab * (d * half / 3))
               + (take(area, i1) - take(area, after)) * inv]
        if order >= 1:
            out.append(f * (va + aa * mid) + g * (vb + ab * half) + (ub - take(u0, after)) * inv)
        if order >= 2:
            out.append(f * aa + g * ab + (vb - take(v0, after)) * inv)
        if order >= 3:
            out.append((ab - aa) / self.window)
        return out

    def inverse(self, u) -> np.ndarray:
        """Times t with u(t) = u (u strictly increasing inside), by bisection to rounding."""
        u = np.asarray(u, float)
        lo, hi = np.zeros_like(u), np.full_like(u, self.duration)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            below = self.derivatives(mid, 0)[0] < u
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return np.where(u <= 0, 0.0, np.where(u >= self.length, self.duration, 0.5 * (lo + hi)))
