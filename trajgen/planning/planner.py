r"""``plan``: waypoint orientations → a timed C² spline → samples at the control rate.

The flow is one way: quaternions (or rotations) → sign-aligned points on S³ → waypoint times (given, or
from limits by :mod:`trajgen.planning.timing`) → the spline (:mod:`trajgen.splines.hermite_spline` by default) →
samples q, ω, α at t_k = t₀ + k / rate (→ wrist joints, when a wrist is given). Timed from limits, the spline is
a geometric path with a C² time law (:class:`trajgen.planning.retimed.RetimedSpline`).

The time base: waypoint times are seconds on the caller's clock (any origin: 0, 10⁴ s, a Unix timestamp).
The spline is built and evaluated in *local* time τ = t − t₀ from the first waypoint time t₀, which the
:class:`OrientationSpline` keeps apart (``start_time``): at t₀ = 1.7·10⁹ s a float64 time is only good to
2.4·10⁻⁷ s, but τ is exact, so q, ω and α are those of the exact sample instants, and the work and memory
are those of the same motion at 0. Waypoints that are all one attitude plan as a hold
(:class:`trajgen.splines.hold.Hold`).
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError, UnreachableError
from trajgen.geometry import quaternion as quat
from trajgen.io.validation import check_flag, is_real, shown
from trajgen.planning.bounded import bounded_pieces, check_max_deviation
from trajgen.planning.double_s import double_s_duration
from trajgen.planning.geodesic_move import time_geodesic
from trajgen.planning.retimed import MotionChain
from trajgen.planning.timing import (
    LIMIT_RANGE,
    LIMIT_UNITS,
    Limits,
    beyond_limits,
    control_rate_limits,
    densify,
    limit_ratio,
    lower_bound,
    peak_rates,
    peaks,
    positive_number,
    time_path,
    trajectory_peaks,
    trapezoid_lower_bound,
    violations,
)
from trajgen.splines.hermite_spline import REPEAT_TOL, check_time_steps, end_vector, spherical_spline
from trajgen.splines.hold import Hold
from trajgen.splines.orientation_spline import (
    SAMPLE_BYTES,
    OrientationSpline,
    check_memory,
    sample_count,
    sample_times,
)

METHODS = ("hermite5", "paper")
#: where plan_spline checks the limits when no control rate is given (Hz)
CHECK_RATE_HZ = 1000.0
#: untimed neighbours closer than this (rad of rotation) repeat each other
SAME_ANGLE = 1e-9
#: what the joint columns add to a sample with a wrist: angles, rates, accelerations and jerks, 3 float64 each
JOINT_SAMPLE_BYTES = 8 * 4 * 3
#: samples within this of a limit (relative) count as at it when the limits are enforced on the samples
AT_LIMIT = 1e-12
#: how far (relative) a piece's samples may be over a limit before it is searched again rather than slowed
SEARCH_AGAIN = 1e-4


def _time_base(times, n):
    """(t₀, local times τ_i = t_i − t₀) from the waypoint times, validated: n finite, strictly increasing
    numbers (seconds, any origin). τ is exact where t_i ≤ 2 t₀ (Sterbenz) and otherwise rounded relative to
    t_i, never reordered: a step that rounds away is refused."""
    try:
        raw = np.asarray(times)
    except ValueError:  # ragged nesting
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        what = "nested sequences of different lengths" if raw is None else quat.kind_of(raw)
        if raw is not None and raw.dtype.kind in "Mm":
            what += "; convert them to seconds, e.g. t.astype('datetime64[ns]').astype('int64') / 1e9"
        raise InputError(f"times must be {n} numbers (seconds, one per waypoint), got {what}")
    t = raw.astype(float)
    if t.shape != (n,):
        raise InputError(f"times has shape {t.shape}, expected ({n},): one time per waypoint (seconds)")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"time of waypoint {i} is {t[i]}: waypoint times must be finite seconds")
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        raise InputError(f"times must increase strictly: waypoint {i} has time {t[i]:.17g} s after "
                         f"{t[i - 1]:.17g} s (repeat a waypoint with a later time to hold there)")
    check_time_steps(step)
    local = t - t[0]
    if np.any(np.diff(local) <= 0):  # pragma: no cover - needs times ≥ 2⁵² steps from their origin
        i = int(np.argmax(np.diff(local) <= 0)) + 1
        raise InputError(f"waypoint {i}: its time {t[i]:.17g} s is too close to the one before for the clock's "
                         f"origin {t[0]:.17g} s; give times with a nearer origin")
    return float(t[0]), local


def _boundary(q, omega, alpha, end):
    """Ambient tangent velocity and covariant acceleration on S³ from world-frame ω, α (None → None), the
    options ``{end}_velocity`` and ``{end}_acceleration`` (``end``: "start" or "end")."""
    if omega is None and alpha is None:
        return None, None
    w = end_vector(omega, 3, f"{end}_velocity (the boundary angular velocity, rad/s, world frame)")
    a = end_vector(alpha, 3, f"{end}_acceleration (the boundary angular acceleration, rad/s², world frame)")
    w, a = np.zeros(3) if w is None else w, np.zeros(3) if a is None else a
    qd, qdd = quat.derivatives_from_rates(q, w, a)
    return qd, qdd - np.dot(q, qdd) * q


def _dwell_holds(n, dwell):
    """Validated {waypoint index: seconds > 0} from ``dwell``."""
    holds = {}
    if dwell is not None and not isinstance(dwell, dict):
        raise InputError(f"dwell must be a mapping {{waypoint index: seconds}}, e.g. {{1: 0.5}}, got "
                         f"{type(dwell).__name__}")
    for i, d in (dwell or {}).items():
        if not isinstance(i, (int, np.integer)) or isinstance(i, (bool, np.bool_)) or not 0 <= i < n:
            raise InputError(f"dwell names waypoint {i!r}, but the waypoints are numbered 0 to {n - 1}")
        d = _finite(d, f"waypoint {i}: dwell")
        if d < 0:
            raise InputError(f"waypoint {i}: dwell must be a non-negative number of seconds, got {d}")
        if d > 0:
            holds[int(i)] = d
    return holds


def _untimed_pieces(q, limits, wrist, dwell, method, stops=(), cache=None):
    """Rest-to-rest retimed pieces between dwells and ``stops``, the holds (before, between, after) and the
    waypoints' positions among the knots of the chained motion (a held waypoint twice: arrival and departure;
    a stop without a dwell once).

    A piece of one step without a wrist is the closed-form double-S along its geodesic
    (:func:`trajgen.planning.geodesic_move.time_geodesic`); any other piece is timed by
    :func:`trajgen.planning.timing.time_path` on the points of :func:`trajgen.planning.timing.densify`.
    ``limits`` and ``wrist`` carry their jerk limits (:func:`trajgen.planning.timing.control_rate_limits`);
    ``cache`` ({(lo, hi): piece}) keeps pieces already timed.
    """
    n = len(q)
    holds = _dwell_holds(n, dwell)
    cache = {} if cache is None else cache
    cuts = sorted({i for i in holds if 0 < i < n - 1} | {int(i) for i in stops})
    bounds = [0, *cuts, n - 1]
    pieces, infos, index = [], [], []
    count = 0
    if holds.get(0, 0) > 0:
        index.append(0)
        count = 1
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        if (lo, hi) not in cache:
            cache[lo, hi] = _piece(q, lo, hi, limits, wrist, method)
        piece, piece_info, dense, orig = cache[lo, hi]
        pieces.append(piece)
        infos.append(piece_info)
        # a waypoint where the motion stops without a hold is passed once (arrival and departure coincide)
        start = 1 if lo > 0 and holds.get(lo, 0) == 0 else 0
        index.extend(count + np.asarray(orig[start:], dtype=int))
        count += dense
    if holds.get(n - 1, 0) > 0:
        index.append(count)
    gaps = [holds.get(0, 0.0), *(holds.get(c, 0.0) for c in cuts), holds.get(n - 1, 0.0)]
    return pieces, gaps, [int(i) for i in index], infos


def _piece(q, lo, hi, limits, wrist, method, extra_u=None):
    """The rest-to-rest piece from waypoint ``lo`` to ``hi``: (piece, info, its number of knots, the
    waypoints' positions among them). ``extra_u``: path points a searched piece checks in every round
    (:func:`trajgen.planning.timing.time_geometric`)."""
    if hi == lo + 1 and wrist is None:
        piece, info = time_geodesic(q[lo], q[hi], limits.max_angular_velocity, limits.max_angular_acceleration,
                                    limits.max_angular_jerk)
        dense, orig = 2, [0, 1]
    else:
        points, orig = densify(q[lo:hi + 1])
        piece, info = time_path(points, limits, wrist=wrist, method=method, extra_u=extra_u)
        dense = len(points)
    info["waypoints"] = [lo, hi]
    return piece, info, dense, list(orig)


def _searched_again(q, piece_infos, limits, wrist, method, cache):
    """``retime(i, u)`` for :func:`_enforce_on_samples`: piece i of ``piece_infos`` searched again by
    :func:`trajgen.planning.timing.time_path` with the path points u checked in every round (into ``cache``
    and ``piece_infos``), or None for a closed-form double-S step (its samples are over only by rounding)."""
    def retime(i, u):
        lo, hi = piece_infos[i]["waypoints"]
        if hi == lo + 1 and wrist is None:
            return None
        cache[lo, hi] = _piece(q, lo, hi, limits, wrist, method, extra_u=u)
        piece, piece_infos[i] = cache[lo, hi][:2]
        return piece

    return retime


def _stop_and_go_floor(q, lo, hi, limits):
    """The duration of stopping at every waypoint from ``lo`` to ``hi`` along the geodesics, each step the
    double-S under the tool limits alone: no stop-and-go motion with a wrist's limits too is faster."""
    angles = quat.rotation_angle(q[lo:hi], q[lo + 1:hi + 1])
    return sum(double_s_duration(a, limits.max_angular_velocity, limits.max_angular_acceleration,
                                 limits.max_angular_jerk) for a in angles)


def _stops_that_pay(q, motion, piece_infos, limits, wrist, method, cache):
    """The interior waypoints of the rest-to-rest pieces of ``motion`` where stopping at every waypoint along
    the geodesics is faster than the piece, and the durations compared.

    A smooth piece through waypoints lo … hi is kept unless its duration (enforced on the samples) exceeds
    the stop-and-go floor of those steps (:func:`_stop_and_go_floor`); only then are the steps timed (with
    the wrist's limits, when given, into ``cache``), and they replace the piece where they are faster and the
    wrist reaches every geodesic. Returns (stops, {(lo, hi): (smooth duration, stop-and-go duration)})."""
    done = motion.pieces if isinstance(motion, MotionChain) else [motion]
    stops, compared = [], {}
    for piece, info in zip(done, piece_infos, strict=True):
        lo, hi = info["waypoints"]
        if hi == lo + 1 or piece.duration <= _stop_and_go_floor(q, lo, hi, limits):
            continue
        try:
            for i in range(lo, hi):
                cache[i, i + 1] = _piece(q, i, i + 1, limits, wrist, method)
        except UnreachableError:  # a geodesic leaves the wrist's joint ranges: the smooth path it is
            continue
        steps = sum(cache[i, i + 1][0].duration for i in range(lo, hi))
        compared[(lo, hi)] = (piece.duration, steps)
        if steps < piece.duration:
            stops.extend(range(lo + 1, hi))
    return stops, compared


def _chain(pieces, holds):
    """One piece as itself; otherwise the chain with its holds."""
    return pieces[0] if len(pieces) == 1 and not any(holds) else MotionChain(pieces, holds)


def plan(quats, times=None, *, rate, max_angular_velocity=None, max_angular_acceleration=None,
         max_angular_jerk=None, wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
         start_velocity=None, start_acceleration=None, end_velocity=None, end_acceleration=None, start_time=None,
         max_deviation=None, smoothing=None):
    """Plan a trajectory through orientation waypoints and sample it at ``rate`` Hz.

    Parameters
    ----------
    quats : (N ≥ 2, 4) quaternions (scalar-first unless ``scalar_first=False``), (N, 3, 3) rotation matrices,
        a scipy ``Rotation`` (stacked) or a list or tuple of ``Rotation`` objects (single or stacked, in order).
        Signs are aligned for the shortest rotation between neighbours
        (:func:`trajgen.geometry.quaternion.align_signs`). Waypoints that are all one attitude are a hold: for
        the given times, or without times for the dwells given (a motion of duration zero, one sample, when
        there are none). Any other shape is an :class:`~trajgen.errors.InputError` naming it.
    times : (N,) waypoint times in seconds on the caller's clock (strictly increasing, any origin: 0, 10⁴ s,
        a Unix timestamp; a repeated waypoint with a later time is a dwell), or None to time the motion
        from the limits.
    rate : control rate in Hz.
    max_angular_velocity, max_angular_acceleration, max_angular_jerk : tool limits in rad/s, rad/s², rad/s³.
        Without times the first two are required and the motion is timed to respect all given limits (and
        the wrist's) on the samples at ``rate``. **With times the limits cannot change the motion**: they
        are checked on the samples (and inside any segment between waypoints that holds no sample, whose
        motion the samples would not show), and every one exceeded is reported in ``info["limit_violations"]``
        ({name: {"peak", "limit"}}; ``trajgen plan`` prints a warning line). To have the limits respected,
        leave out ``times``.
    wrist : a :class:`trajgen.robot.wrist.Wrist`; adds joint columns; its joint speed, acceleration and jerk
        limits are respected without times and checked (reported like the tool limits) with times.
    method : "hermite5" (default, stable and C² in time) or "paper" (Luo & Wang's recursion).
    dwell : without times, {waypoint index: seconds} to hold still at those waypoints.
    start_velocity, ... : boundary ω and α (world frame) for timed waypoints; default rest to rest.
    start_time : without times, the time of the first sample on the caller's clock (default 0 s).
    max_deviation : without times, the largest rotation angle (rad) the path may stray from the geodesic
        polygon of the waypoints: geodesics between blend zones at the corners, within that angle of every
        waypoint, through the first and last at rest (:mod:`trajgen.planning.bounded`); ``info["bounded"]``
        has the deviation used at each waypoint. With times it is refused (the path would not pass the
        waypoints at their times).
    smoothing : with times, a tolerance (rotation angle, rad; one, or one per waypoint): the path is the
        least-jerk fit of the waypoints that passes within it of each (:mod:`trajgen.splines.smoothing`), for
        noisy recordings; ``info["smoothing"]`` has the tolerance, the residuals, their RMS and maximum.

    Returns
    -------
    Trajectory with t = t₀ + k / rate on the caller's clock (t₀ the first waypoint time, or ``start_time``,
    through the last waypoint time), q, ω, α (world frame, evaluated at the exact local times k / rate) and,
    with a wrist, joint angles and rates. ``info`` has ``start_time`` (t₀), the waypoint times (on the
    caller's clock), the duration, the peaks on the samples (with times, and inside segments that hold none)
    (``peak_angular_velocity``, ``peak_angular_acceleration``, ``peak_angular_jerk`` and with a wrist
    ``peak_joint_velocity/acceleration/jerk`` per joint) and, timed from limits, ``info["timing"]``: the
    bounds (trapezoid; double-S with a jerk limit) and the bang-bang optimum on the same path, with ratios;
    ``spline`` is the continuous :class:`OrientationSpline`.

    Examples
    --------
    >>> import numpy as np, trajgen
    >>> from scipy.spatial.transform import Rotation
    >>> waypoints = Rotation.from_rotvec([[0, 0, 0], [0, 0, np.pi / 2], [np.pi / 2, 0, 0]])
    >>> traj = trajgen.plan(waypoints, [0.0, 1.0, 2.0], rate=100)
    >>> traj.q.shape, float(traj.t[-1])
    ((201, 4), 2.0)
    >>> bool(np.abs(traj.omega[[0, -1]]).max() < 1e-12)  # rest to rest
    True

    Times are seconds on your clock: the same motion at a Unix timestamp has the same samples, there.

    >>> late = trajgen.plan(waypoints, 1.7e9 + np.array([0.0, 1.0, 2.0]), rate=100)
    >>> float(late.t[0]), len(late), bool(np.array_equal(late.q, traj.q))
    (1700000000.0, 201, True)

    Without times, the motion is timed from the limits, which hold on the samples:

    >>> fast = trajgen.plan(waypoints, rate=100, max_angular_velocity=1.0, max_angular_acceleration=4.0)
    >>> bool(fast.info["peak_angular_velocity"] <= 1.0 and fast.info["peak_angular_acceleration"] <= 4.0)
    True
    """
    spline, checked = _planned(
        quats, times, rate=rate, max_angular_velocity=max_angular_velocity,
        max_angular_acceleration=max_angular_acceleration, max_angular_jerk=max_angular_jerk, wrist=wrist,
        method=method, scalar_first=scalar_first, normalize=normalize, dwell=dwell, start_velocity=start_velocity,
        start_acceleration=start_acceleration, end_velocity=end_velocity, end_acceleration=end_acceleration,
        start_time=start_time, max_deviation=max_deviation, smoothing=smoothing,
        sample_bytes=SAMPLE_BYTES + (JOINT_SAMPLE_BYTES if wrist is not None else 0))
    traj = spline.sample(rate)
    traj.info = dict(spline.info)
    if wrist is not None:
        from trajgen.robot.kinematics import annotate

        traj = annotate(traj, wrist)
    if checked is not None:
        # timed: the limits are checked on these very samples, not on a second evaluation of the spline, and
        # inside the segments too short for them to resolve
        _report_rates(spline.info, _with_unresolved(trajectory_peaks(traj), spline, rate, wrist), checked, wrist)
        traj.info.update(spline.info)
    return traj


def plan_spline(quats, times=None, *, rate=None, max_angular_velocity=None, max_angular_acceleration=None,
                max_angular_jerk=None, wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
                start_velocity=None, start_acceleration=None, end_velocity=None, end_acceleration=None,
                start_time=None, max_deviation=None, smoothing=None):
    """The continuous :class:`~trajgen.splines.orientation_spline.OrientationSpline` that :func:`plan` samples.

    Same arguments as :func:`plan`; ``rate`` is optional here. The limits are enforced (without times) or
    checked (with times) on the samples at ``rate`` (default :data:`~trajgen.planning.planner.CHECK_RATE_HZ`), where a trajectory
    will be sampled (with times, also inside the segments that hold no sample); the peaks in ``info`` are
    those.

    Examples
    --------
    >>> import numpy as np, trajgen
    >>> from scipy.spatial.transform import Rotation
    >>> waypoints = Rotation.from_rotvec([[0, 0, 0], [0, 0, np.pi / 2], [np.pi / 2, 0, 0]])
    >>> spline = trajgen.plan_spline(waypoints, [0.0, 1.0, 2.0])
    >>> bool(np.allclose(spline(1.0).as_rotvec(), [0, 0, np.pi / 2], atol=1e-12))  # the waypoint at its time
    True
    >>> bool(np.abs(spline(0.0, 1)).max() < 1e-12)  # ω (world frame) at the start: at rest
    True
    """
    spline, checked = _planned(
        quats, times, rate=rate, max_angular_velocity=max_angular_velocity,
        max_angular_acceleration=max_angular_acceleration, max_angular_jerk=max_angular_jerk, wrist=wrist,
        method=method, scalar_first=scalar_first, normalize=normalize, dwell=dwell, start_velocity=start_velocity,
        start_acceleration=start_acceleration, end_velocity=end_velocity, end_acceleration=end_acceleration,
        start_time=start_time, max_deviation=max_deviation, smoothing=smoothing)
    if checked is not None:
        # through the fitted evaluator the samples will use: the peaks are those of what is sampled, and the
        # exact recursion at every check sample would cost several times the whole plan
        rate = rate or CHECK_RATE_HZ
        rates = peak_rates(spline.evaluator, sample_times(spline.duration, rate), wrist)
        _report_rates(spline.info, _with_unresolved(rates, spline, rate, wrist), checked, wrist)
    return spline


#: a knot segment with no sample inside it is checked at this many equally spaced times inside
UNRESOLVED_CHECKS = 8


def _with_unresolved(rates, spline, rate, wrist):
    """The peak ``rates`` on the samples at ``rate`` (local times k / rate), raised by the rates inside every
    knot segment that holds no sample (at :data:`UNRESOLVED_CHECKS` times in each): its motion happens between
    two samples, which do not show it, and its rates are still the servo's to follow."""
    knots = spline.spline.knots
    # the first sample after each knot is at or beyond the next knot: none inside
    short = np.flatnonzero(np.floor(knots[:-1] * rate) + 1.0 >= knots[1:] * rate)
    if not len(short):
        return rates
    frac = (np.arange(UNRESOLVED_CHECKS) + 0.5) / UNRESOLVED_CHECKS
    t = (knots[short, None] + np.diff(knots)[short, None] * frac).ravel()
    inside = peak_rates(spline.evaluator, t, wrist)
    return {name: np.maximum(r, inside[name]) if name in inside else r for name, r in rates.items()}


def _report_rates(info, rates, checked, wrist):
    """The peaks of the sampled rates into ``info``, and the limits given with times that they exceed."""
    over = violations(rates, checked, wrist)
    if over:
        info["limit_violations"] = over
    info.update(peaks(rates))


def _planned(quats, times, *, rate, max_angular_velocity, max_angular_acceleration, max_angular_jerk, wrist,
             method, scalar_first, normalize, dwell, start_velocity, start_acceleration, end_velocity,
             end_acceleration, start_time, max_deviation, smoothing, sample_bytes=8):
    """The spline of :func:`plan_spline` and, for timed waypoints, the limits still to check on its samples
    (None when timed from limits: those were enforced on the samples and their peaks are in ``info``).
    ``sample_bytes``: what each sample at ``rate`` will take, for the memory check before the limits are
    enforced on the samples (8, their times, for the spline alone)."""
    if rate is not None:
        rate = positive_number(rate, "rate", "of Hz")
        if not LIMIT_RANGE[0] <= rate <= LIMIT_RANGE[1]:  # a 1/time like the limits, within their range
            raise InputError(f"rate = {rate:g} Hz cannot be sampled in float64 (its period's cube over- or "
                             f"underflows): give a rate from {LIMIT_RANGE[0]:.3g} to {LIMIT_RANGE[1]:.3g} Hz")
    scalar_first, normalize = check_flag(scalar_first, "scalar_first"), check_flag(normalize, "normalize")
    if wrist is not None:
        from trajgen.robot.wrist import Wrist

        if not isinstance(wrist, Wrist):
            raise InputError(f"wrist must be a trajgen.Wrist (read a wrist file with trajgen.load_wrist(path)), "
                             f"got {type(wrist).__name__}")
    if max_deviation is not None:
        max_deviation = _bounded_options(max_deviation, times, method)
    if smoothing is not None:
        _smoothing_options(times, method, max_deviation, (start_velocity, start_acceleration, end_velocity,
                                                          end_acceleration))
    method = "hermite5" if method is None else method  # an empty name is unknown, not the default
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    q = quat.align_signs(quat.as_quaternions(quats, scalar_first=scalar_first, normalize=normalize))
    if len(q) < 2:
        raise InputError(f"need at least two waypoints, got {len(q)}"
                         + (" (a single Rotation: stack two or more)" if len(q) == 1 and hasattr(quats, "as_quat")
                            else ""))
    v0, a0 = _boundary(q[0], start_velocity, start_acceleration, "start")
    v1, a1 = _boundary(q[-1], end_velocity, end_acceleration, "end")
    info = {"method": method}
    if rate is not None:
        info["rate"] = rate
    given = {"max_angular_velocity": max_angular_velocity, "max_angular_acceleration": max_angular_acceleration,
             "max_angular_jerk": max_angular_jerk}
    given = {k: None if v is None else positive_number(v, k, LIMIT_UNITS[k]) for k, v in given.items()}
    info["limits"] = {k: v for k, v in given.items() if v is not None}
    if times is not None and start_time is not None:
        raise InputError("start_time is for untimed waypoints: with times, the first waypoint's time is the start")
    if times is None:
        return _from_limits(q, given, info, rate=rate or CHECK_RATE_HZ, wrist=wrist, method=method, dwell=dwell,
                            moving_ends=any(x is not None for x in (v0, v1, a0, a1)), start_time=start_time,
                            max_deviation=max_deviation, sample_bytes=sample_bytes), None
    return _on_times(q, times, info, method=method, dwell=dwell, ends=(v0, v1, a0, a1), smoothing=smoothing), given


def _from_limits(q, given, info, *, rate, wrist, method, dwell, moving_ends, start_time, max_deviation,
                 sample_bytes=8):
    """The plan of untimed waypoints ``q`` from the ``given`` limits, checked at ``rate``: a hold where they
    are all one attitude, else the pieces' time laws enforced on the samples, and stops where stopping at a
    waypoint along the geodesics is faster."""
    t0 = 0.0 if start_time is None else _finite(start_time, "start_time")
    if given["max_angular_velocity"] is None or given["max_angular_acceleration"] is None:
        raise InputError("waypoints have no times: give max_angular_velocity and max_angular_acceleration "
                         "(limits: {max_angular_velocity: ..., max_angular_acceleration: ...}) or a time for each")
    if moving_ends:
        raise InputError("boundary angular velocity/acceleration apply to timed waypoints; "
                         "a plan from limits goes from rest to rest")
    same = quat.rotation_angle(q[:-1], q[1:]) < SAME_ANGLE
    if same.all():  # one attitude throughout: a hold
        spline, info["timing"] = _untimed_hold(q, given["max_angular_jerk"], dwell, t0)
        info.update(peaks(peak_rates(spline, np.zeros(1), wrist)))
        return _finish(spline, info, spline.info["waypoint_times"], t0, None)
    if same.any():
        i = int(np.argmax(same)) + 1
        raise InputError(f"waypoint {i} repeats waypoint {i - 1} with no time in between: remove it, "
                         "or hold there with dwell={%d: seconds}" % (i - 1))
    given_limits = Limits(given["max_angular_velocity"], given["max_angular_acceleration"], given["max_angular_jerk"])
    # without a jerk limit the control rate implies one, so that α steps by at most a tenth of its limit
    try:
        limits, timing_wrist, implied = control_rate_limits(given_limits, wrist, rate)
    except InputError:  # the given limits are in range: the jerk limit the rate implies is not
        raise InputError(f"without max_angular_jerk, the rate {rate:g} Hz implies a jerk limit (0.09 × "
                         "max_angular_acceleration × rate) that cannot be timed in float64: give "
                         "max_angular_jerk, or another rate") from None
    stops, compared, cache = [], {}, {}
    if max_deviation is None:
        pieces, holds, index, piece_infos = _untimed_pieces(q, limits, timing_wrist, dwell, method, (), cache)
    else:
        pieces, holds, index, piece_infos, info["bounded"] = bounded_pieces(
            q, limits, timing_wrist, _dwell_holds(len(q), dwell), max_deviation)
        info["method"] = "blended"
    retime = None if max_deviation is not None else _searched_again(q, piece_infos, limits, timing_wrist, method,
                                                                        cache)
    spline, fast, rates = _enforce_on_samples(pieces, holds, limits, rate, timing_wrist, retime=retime,
                                              sample_bytes=sample_bytes)
    if max_deviation is None:
        # no slower than stopping at every waypoint along the geodesics: where that is faster, it is the plan
        stops, compared = _stops_that_pay(q, spline, piece_infos, limits, timing_wrist, method, cache)
        if stops:
            pieces, holds, index, piece_infos = _untimed_pieces(q, limits, timing_wrist, dwell, method, stops, cache)
            retime = _searched_again(q, piece_infos, limits, timing_wrist, method, cache)
            spline, fast, rates = _enforce_on_samples(pieces, holds, limits, rate, timing_wrist, retime=retime,
                                                      sample_bytes=sample_bytes)
    info["timing"] = _timing_report(q, spline, holds, given_limits, piece_infos, index,
                                    _dwell_holds(len(q), dwell) if max_deviation is None else None)
    info["timing"]["stops"] = [int(i) for i in stops]
    info["timing"]["stop_and_go"] = [{"waypoints": list(k), "smooth_duration": d, "stop_and_go_duration": s}
                                     for k, (d, s) in compared.items()]
    info["timing"]["implied_limits"] = implied  # empty when every jerk limit was given
    info.update(peaks(rates))
    return _finish(spline, info, t0 + spline.knots[index], t0, fast)


def _on_times(q, times, info, *, method, dwell, ends, smoothing):
    """The spline through ``q`` at the given ``times`` (on their own time base): a hold where they are all
    one attitude, a least-jerk fit with ``smoothing``, else the interpolating construction with the boundary
    rates ``ends`` (v₀, v₁, a₀, a₁)."""
    if dwell:
        raise InputError("dwell is for untimed waypoints: with times, repeat the waypoint with a later time")
    t0, local = _time_base(times, len(q))
    v0, v1, a0, a1 = ends
    if np.all(np.linalg.norm(np.diff(q, axis=0), axis=1) < REPEAT_TOL):
        # one attitude throughout: held over the given times (the spline has no direction to take)
        if any(x is not None and np.any(x) for x in ends):
            raise InputError("the waypoints are all one attitude, a hold at rest: boundary angular velocity "
                             "and acceleration other than zero need waypoints that move")
        spline = Hold(q[0], local, info={"method": "hold", "waypoint_knots": list(range(len(q))), "timed": True})
    elif smoothing is None:
        spline = spherical_spline(q, local, velocity=(v0, v1), acceleration=(a0, a1), method=method)
    else:
        spline = _smoothed(q, local, smoothing, info)
    return _finish(spline, info, np.asarray(times, float), t0, None)  # the times as given: knots may be inserted


def _finish(spline, info, knots, t0, fast):
    """The OrientationSpline on the time base t₀, with the time entries of ``info``."""
    info.update(start_time=t0, waypoint_times=np.asarray(knots, float).tolist(),
                duration=float(spline.knots[-1]), spline_info=spline.info)
    return OrientationSpline(spline, info, fast=fast, start_time=t0)


def _finite(value, name):
    """``value`` as a finite float (seconds), or an InputError naming it."""
    if not is_real(value) or not np.isfinite(float(value)):
        raise InputError(f"{name} must be a finite number of seconds, got {shown(value)}")
    return float(value)


def _untimed_hold(q, max_angular_jerk, dwell, t0):
    """The plan of untimed waypoints that are all one attitude: held for the dwells given (summed, in order),
    a motion of duration zero when there are none. Returns the :class:`Hold` (``info["waypoint_times"]``: each
    waypoint's arrival and, where held, departure, on the caller's clock) and its timing report."""
    holds = _dwell_holds(len(q), dwell)
    arrive, times, index = 0.0, [], []
    for i in range(len(q)):
        times.append(arrive)
        index.append(len(times) - 1)
        if i in holds:
            arrive += holds[i]
            times.append(arrive)
    held = float(sum(holds.values()))
    knots = [0.0, held] if held > 0 else [0.0]
    spline = Hold(q[0], knots, info={"method": "hold", "timed": False})
    spline.info["waypoint_times"] = (t0 + np.asarray(times)).tolist()
    timing = {"duration": held, "lower_bound": held, "ratio_to_lower_bound": 1.0, "time_optimal": held,
              "ratio_to_time_optimal": 1.0, "total_angle": 0.0, "waypoint_index": index, "pieces": []}
    if max_angular_jerk is not None:
        timing.update(double_s_bound=held, ratio_to_double_s=1.0)
    return spline, timing


def _bounded_options(max_deviation, times, method):
    """``max_deviation`` validated against the other options: it shapes plans from limits only."""
    if times is not None:
        raise InputError("max_deviation bounds plans from limits, whose path leaves the waypoints inside "
                         "the zones: leave out the times, or leave out max_deviation to pass every waypoint "
                         "at its time")
    if method is not None:
        raise InputError(f"method {method!r} names an interpolating spline; with max_deviation the path is "
                         "the blended geodesic polygon: leave out one of them")
    return check_max_deviation(max_deviation)


def _smoothing_options(times, method, max_deviation, boundary):
    """``smoothing`` fits timed recordings, resting at both ends: refuse what it cannot honour."""
    if times is None:
        raise InputError("smoothing fits timed recordings: give a time for each waypoint (or leave out "
                         "smoothing and plan from the limits)")
    if max_deviation is not None:
        raise InputError("smoothing (timed recordings) and max_deviation (plans from limits) exclude each "
                         "other: give one of them")
    if method is not None:
        raise InputError(f"method {method!r} names an interpolating spline; with smoothing the path is the "
                         "least-jerk fit: leave out one of them")
    if any(b is not None for b in boundary):
        raise InputError("the smoothed path rests at both ends: leave out the boundary angular velocity and "
                         "acceleration, or leave out smoothing")


def _smoothed(q, times, smoothing, info):
    """The smoothed path through timed waypoints, its report into ``info``."""
    from trajgen.splines.smoothing import smooth

    t = np.asarray(times, float)
    if t.shape != (len(q),) or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InputError(f"smoothing needs one finite, strictly increasing time per waypoint ({len(q)})")
    fitted = smooth(q, t, smoothing)
    info["smoothing"] = fitted.info
    info["method"] = "smoothed"
    return fitted.path



def _timing_report(q, spline, holds, limits, piece_infos, index, dwells=None):
    """Duration against the bounds for the waypoints' own rotation angles (plus the holds) and the optimum.

    Each rest-to-rest stretch is bounded by its own total angle: the stretches between ``dwells`` ({waypoint:
    seconds}) when given (a stop the plan chose leaves the bound of any motion through the waypoints as it
    is), else the pieces themselves."""
    angles = quat.rotation_angle(q[:-1], q[1:])
    held = float(sum(holds))
    if dwells is None:
        stretches = [info["waypoints"] for info in piece_infos]
    else:
        cuts = [0, *sorted(i for i in dwells if 0 < i < len(q) - 1), len(q) - 1]
        stretches = list(zip(cuts[:-1], cuts[1:], strict=True))
    bounds_trap, bounds_ds = [], []
    for lo, hi in stretches:
        total = float(angles[lo:hi].sum())
        bounds_trap.append(trapezoid_lower_bound(total, limits))
        bounds_ds.append(lower_bound(total, limits))
    duration = float(spline.knots[-1])
    trap = sum(bounds_trap) + held
    report = {"duration": duration, "lower_bound": trap, "ratio_to_lower_bound": duration / trap,
              "time_optimal": sum(i["time_optimal"] for i in piece_infos) + held,
              "total_angle": float(angles.sum()), "waypoint_index": index,
              "pieces": piece_infos}
    report["ratio_to_time_optimal"] = duration / report["time_optimal"]
    if limits.max_angular_jerk is not None:
        ds = sum(bounds_ds) + held
        report.update(double_s_bound=ds, ratio_to_double_s=duration / ds)
    return report


def _enforce_on_samples(pieces, holds, limits, rate, wrist, rounds=8, retime=None, sample_bytes=8):
    """Re-check the limits on the control-rate samples and slow down the pieces where the search grid missed.

    A piece whose samples are more than :data:`SEARCH_AGAIN` over a limit, and that ``retime(i, u)`` can time
    again (a searched path: the piece i and the path points u where its samples went over), is searched
    again once, with those points checked in every round of its search, so that its law is lowered there and
    not slowed as a whole (a long path's local peak would otherwise slow all of it).

    What is still over is slowed: each piece is rest to rest, so slowing its time law by a factor k keeps its
    path and divides ω, α and the jerk by k, k² and k³; holds keep their length. Below the threshold slowing
    costs at most about twice it, so the duration moves by no more where a piece crosses it. Returns the
    motion, its fitted fast form (what the samples are taken through) and the peaks of its sampled rates
    (:func:`~trajgen.planning.timing.peak_rates`). Samples that would not fit in memory at ``sample_bytes``
    each (what the caller will keep of each) are refused before any is evaluated: slowing only adds samples.
    """
    pieces = list(pieces)  # the caller's list stays as given
    searched_again = np.zeros(len(pieces), dtype=bool)
    for k in range(rounds):
        motion = _chain(pieces, holds)
        check_memory(sample_count(motion.knots[-1], rate), sample_bytes, motion.knots[-1], rate)
        t = sample_times(motion.knots[-1], rate)
        # the samples are taken through the fast evaluator, as OrientationSpline.sample takes them
        fast = motion.fast()
        over, beyond = np.zeros(len(pieces)), np.zeros(len(pieces), dtype=bool)
        over_u = [[] for _ in pieces]

        def most_over(tc, rates, motion=motion, pieces=pieces, over=over, beyond=beyond, over_u=over_u):
            """Per piece, the largest limit ratio of its samples, whether any is beyond a limit and the path
            points of those over it (in chunks: memory stays bounded)."""
            which = motion.piece_of(tc) if isinstance(motion, MotionChain) else np.zeros(len(tc), dtype=int)
            ratio = limit_ratio(rates, limits, wrist)
            np.maximum.at(over, which, ratio)
            beyond[which[beyond_limits(rates, limits, wrist)]] = True
            if retime is not None:
                for i in np.unique(which[ratio > 1.0]):
                    at = (ratio > 1.0) & (which == i)
                    start = motion.starts[i] if isinstance(motion, MotionChain) else 0.0
                    if hasattr(pieces[i], "law"):
                        over_u[i].append(pieces[i].law.derivatives(tc[at] - start, 0)[0])

        rates = peak_rates(fast, t, wrist, each=most_over)
        if not beyond.any():
            return motion, fast, rates
        again = [i for i in range(len(pieces))
                 if over[i] > 1.0 + SEARCH_AGAIN and over_u[i] and not searched_again[i]]
        for i in again:
            searched = retime(i, np.concatenate(over_u[i]))
            if searched is not None:
                pieces[i] = searched
            searched_again[i] = True
        if again:
            continue
        # the samples move along the stretched law and may sit nearer its peaks: aim below the limit by as much
        # as the samples were over it (the slow-down r² is continuous in r, so the duration does not jump with
        # the number of rounds), and by a rounding margin that grows each round. Pieces within rounding of a
        # limit take the margin too: a double-S step runs at its limits for whole phases, and slowing one
        # piece moves the samples of every later one, which can then land an ulp over
        pieces = [p.scaled(max(r, 1.0) * max(r, 1 + 1e-12 * 16**k)) if b or r > 1.0 - AT_LIMIT else p
                  for p, r, b in zip(pieces, over, beyond, strict=True)]
    raise InputError(f"could not meet the limits on the {rate:g} Hz samples (still {over.max():.6f}× over "
                     "after rescaling); raise the limits or the rate")
