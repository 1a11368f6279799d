r"""A spherical Bézier spline as one polynomial per piece: the fast evaluator, bounded against de Casteljau.

The differentiated de Casteljau recursion (:mod:`trajgen.curves.casteljau`) is exact but costs a few
microseconds per sample. Each segment of a spline is an analytic function of its local parameter, so a
polynomial of moderate degree reproduces it to rounding; evaluating that is a power basis and a matrix
product per sample.

The fit
-------
A piece covers ``t_a ≤ t ≤ t_b`` of one segment, with s ∈ [−1, 1], t = t_a + (t_b − t_a)(s + 1)/2. Its
polynomial p(s) = Σ_{k≤D} c_k T_k(s) (Chebyshev, degree D = 5 + 3 :data:`INTERIOR` = 20) takes the exact jet
at both ends and at the interior nodes s_i (the zeros of the Jacobi polynomial P^{(1,1)}_{INTERIOR}):

.. math::  p^{(j)}(±1) = β^{(j)}(±1),\qquad p^{(j)}(s_i) = β^{(j)}(s_i),\qquad j = 0, 1, 2,

β the exact de Casteljau curve, derivatives with respect to s. Interpolating the derivatives themselves
(rather than only values) keeps their own relative precision: no derivative of the fit is a difference of
rounded values. Both ends take the exact jet, so neighbouring pieces have the same value, first and second
derivative at their common point: wherever the spline is C² the polynomial form is C² to rounding, and
wherever it is not (G² joints of the paper's construction) it has the same jumps.

The exact jets are computed in a frame where the segment starts at ±e₀: the control points are reflected
by the Householder matrix H with H x₀ = ±e₀ (an isometry, so the reflected curve is H β). There the
components along the motion are small numbers with small absolute rounding, so a segment that moves a few
micro-radians keeps the relative precision of its motion; the coefficients are reflected back, so no sample
pays for the frame.

Error control (a posteriori, per piece)
---------------------------------------
The interpolation error is dominated by the first Chebyshev modes the degree cannot hold. For a mode
T_k, k = D + 1, D + 2, the scheme above leaves the error T_k − I T_k (I the interpolation), whose j-th derivative has the maximum
G_{k,j} (computed once, :func:`_error_kernel`); the coefficient of that mode is estimated by the largest of
the two last computed ones, m = max(|c_{D−1}|, |c_D|) (the coefficients of these analytic curves decay faster
than geometrically, so this over-estimates it). A piece is accepted when

.. math::  m\,G_{·,0} ≤ \text{TOL}_0,\qquad m\,G_{·,j} ≤ \text{TOL}_{rel}\,\max(S_j, S_{floor})\quad (j = 1, 2),

with S_j the size of p^{(j)} on the piece (ends and middle); otherwise it is halved and fitted again, up to
:data:`MAX_HALVINGS` times, after which it is left to the exact recursion (:attr:`PolynomialSpline.exact`).

Evaluation
----------
Coefficients are stored in the monomial basis of s, one row per order and component (orders 0 … 3, scaled to
derivatives with respect to the spline parameter u), so a sample costs one power basis s⁰ … s^D and a
d(order + 1) × (D + 1) product; samples are grouped in blocks of one piece and multiplied as a batch, in
chunks that stay in cache.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.polynomial import chebyshev as cheb
from scipy.special import roots_jacobi

from trajgen.curves import casteljau, jet_casteljau
from trajgen.errors import InputError

#: interior nodes of a piece and the order of the exact jet taken at each (degree 5 + interior·(jet + 1))
INTERIOR = 5
JET = 2
#: accepted (estimated) error of the values; the curve lies on the unit sphere
TOL_VALUE = 5e-13
#: accepted (estimated) error of the first and second derivatives, relative to their size on the piece
TOL_RELATIVE = 5e-10
#: derivative sizes (per unit of s) below this count as this size: rounding, not motion
SIZE_FLOOR = 1e-6
MAX_HALVINGS = 6
#: samples of one piece multiplied together, and samples per chunk (in cache)
_BLOCK = 32
_CHUNK = 1 << 13
MAX_ORDER = 3
#: rows per block of the products with the scheme's small matrices (:func:`_solve`, :func:`_monomials`)
_PRODUCT_ROWS = 512


# --------------------------------------------------------------------------- the interpolation scheme
def _chebyshev_rows(s, order, degree):
    """d^order T_k / ds^order at points s, k = 0 … degree: (len(s), degree + 1)."""
    eye = np.eye(degree + 1)
    return np.stack([cheb.chebval(s, cheb.chebder(eye[k], order) if order else eye[k])
                     for k in range(degree + 1)], axis=-1)


def _rows(nodes, jet, degree):
    """Condition rows, order-major: for j = 0, 1, 2 the j-th derivative at −1, +1 and (j ≤ ``jet``) the
    interior ``nodes``; the order of :func:`_data`."""
    ends = np.array([-1.0, 1.0])
    return np.vstack([_chebyshev_rows(np.concatenate([ends, nodes]) if j <= jet else ends, j, degree)
                      for j in range(3)])


def _error_kernel(sch_nodes, jet, degree, inverse):
    """G[j] = max over modes k = D+1, D+2 of max_s |d^j/ds^j (T_k − I T_k)|, j = 0 … 3."""
    s = np.cos(np.linspace(0.0, np.pi, 4001))
    big = degree + 2
    rows = _rows(sch_nodes, jet, big)
    g = np.zeros(MAX_ORDER + 1)
    for k in (degree + 1, degree + 2):
        mode = np.eye(big + 1)[k]
        err = mode.copy()
        err[: degree + 1] -= inverse @ rows[:, k]
        for j in range(MAX_ORDER + 1):
            g[j] = max(g[j], np.abs(cheb.chebval(s, cheb.chebder(err, j) if j else err)).max())
    return g


def _monomial_maps(degree):
    """(order + 1, D + 1, D + 1): Chebyshev coefficients → monomial coefficients of d^j p/ds^j."""
    to_poly = np.zeros((degree + 1, degree + 1))
    for k in range(degree + 1):
        col = cheb.cheb2poly(np.eye(degree + 1)[k])
        to_poly[: len(col), k] = col
    maps = []
    for j in range(MAX_ORDER + 1):
        der = np.zeros((degree + 1, degree + 1))
        for i in range(degree + 1 - j):
            der[i, i + j] = math.perm(i + j, j)
        maps.append(der @ to_poly)
    return np.stack(maps)


@dataclasses.dataclass(frozen=True)
class _Scheme:
    """Interior nodes s_i, the jet order taken there, and the precomputed matrices of the fit."""

    degree: int
    nodes: np.ndarray
    jet: int
    conditions: np.ndarray
    inverse: np.ndarray
    error: np.ndarray
    monomial: np.ndarray
    #: the conditions among the (order, point) pairs of :func:`_data` (all of them when ``jet`` is 2)
    select: np.ndarray


def scheme(interior=INTERIOR, jet=JET) -> _Scheme:
    """The fit with ``interior`` nodes inside the piece, the zeros of the Jacobi polynomial P^{(1,1)}_interior."""
    key = (interior, jet)
    if key not in _SCHEMES:
        degree = 5 + interior * (jet + 1)
        nodes = roots_jacobi(interior, 1.0, 1.0)[0]
        cond = _rows(nodes, jet, degree)
        inv = np.linalg.inv(cond)
        points = 2 + interior
        select = np.array([j * points + i for j in range(3) for i in range(points if j <= jet else 2)])
        _SCHEMES[key] = _Scheme(degree, nodes, jet, cond, inv, _error_kernel(nodes, jet, degree, inv),
                                _monomial_maps(degree), select)
    return _SCHEMES[key]


_SCHEMES: dict[tuple[int, int], _Scheme] = {}


# --------------------------------------------------------------------------- the fit
def _householder(x0):
    """H (S, d, d) with H x₀ = −sign(x₀[0]) e₀; w = x₀ + sign(x₀[0]) e₀ has no cancellation."""
    sign = np.where(x0[:, 0] >= 0, 1.0, -1.0)
    w = x0.copy()
    w[:, 0] += sign
    ww = np.einsum("ij,ij->i", w, w)  # 2(1 + |x₀[0]|) ≥ 2
    return np.eye(x0.shape[1]) - 2.0 * w[:, :, None] * w[:, None, :] / ww[:, None, None]


def _jets(frame_ctrl, seg, t):
    """Exact β, β′, β″ (t-derivatives) of the segments ``seg`` (P,) at local parameters ``t`` (P, m): (3, d, P, m)."""
    count, m = t.shape
    jets = casteljau.evaluate(frame_ctrl, t.ravel(), 2, segment=np.repeat(seg, m))
    # the kernel's results are (N, d) views of component-major (d, N) storage: reshape that storage
    return np.stack([j.T.reshape(-1, count, m) for j in jets])


def _end_jets(frame_ctrl):
    """β, β′, β″ (t-derivatives) at t = 0 and t = 1 of every segment: (3, d, S, 2). At an end the recursion
    has a closed form (:func:`trajgen.curves.jet_casteljau.start_jet`, which agrees with it to rounding); the
    end t = 1 is the start of the reversed segment, whose odd derivatives change sign."""
    out = np.empty((3, frame_ctrl.shape[-1], frame_ctrl.shape[0], 2))
    for side, ctrl in enumerate((frame_ctrl, frame_ctrl[:, ::-1])):
        for j, jet in enumerate(jet_casteljau.start_jet(ctrl)[:3]):
            np.multiply(jet.T, -1.0 if side and j == 1 else 1.0, out=out[j, :, :, side])
    return out


def _data(ends, inner, half, sch):
    """The conditions (P·d, D+1) per unit of s, row p·d + i for component i of piece p, from the end jets
    ``ends`` (3, d, P, 2) and the interior ones ``inner`` (3, d, P, nodes), both t-derivatives."""
    pts = np.concatenate([ends, inner], axis=3)
    pts *= (half[None, :] ** np.arange(3)[:, None])[:, None, :, None]  # d/ds = (t_b − t_a)/2 · d/dt
    data = pts.transpose(2, 1, 0, 3).reshape(len(half) * pts.shape[1], -1)
    return data if sch.jet == 2 else data[:, sch.select]


def _solve(data, sch):
    """Chebyshev coefficients (P·d, D+1) of the interpolant of ``data``, with one step of refinement: the
    conditions hold to rounding. In blocks of ``_PRODUCT_ROWS`` rows on the usable cores
    (:func:`~trajgen.curves.casteljau.run_blocks`): one product this narrow is split by BLAS over threads
    of its own, whose start and spinning cost more than the product on a busy machine; a block is below
    the size at which it does, and each row is the same dot products either way."""
    c = np.empty_like(data)

    def run(lo):
        rows = slice(lo, lo + _PRODUCT_ROWS)
        block = data[rows] @ sch.inverse.T
        block += (data[rows] - block @ sch.conditions.T) @ sch.inverse.T
        c[rows] = block

    casteljau.run_blocks(run, range(0, len(data), _PRODUCT_ROWS))
    return c


def _monomials(c, scale, sch, dim):
    """Monomial coefficients (P, MAX_ORDER + 1, d, D+1) of every order per unit of u from the Chebyshev
    ones ``c`` (P·d, D+1) and ``scale`` (P, MAX_ORDER + 1), the powers of du/ds per piece; in blocks of
    pieces, as :func:`_solve`."""
    pieces, rows = len(scale), sch.degree + 1
    coef = np.empty((pieces, MAX_ORDER + 1, dim, rows))
    step = max(1, _PRODUCT_ROWS // dim)

    def run(lo):
        block = slice(lo, lo + step)
        part = c[lo * dim: (lo + step) * dim]
        for j in range(MAX_ORDER + 1):
            np.multiply((part @ sch.monomial[j].T).reshape(-1, dim, rows), scale[block, j, None, None],
                        out=coef[block, j])

    casteljau.run_blocks(run, range(0, pieces, step))
    return coef


def _accepted(c, ends, half, dim, sch):
    """The a-posteriori test of the module docstring, per piece, from the Chebyshev coefficients ``c``
    (P·d, D+1) in the reflected frame. Components 1… are the tangent directions at
    the reflected start ±e₀; the first one changes only at second order there and is held to size-1 tolerances."""
    deg = sch.degree
    tail = np.abs(c[:, deg - 1:deg + 1]).reshape(-1, dim, 2)
    tan = np.sqrt((tail[:, 1:] ** 2).sum(1)).max(-1)
    first = tail[:, 0].max(-1)
    ok = np.maximum(tan, first) * sch.error[0] <= TOL_VALUE
    mids = np.empty((2, len(c)))  # p′(0), p″(0) per row

    def run(lo):  # in blocks of rows, as in _solve
        rows = slice(lo, lo + _PRODUCT_ROWS)
        for j in (1, 2):
            np.matmul(c[rows], sch.monomial[j][0], out=mids[j - 1, rows])

    casteljau.run_blocks(run, range(0, len(c), _PRODUCT_ROWS))
    for j in (1, 2):
        mid = mids[j - 1].reshape(-1, dim)  # p^(j)(0)
        size = np.maximum(np.linalg.norm(mid, axis=1), np.linalg.norm(ends[j], axis=0).max(-1) * half**j)
        ok &= tan * sch.error[j] <= TOL_RELATIVE * np.maximum(size, SIZE_FLOOR)
        ok &= first * sch.error[j] <= TOL_RELATIVE * np.maximum(size, 1.0)
    return ok


def _fit_pieces(frame_ctrl, sch):
    """Pieces (seg, t_a, t_b), their Chebyshev coefficients (P, d, D+1) per unit of s in the reflected frame,
    and which are left to the exact recursion."""
    segments, dim = frame_ctrl.shape[0], frame_ctrl.shape[-1]
    seg = np.arange(segments)
    ta, tb = np.zeros(segments), np.ones(segments)
    nodes = 0.5 * (sch.nodes + 1.0)
    ends = _end_jets(frame_ctrl)
    inner = _jets(frame_ctrl, seg, np.broadcast_to(nodes, (segments, len(nodes))))
    kept = []
    for level in range(MAX_HALVINGS + 1):
        half = 0.5 * (tb - ta)
        if level:
            inner = _jets(frame_ctrl, seg, ta[:, None] + (tb - ta)[:, None] * nodes)
        c = _solve(_data(ends, inner, half, sch), sch)
        ok = _accepted(c, ends, half, dim, sch)
        last = level == MAX_HALVINGS
        take = np.ones_like(ok) if last else ok  # the last round keeps all, failures for the exact recursion
        kept.append((seg[take], ta[take], tb[take], c.reshape(len(seg), dim, -1)[take], ~ok[take]))
        bad = ~ok
        if last or not bad.any():
            break
        # halve: the children share the parent's end jets and one new jet at the middle
        seg, ta, tb, ends = seg[bad], ta[bad], tb[bad], ends[:, :, bad]
        mid = 0.5 * (ta + tb)
        mid_jet = _jets(frame_ctrl, seg, mid[:, None])[..., 0]
        ends = np.stack([ends[..., 0], mid_jet, mid_jet, ends[..., 1]], axis=-1).reshape(3, dim, -1, 2)
        seg = np.repeat(seg, 2)
        ta, tb = np.column_stack([ta, mid]).ravel(), np.column_stack([mid, tb]).ravel()
    seg, ta, tb, c, exact = (np.concatenate([k[i] for k in kept]) for i in range(5))
    if len(kept) > 1:
        order = np.lexsort((ta, seg))
        seg, ta, tb, c, exact = seg[order], ta[order], tb[order], c[order], exact[order]
    return seg, ta, tb, c, exact


@dataclasses.dataclass(frozen=True)
class PolynomialSpline:
    """A :class:`~trajgen.curves.piecewise.BezierSpline` as one polynomial per piece (see the module docstring).

    Same ``knots`` and ``derivatives(u, order)`` / ``evaluate(u, order)`` as the spline it was fitted to,
    orders 0 … 3. Built by :meth:`fit` (or ``BezierSpline.fast()``).

    Attributes
    ----------
    knots : (r+1,) the spline's knots.
    breaks : (P+1,) piece boundaries in u (the knots and the points where segments were halved).
    coef : (P, 4d, D+1) monomial coefficients in s: row j·d + i holds component i of d^j β / du^j, j = 0 … 3.
    exact : (P,) pieces left to the exact recursion (normally none: the bound holds either way).
    source : the fitted spline.
    info : degree, pieces, halvings, exact pieces.
    """

    knots: np.ndarray
    breaks: np.ndarray
    coef: np.ndarray
    exact: np.ndarray
    source: object = dataclasses.field(repr=False)
    info: dict = dataclasses.field(default_factory=dict)

    @classmethod
    def fit(cls, spline, interior=INTERIOR, jet=JET) -> PolynomialSpline:
        sch = scheme(interior, jet)
        ctrl = spline.control_points
        dim = ctrl.shape[-1]
        frame = _householder(ctrl[:, 0])
        frame_ctrl = np.matmul(ctrl, frame)  # H symmetric: rows x_j H = (H x_j)ᵀ
        seg, ta, tb, c, exact = _fit_pieces(frame_ctrl, sch)
        knots = spline.knots
        h = np.diff(knots)[seg]
        breaks = np.append(knots[seg] + h * ta, knots[-1])
        # back to the spline's frame (per piece), then monomials of every order per unit of u, rows (order, d)
        rows = sch.degree + 1
        c = np.matmul(frame[seg], c).reshape(-1, rows)  # H c: (P·d, D+1)
        scale = (0.5 * h * (tb - ta))[:, None] ** -np.arange(MAX_ORDER + 1.0)
        coef = _monomials(c, scale, sch, dim).reshape(len(seg), -1, rows)
        halvings = np.round(np.log2(1.0 / (tb - ta))).astype(int)
        info = {"degree": sch.degree, "pieces": len(seg), "segments": spline.segments,
                "exact_pieces": int(exact.sum()), "peak_halvings": int(halvings.max())}
        return cls(knots, breaks, coef, exact, spline, info)

    @property
    def segments(self) -> int:
        return len(self.knots) - 1

    @property
    def dim(self) -> int:
        return self.coef.shape[1] // (MAX_ORDER + 1)

    # ------------------------------------------------------------------ evaluation
    def derivatives(self, u, order=2):
        """[β(u), β′(u), …] up to ``order`` ≤ 3, each u.shape + (d,); u is clipped to the knot range."""
        if order not in range(MAX_ORDER + 1):
            raise InputError(f"derivative order must be 0 to {MAX_ORDER}, got {order}")
        u = np.asarray(u, float)
        flat = u.reshape(-1)
        n, dim = flat.shape[0], self.dim
        perm = None
        if n > 1 and np.any(flat[1:] < flat[:-1]):
            perm = np.argsort(flat, kind="stable")
            flat = flat[perm]
        if n and (flat[0] < self.knots[0] or flat[-1] > self.knots[-1]):  # sorted: the ends bound the rest
            flat = np.clip(flat, self.knots[0], self.knots[-1])
        # sorted samples: piece p holds breaks[p] ≤ u < breaks[p+1] (the last piece its end too)
        bounds = np.concatenate([[0], np.searchsorted(flat, self.breaks[1:-1], side="left"), [n]])
        # component-major, returned as (n, d) views: callers that take components read contiguous memory
        out = np.empty(((order + 1) * dim, n))
        if n:
            _evaluate_sorted(flat, bounds, self.breaks, self.coef, out)
        for p in np.flatnonzero(self.exact):
            lo, hi = bounds[p], bounds[p + 1]
            if hi > lo:
                out[:, lo:hi] = np.hstack(self.source.derivatives(flat[lo:hi], order)).T
        if perm is not None:
            # back to the callers' order, gathered by the inverse permutation (a scatter of whole columns is
            # several times slower)
            inverse = np.empty_like(perm)
            inverse[perm] = np.arange(n)
            out = np.take(out, inverse, axis=1)
        return [out[j * dim:(j + 1) * dim].T.reshape(u.shape + (dim,)) for j in range(order + 1)]

    def evaluate(self, u, order=0):
        """β(u) (order 0) or its derivative of order 1, 2 or 3."""
        return self.derivatives(u, order)[order]

    __call__ = evaluate


def _evaluate_sorted(u, bounds, breaks, coef, out):
    """out[:, i] = Σ_k coef[p, :ncol, k] s_i^k for sorted u, piece p from ``bounds``: blocks of one piece, batched.

    A block holds up to :data:`_BLOCK` samples of one piece; a short block repeats its last sample and only
    its first ``size`` results are kept. Powers are laid out (D+1, blocks, lanes), so each power is one
    contiguous product and the matrix product reads them in place; the kept columns are gathered by ``take``.
    """
    ncol = out.shape[0]
    rows = coef.shape[2]
    used = np.flatnonzero(bounds[1:] > bounds[:-1])
    starts, stops = bounds[used], bounds[used + 1]
    blocks = -(-(stops - starts) // _BLOCK)
    run = np.repeat(np.arange(len(used)), blocks)
    first = starts[run] + _BLOCK * (np.arange(len(run)) - np.repeat(np.cumsum(blocks) - blocks, blocks))
    size = np.minimum(stops[run] - first, _BLOCK)
    block_piece = used[run]
    # s = (u − start)·2/width − 1 rather than (u − middle)·2/width: at a piece's start (a knot, a waypoint) s is
    # −1 exactly, as the recursion's local t is 0 there, so a waypoint's sample is its value to rounding even
    # where the motion is so fast that the rounding of u − middle alone would move it
    start = breaks[:-1]
    inv_half = 2.0 / (breaks[1:] - breaks[:-1])
    lane = np.arange(_BLOCK)
    per_chunk = max(1, _CHUNK // _BLOCK)
    cols = coef[:, :ncol]

    def run_chunk(lo):
        hi = min(lo + per_chunk, len(run))
        p, count = block_piece[lo:hi], size[lo:hi, None]
        powers = np.empty((rows, hi - lo, _BLOCK))
        powers[0] = 1.0
        s = powers[1]
        np.subtract(u[first[lo:hi, None] + np.minimum(lane, count - 1)], start[p][:, None], out=s)
        s *= inv_half[p][:, None]
        s -= 1.0
        for k in range(2, rows):
            np.multiply(powers[k - 1], s, out=powers[k])
        res = np.empty((ncol, hi - lo, _BLOCK))
        np.matmul(cols[p], powers.transpose(1, 0, 2), out=res.transpose(1, 0, 2))
        a, b = first[lo], first[hi - 1] + size[hi - 1]
        flat = res.reshape(ncol, -1)
        if b - a == flat.shape[1]:
            out[:, a:b] = flat
        else:
            out[:, a:b] = np.take(flat, np.flatnonzero(lane < count), axis=1, mode="clip")

    casteljau.run_blocks(run_chunk, range(0, len(run), per_chunk))
