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

The time base. The wrapped spline runs in *local* time τ = t − t₀ (its knots start at 0); ``start_time`` is
t₀ on the caller's clock (the first waypoint time: 0, 10⁴ s, a Unix timestamp). ``spline(t)`` takes times
on the caller's clock; the samples are taken at the exact local times τ_k = k / rate and carry
t_k = t₀ + k / rate. So a plan at t₀ = 1.7·10⁹ s costs what it costs at 0, and its q, ω, α are those of the
exact instants, although a float64 t there is only good to 2.4·10⁻⁷ s.

Long plans are sampled in chunks (:meth:`OrientationSpline.iter_samples`), so memory stays bounded however
long the motion; :meth:`OrientationSpline.sample` assembles them.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from trajgen.curves.casteljau import run_blocks
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.io.validation import is_real, shown
from trajgen.samples.trajectory import Trajectory

#: the frames rates are given in: trajgen's (world, q̇ = ½ ω ⊗ q) and scipy RotationSpline's (body, q̇ = ½ q ⊗ ω_b)
FRAMES = ("world", "body")
#: samples evaluated together (bounds the temporaries: q and three derivatives, 4 × 4 doubles a sample)
CHUNK = 1 << 16


#: bytes a sample takes when a whole plan is held at once: t, q, ω, α and the angular jerk (float64)
SAMPLE_BYTES = 8 * (1 + 4 + 3 + 3 + 3)


def sample_times(duration, rate, start=0.0):
    """t_k = start + k / rate from ``start`` through ``start + duration`` (the last sample is the first at or
    after it). With the default ``start = 0`` these are the exact local times of the samples.

    Examples
    --------
    >>> sample_times(0.05, 100)
    array([0.  , 0.01, 0.02, 0.03, 0.04, 0.05])
    >>> sample_times(0.02, 100, start=10.0)
    array([10.  , 10.01, 10.02])
    """
    count = sample_count(duration, rate)
    check_memory(count, 8, duration, rate)
    local = np.arange(count) / rate
    return local + start if start else local


def check_memory(count, bytes_per_sample, duration, rate):
    """Refuse, before anything is allocated, ``count`` samples that would not fit in this machine's memory
    (most often times that are not seconds: nanosecond timestamps make a 3 s motion last 95 years)."""
    need = count * bytes_per_sample
    total = _physical_memory()
    if total is not None and need > total:
        shown = f"{count:,}" if count < 10**16 else f"{count:.3g}"  # beyond, a count in full is unreadable
        gb = float(count) * bytes_per_sample / 1e9  # a float: an int that large has no float quotient
        raise InputError(f"{shown} samples ({duration:.6g} s at {rate:g} Hz) need {gb:,.3g} GB at once, "
                         f"more than this machine's {total / 1e9:,.3g} GB: check that the times are in seconds, "
                         "lower the rate, or take the samples in pieces (iter_samples)")


