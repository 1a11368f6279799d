r"""Geodesic polygons with blend zones at the corners: a path that keeps within a stated angle of its waypoints.

Between zones the path *is* the geodesic polygon of the waypoints q_0 … q_{N−1} (unit quaternions on S³). At an
interior waypoint c = q_i the two legs leave c along the unit tangents a = log_c(q_{i−1})/|·| and
b = log_c(q_{i+1})/|·|; a zone of length d (radians on S³, along each leg) is replaced by one spherical Bézier
curve of degree 6 (Luo & Wang §2, the generalized de Casteljau algorithm) with the control points

.. math::  x_k = \exp_c\bigl(\tfrac{3-k}{3} d\,a\bigr)\ (k = 0…3),\qquad x_{3+k} = \exp_c\bigl(\tfrac{k}{3} d\,b\bigr)\ (k = 1…3),

four on each geodesic, evenly spaced, x_3 = c. Why this curve joins the geodesics C² in arc length:

* Theorem 1: β̇(0) = n θ_{01} T = 6 (d/3) T = 2d T, along the incoming geodesic; over a parameter span h = 2d
  the speed is 1, the geodesic's own in arc length.
* Lemma 2: s̈(0) = −n(n−1)(θ_{01} + λ/sin θ_{01}), and with x_0, x_1, x_2 evenly spaced on one great circle
  λ = ⟨x_0, β̇_1(0, x_1, x_2)⟩ = −θ_{12} sin θ_{01}, so s̈(0) = −n(n−1)(θ_{01} − θ_{12}) = 0.
* Theorem 4: three control points on one great circle give zero geodesic curvature at the end. So the
  covariant acceleration is zero at both ends, as on a geodesic (γ″ = −γ in ambient terms, on both sides).

The curve is symmetric under the reflection of S³ that fixes c and swaps a and b, so its middle point β(½)
lies on the bisector, closest to c. The deviation used at the waypoint is the rotation angle
2 d_{S³}(β(½), c); in the plane (small d) it is 2 · (10/64) d |a + b| = (5/8) d sin(ψ/2), ψ the turn angle,
and on S³ the zone length that meets a bound is found from that guess by a secant iteration on the exact
curve (:func:`zone_lengths`). The distance of every blend point to the two legs is checked on a grid too;
it is below the middle point's distance to c (the legs pass through c), and the zone is shortened if not.

Each zone is capped at half of each neighbouring leg (as ABB's and KUKA's zones are), so zones never overlap
and the geodesic between two zones has length ≥ 0. A geodesic leg is itself a spherical Bézier of degree 6
with evenly spaced control points on it (the recursion then moves at constant speed along the great circle),
so the whole path is one :class:`~trajgen.curves.piecewise.BezierSpline` with knots in arc length: C² in u,
unit speed on the geodesics, the paper's framework throughout.

Corners that turn back almost onto their own leg (turn > :data:`REVERSAL`) are not blended: the motion
stops there (the path is cut into rest-to-rest pieces), as it would have to nearly stop in any zone.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.curves.bezier import de_casteljau
from trajgen.curves.piecewise import BezierSpline
from trajgen.geometry import sphere

#: degree of the blend curves and of the geodesic legs (see the module docstring)
DEGREE = 6
#: turn angle (rad, between the incoming and outgoing directions) beyond which the motion stops at the corner
REVERSAL = np.radians(175.0)
#: longest Bézier segment along a geodesic leg (S³ radians): the timing grid places points per segment
MAX_LEG = np.radians(5.0)
#: points per blend on which the distance to the legs is checked
CHECK_POINTS = 65
#: relative margin kept below the bound, so rounding in later evaluations never crosses it
MARGIN = 1e-9


@dataclasses.dataclass(frozen=True)
class Zones:
    """Per waypoint: the zone length along each leg (S³ rad, 0 at the ends and at stops), the deviation used
    (rotation angle in rad from the waypoint to the path), and whether the motion stops there."""

    length: np.ndarray
    deviation: np.ndarray
    stop: np.ndarray


def corner_tangents(q):
    """Unit tangents a (towards the previous waypoint) and b (towards the next) at the interior waypoints,
    and the turn angles ψ = π − ∠(a, b) between the legs."""
    c = q[1:-1]
    a = sphere.log_map(c, q[:-2])
    b = sphere.log_map(c, q[2:])
    a /= sphere.norm(a)[:, None]
    b /= sphere.norm(b)[:, None]
    turn = np.pi - 2.0 * np.arctan2(sphere.norm(a - b), sphere.norm(a + b))
    return a, b, turn


def blend_controls(c, a, b, d):
    """(M, 7, 4) control points of the blends at corners c with unit leg tangents a, b and zone lengths d."""
    k = np.arange(3, -1, -1) / 3.0
    side_a = sphere.exp_map(c[:, None], (d[:, None] * k)[..., None] * a[:, None])   # x_0 … x_3 = c
    side_b = sphere.exp_map(c[:, None], (d[:, None] * k[::-1][1:])[..., None] * b[:, None])  # x_4 … x_6
    return np.concatenate([side_a, side_b], axis=1)


def _leg_distance(x, c, t):
    """S³ distance from points x (M, K, 4) to the geodesic arcs from c (M, 4) along unit tangents t, of any
    length ≥ the zone (the part of the arc beyond c excluded): the projection onto the arc's plane."""
    along = sphere.dot(x, t[:, None])
    at_c = sphere.dot(x, c[:, None])
    inside = along >= 0
    r = np.hypot(along, at_c)
    return np.where(inside, np.arccos(np.clip(r, 0.0, 1.0)),
                    2.0 * np.arctan2(sphere.norm(x - c[:, None]), sphere.norm(x + c[:, None])))


