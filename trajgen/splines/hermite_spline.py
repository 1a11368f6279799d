r"""The stable C² spherical spline: quintic spherical Bézier segments with globally chosen waypoint derivatives.

Why not the paper's recursion
-----------------------------
Luo & Wang's construction (:mod:`trajgen.splines.paper_spline`) is a forward recursion: each segment's shape
parameters are fixed from the previous one, and the control legs roughly double per segment, reaching π
(where the construction is undefined) within tens of segments. Real waypoint lists have 10 to 10⁴ entries.

The construction
----------------
Each segment i is a spherical Bézier curve of degree n = 5 (the paper's framework: de Casteljau on S^m,
§2) on the time interval [t_i, t_{i+1}] of length h_i. At every waypoint z_i a velocity v_i and a covariant
acceleration a_i (both tangent at z_i) are assigned; the segment's inner control points then follow in closed
form from Theorem 1 and Theorem 4 / Lemma 2 (:func:`trajgen.curves.bezier.controls_from_derivatives`):

.. math::  (x_1, x_2) = F(z_i, h_i v_i, h_i^2 a_i),\qquad (x_4, x_3) = F(z_{i+1}, −h_i v_{i+1}, h_i^2 a_{i+1}).

Neighbouring segments share v_i and a_i, hence position, velocity and acceleration are continuous in time at
every joint: the curve is C² in time, so in particular G1 and G2 (Theorems 3 and 5) with equal speeds.
Every segment depends only on its own two waypoints' data, so nothing can grow along the chain.

The waypoint derivatives are chosen globally, in O(N) with a banded solve: the quintic C⁴ interpolating
spline p(t) of the points in the ambient space R^{m+1} (the minimiser of ∫|p‴|², clamped to the boundary
velocity and acceleration), read through the normalisation q = p/|p| onto the sphere. At a knot |p| = 1 and

.. math::  v = P\dot p,\qquad a = P\ddot p − 2⟨z, \dot p⟩ v,\qquad P = I − z z^⊤,

the velocity and covariant acceleration of the normalised curve. Because normalisation is smooth near the
sphere these inherit the quintic spline's accuracy (O(h⁵) for v, O(h⁴) for a on smooth data), so the
spherical curve follows a smooth path far more closely than a cubic construction.

A safeguard keeps every control leg no longer than its segment's chord: where wildly uneven steps would make
a leg exceed it, the derivatives at the offending interior knots are shrunk (by quarters) until it holds; where
the data double back at a knot, its velocity is turned onto the bisector of the two chords (see
:func:`_limit_legs`). Changing a shared derivative keeps the curve C², and since no knot is brought to rest
it stays G2 at every joint; it only triggers on data no smooth interpolant fits.

Dwells: a waypoint repeated with a later time holds still between the two times; the motion before
comes to rest at it and the motion after starts from rest (a constant segment in between), so ω and α stay
continuous. A repeat without a time in between is an error.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from trajgen.curves.bezier import controls_from_derivatives
from trajgen.curves.piecewise import BezierSpline
from trajgen.errors import InputError
from trajgen.geometry import sphere

DEGREE = 5
#: steps shorter than this (rad) count as a repeated waypoint
REPEAT_TOL = 1e-12


def knot_derivatives(points, times, start=(None, None), end=(None, None)):
    """Velocities and covariant accelerations at the knots from the ambient C⁴ quintic spline.

    ``start`` and ``end`` are (velocity, covariant acceleration) at the ends, tangent there, or None.
    Given values clamp the ambient spline (they are data) and are returned exactly at the ends. An end
    left None is estimated like the interior (not-a-knot ends; below six points a natural cubic; natural
    ends p‴ = p⁗ = 0 opposite a given end) and then set to rest *at that knot only*: the derivative estimates inside are those of the free
    spline, so the rest-to-rest default changes only the first and last segment instead of bending the
    whole curve (boundary effects of a quintic spline decay only by ≈ 0.43 per knot).
    Returns ``(v, a)``, each (N, m+1), tangent at the points.
    """
    z = np.asarray(points, float)
    dim = z.shape[1]

    def ambient_bc(point, vel, acc):
        if vel is None and acc is None:
            return None
        vel = np.zeros(dim) if vel is None else np.asarray(vel, float)
        acc = np.zeros(dim) if acc is None else np.asarray(acc, float)
        # ambient second derivative of a curve on the sphere: covariant part minus |v|² z
        return [(1, vel), (2, acc - np.dot(vel, vel) * point)]

    given = (ambient_bc(z[0], *start), ambient_bc(z[-1], *end))
    if given == (None, None):
        # not-a-knot quintic; below six points the natural cubic (a geodesic-like chord for two)
        degree, bc = (DEGREE, None) if len(z) >= DEGREE + 1 else (3, "natural")
    else:
        free = [(3, np.zeros(dim)), (4, np.zeros(dim))]
        degree, bc = DEGREE, tuple(free if g is None else g for g in given)
    spline = make_interp_spline(times, z, k=degree, bc_type=bc)
    pd, pdd = spline(times, 1), spline(times, 2)
    rdot = sphere.dot(z, pd)
    v = sphere.project_tangent(z, pd)
    a = sphere.project_tangent(z, pdd) - 2.0 * rdot[:, None] * v
    for idx, (vel, acc) in ((0, start), (-1, end)):
        v[idx] = 0.0 if vel is None else sphere.project_tangent(z[idx], np.asarray(vel, float))
        a[idx] = 0.0 if acc is None else sphere.project_tangent(z[idx], np.asarray(acc, float))
    return v, a


def hermite_controls(points, times, v, a, segments=None):
    """Control points (S, 6, m+1) of the quintic segments (all, or those listed) with the given knot data,
    and each segment's longest control leg (the tangent lengths |v h|/5 and |w| at both ends, which the
    construction needs below π, and the middle leg x₂x₃)."""
    z = np.asarray(points, float)
    i = np.arange(len(z) - 1) if segments is None else np.asarray(segments)
    h = (times[i + 1] - times[i])[:, None]
    x1, x2, l01, l12 = controls_from_derivatives(z[i], v[i] * h, a[i] * h**2, DEGREE, legs=True)
    x4, x3, l54, l43 = controls_from_derivatives(z[i + 1], -v[i + 1] * h, a[i + 1] * h**2, DEGREE, legs=True)
    longest = np.max([l01, l12, sphere.distance(x2, x3), l43, l54], axis=0)
    return np.stack([z[i], x1, x2, x3, x4, z[i + 1]], axis=1), longest


#: relative slack when comparing a control leg with its chord (rounding of the distances)
LEG_SLACK = 1e-9


def _limit_legs(points, times, v, a, halvings=2, more=20, factor=0.25):
    """Shrink interior knot derivatives until every control leg is at most its segment's chord.

    First the velocity and acceleration of each offending knot are scaled by ``factor`` (``halvings`` times,
    so a sixteenth at most). Where that
    is not enough the data double back at the knot: the middle leg of a neighbouring segment then grows at
    first order with any velocity pointing back along the chord. Such a knot keeps a (small) velocity but
    along the bisector of the incoming and outgoing chord directions, which has a positive component along
    both, and zero acceleration; its speed is then scaled down further as needed (``more`` times; only a knot
    still over after that passes at rest). Shared by both segments, the modified derivatives keep the curve
    C², and with a non-zero velocity G1 and G2 (zero covariant acceleration means zero geodesic curvature on
    both sides). Only the segments next to a changed knot are recomputed.
    """
    z = np.asarray(points, float)
    chord = sphere.distance(z[:-1], z[1:]) * (1 + LEG_SLACK)
    ctrl, legs = hermite_controls(z, times, v, a)
    shrunk = np.zeros(len(z), dtype=int)
    turned = np.zeros(len(z), dtype=bool)
    todo = np.arange(len(z) - 1)
    for _ in range(len(z) + halvings + more):
        over = todo[legs[todo] > chord[todo]]
        knots = np.zeros(len(z), dtype=bool)
        knots[over] = True
        knots[over + 1] = True
        knots[[0, -1]] = False  # boundary derivatives are the caller's
        if not knots.any():
            break
        halve = knots & (shrunk < halvings)
        turn = knots & (shrunk >= halvings) & ~turned
        stop = knots & (shrunk >= halvings + more)
        v[halve | (knots & turned)] *= factor
        a[halve] *= factor
        if turn.any():
            i = np.flatnonzero(turn)
            incoming = -sphere.log_map(z[i], z[i - 1])
            outgoing = sphere.log_map(z[i], z[i + 1])
            bisector = (incoming / sphere.norm(incoming)[:, None] + outgoing / sphere.norm(outgoing)[:, None])
            size = sphere.norm(bisector)
            # exactly reversed chords: any direction across them keeps the first-order growth at zero
            fallback = sphere.project_tangent(z[i], np.roll(outgoing, 1, axis=1))
            bisector = np.where(size[:, None] > 1e-12, bisector, fallback)
            bisector /= sphere.norm(bisector)[:, None]
            v[i] = sphere.norm(v[i])[:, None] * bisector
            a[i] = 0.0
            turned[i] = True
        v[stop] = 0.0
        a[stop] = 0.0
        shrunk[knots] += 1
        k = np.flatnonzero(knots)
        todo = np.unique(np.concatenate([k - 1, k]))
        todo = todo[(todo >= 0) & (todo < len(z) - 1)]
        ctrl[todo], legs[todo] = hermite_controls(z, times, v, a, todo)
    return ctrl, shrunk


def _check_times(times, n):
    t = np.asarray(times, dtype=float)
    if t.shape != (n,):
        raise InputError(f"times has shape {t.shape}, expected ({n},): one time per waypoint")
    bad = ~np.isfinite(t)
    if bad.any():
        raise InputError(f"time of waypoint {int(np.argmax(bad))} is not finite")
    if t[0] < 0:
        raise InputError(f"time of waypoint 0 is negative ({t[0]:g} s); times start at 0 or later")
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        raise InputError(f"times must increase strictly: waypoint {i} has time {t[i]:g} s after {t[i - 1]:g} s")
    return t


def _dwell_pieces(z):
    """Where consecutive points repeat (dwells), and the (lo, hi) index ranges of the pieces between them."""
    repeat = np.linalg.norm(np.diff(z, axis=0), axis=1) < REPEAT_TOL
    bounds = np.concatenate([[0], np.flatnonzero(repeat) + 1, [len(z)]])
    return repeat, list(zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True))


def _paper_spline(z, times, normalize):
    """The paper's recursion with knots at the times; each piece between dwells is its own recursion (from
    the default geodesic start) and a dwell is a constant segment, so a dwell stops the motion there too."""
    from trajgen.splines.paper_spline import g2_spline

    if times is None:
        spline = g2_spline(z, normalize=normalize)
        return BezierSpline(spline.control_points, _chord_knots(spline.points), spline.tau1, spline.tau2,
                            info={**spline.info, "method": "paper"})
    t = _check_times(times, len(z))
    if normalize:
        z = z / np.linalg.norm(z, axis=1, keepdims=True)
    repeat, pieces = _dwell_pieces(z)
    blocks = []  # (control points, τ₁ and τ₂ at the block's inner joints)
    for k, (lo, hi) in enumerate(pieces):
        if k > 0:  # the dwell before this piece
            blocks.append((np.repeat(z[lo][None, None], 4, axis=1), np.zeros((2, 0))))
        if hi - lo >= 2:
            piece = g2_spline(z[lo:hi])
            blocks.append((piece.control_points, np.vstack([piece.tau1, piece.tau2])))
    ctrl = np.concatenate([b[0] for b in blocks], axis=0)
    # a joint between two blocks (at a dwell) has no shape parameters: NaN there
    taus = np.concatenate([np.hstack([np.full((2, 1), np.nan), b[1]]) if i else b[1]
                           for i, b in enumerate(blocks)], axis=1)
    tau1, tau2 = taus
    return BezierSpline(ctrl, t, tau1, tau2, info={"method": "paper", "dwells": [int(i) for i in np.flatnonzero(repeat)]})


def _chord_knots(z):
    """Cumulative geodesic distance: the natural parameter when no times are given (unit speed ≈ 1)."""
    return np.concatenate([[0.0], np.cumsum(sphere.distance(z[:-1], z[1:]))])


def spherical_spline(points, times=None, *, velocity=(None, None), acceleration=(None, None),
                     method="hermite5", normalize=False):
    """A C² spherical spline through ``points`` (N, m+1) on S^m, with ``evaluate(t, order)`` in time.

    Parameters
    ----------
    points : (N, m+1) unit vectors (N ≥ 2). With ``normalize=True`` they are normalised first. A scipy
        ``Rotation`` is taken as its scalar-first quaternions, signs aligned along the sequence.
    times : (N,) strictly increasing, or None for the chord-length parameter (cumulative geodesic distance).
        A point repeated with a later time is a dwell.
    velocity, acceleration : (start, end) boundary velocity and covariant acceleration (tangent vectors in
        R^{m+1}). None (the default) is rest — robots start and stop at rest — imposed at the end knot only,
        so the rest of the curve follows the data as the free spline would; given vectors (zeros included)
        clamp the whole spline, which spreads the start-up over several segments (lower jerk; used by plans
        from limits, :func:`trajgen.planning.timing.rest_to_rest`).
    method : "hermite5" (this module, the default) or "paper" (Luo & Wang's greedy G2 recursion with
        the paper's shape parameters, knots at the times; G2 but not C² in time, and unstable over many
        segments).

    Returns
    -------
    BezierSpline with ``knots`` = times; ``info`` records the method, the dwells and shrunk knots.
    """
    from trajgen.geometry.points import as_points

    if hasattr(points, "as_quat"):  # a scipy Rotation: its unit quaternions, signs aligned (S³)
        from trajgen.geometry.quaternion import align_signs, as_quaternions

        points = align_signs(as_quaternions(points))
    z = np.asarray(points, dtype=float)
    if z.ndim != 2 or z.shape[0] < 2:
        raise InputError(f"need at least two points as an (N, m+1) array, got shape {z.shape}")
    if method == "paper":
        return _paper_spline(z, times, normalize)
    if method != "hermite5":
        raise InputError(f"unknown method {method!r}: use 'hermite5' (default) or 'paper'")

    if times is None:
        z = as_points(z, normalize=normalize)  # rejects repeats: without times they cannot be dwells
        t = _chord_knots(z)
        repeat, pieces = np.zeros(len(z) - 1, dtype=bool), [(0, len(z))]
    else:
        t = _check_times(times, len(z))
        # split at dwells; each piece has no repeats inside and is validated on its own
        repeat, pieces = _dwell_pieces(z)
        if normalize:
            z = z / np.linalg.norm(z, axis=1, keepdims=True)
        for lo, hi in pieces:
            if hi - lo >= 2:
                as_points(z[lo:hi], name="waypoint")
        if len(pieces) == len(z):
            raise InputError("all waypoints are the same point: nothing to interpolate")

    segments = []
    shrunk = np.zeros(len(z), dtype=int)
    for k, (lo, hi) in enumerate(pieces):
        if k > 0:  # the dwell: hold z[lo] from t[lo-1] to t[lo]
            segments.append(np.repeat(z[lo][None, None], DEGREE + 1, axis=1))
        if hi - lo < 2:
            continue
        first, last = k == 0, k == len(pieces) - 1
        start = (velocity[0], acceleration[0]) if first else (None, None)
        end = (velocity[1], acceleration[1]) if last else (None, None)
        v, a = knot_derivatives(z[lo:hi], t[lo:hi], start, end)
        ctrl, sh = _limit_legs(z[lo:hi], t[lo:hi], v, a)
        shrunk[lo:hi] = sh
        segments.append(ctrl)
    ctrl = np.concatenate(segments, axis=0)
    info = {"method": "hermite5", "degree": DEGREE, "dwells": [int(i) for i in np.flatnonzero(repeat)],
            "shrunk_knots": [int(i) for i in np.flatnonzero(shrunk)], "timed": times is not None}
    return BezierSpline(ctrl, t, info=info)
