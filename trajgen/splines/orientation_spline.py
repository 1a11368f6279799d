r"""A timed orientation spline: the continuous object behind a planned trajectory.

Wraps a spline on S³ (unit quaternions, scalar-first, knots in seconds; a
:class:`~trajgen.curves.piecewise.BezierSpline` or anything with its ``knots`` and ``derivatives(u, order)``)
with the call signature of scipy's ``RotationSpline``: ``spline(t)`` is a ``Rotation``, ``spline(t, 1)`` the
angular velocity ω, ``spline(t, 2)`` the angular acceleration α and ``spline(t, 3)`` the angular jerk dα/dt.

**Frames.** trajgen's ω, α and jerk are in the *world* frame, q̇ = ½ ω ⊗ q. scipy's ``RotationSpline(t, 1)``
is the *body*-frame rate ω_b = Rᵀω (q̇ = ½ q ⊗ ω_b) and ``RotationSpline(t, 2)`` its derivative dω_b/dt = Rᵀα;
they differ from the world-frame values whenever the orientation is not the identity. ``spline(t, order,
frame="body")`` returns scipy's quantities (and for order 3 d²ω_b/dt², :func:`trajgen.geometry.quaternion.body_rates`),
so code written for ``RotationSpline`` switches over unchanged. World frame:

.. math::  ω = 2\,\mathrm{vec}(\dot q ⊗ q^*),\quad α = 2\,\mathrm{vec}(\ddot q ⊗ q^*),\quad
           \dot α = 2\,\mathrm{vec}(\dddot q ⊗ q^* + \ddot q ⊗ \dot q^*)

(:mod:`trajgen.geometry.quaternion`). Evaluation goes through the spline's ``fast()`` form when it has one
(:mod:`trajgen.curves.polynomial`: within 10⁻¹² of the exact de Casteljau values, first and second
derivatives within 10⁻⁹ of their size), built on first use and kept; ``exact=True`` asks the de Casteljau
recursion itself. Before the first knot and after the last the orientation holds still (rates zero).

Long plans are sampled in chunks (:meth:`OrientationSpline.iter_samples`), so memory stays bounded however
long the motion; :meth:`OrientationSpline.sample` assembles them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.curves.casteljau import run_blocks
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.io.trajectory import Trajectory

#: the frames rates are given in: trajgen's (world, q̇ = ½ ω ⊗ q) and scipy RotationSpline's (body, q̇ = ½ q ⊗ ω_b)
FRAMES = ("world", "body")
#: samples evaluated together (bounds the temporaries: q and three derivatives, 4 × 4 doubles a sample)
CHUNK = 1 << 16


def sample_times(duration, rate):
    """t_k = k / rate from 0 through ``duration`` (the last sample is the first at or after it).

    Examples
    --------
    >>> sample_times(0.05, 100)
    array([0.  , 0.01, 0.02, 0.03, 0.04, 0.05])
    """
    return np.arange(sample_count(duration, rate)) / rate


def sample_count(duration, rate) -> int:
    """How many samples :func:`sample_times` has."""
    return int(np.ceil(duration * rate - 1e-9)) + 1


def _check_rate(rate):
    if rate is None or not np.isfinite(rate) or rate <= 0:
        raise InputError(f"rate must be a positive number of Hz, got {rate}")


def _check_order(order):
    if order not in (0, 1, 2, 3):
        raise InputError(f"order must be 0 (rotation), 1 (ω), 2 (α) or 3 (angular jerk), got {order!r}")


@dataclasses.dataclass
class OrientationSpline:
    """Orientation as a function of time. ``info`` holds what the planner decided (times, timing, method)."""

    spline: object
    info: dict = dataclasses.field(default_factory=dict)
    #: the spline's ``fast()`` form when the caller has already fitted it (else fitted on first use)
    fast: object = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def knots(self) -> np.ndarray:
        return self.spline.knots

    @property
    def duration(self) -> float:
        return float(self.spline.knots[-1])

    @property
    def evaluator(self):
        """What evaluates the curve: the spline's ``fast()`` form (fitted once), or the spline itself."""
        if self.fast is None:
            self.fast = self.spline.fast() if hasattr(self.spline, "fast") else self.spline
        return self.fast

    def derivatives(self, t, order=2, *, exact=False):
        """[q, q̇, q̈, q⃛][:order + 1] (scalar-first quaternions and time derivatives), zero rates outside the
        knots. ``exact=True`` evaluates the spline's own recursion instead of its fast form."""
        _check_order(order)
        t = np.asarray(t, float)
        res = (self.spline if exact else self.evaluator).derivatives(t, order)
        outside = (t < self.knots[0]) | (t > self.knots[-1])
        if order and np.any(outside):
            for r in res[1:]:
                r[outside] = 0.0
        return res

    def quaternions(self, t, *, exact=False) -> np.ndarray:
        return self.derivatives(t, 0, exact=exact)[0]

    def angular_velocity(self, t, *, exact=False, frame="world") -> np.ndarray:
        """ω (rad/s) in the world frame, or ω_b = Rᵀω with ``frame="body"`` (scipy's ``RotationSpline(t, 1)``)."""
        return self._rates(t, 1, exact, frame)

    def angular_acceleration(self, t, *, exact=False, frame="world") -> np.ndarray:
        """α (rad/s²) in the world frame, or dω_b/dt = Rᵀα with ``frame="body"`` (``RotationSpline(t, 2)``)."""
        return self._rates(t, 2, exact, frame)

    def angular_jerk(self, t, *, exact=False, frame="world") -> np.ndarray:
        """dα/dt (rad/s³) in the world frame, or d²ω_b/dt² with ``frame="body"``."""
        return self._rates(t, 3, exact, frame)

    def _rates(self, t, order, exact, frame):
        if frame not in FRAMES:
            raise InputError(f"frame must be 'world' (trajgen's ω, α, jerk) or 'body' (scipy RotationSpline's), "
                             f"got {frame!r}")
        res = self.derivatives(t, order, exact=exact)
        q = res[0]
        if frame == "world":  # only the rate asked for
            if order == 1:
                return quat.angular_velocity(q, res[1])
            return quat.angular_acceleration(q, res[2]) if order == 2 else quat.angular_jerk(*res)
        world = [quat.angular_velocity(q, res[1])]
        if order >= 2:
            world.append(quat.angular_acceleration(q, res[2]))
        if order == 3:
            world.append(quat.angular_jerk(*res))
        return quat.body_rates(q, *world)[order - 1]

    def evaluate(self, t, order=0, *, exact=False, frame="world"):
        """Like ``RotationSpline.__call__``: order 0 a ``Rotation``, 1 ω (rad/s), 2 α (rad/s²), 3 the angular
        jerk dα/dt (rad/s³), world frame; with ``frame="body"`` the body-frame rate ω_b and its derivatives,
        which is what ``RotationSpline`` returns for orders 1 and 2. For a scalar t a single rotation or
        3-vector."""
        _check_order(order)
        if order == 0:
            from scipy.spatial.transform import Rotation

            return Rotation.from_quat(self.quaternions(t, exact=exact), scalar_first=True)
        return self._rates(t, order, exact, frame)

    __call__ = evaluate

    # ------------------------------------------------------------------ sampling at the control rate
    def iter_samples(self, rate, chunk=CHUNK, *, wrist=None):
        """The samples of :meth:`sample` as consecutive :class:`Trajectory` pieces of at most ``chunk`` samples
        (the last one shorter), for scripts that stream a long plan to their own sink. Each piece carries
        t, q, ω, α and the angular jerk; ``spline`` is this spline. With a ``wrist`` the pieces carry the
        joint columns too (:func:`trajgen.robot.kinematics.annotate`), each piece continuing from the last
        joint row of the one before, so the joints are those of the whole plan annotated at once."""
        _check_rate(rate)
        if not isinstance(chunk, (int, np.integer)) or isinstance(chunk, bool) or chunk < 1:
            raise InputError(f"chunk must be a positive number of samples, got {chunk!r}")
        if wrist is not None:
            from trajgen.robot.kinematics import annotate
        count = sample_count(self.duration, rate)
        previous = None
        for lo in range(0, count, int(chunk)):
            piece = self._samples(np.arange(lo, min(lo + chunk, count)) / rate)
            if wrist is not None:
                piece = annotate(piece, wrist, previous=previous)
                previous = piece.joints[-1]
            yield piece

    def sample_count(self, rate) -> int:
        """The number of samples :meth:`sample` gives at ``rate``."""
        _check_rate(rate)
        return sample_count(self.duration, rate)

    def sample(self, rate, chunk=None):
        """Samples at t_k = k / rate from 0 through the last knot: q, ω, α and the angular jerk (world frame).

        With ``chunk`` (a number of samples) an iterator of :class:`Trajectory` pieces instead
        (:meth:`iter_samples`)."""
        if chunk is not None:
            return self.iter_samples(rate, chunk)
        _check_rate(rate)
        return self._samples(sample_times(self.duration, rate))

    def _samples(self, t) -> Trajectory:
        """q, ω, α and the angular jerk at the times ``t``, a chunk at a time: q̇, q̈ and q⃛ never exist for all
        of ``t`` at once, and the chunks run on the usable cores (each writes its own rows)."""
        q, omega, alpha, jerk = (np.empty((len(t), w)) for w in (4, 3, 3, 3))  # C order, as callers expect
        self.evaluator  # noqa: B018 (fitted here, once, not by the first two chunks at the same time)

        def chunk(lo):
            sl = slice(lo, lo + CHUNK)
            res = self.derivatives(t[sl], 3)
            q[sl] = res[0]
            quat.world_rates_into((omega[sl], alpha[sl], jerk[sl]), *res)

        run_blocks(chunk, range(0, len(t), CHUNK))
        return Trajectory(t=t, q=q, omega=omega, alpha=alpha, jerk=jerk, spline=self)