def corner_deviation(c, a, b, d):
    """Rotation angles (rad): from each corner to the middle of its blend, and the largest distance of the
    blend's check points from the two legs; the first bounds the second, the larger is the zone's deviation."""
    ctrl = blend_controls(c, a, b, d)
    mid = de_casteljau(ctrl, np.full(len(c), 0.5))[0]
    to_corner = 2.0 * sphere.distance(mid, c)
    t = np.linspace(0.0, 1.0, CHECK_POINTS)
    pts = de_casteljau(ctrl[:, None], t[None, :])[0]
    to_legs = np.minimum(_leg_distance(pts, c, a), _leg_distance(pts, c, b)).max(axis=1)
    return to_corner, 2.0 * to_legs


def zone_lengths(q, max_deviation, stops=()):
    """The :class:`Zones` of aligned waypoints ``q`` (N, 4) for a deviation bound (rotation angle, rad; one,
    or one per waypoint).

    Zone lengths start from the planar estimate d = 8δ/(5 sin(ψ/2)) (S³ units: δ/2 over 5/16 sin(ψ/2)), are
    capped at half of each neighbouring leg, and corrected by a secant step on the exact deviation, then
    shortened until the exact deviation is within the bound (a few rounds; the deviation is nearly linear in
    d). ``stops`` are waypoint indices where the motion rests anyway (dwells).
    """
    n = len(q)
    length, used, stop = np.zeros(n), np.zeros(n), np.zeros(n, bool)
    stop[[0, -1]] = True
    if n < 3:
        return Zones(length, used, stop)
    legs = sphere.distance(q[:-1], q[1:])
    a, b, turn = corner_tangents(q)
    limit = np.broadcast_to(np.asarray(max_deviation, float), (n,))[1:-1]
    inner = (turn <= REVERSAL) & (limit > 0)
    for s in stops:
        if 0 < s < n - 1:
            inner[s - 1] = False
    cap = 0.5 * np.minimum(legs[:-1], legs[1:])
    bound = limit * (1.0 - MARGIN)
    d = np.where(inner, np.minimum(cap, 8.0 * bound / (5.0 * np.maximum(np.sin(turn / 2), 1e-12))), 0.0)
    c = q[1:-1]
    act = np.flatnonzero(inner & (d > 0))
    dev = np.zeros(n - 2)
    for _ in range(8):
        if not len(act):
            break
        mid, legs_dev = corner_deviation(c[act], a[act], b[act], d[act])
        e = np.maximum(mid, legs_dev)
        dev[act] = e
        over = e > bound[act]
        # a secant step through the origin (e ∝ d to first order), never beyond the cap
        grow = (~over) & (d[act] < cap[act]) & (e < bound[act] * (1 - 1e-6))
        scale = np.where(over | grow, bound[act] / np.maximum(e, 1e-300), 1.0)
        scale = np.where(over, scale * (1 - 1e-7), scale)
        if not (over.any() or grow.any()):
            break
        d[act] = np.minimum(cap[act], d[act] * scale)
    # what remains over the bound after the rounds (none in practice) is shortened until it holds
    for _ in range(60):
        if not len(act):
            break
        mid, legs_dev = corner_deviation(c[act], a[act], b[act], d[act])
        dev[act] = np.maximum(mid, legs_dev)
        over = dev[act] > bound[act]
        if not over.any():
            break
        d[act[over]] *= 0.9
    length[1:-1], used[1:-1] = d, dev
    stop[1:-1] = ~inner | (d <= 0)
    return Zones(length, used, stop)


