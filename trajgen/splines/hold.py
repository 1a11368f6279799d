r"""A constant orientation over a span of time: the plan of waypoints that are all one attitude.

q(t) = z for every t, so q̇ = q̈ = q⃛ = 0 and ω = α = dα/dt = 0. The knots are the waypoint times (timed), or
``[0, hold]`` for a hold of that length (untimed with dwells), or ``[0]`` alone: a motion of duration zero,
sampled as the single sample at its start. Same ``knots`` and ``derivatives(u, order)`` interface as
:class:`~trajgen.curves.piecewise.BezierSpline`, so :class:`~trajgen.splines.orientation_spline.OrientationSpline`
wraps it like any spline.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class Hold:
    """The point ``point`` (a unit vector, e.g. a scalar-first quaternion) held over ``knots`` (increasing)."""

    point: np.ndarray
    knots: np.ndarray
    info: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        self.point = np.asarray(self.point, float)
        self.knots = np.asarray(self.knots, float).reshape(-1)

    @property
    def segments(self) -> int:
        return len(self.knots) - 1

    @property
    def control_points(self) -> np.ndarray:
        """Each segment as a constant quintic (segments, 6, m+1): every control point is the held point."""
        return np.broadcast_to(self.point, (self.segments, 6, len(self.point))).copy()

    def derivatives(self, u, order=2):
        """[z, 0, 0, 0][: order + 1] at every u, each (…, m+1) and writable."""
        u = np.asarray(u, float)
        shape = u.shape + self.point.shape
        return [np.broadcast_to(self.point, shape).copy()] + [np.zeros(shape) for _ in range(order)]

    def evaluate(self, u, order=0):
        return self.derivatives(u, order)[order]

    __call__ = evaluate

    def fast(self):
        """Already as cheap as it gets: itself."""
        return self
