r"""A geometric path composed with a time law, q(t) = γ(u(t)), and chains of such pieces with holds between.

Derivatives by the chain rule (Faà di Bruno up to order 3), exact from the path's exact u-derivatives and the
law's exact t-derivatives:

.. math::  \dot q = γ′\dot u,\qquad \ddot q = γ″\dot u^2 + γ′\ddot u,\qquad
           \dddot q = γ‴\dot u^3 + 3γ″\dot u\ddot u + γ′\dddot u.

With γ C² in u (the quintic spherical spline) and u(t) C² in t, q is C² in t; at rest (u̇ = ü = 0) at both
ends of the law it starts and ends at rest.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from trajgen.planning.time_law import TimeLaw


def compose(path_derivs, law_derivs, order):
    """[q, q̇, q̈, q⃛][: order + 1] from [γ, γ′, γ″, γ‴] at u(t) and [u, u̇, ü, u⃛] (Faà di Bruno)."""
    g = path_derivs
    out = [g[0]]
    if order >= 1:
        v = law_derivs[1][..., None]
        out.append(g[1] * v)
    if order >= 2:
        a = law_derivs[2][..., None]
        out.append(g[2] * v * v + g[1] * a)
    if order >= 3:
        j = law_derivs[3][..., None]
        out.append(g[3] * (v * v * v) + 3.0 * g[2] * v * a + g[1] * j)  # v**3 would be pow(), far slower
    return out


@dataclasses.dataclass
class RetimedSpline:
    """γ(u(t)) on [0, law.duration]. ``knots`` are the times of the path's points ``point_u`` (waypoints)."""

    path: object
    law: TimeLaw
    point_u: np.ndarray
    info: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        self.point_u = np.asarray(self.point_u, float)

    @functools.cached_property
    def knots(self) -> np.ndarray:
        t = np.empty(len(self.point_u))
        t[0], t[-1] = 0.0, self.law.duration  # the ends exactly, with no inversion
        if len(t) > 2:
            t[1:-1] = self.law.inverse(self.point_u[1:-1] - self.point_u[0])
        return t

    @property
    def duration(self) -> float:
        return self.law.duration

    @property
    def control_points(self) -> np.ndarray:
        """The path's control polygons: the curve in space is the path's, only its timing differs."""
        return self.path.control_points

    @property
    def segments(self) -> int:
        return len(self.knots) - 1

    def derivatives(self, t, order=2):
        """[q, q̇, q̈, q⃛][: order + 1] at times t (seconds), exact."""
        t = np.asarray(t, float)
        law = self.law.derivatives(t, order)
        path = self.path.derivatives(self.point_u[0] + law[0], order)
        return compose(path, law, order)

    def evaluate(self, t, order=0):
        return self.derivatives(t, order)[order]

    __call__ = evaluate

    def scaled(self, k) -> RetimedSpline:
        """The same motion k times slower."""
        return RetimedSpline(self.path, self.law.scaled(k), self.point_u, self.info)

    def fast(self) -> RetimedSpline:
        """The same motion with the path's fast evaluator, when it has one."""
        if not hasattr(self.path, "fast"):
            return self
        return RetimedSpline(self.path.fast(), self.law, self.point_u, self.info)

    def breakpoints(self) -> np.ndarray:
        """Times where the time law's cubic pieces join (the motion is C² there too)."""
        return self.law.breakpoints()


@dataclasses.dataclass
class MotionChain:
    """Rest-to-rest pieces one after the other with holds: ``holds[0]`` s before the first piece,
    ``holds[k]`` after piece k − 1 (len(pieces) + 1 of them, zeros allowed).

    ``knots`` are the pieces' knots one after the other, with a held point twice (arrival and departure).
    """

    pieces: list
    holds: list
    info: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        starts = [float(self.holds[0])]
        for piece, hold in zip(self.pieces[:-1], self.holds[1:-1], strict=True):
            starts.append(starts[-1] + piece.duration + hold)
        self.starts = np.asarray(starts)
        knots = [s + p.knots for s, p in zip(self.starts, self.pieces, strict=True)]
        if self.holds[0] > 0:
            knots.insert(0, [0.0])
        if self.holds[-1] > 0:
            knots.append([self.duration])
        self.knots = np.concatenate(knots)

    @property
    def duration(self) -> float:
        return float(self.starts[-1] + self.pieces[-1].duration + self.holds[-1])

    @property
    def control_points(self) -> np.ndarray:
        return np.concatenate([p.control_points for p in self.pieces], axis=0)

    @property
    def segments(self) -> int:
        return len(self.knots) - 1

    def piece_of(self, t) -> np.ndarray:
        """Index of the piece each time belongs to (a hold belongs to the piece before it, the first to the first)."""
        return np.clip(np.searchsorted(self.starts, np.asarray(t, float), side="right") - 1, 0, len(self.pieces) - 1)

    def derivatives(self, t, order=2):
        t = np.asarray(t, float)
        flat = t.reshape(-1)
        which = self.piece_of(flat)
        out = None
        for k, piece in enumerate(self.pieces):
            sel = np.flatnonzero(which == k)
            if not len(sel):
                continue
            # past a piece's end its law holds u at the end: the hold is the piece at rest
            res = piece.derivatives(flat[sel] - self.starts[k], order)
            if out is None:
                out = [np.empty((len(flat), r.shape[-1])) for r in res]
            for o, r in zip(out, res, strict=True):
                o[sel] = r
        return [o.reshape(t.shape + (o.shape[-1],)) for o in out]

    def evaluate(self, t, order=0):
        return self.derivatives(t, order)[order]

    __call__ = evaluate

    def fast(self) -> MotionChain:
        return MotionChain([p.fast() for p in self.pieces], self.holds, self.info)

    def breakpoints(self) -> np.ndarray:
        return np.concatenate([s + p.breakpoints() for s, p in zip(self.starts, self.pieces, strict=True)])
