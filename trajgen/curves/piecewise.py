"""Piecewise spherical Bézier curves: one ``evaluate`` for every construction.

Segment i covers ``knots[i] ≤ u ≤ knots[i+1]`` with local parameter ``t = (u − knots[i]) / h_i``; a
parameter exactly on a knot belongs to the segment that starts there (the last knot to the last segment).
With the default knots ``0, 1, …, r`` this is the paper's uniform parameter (segment ⌊u⌋ at t = u − ⌊u⌋);
with knots at waypoint times it is a trajectory, and derivatives are with respect to time
(``d/du = (1/h_i) d/dt``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.curves import casteljau
from trajgen.errors import InputError


@dataclasses.dataclass
class BezierSpline:
    """A chain of spherical Bézier segments of one degree.

    Attributes
    ----------
    control_points : (r, n+1, m+1) control points; ``control_points[i, -1] == control_points[i+1, 0]``.
    knots : (r+1,) increasing parameter values at the joints (default ``0 … r``).
    tau1, tau2 : (r−1,) the shape parameters of the paper's constructions (None for others).
    info : construction details (method, start, clipping of constraints, the knots that are waypoints ...).
    """

    control_points: np.ndarray
    knots: np.ndarray | None = None
    tau1: np.ndarray | None = None
    tau2: np.ndarray | None = None
    info: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        x = np.asarray(self.control_points, float)
        if x.ndim != 3 or x.shape[1] < 2:
            raise InputError(f"control_points must be (segments, degree+1, dim), got {x.shape}")
        self.control_points = x
        if self.knots is None:
            self.knots = np.arange(x.shape[0] + 1, dtype=float)
        self.knots = np.asarray(self.knots, float)
        if self.knots.shape != (x.shape[0] + 1,) or np.any(np.diff(self.knots) <= 0):
            raise InputError("knots must be strictly increasing, one more than the segments")

    @property
    def segments(self) -> int:
        return self.control_points.shape[0]

    @property
    def degree(self) -> int:
        return self.control_points.shape[1] - 1

    @property
    def knot_points(self) -> np.ndarray:
        """The point at every knot: first control point of each segment and the last one."""
        return np.vstack([self.control_points[:, 0], self.control_points[-1:, -1]])

    @property
    def points(self) -> np.ndarray:
        """The interpolated points: the knot points, or only those at ``info["waypoint_knots"]`` when the
        construction inserted knots of its own."""
        way = self.info.get("waypoint_knots")
        return self.knot_points if way is None else self.knot_points[way]

    def locate(self, u):
        """Segment index and local parameter t ∈ [0, 1] of each u (clipped to the knot range)."""
        u = np.minimum(np.maximum(np.asarray(u, float), self.knots[0]), self.knots[-1])
        seg = np.searchsorted(self.knots, u, side="right") - 1
        np.minimum(seg, self.segments - 1, out=seg)
        h = self.knots[seg + 1] - self.knots[seg]
        t = u - self.knots[seg]
        t /= h
        np.minimum(t, 1.0, out=t)
        return seg, t, h

    def derivatives(self, u, order=2):
        """[β(u), β′(u), β″(u), β‴(u)] up to ``order`` (0 to 3), exact (differentiated de Casteljau recursion)."""
        u = np.asarray(u, float)
        seg, t, h = self.locate(u.reshape(-1))
        res = casteljau.evaluate(self.control_points, t, order, segment=seg, rate=1.0 / h)
        return [r.reshape(u.shape + (r.shape[-1],)) for r in res]

    def evaluate(self, u, order=0):
        """β(u) (order = 0) or its exact derivative of order 1, 2 or 3, vectorized over u."""
        return self.derivatives(u, order)[order]

    __call__ = evaluate

    def fast(self):
        """The same curve as one polynomial per piece (:class:`~trajgen.curves.polynomial.PolynomialSpline`):
        same ``knots`` and ``derivatives(u, order)`` (order ≤ 3), values within 10⁻¹² of this recursion, for
        evaluating many samples. Fitting costs the exact jets at seven points per segment."""
        from trajgen.curves.polynomial import PolynomialSpline

        return PolynomialSpline.fit(self)

    def max_control_leg(self) -> np.ndarray:
        """Per segment, the largest distance between consecutive control points."""
        from trajgen.geometry.sphere import distance

        x = self.control_points
        return distance(x[:, :-1], x[:, 1:]).max(axis=1)
