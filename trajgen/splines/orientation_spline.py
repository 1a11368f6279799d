"""A timed orientation spline: the continuous object behind a planned trajectory.

Wraps a :class:`~trajgen.curves.piecewise.BezierSpline` on S³ (unit quaternions, scalar-first, knots in seconds)
with the rotation-level interface of scipy's ``RotationSpline``: ``spline(t)`` is a ``Rotation``,
``spline(t, 1)`` the world-frame angular velocity ω and ``spline(t, 2)`` the angular acceleration α, with
q̇ = ½ ω ⊗ q (:mod:`trajgen.geometry.quaternion`). All of them are exact (the differentiated de Casteljau recursion).
Before the first knot and after the last the orientation holds still.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.curves.piecewise import BezierSpline
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.io.trajectory import Trajectory

_CHUNK = 1 << 16


def sample_times(duration, rate):
    """t_k = k / rate from 0 through ``duration`` (the last sample is the first at or after it)."""
    count = int(np.ceil(duration * rate - 1e-9)) + 1
    return np.arange(count) / rate


@dataclasses.dataclass
class OrientationSpline:
    """Orientation as a function of time. ``info`` holds what the planner decided (times, timing, method)."""

    spline: BezierSpline
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def knots(self) -> np.ndarray:
        return self.spline.knots

    @property
    def duration(self) -> float:
        return float(self.spline.knots[-1])

    def derivatives(self, t, order=2):
        """[q, q̇, q̈] (scalar-first quaternions and their time derivatives), zero rates outside the knots."""
        t = np.asarray(t, float)
        res = self.spline.derivatives(t, order)
        outside = (t < self.knots[0]) | (t > self.knots[-1])
        if order and np.any(outside):
            for r in res[1:]:
                r[outside] = 0.0
        return res

    def quaternions(self, t) -> np.ndarray:
        return self.derivatives(t, 0)[0]

    def angular_velocity(self, t) -> np.ndarray:
        q, qd = self.derivatives(t, 1)
        return quat.angular_velocity(q, qd)

    def angular_acceleration(self, t) -> np.ndarray:
        q, _, qdd = self.derivatives(t, 2)
        return quat.angular_acceleration(q, qdd)

    def __call__(self, t, order=0):
        """Like ``RotationSpline``: order 0 a ``Rotation``, 1 the angular velocity, 2 the acceleration."""
        if order == 0:
            from scipy.spatial.transform import Rotation

            return Rotation.from_quat(self.quaternions(t), scalar_first=True)
        if order == 1:
            return self.angular_velocity(t)
        if order == 2:
            return self.angular_acceleration(t)
        raise InputError(f"order must be 0, 1 or 2, got {order}")

    def sample(self, rate) -> Trajectory:
        """Samples at t_k = k / rate from 0 through the last knot: q, ω, α (world frame)."""
        if rate is None or not np.isfinite(rate) or rate <= 0:
            raise InputError(f"rate must be a positive number of Hz, got {rate}")
        t = sample_times(self.duration, rate)
        q, omega, alpha = np.empty((len(t), 4)), np.empty((len(t), 3)), np.empty((len(t), 3))
        # in chunks, so q̇ and q̈ never exist for the whole trajectory (half the memory traffic)
        for lo in range(0, len(t), _CHUNK):
            sl = slice(lo, lo + _CHUNK)
            qc, qd, qdd = self.derivatives(t[sl], 2)
            q[sl], omega[sl], alpha[sl] = qc, quat.angular_velocity(qc, qd), quat.angular_acceleration(qc, qdd)
        return Trajectory(t=t, q=q, omega=omega, alpha=alpha, spline=self)