def _physical_memory():
    """This machine's memory in bytes, or None where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def sample_count(duration, rate) -> int:
    """How many samples :func:`sample_times` has: a motion of any positive duration has two at least (its
    last sample at or after its end, however short it is)."""
    periods = np.ceil(duration * rate - 1e-9)
    if not np.isfinite(periods):  # an overflow, or a duration that is not a number (limits far apart)
        raise InputError(f"a motion of {duration:.6g} s at {rate:g} Hz has no number of samples float64 can hold: "
                         "check that the times are in seconds and the limits and the rate in SI units")
    return max(int(periods), 1 if duration > 0 else 0) + 1


def check_clock(start, duration, rate):
    """Refuse sample times t₀ + k / rate that float64 cannot tell apart. With s the spacing of float64 numbers
    at the largest time |t₀| or |t₀ + duration|, each k / rate is rounded by at most s / 2, so neighbours are at
    least 1 / rate − s apart before t₀ is added; the sum is rounded to the nearest multiple of s (or finer),
    which keeps two numbers more than s apart distinct: the period must exceed 2 s."""
    largest = max(abs(start), abs(start + duration))
    if 2.0 * np.spacing(largest) >= 1.0 / rate:
        raise InputError(f"samples at {rate:g} Hz cannot be told apart at t = {largest:.6g} s, where float64 times "
                         f"are {np.spacing(largest):.3g} s apart: give times (or start_time) on a clock with a "
                         "nearer origin, or lower the rate")


def _check_rate(rate):
    if not is_real(rate) or not np.isfinite(float(rate)) or rate <= 0:
        raise InputError(f"rate must be a positive number of Hz, got {shown(rate)}")


def _check_order(order):
    if order not in (0, 1, 2, 3):
        raise InputError(f"order must be 0 (rotation), 1 (ω), 2 (α) or 3 (angular jerk), got {order!r}")


@dataclasses.dataclass
class OrientationSpline:
    """Orientation as a function of time. ``info`` holds what the planner decided (times, timing, method).

    ``spline`` runs in local time from 0; ``start_time`` is where local 0 lies on the caller's clock."""

    spline: object
    info: dict = dataclasses.field(default_factory=dict)
    #: the spline's ``fast()`` form when the caller has already fitted it (else fitted on first use)
    fast: object = dataclasses.field(default=None, repr=False, compare=False)
    #: t₀, seconds on the caller's clock at the spline's local time 0
    start_time: float = 0.0

    @property
    def knots(self) -> np.ndarray:
        """The knot times on the caller's clock (t₀ + the local knots)."""
        return self.start_time + self.spline.knots

    @property
    def duration(self) -> float:
        return float(self.spline.knots[-1] - self.spline.knots[0])

    def local_times(self, t) -> np.ndarray:
        """τ = t − t₀: the caller's times as the spline's local times."""
        t = np.asarray(t, float)
        return t - self.start_time if self.start_time else t

    @property
    def evaluator(self):
        """What evaluates the curve: the spline's ``fast()`` form (fitted once), or the spline itself."""
        if self.fast is None:
            self.fast = self.spline.fast() if hasattr(self.spline, "fast") else self.spline
        return self.fast

    def derivatives(self, t, order=2, *, exact=False):
        """[q, q̇, q̈, q⃛][:order + 1] (scalar-first quaternions and time derivatives) at times ``t`` on the
        caller's clock, zero rates outside the knots. ``exact=True`` evaluates the spline's own recursion
        instead of its fast form."""
        _check_order(order)
        return self._local_derivatives(self.local_times(t), order, exact)

    def _local_derivatives(self, t, order, exact=False):
        """:meth:`derivatives` at local times ``t`` (an array)."""
        res = (self.spline if exact else self.evaluator).derivatives(t, order)
        knots = self.spline.knots
        outside = (t < knots[0]) | (t > knots[-1])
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
        check_clock(self.start_time, self.duration, rate)
        previous = None
        for lo in range(0, count, int(chunk)):
            piece = self._samples(np.arange(lo, min(lo + chunk, count)) / rate, self.start_time,
                                  last=lo + chunk >= count)
            if wrist is not None:
                piece = annotate(piece, wrist, previous=previous)
                previous = piece.joints[-1]
            yield piece

    def sample_count(self, rate) -> int:
        """The number of samples :meth:`sample` gives at ``rate``."""
        _check_rate(rate)
        return sample_count(self.duration, rate)

    def sample(self, rate, chunk=None):
        """Samples at t_k = t₀ + k / rate from the first knot through the last: q, ω, α and the angular jerk
        (world frame), evaluated at the exact local times k / rate.

        With ``chunk`` (a number of samples) an iterator of :class:`Trajectory` pieces instead
        (:meth:`iter_samples`)."""
        if chunk is not None:
            return self.iter_samples(rate, chunk)
        _check_rate(rate)
        check_memory(sample_count(self.duration, rate), SAMPLE_BYTES, self.duration, rate)
        check_clock(self.start_time, self.duration, rate)
        return self._samples(sample_times(self.duration, rate), self.start_time, last=True)

    def _samples(self, t, start, last=False) -> Trajectory:
        """q, ω, α and the angular jerk at the local times ``t``, a chunk at a time: q̇, q̈ and q⃛ never exist for
        all of ``t`` at once, and the chunks run on the usable cores (each writes its own rows). The
        trajectory's times are ``start + t``. With ``last`` (``t`` ends with the last sample, the first at or
        after the end to within 10⁻⁹ of a period), a last sample before the end, where the rounding of the
        waypoint times put the end a hair after it, is evaluated at the end itself: the motion's final state
        (on the last waypoint, at rest) is the last sample's."""
        q, omega, alpha, jerk = (np.empty((len(t), w)) for w in (4, 3, 3, 3))  # C order, as callers expect
        self.evaluator  # noqa: B018 (fitted here, once, not by the first two chunks at the same time)
        at = t
        if last and len(t) and t[-1] < self.duration:
            at = t.copy()
            at[-1] = self.duration

        def chunk(lo):
            sl = slice(lo, lo + CHUNK)
            res = self._local_derivatives(at[sl], 3)
            q[sl] = res[0]
            quat.world_rates_into((omega[sl], alpha[sl], jerk[sl]), *res)

        run_blocks(chunk, range(0, len(t), CHUNK))
        return Trajectory(t=t + start if start else t, q=q, omega=omega, alpha=alpha, jerk=jerk, spline=self)
