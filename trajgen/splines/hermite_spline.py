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

The waypoint derivatives are chosen globally, in O(N): an interpolating curve p(t) of the points in the
ambient space R^{m+1} (:mod:`trajgen.splines.ambient_curve`: piecewise quintic, C⁴ where it is the quintic
spline and C² where a knot takes the cubic spline's data, chosen knot by knot so that no piece strays from
its chord much more than the cubic's; at rest at an end knot unless end data are given), read through the
normalisation q = p/|p| onto the sphere. At a knot |p| = 1 and

.. math::  v = P\dot p,\qquad a = P\ddot p − 2⟨z, \dot p⟩ v,\qquad P = I − z z^⊤,

the velocity and covariant acceleration of the normalised curve. Because normalisation is smooth near the
sphere these inherit the quintic spline's accuracy on smooth data (O(h⁵) for v, O(h⁴) for a), so the
spherical curve follows a smooth path far more closely than a cubic construction, and the cubic's shape
where taught poses turn sharply. The curve q satisfies the end conditions itself, so the refinement below
converges toward a curve that starts and stops as asked, ends included.

Knots on the curve where the data are rough
--------------------------------------------
The segment's control legs scale with its duration: the first is |v h|/5, the second ≈ |a| h²/20 plus terms
in |v h|², so on a segment where q turns or speeds up much more than its chord suggests (beside a burst of
waypoints tens of ms apart, between long steps) the legs the data call for can exceed the chord and even π,
where the inverse of Theorem 1 wraps around. Bending the shared knot derivatives there makes jerk spikes.
Instead such a segment is *refined* (:func:`refine`): a knot is inserted at its middle time τ carrying q's
own point q(τ) = p(τ)/|p(τ)|, velocity q̇ = P ṗ/|p| and covariant acceleration (P p̈ − 2⟨q, ṗ⟩ q̇)/|p| (the
formulas above with |p| ≠ 1, :func:`normalised_derivatives`). Halving h halves the legs, so they become short,
and the quintic Hermite segment with exact end data of the smooth curve q differs from it by O(h⁶) in
position and O(h³) in the third derivative: a segment is also split while its β⃛ at the start or end
(where the third derivative of that error is largest) differs from q⃛ by more than ``JERK_TOL`` (5 %) of
the local |q⃛| (at least of the median at the waypoints); those end values are the exact jets at an end
point (:func:`trajgen.curves.jet_casteljau.start_jet`, from the first four control points, the segment
reversed for its end). The spherical spline so converges to the C⁴ curve p/|p| and keeps at most its roughness. Inserted
knots share their data with both neighbours, so the curve stays C² in time, on the sphere, through the
waypoints at their times; segments stay quintic spherical Bézier curves of the paper's framework.
``info["waypoint_knots"]`` gives the indices of the waypoints among the knots, ``info["inserted_knots"]``
the number added.

The refinement is bounded: at most ``MAX_DEPTH`` = 6 bisections of a waypoint segment (64 pieces), so the
work stays O(N). The normalisation is singular at p = 0 and its derivatives grow like 1/|p|^k; a segment on
which |p| drops below ``MIN_RADIUS`` = 1/4 (at nine equally spaced times) is not split. Where a leg is still longer than the chord after
that (a swing through the ball's interior, a depth not enough), the last resort :func:`_limit_legs` shrinks
the derivatives at that segment's knots (by quarters; where the data double back at a knot, its velocity is
turned onto the bisector of the two chords) until it holds: a shared derivative keeps the curve C², and since
no knot is brought to rest it stays G2. ``info["shrunk_knots"]`` lists the knots it changed (indices into
``knots``). Where |p| itself dips far inside the sphere the C⁴ curve is rough there, and so is the spline.

Dwells: a waypoint repeated with a later time holds still between the two times; the motion before
comes to rest at it and the motion after starts from rest (a constant segment in between), so ω and α stay
continuous. A repeat without a time in between is an error.
"""

from __future__ import annotations

import numpy as np

from trajgen.curves import jet_casteljau as jets
from trajgen.curves.bezier import inner_controls
from trajgen.curves.piecewise import BezierSpline
from trajgen.errors import InputError
from trajgen.geometry import sphere
from trajgen.splines.ambient_curve import ambient_curve

DEGREE = 5
#: steps shorter than this (rad) count as a repeated waypoint
REPEAT_TOL = 1e-12


def ambient_spline(points, times, start=(None, None), end=(None, None)):
    """The ambient curve p(t) of the points in R^{m+1} (:func:`trajgen.splines.ambient_curve.ambient_curve`):
    callable as ``p(t, nu)`` like a scipy spline, with its knot data.

    ``start`` and ``end`` are (velocity, covariant acceleration) at the ends, tangent there, or None; given
    values clamp the curve (they are data); with none given it is at rest at that end knot.
    """
    return ambient_curve(points, times, start, end)


def normalised_derivatives(p, pd, pdd):
    r"""Point, velocity and covariant acceleration of q = p/|p| from p, ṗ, p̈ (rows).

    With r = |p|, ṙ = ⟨q, ṗ⟩ and P = I − q q^⊤:  q̇ = P ṗ / r  and  D/dt q̇ = P q̈ = (P p̈ − 2 ṙ q̇) / r.
    """
    r = np.linalg.norm(p, axis=-1)
    q = p / r[..., None]
    rdot = sphere.dot(q, pd)
    v = sphere.project_tangent(q, pd) / r[..., None]
    a = (sphere.project_tangent(q, pdd) - 2.0 * rdot[..., None] * v) / r[..., None]
    return q, v, a


def knot_derivatives(points, times, start=(None, None), end=(None, None)):
    """Velocities and covariant accelerations at the knots of q = p/|p| (:func:`ambient_spline`).

    ``start`` and ``end`` are (velocity, covariant acceleration) at the ends, tangent there, or None (rest);
    given values are returned exactly at the ends. Returns ``(v, a)``, each (N, m+1), tangent at the points.
    """
    z = np.asarray(points, float)
    curve = ambient_spline(z, times, start, end)
    _, v, a = normalised_derivatives(z, curve.velocity, curve.acceleration)
    _set_ends(z, v, a, start, end)
    return v, a


def _set_ends(z, v, a, start, end):
    """The given (or rest) end values into the knot data ``v, a`` (row-major, in place)."""
    for idx, (vel, acc) in ((0, start), (-1, end)):
        v[idx] = 0.0 if vel is None else sphere.project_tangent(z[idx], np.asarray(vel, float))
        a[idx] = 0.0 if acc is None else sphere.project_tangent(z[idx], np.asarray(acc, float))


def _knot_jets(curve):
    """The knot data (v, a) of :func:`normalised_derivatives` (without the end values) and q⃛ leaving and
    arriving at the knots, all component-major (m+1, K), from the jet of q = p/|p|: v = q̇ and a = P q̈.

    p interpolates, so p = z at the knots, where the curve holds ṗ and p̈; p⃛ is one-sided (it jumps at a
    knot with the cubic's data), so q⃛ is formed with the piece after the knot and with the piece before it."""
    start, end = curve.third_derivatives()
    # one jet whose third order holds both sides, (m+1, 2, K), over lower orders (m+1, 1, K) they share:
    # broadcasting forms those once and each entry as the jet of one side alone would
    base = [x.T[:, None] for x in (curve.z, curve.velocity, curve.acceleration)]
    third = np.stack([np.vstack([start, end[-1:]]).T, np.vstack([start[:1], end]).T], axis=1)
    jet = _normalised(base + [third])
    q, qd, qdd = (x[:, 0] for x in jet[:3])
    return qd, qdd - np.einsum("ij,ij->j", q, qdd) * q, jet[3][:, 0], jet[3][:, 1]


def hermite_controls(points, times, v, a, segments=None):
    """Control points (S, 6, m+1) of the quintic segments (all, or those listed) with the given knot data,
    and each segment's longest control leg (the tangent lengths |v h|/5 and |w| at both ends, which the
    construction needs below π, and the middle leg x₂x₃)."""
    z = np.asarray(points, float)
    i = np.arange(len(z) - 1) if segments is None else np.asarray(segments)
    return _controls(z, times, v, a, i, i + 1)


def _controls(z, t, v, a, lo, hi):
    """:func:`hermite_controls` of the segments from knot ``lo`` to knot ``hi`` (index arrays)."""
    near, _, longest = _near_points(z.T, t, v.T, a.T, lo, hi)
    return _assemble(near), longest


def _near_points(z, t, v, a, lo, hi):
    """The four control points next to each end of the segments lo → hi, both ends' inner ones from one
    :func:`~trajgen.curves.bezier.inner_controls` call (the end's on the reversed segment). The knots'
    points, velocities and accelerations ``z, v, a`` are component-major (m+1, K), like the results.

    Returns ``(near, h, longest)``: ``near`` the points x₀, x₁, x₂, x₃ of every segment and then x₅, x₄, x₃, x₂
    (its reversal), four (m+1, 2S); ``h`` the durations; ``longest`` each segment's longest control leg.
    """
    count = len(lo)
    h = t[hi] - t[lo]
    ends = np.concatenate([lo, hi])
    scale = np.concatenate([h, -h])
    x0 = np.take(z, ends, axis=1)
    x1, x2, l1, l2 = inner_controls(x0, np.take(v, ends, axis=1) * scale, np.take(a, ends, axis=1) * scale**2, DEGREE)
    middle = sphere.distance(x2[:, :count].T, x2[:, count:].T)
    longest = np.maximum(np.maximum(np.maximum(l1[:count], l2[:count]), np.maximum(l1[count:], l2[count:])), middle)
    return (x0, x1, x2, np.concatenate([x2[:, count:], x2[:, :count]], axis=1)), h, longest


def _assemble(near, ctrl=None):
    """Control points (S, 6, m+1) from :func:`_near_points`' ``near`` (into ``ctrl`` if given)."""
    count = near[0].shape[1] // 2
    ctrl = np.empty((count, DEGREE + 1, len(near[0]))) if ctrl is None else ctrl
    for k in range(3):
        ctrl[:, k], ctrl[:, DEGREE - k] = near[k][:, :count].T, near[k][:, count:].T
    return ctrl


def _end_jerks(near, h):
    """β⃛ at the start of every segment and then at its end, component-major (m+1, 2S), from
    :func:`_near_points`: the end's is the start's of the reversed segment with the sign changed, and a
    t-derivative of order three scales with 1/h³."""
    cm = np.empty((len(near[0]), len(near), near[0].shape[1]))
    for k, x in enumerate(near):
        cm[:, k] = x
    jerk = jets.start_third_derivative(cm, DEGREE)
    cube = h**3
    jerk /= np.concatenate([cube, -cube])
    return jerk


#: relative slack when comparing a control leg with its chord (rounding of the distances)
LEG_SLACK = 1e-9


def _limit_legs(points, times, v, a, halvings=2, more=20, factor=0.25, controls=None):
    """The last resort after :func:`refine`: shrink interior knot derivatives until every control leg is at
    most its segment's chord.

    First the velocity and acceleration of each offending knot are scaled by ``factor`` (``halvings`` times,
    so a sixteenth at most). Where that
    is not enough the data double back at the knot: the middle leg of a neighbouring segment then grows at
    first order with any velocity pointing back along the chord. Such a knot keeps a (small) velocity but
    along the bisector of the incoming and outgoing chord directions, which has a positive component along
    both, and zero acceleration; its speed is then scaled down further as needed (``more`` times; only a knot
    still over after that passes at rest). Shared by both segments, the modified derivatives keep the curve
    C², and with a non-zero velocity G1 and G2 (zero covariant acceleration means zero geodesic curvature on
    both sides). Only the segments next to a changed knot are recomputed; ``controls`` are the segments'
    :func:`hermite_controls` (control points, longest legs) and the chords when the caller has them already.
    """
    z = np.asarray(points, float)
    if controls is None:
        controls = (*hermite_controls(z, times, v, a), sphere.distance(z[:-1], z[1:]))
    ctrl, legs, chord = controls
    chord = chord * (1 + LEG_SLACK)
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


#: a segment is bisected while a control leg is longer than this fraction of its chord
LEG_RATIO = 1.0
#: ... or while its third derivative departs from q⃛ by more than this fraction of the local |q⃛| (see refine)
JERK_TOL = 0.05
#: bisections of one waypoint segment at most (so at most 2^depth pieces)
MAX_DEPTH = 6
#: where |p| is below this the normalisation is not followed (its derivatives grow like 1/|p|^k)
MIN_RADIUS = 0.25
#: how far above MIN_RADIUS a piece's floor of |p| must be for |p| not to be evaluated along it (far more
#: than the rounding of an evaluation)
RADIUS_SLACK = 1e-9


def normalised_jet(ambient, t):
    """q = p/|p| and its first three time derivatives at the times t, each (len(t), m+1)."""
    return [x.T for x in _normalised(_ambient_jet(ambient, t))]


def _ambient_jet(ambient, t):
    """p, ṗ, p̈, p⃛ at the times t, component-major (m+1, len(t)) for the jet arithmetic."""
    return [ambient(t, k).T for k in range(4)]


class _AmbientJets:
    """p, ṗ, p̈, p⃛ at times on the ambient curve ``curve`` (:meth:`~trajgen.splines.ambient_curve.AmbientCurve.jet`)."""

    def __init__(self, curve):
        self.curve = curve

    def __call__(self, t, orders=4):
        """[p, ṗ, …] up to ``orders`` at the times t, each (len(t), m+1)."""
        return self.curve.jet(t, orders)

    def points(self, t):
        """p at the times t, (len(t), m+1)."""
        return self(t, 1)[0]

    def radius_floor(self, t):
        """A number below |p| on the whole piece holding each time t
        (:meth:`~trajgen.splines.ambient_curve.AmbientCurve.radius_floor`)."""
        knots = self.curve.t
        return self.curve.radius_floor(np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2))


def _normalised(p):
    """The jet of q = p/|p| from the component-major jet of p, component-major too: each (m+1, len(t))."""
    rsq = jets.squared_norm(p)
    r = np.sqrt(rsq[0])
    root = jets.compose([r, 0.5 / r, -0.25 / r**3, 0.375 / r**5], rsq)  # √x and its derivatives
    return jets.div(p, root)


def _end_third_derivatives(ctrl, h):
    """β⃛ of each segment at its start and end (one-sided), time-scaled: (S, 2, m+1)
    (:func:`~trajgen.curves.jet_casteljau.end_third_derivatives`)."""
    return jets.end_third_derivatives(ctrl) / h[:, None, None] ** 3


def _radius_along(ambient, lo, hi, middle, count=9):
    """The smallest |p| at ``count`` (odd) equally spaced times on each segment [lo, hi], given it at the
    ``middle``. The ends are knots, where |p| is 1 (waypoints) or was at the middle of a segment that
    passed, so only the times strictly between them and the middle are evaluated."""
    frac = np.linspace(0.0, 1.0, count)[1:-1]
    frac = frac[np.abs(frac - 0.5) > 0.25 / count]
    u = (lo[:, None] + (hi - lo)[:, None] * frac).ravel()
    inner = np.linalg.norm(ambient(u), axis=1).reshape(len(lo), len(frac)).min(axis=1)
    return np.minimum(inner, middle)


def refine(ambient):
    """Bisect the segments that do not follow q = p/|p| closely, inserting knots on q.

    ``ambient`` is p(t) (:func:`ambient_spline`, an :class:`~trajgen.splines.ambient_curve.AmbientCurve`),
    whose knots and knot data start the refinement. A segment is split at its middle time τ when its longest
    leg exceeds ``LEG_RATIO`` × its chord, or when its β⃛ at the start or end departs from q⃛ there by more
    than ``JERK_TOL`` × the largest |q⃛| at its ends and middle (or, if larger, × the median |q⃛| at the
    waypoints, below which errors are small in any case). The ends are where the quintic Hermite error
    e = q⁽⁶⁾ t³(h − t)³/720 has its largest third derivative (e‴(0) = q⁽⁶⁾h³/120, e‴(h/2) = 0). The end
    segments are checked like the others: q itself satisfies the end conditions. The new knot carries
    q(τ), q̇(τ) and D/dt q̇(τ) — unless |p| < ``MIN_RADIUS`` on the segment. Both halves are checked again, at
    most ``MAX_DEPTH`` times. Returns the refined ``z, t, v, a`` and a mask of the given knots among them.
    """
    v, a, jerk, jerk_in = _knot_jets(ambient)
    return _refine(_AmbientJets(ambient), ambient.z.T.copy(), ambient.t, v, a, jerk, jerk_in)[:5]


def _refine(ambient, z, t, v, a, jerk, jerk_in):
    """:func:`refine` given p's :class:`_AmbientJets` and q⃛ leaving (``jerk``) and arriving
    (``jerk_in``) at the knots, also returning the final segments' :func:`hermite_controls` (control points,
    legs) and chords. The knot data ``z, v, a`` and the jerks come component-major (m+1, K), as the control
    point and jet arithmetic wants them; the results are row-major.

    Knots are appended as they are inserted (:class:`_Knots`) and the segments still to check are (start,
    end) knot index pairs, so a round costs only its own segments; knots and segments are put in time order
    at the end.
    """
    count = len(t)
    knots = _Knots(z, t, v, a, jerk, jerk_in)
    # below a floor (the median |q⃛| at the waypoints, ends included: with three waypoints one interior
    # knot alone can be nearly still) an error is small enough in any case
    floor = np.median(knots.size[:count]) if count > 2 else np.inf
    lo = np.arange(count - 1)
    hi = lo + 1
    done = []  # per round: (start knots, control points, legs, chords) of its segments, which are accepted
    for _ in range(MAX_DEPTH):
        if not len(lo):
            break
        ctrl, legs, chord, off = _round(knots, lo, hi, spare=0 if done else len(lo) // 32 + 16)
        split, mid, jet = _to_split(ambient, knots.t, lo, hi, legs > LEG_RATIO * chord * (1 + LEG_SLACK), off,
                                    np.maximum(knots.size[lo], knots.size[hi]), floor)
        if not split.any():
            done.append((lo, ctrl, legs, chord, None))
            lo = lo[:0]
            break
        done.append((lo, ctrl, legs, chord, np.flatnonzero(~split)))
        new = knots.append(mid, jet)
        lo, hi = np.concatenate([lo[split], new]), np.concatenate([new, hi[split]])
    if len(lo):  # the depth ran out: the last halves' controls are still to be formed
        near, _, legs = _near_points(knots.z, knots.t, knots.v, knots.a, lo, hi)
        done.append((lo, _assemble(near), legs, _chords(near), None))
    return _in_time_order(*knots.used(), count, done)


class _Knots:
    """The knots of a refinement, with room to append: points, velocities, covariant accelerations and q⃛
    leaving and arriving at the knot, component-major (``z, v, a, jerk, jerk_in``, (m+1, capacity); the two
    q⃛ differ only at waypoints with the cubic's data, and are one at an inserted knot), times ``t`` and the
    larger |q⃛| ``size``; the first ``count`` entries are in use (a knot's index stays valid while more are
    appended)."""

    def __init__(self, z, t, v, a, jerk, jerk_in):
        self.count = len(t)
        # taken over (copied only where not already contiguous): appending grows them into new arrays
        self.z, self.v, self.a, self.jerk, self.jerk_in = (np.ascontiguousarray(x, float)
                                                           for x in (z, v, a, jerk, jerk_in))
        self.t = np.array(t, float)
        self.size = np.sqrt(np.maximum(np.einsum("ij,ij->j", self.jerk, self.jerk),
                                       np.einsum("ij,ij->j", self.jerk_in, self.jerk_in)))

    def append(self, t, jet):
        """Append knots at the times t on q with its jet (q, q̇, q̈, q⃛ component-major); their indices."""
        q, qd, qdd, qddd = jet
        new = self.count + np.arange(len(t))
        if new[-1] >= len(self.t):  # grow by doubling, so appending stays O(knots) in all
            grow = max(len(self.t), len(t))
            for name in ("z", "v", "a", "jerk", "jerk_in", "t", "size"):
                x = getattr(self, name)
                setattr(self, name, np.concatenate([x, np.empty(x.shape[:-1] + (grow,))], axis=-1))
        self.z[:, new], self.v[:, new], self.jerk[:, new], self.jerk_in[:, new], self.t[new] = q, qd, qddd, qddd, t
        self.a[:, new] = qdd - np.einsum("ij,ij->j", q, qdd) * q  # covariant: tangent part
        self.size[new] = np.sqrt(np.einsum("ij,ij->j", qddd, qddd))
        self.count += len(t)
        return new

    def used(self):
        """``z, t, v, a`` of the knots in use."""
        used = slice(0, self.count)
        return self.z[:, used], self.t[used], self.v[:, used], self.a[:, used]


#: segments per block of a refinement round: the temporaries of a block stay in cache and are reused
#: instead of being fetched from the system afresh for every whole-array operation
ROUND_BLOCK = 2048


def _round(knots, lo, hi, spare=0):
    """Control points, longest legs, chords and end jerk errors (:func:`_jerk_error`) of the segments
    lo → hi between ``knots`` (:class:`_Knots`), in blocks of ``ROUND_BLOCK`` segments. The control points
    are the first rows of a buffer with ``spare`` rows more, room for the segments that splitting adds."""
    ctrl = np.empty((len(lo) + spare, DEGREE + 1, len(knots.z)))[: len(lo)]
    legs, chord, off = np.empty(len(lo)), np.empty(len(lo)), np.empty(len(lo))
    for start in range(0, len(lo), ROUND_BLOCK):
        block = slice(start, start + ROUND_BLOCK)
        near, h, legs[block] = _near_points(knots.z, knots.t, knots.v, knots.a, lo[block], hi[block])
        _assemble(near, ctrl[block])
        chord[block] = _chords(near)
        off[block] = _jerk_error(near, h, knots, lo[block], hi[block])
    return ctrl, legs, chord, off


def _chords(near):
    """The segments' chords d(x₀, x₅) from :func:`_near_points`' ``near``."""
    count = near[0].shape[1] // 2
    return sphere.distance(near[0][:, :count].T, near[0][:, count:].T)


def _jerk_error(near, h, knots, lo, hi):
    """Per segment lo → hi, the larger distance |β⃛ − q⃛| at its two ends (q⃛ leaving its first knot and
    arriving at its last, from the :class:`_Knots` ``knots``)."""
    diff = _end_jerks(near, h)
    diff[:, : len(lo)] -= np.take(knots.jerk, lo, axis=1)
    diff[:, len(lo):] -= np.take(knots.jerk_in, hi, axis=1)
    sq = np.einsum("ij,ij->j", diff, diff)
    return np.sqrt(np.maximum(sq[: len(lo)], sq[len(lo):]))


def _to_split(ambient, t, lo, hi, long_legs, off, ends, floor):
    """Which segments (lo → hi) to bisect, their middle times and q's jet there, given which have a leg
    longer than the bound, their end jerk errors ``off`` and largest |q⃛| at the ends; ``ambient`` is p's
    :class:`_AmbientJets`, and the jet is component-major.

    The criteria are evaluated in order of cost: the legs and end jerks on every segment, q⃛ at the middle
    only where the end jerk exceeds the bound without it (the bound only grows with |q⃛(τ)|, so no other
    segment can split) or a leg is long, and |p| along the segment only where it would split.
    """
    maybe = np.flatnonzero(long_legs | (off > JERK_TOL * np.maximum(ends, floor)))
    mid = 0.5 * (t[lo[maybe]] + t[hi[maybe]])
    p = [x.T for x in ambient(mid)]
    jet = _normalised(p)
    scale = JERK_TOL * np.maximum(np.maximum(ends[maybe], np.sqrt(np.einsum("ij,ij->j", jet[3], jet[3]))), floor)
    cut = long_legs[maybe] | (off[maybe] > scale)
    # |p| is evaluated along only the segments whose piece's floor does not keep it above MIN_RADIUS (with
    # room for the rounding of the evaluation): the others pass, as the evaluation would find
    check = cut.copy()
    check[cut] = ambient.radius_floor(t[lo[maybe[cut]]]) < MIN_RADIUS + RADIUS_SLACK
    middle = np.sqrt(np.einsum("ij,ij->j", p[0][:, check], p[0][:, check]))
    cut[check] = _radius_along(ambient.points, t[lo[maybe[check]]], t[hi[maybe[check]]], middle) >= MIN_RADIUS
    split = np.zeros(len(lo), dtype=bool)
    split[maybe[cut]] = True
    return split, mid[cut], [x[:, cut] for x in jet]


def _in_time_order(z, t, v, a, given, done):
    """The knots (``z, v, a`` component-major) sorted by time, row-major, with the mask of the ``given``
    first ones (the waypoints), and the accepted segments' control points, legs and chords in the same order
    (``done`` as :func:`_refine` collects it: a round's segments and the indices of those accepted, None
    for all)."""
    if len(done) == 1:  # nothing was inserted: already in order
        return z.T, t, v.T, a.T, np.ones(len(t), dtype=bool), *done[0][1:4]
    order = np.argsort(t, kind="stable")
    accepted = [np.arange(len(lo)) if keep is None else keep for lo, *_, keep in done]
    starts = np.concatenate([lo[keep] for (lo, *_), keep in zip(done, accepted, strict=True)])
    rank = np.empty(len(starts), dtype=int)
    rank[np.argsort(t[starts], kind="stable")] = np.arange(len(starts))
    first = done[0][1]
    # the first round's buffer when it has room: its rows only move towards the end, in place
    room = (first.base is not None and first.base.shape[0] >= len(starts)
            and _runs(rank[: len(accepted[0])], accepted[0]) is not None)
    ctrl = first.base[: len(starts)] if room else np.empty((len(starts), DEGREE + 1, len(z)))
    legs, chord = np.empty(len(starts)), np.empty(len(starts))
    offset = 0
    for (_, round_ctrl, round_legs, round_chord, _), keep in zip(done, accepted, strict=True):
        where = rank[offset : offset + len(keep)]
        legs[where], chord[where] = round_legs[keep], round_chord[keep]
        _copy_rows(ctrl, where, round_ctrl, keep)
        offset += len(keep)
    z, v, a = (np.take(x, order, axis=1).T for x in (z, v, a))
    return z, t[order], v, a, order < given, ctrl, legs, chord


def _runs(where, rows, most=64):
    """The stretches (start, end) in which the increasing index arrays ``where`` and ``rows`` both run
    consecutively, or None when there are more than ``most``."""
    cut = np.flatnonzero((np.diff(where) != 1) | (np.diff(rows) != 1)) + 1
    if len(cut) > most:
        return None
    return list(zip(np.concatenate([[0], cut]).tolist(), np.concatenate([cut, [len(rows)]]).tolist(), strict=True))


def _copy_rows(out, where, src, rows):
    """out[where] = src[rows] for increasing index arrays, as slice copies where both run in few stretches
    (a round where few segments split), without the temporary copy of src[rows]. ``src`` may be the start
    of ``out``'s own buffer with rows ≤ where: the stretches are then copied from the last one, each as one
    flat stretch of memory, which numpy copies in place (the rows move towards the end)."""
    if not len(rows):
        return
    runs = _runs(where, rows)
    if runs is None:
        out[where] = src[rows]
        return
    flat_out, flat_src, width = out.reshape(-1), src.reshape(-1), out[0].size
    for lo, hi in reversed(runs):
        dst, at, count = where[lo] * width, rows[lo] * width, (hi - lo) * width
        flat_out[dst : dst + count] = flat_src[at : at + count]


def _piece(z, t, start, end):
    """One piece between dwells: its refined knots and control points.

    Returns ``(control points, knot times, waypoint mask, shrunk mask, cubic mask)``; the shrunk mask marks
    knots where the last resort (:func:`_limit_legs`) changed the derivatives, the cubic mask the waypoints
    that took the cubic spline's data (:mod:`trajgen.splines.ambient_curve`).
    """
    curve = ambient_curve(z, t, start, end)
    v, a, jerk, jerk_in = _knot_jets(curve)
    _set_ends(z, v.T, a.T, start, end)
    z, t, v, a, way, *controls = _refine(_AmbientJets(curve), z.T, t, v, a, jerk, jerk_in)
    ctrl, shrunk = _limit_legs(z, t, v, a, controls=controls)
    return ctrl, t, way, shrunk > 0, curve.cubic


def waypoint_knots(spline):
    """Indices into ``spline.knots`` of the waypoints (``info["waypoint_knots"]``; all knots if absent)."""
    return np.asarray(spline.info.get("waypoint_knots", range(len(spline.knots))), dtype=int)


#: the steps between waypoint times that can be timed in float64: over a step h the spline's ω, α and jerk
#: scale like 1/h, 1/h² and 1/h³, and their squared norms are formed, so h⁶ and 1/h⁶ must be normal float64
#: numbers (h⁶ ≥ the smallest normal, 2.2e-308, and likewise 1/h⁶), else they overflow to inf or underflow to 0
STEP_RANGE = (float(np.finfo(float).tiny) ** (1 / 6), float(np.finfo(float).tiny) ** (-1 / 6))


def check_time_steps(step):
    """Refuse steps between waypoint times (positive, s) outside :data:`STEP_RANGE`, naming the first."""
    lo, hi = STEP_RANGE
    out = (step < lo) | (step > hi)
    if np.any(out):
        i = int(np.argmax(out)) + 1
        raise InputError(f"waypoint {i} is {step[i - 1]:.3g} s after waypoint {i - 1}: steps between waypoint "
                         f"times from {lo:.3g} to {hi:.3g} s can be timed in float64; check that the times are "
                         "in seconds")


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
    check_time_steps(step)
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
                            info={**spline.info, "method": "paper",
                                  "waypoint_knots": list(range(spline.segments + 1))})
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
    return BezierSpline(ctrl, t, tau1, tau2, info={"method": "paper", "dwells": [int(i) for i in np.flatnonzero(repeat)],
                                                   "waypoint_knots": list(range(len(t)))})


def end_vector(value, dim, where):
    """A boundary derivative: None, or ``value`` as a finite ``(dim,)`` float array; else an InputError naming
    ``where`` (numbers only: text and booleans are refused, not converted)."""
    if value is None:
        return None
    try:
        raw = np.asarray(value)
    except ValueError:  # ragged nesting
        raw = None
    if raw is None or raw.dtype.kind not in "iuf" or raw.shape != (dim,) or not np.all(np.isfinite(raw)):
        from trajgen.geometry.quaternion import kind_of

        got = ("nested sequences of different lengths" if raw is None else kind_of(raw)
               if raw.dtype.kind not in "iuf" else f"shape {raw.shape}" if raw.shape != (dim,) else raw.tolist())
        raise InputError(f"{where} must be {dim} finite numbers, got {got}")
    return raw.astype(float)


def _point_array(points):
    """``points`` as an (N ≥ 2, m+1) float array, or an InputError."""
    try:
        z = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError("points must be a numeric (N, m+1) array of unit vectors: give a list of "
                         "equal-length vectors") from None
    if z.ndim != 2 or z.shape[0] < 2:
        raise InputError(f"need at least two points as an (N, m+1) array, got shape {z.shape}")
    return z


def _end_pair(pair, dim, name):
    """``velocity`` or ``acceleration`` of :func:`spherical_spline`: (start, end), each checked by
    :func:`end_vector`."""
    try:
        start, end = pair
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a pair (start, end), each None or {dim} numbers, "
                         f"got {type(pair).__name__}") from None
    return (end_vector(start, dim, f"{name}[0] (at the start)"), end_vector(end, dim, f"{name}[1] (at the end)"))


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
        R^{m+1}). None (the default) is rest — robots start and stop at rest — taken by the ambient curve at
        the end knot itself, so the rest of the curve follows the data as the free construction would; given
        vectors (zeros included) clamp the whole construction, which spreads the start-up over several
        segments (lower jerk; used by plans from limits, whose path
        :func:`trajgen.planning.timing.geometric_path` is given its free end derivatives).
    method : "hermite5" (this module, the default) or "paper" (Luo & Wang's greedy G2 recursion with
        the paper's shape parameters, knots at the times; G2 but not C² in time, and unstable over many
        segments).

    Returns
    -------
    BezierSpline whose knots are the times plus those inserted on rough data; ``info`` records the method,
    the dwells (waypoint indices i where z_i repeats as z_{i+1}), ``waypoint_knots`` (indices of the
    waypoints in ``knots``, see :func:`~trajgen.splines.hermite_spline.waypoint_knots`), ``inserted_knots``
    (how many were added), ``shrunk_knots`` (indices in ``knots`` where the last resort changed the
    derivatives) and ``cubic_waypoints`` (indices of the waypoints whose derivatives are the cubic spline's,
    where the quintic's would stray: :mod:`trajgen.splines.ambient_curve`).

    Examples
    --------
    Any S^m: here three points of S², at rest at both ends, every sample on the sphere.

    >>> import numpy as np
    >>> spline = spherical_spline(np.eye(3), [0.0, 1.0, 2.0])
    >>> spline(1.0)
    array([0., 1., 0.])
    >>> t = np.linspace(0.0, 2.0, 101)
    >>> bool(np.abs(np.linalg.norm(spline(t), axis=1) - 1).max() < 1e-14)
    True
    >>> bool(np.abs(spline(np.array([0.0, 2.0]), 1)).max() < 1e-14)  # velocity at the ends
    True
    """
    from trajgen.geometry.points import as_points

    if hasattr(points, "as_quat"):  # a scipy Rotation: its unit quaternions, signs aligned (S³)
        from trajgen.geometry.quaternion import align_signs, as_quaternions

        points = align_signs(as_quaternions(points))
    z = _point_array(points)
    velocity, acceleration = _end_pair(velocity, z.shape[1], "velocity"), _end_pair(acceleration, z.shape[1],
                                                                                      "acceleration")
    if method == "paper":
        if any(x is not None for x in (*velocity, *acceleration)):
            raise InputError("the paper's recursion starts and ends at rest: end velocities and accelerations "
                             "are the hermite5 construction's; drop them, or use method='hermite5'")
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

    segments, knots, way, shrunk, cubic = [], [], [], [], []
    for k, (lo, hi) in enumerate(pieces):
        if k > 0:  # the dwell: hold z[lo] from t[lo-1] to t[lo]
            segments.append(np.repeat(z[lo][None, None], DEGREE + 1, axis=1))
        if hi - lo < 2:
            knots.append(t[lo:hi])
            way.append(np.ones(hi - lo, dtype=bool))
            shrunk.append(np.zeros(hi - lo, dtype=bool))
            continue
        first, last = k == 0, k == len(pieces) - 1
        start = (velocity[0], acceleration[0]) if first else (None, None)
        end = (velocity[1], acceleration[1]) if last else (None, None)
        ctrl, kt, w, sh, cubic_here = _piece(z[lo:hi], t[lo:hi], start, end)
        cubic.extend((lo + np.flatnonzero(cubic_here)).tolist())
        segments.append(ctrl)
        knots.append(kt)
        way.append(w)
        shrunk.append(sh)
    ctrl = segments[0] if len(segments) == 1 else np.concatenate(segments, axis=0)  # no copy of one piece
    way, shrunk = np.concatenate(way), np.concatenate(shrunk)
    info = {"method": "hermite5", "degree": DEGREE, "dwells": np.flatnonzero(repeat).tolist(),
            "waypoint_knots": np.flatnonzero(way).tolist(), "inserted_knots": int((~way).sum()),
            "shrunk_knots": np.flatnonzero(shrunk).tolist(), "cubic_waypoints": cubic,
            "timed": times is not None}
    return BezierSpline(ctrl, np.concatenate(knots), info=info)