@dataclasses.dataclass(frozen=True)
class BlendedPath:
    """A rest-to-rest stretch of the blended polygon: the curve (knots in S³ arc length from 0), the knots
    the timing grid starts from (``grid_u``) and the positions of the waypoints among them."""

    spline: BezierSpline
    grid_u: np.ndarray
    waypoint_index: np.ndarray


def _leg_controls(p, q, lo, hi, pieces):
    """Degree-6 Bézier segments along the geodesic from p to q covering the arc from lo to hi (S³ rad from p)."""
    e = sphere.log_map(p, q)
    e /= np.linalg.norm(e)
    s = lo + (hi - lo) * np.arange(pieces * DEGREE + 1) / (pieces * DEGREE)
    pts = np.cos(s)[:, None] * p + np.sin(s)[:, None] * e
    return np.stack([pts[k * DEGREE:(k + 1) * DEGREE + 1] for k in range(pieces)])


def blended_path(q, zones: Zones, grid_per_blend=4) -> BlendedPath:
    """The path through the stretch ``q`` (its first and last waypoints are its ends) with ``zones`` of the
    same waypoints (their ``length``; the ends' are 0)."""
    n = len(q)
    d = zones.length
    legs = sphere.distance(q[:-1], q[1:])
    a, b, _ = corner_tangents(q) if n > 2 else (None, None, None)
    blocks, spans, grid, index = [], [], [0.0], [0]
    u = 0.0
    for i in range(n - 1):
        lo, hi = d[i], legs[i] - d[i + 1]
        if hi - lo > 1e-15 * max(legs[i], 1.0):
            pieces = max(1, int(np.ceil((hi - lo) / MAX_LEG - 1e-9)))
            blocks.append(_leg_controls(q[i], q[i + 1], lo, hi, pieces))
            spans += [(hi - lo) / pieces] * pieces
            grid += list(u + (hi - lo) * np.arange(1, pieces + 1) / pieces)
            u += hi - lo
        if i + 1 < n - 1 and d[i + 1] > 0:
            j = i  # corner index among the interior waypoints
            blocks.append(blend_controls(q[i + 1][None], a[j][None], b[j][None], d[i + 1:i + 2]))
            spans.append(2.0 * d[i + 1])
            grid += list(u + 2.0 * d[i + 1] * np.arange(1, grid_per_blend + 1) / grid_per_blend)
            index.append(len(grid) - 1 - grid_per_blend // 2)
            u += 2.0 * d[i + 1]
        elif i + 1 < n - 1:
            index.append(len(grid) - 1)  # a straight continuation: the waypoint is on the path
    index.append(len(grid) - 1)
    ctrl = np.concatenate(blocks, axis=0)
    knots = np.concatenate([[0.0], np.cumsum(spans)])
    spline = BezierSpline(ctrl, knots, info={"method": "blended", "degree": DEGREE})
    grid = np.asarray(grid)
    grid[-1] = knots[-1]
    return BlendedPath(spline, grid, np.asarray(index, dtype=int))


def stretches(q, zones: Zones):
    """The rest-to-rest stretches between the stops of ``zones``: ``(lo, hi, BlendedPath)`` for waypoints
    lo … hi, each resting at both ends."""
    cuts = np.flatnonzero(zones.stop)
    out = []
    for lo, hi in zip(cuts[:-1].tolist(), cuts[1:].tolist(), strict=True):
        length = zones.length[lo:hi + 1].copy()
        length[[0, -1]] = 0.0
        out.append((lo, hi, blended_path(q[lo:hi + 1], dataclasses.replace(zones, length=length))))
    return out
