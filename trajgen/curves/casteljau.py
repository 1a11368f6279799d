r"""The generalized de Casteljau recursion on S^m, differentiated exactly.

Each level replaces neighbouring points a, b by ς(t, a, b) = A a + B b with the weights

.. math::  B = W(t, θ),\quad A = W(1 − t, θ),\qquad W(s, θ) = \frac{\sin sθ}{\sin θ},\quad θ = d(a, b).

At level 1 the end points are control points and θ is a constant of the segment. Above it a and b move
with t, so the weights are differentiated through both arguments: with ṡ = ±1,

.. math::  \dot B = ṡ W_s + W_θ \dot θ,\qquad
           \ddot B = W_{ss} + 2 ṡ W_{sθ} \dot θ + W_{θθ} \dot θ^2 + W_θ \ddot θ,

where W_s = θ cos sθ / sin θ, W_ss = −θ² W, W_θθ = (1 − s²) W − 2 cot θ · W_θ. The distance is
differentiated through d = |e| = 2 sin(θ/2), e = a − b, with θ = 2 atan2(|a − b|, |a + b|), which keeps full
relative precision for close points and near π: d′ = ⟨ê, e′⟩, d″ = (|e′ − d′ê|² + ⟨e, e″⟩)/d. Because θ is only Lipschitz where a and b meet,
the products W_θ θ′ and W_θ θ″ are formed as (W_θ/θ)·(θθ′) and (W_θ/θ)·(θθ″), with the series

.. math::  W_θ/θ = s[(1 − s²)/3 + θ²(7/90 − s²/9 + s⁴/30)] + O(θ⁴),\qquad
           W_{sθ} = θ(1 − 3s²)/3 + θ³(7/90 − s²/3 + s⁴/6) + O(θ⁵)

below θ = 10⁻³, so coincident points (a rest end, a dwell) give the exact limit and never NaN.

The third derivative is computed by :mod:`trajgen.curves.jet_casteljau` (the same recursion in Taylor
arithmetic, written in θ² so that no product needs care), which keeps these closed forms, the plan's hot
path, free of the extra terms.

Arrays are laid out component-major, (dim, k, samples), and processed in blocks that stay in cache.
"""

from __future__ import annotations

import concurrent.futures
import os
import threading

import numpy as np

from trajgen.cores import usable_cores
from trajgen.curves import jet_casteljau
from trajgen.errors import InputError
from trajgen.geometry.sphere import dot_rows

_BLOCK = 1 << 13
_SMALL = 1e-3
#: threads of the block evaluation: one per core this process may use
_WORKERS = usable_cores()


def _weight_pair(t, theta, sin_th, cos_th, order, th1=None, thth1=None, thth2=None):
    r"""Jets of A = W(1 − t, θ) and B = W(t, θ) along t (ṡ = −1 and +1); see the module docstring.

    ``t`` is (N,) and broadcasts against the (k, N) level arrays, so what depends on s alone costs one row.
    ``th1`` is None for a constant θ (level 1). The closed forms are evaluated with safe denominators and
    the entries with θ below 10⁻³ are then replaced by their series (only when there are any: this is the
    hot loop, and ``np.where`` costs more than a multiplication). With W_sθ = K cos sθ − sθ·W,
    K = (1 − θ cot θ)/sin θ, and W_θθ = (1 − s²) W − 2θ cot θ · W_θ/θ, the second derivative is gathered as

    .. math::  \ddot B = W\,[θ'^2 (1 − s^2) − θ^2] + (W_θ/θ)\,[θθ'' − 2θ\cot θ\,θ'^2] + 2ṡθ' W_{sθ}.
    """
    small = theta < _SMALL
    any_small = bool(small.any())
    inv_sin = 1.0 / (np.where(small, 1.0, sin_th) if any_small else sin_th)
    tth = t * theta
    sb = np.sin(tth)
    if theta.max() < 1.0:  # cos tθ ≥ cos 1 > 0.54: the root is as exact as np.cos, at a tenth of the cost
        cb = np.sqrt(1.0 - sb * sb)
    else:
        cb = np.cos(tth)
    sa = sin_th * cb - cos_th * sb  # sin((1 − t)θ)
    ca = cos_th * cb + sin_th * sb  # cos((1 − t)θ)
    if order > 0:
        th_over_sin = theta * inv_sin
        if any_small:
            th_over_sin[small] = (1 + theta**2 / 6)[small]
    if th1 is not None:
        inv_sin2_th = inv_sin * inv_sin / (np.where(small, 1.0, theta) if any_small else theta)
        if order > 1:
            th_sq, th1_sq = theta * theta, th1 * th1
            k_st = inv_sin - theta * cos_th * inv_sin * inv_sin  # K
            g_q = thth2 - (2 * cos_th) * th_over_sin * th1_sq  # θθ'' − 2θ cot θ · θ'²
            two_th1 = 2 * th1
    out = []
    for s, sth, ss, cs, ds in ((1 - t, theta - tth, sa, ca, -1.0), (t, tth, sb, cb, 1.0)):
        w = ss * inv_sin
        if any_small:
            w[small] = (s * (1 + theta**2 * (1 - s * s) / 6))[small]
        jet = [w]
        if order == 0:
            out.append(jet)
            continue
        w_s = cs * th_over_sin
        if th1 is None:  # constant θ
            jet.append(w_s if ds > 0 else -w_s)
            if order > 1:
                jet.append(-(theta**2) * w)
            out.append(jet)
            continue
        s2 = s * s
        q = (s * cs * sin_th - ss * cos_th) * inv_sin2_th  # W_θ / θ
        if any_small:
            q[small] = (s * ((1 - s2) / 3 + theta**2 * (7 / 90 - s2 / 9 + s2 * s2 / 30)))[small]
        jet1 = q * thth1
        if ds > 0:
            jet1 += w_s
        else:
            jet1 -= w_s
        jet.append(jet1)
        if order > 1:
            w_st = cs * k_st
            w_st -= sth * w
            if any_small:
                w_st[small] = (theta * (1 - 3 * s2) / 3 + theta**3 * (7 / 90 - s2 / 3 + s2 * s2 / 6))[small]
            jet2 = th1_sq * (1 - s2)
            jet2 -= th_sq
            jet2 *= w
            jet2 += q * g_q
            w_st *= two_th1
            if ds > 0:
                jet2 += w_st
            else:
                jet2 -= w_st
            jet.append(jet2)
        out.append(jet)
    return out


def _chord_angle(e, s):
    """d = |a − b|, cos(θ/2) = |a + b|/2 and θ from e = a − b, s = a + b (vectors along the first axis).

    |a + b| = 2 cos(θ/2): the arctangent of d/|a + b| keeps full precision at both ends of [0, π] (arcsin
    loses it near π), at half the cost of atan2; the antipode (|a + b| = 0) gives π, not a division by zero.
    """
    d = np.sqrt(dot_rows(e, e))
    cs = np.sqrt(dot_rows(s, s))
    theta = 2 * np.arctan(d / np.maximum(cs, 1e-300))
    return d, 0.5 * cs, theta


def _legs(ctrl):
    """θ, sin θ, cos θ of the control legs of ``ctrl`` (dim, n+1, N): (3, n, N), constant along each segment."""
    d, ch, theta = _chord_angle(ctrl[:, :-1] - ctrl[:, 1:], ctrl[:, :-1] + ctrl[:, 1:])
    return np.stack([theta, d * ch, ch * ch - 0.25 * d * d])


def _distance_jet(a, b, order):
    """θ = d(a, b) and the products θ′, θθ′, θθ″ for moving end points (jets of (dim, k, N) arrays)."""
    e0 = a[0] - b[0]
    s0 = a[0] + b[0]
    d, ch, theta = _chord_angle(e0, s0)
    trig = d * ch, ch * ch - 0.25 * d * d  # sin θ = 2 sin(θ/2) cos(θ/2), cos θ = cos²(θ/2) − sin²(θ/2)
    if order == 0:
        return theta, trig, None, None, None
    zero = d == 0
    any_zero = bool(zero.any())
    d_safe = np.where(zero, 1.0, d) if any_zero else d
    e1 = a[1] - b[1]
    e1e1 = dot_rows(e1, e1)
    d1 = dot_rows(e0, e1) / d_safe
    th_over_d = theta / d_safe
    if any_zero:  # coincident end points: θ′ is the speed of separation, θ/d → 1
        d1[zero] = np.sqrt(e1e1[zero])
        th_over_d[zero] = 1.0
    inv_ch = 1.0 / ch
    th1 = d1 * inv_ch
    thth1 = theta * th1
    thth2 = None
    if order > 1:
        e2 = a[2] - b[2]
        perp2 = np.maximum(e1e1 - d1 * d1, 0.0)
        dd2 = th_over_d * (perp2 + dot_rows(e0, e2))  # θ·d″
        thth2 = (dd2 + theta * d * d1 * d1 * 0.25 * inv_ch * inv_ch) * inv_ch
        if any_zero:
            thth2[zero] = 0.0
    return theta, trig, th1, thth1, thth2


def _combine(wa, wb, a, b, order):
    """Jets of A a + B b (products formed in place: this is the hot loop)."""
    out = [wa[0] * a[0]]
    tmp = np.empty_like(out[0])
    out[0] += np.multiply(wb[0], b[0], out=tmp)
    moving = len(a) > 1
    if order > 0:
        c1 = wa[1] * a[0]
        c1 += np.multiply(wb[1], b[0], out=tmp)
        if moving:
            c1 += np.multiply(wa[0], a[1], out=tmp)
            c1 += np.multiply(wb[0], b[1], out=tmp)
        out.append(c1)
    if order > 1:
        c2 = wa[2] * a[0]
        c2 += np.multiply(wb[2], b[0], out=tmp)
        if moving:
            c2 += np.multiply(2 * wa[1], a[1], out=tmp)
            c2 += np.multiply(2 * wb[1], b[1], out=tmp)
            c2 += np.multiply(wa[0], a[2], out=tmp)
            c2 += np.multiply(wb[0], b[2], out=tmp)
        out.append(c2)
    return out


def evaluate_block(ctrl, t, order, legs=None):
    """De Casteljau on a block: ``ctrl`` (dim, n+1, N), ``t`` (N,) → [β, β̇, β̈, β⃛][:order+1], each (dim, N).
    ``legs`` is :func:`_legs` of ``ctrl`` when the caller has it (computed once per segment)."""
    if order == 3:
        return jet_casteljau.evaluate_block(ctrl, t)
    n = ctrl.shape[1] - 1
    # level 1: fixed end points, θ constant along the segment
    a, b = ctrl[:, :-1], ctrl[:, 1:]
    theta, sin_th, cos_th = _legs(ctrl) if legs is None else legs
    wa, wb = _weight_pair(t, theta, sin_th, cos_th, order)
    pts = _combine(wa, wb, [a], [b], order)
    for _ in range(n - 1):
        a = [p[:, :-1] for p in pts]
        b = [p[:, 1:] for p in pts]
        theta, (sin_th, cos_th), th1, thth1, thth2 = _distance_jet(a, b, order)
        wa, wb = _weight_pair(t, theta, sin_th, cos_th, order, th1, thth1, thth2)
        pts = _combine(wa, wb, a, b, order)
    return [p[:, 0] for p in pts]


def evaluate(ctrl, t, order=0, segment=None, rate=None):
    """β_n(t) and its t-derivatives up to ``order`` (0 to 3) on Bézier segments.

    ``ctrl`` is (N, n+1, dim) control points per sample, or, with ``segment`` (N,) indices, (r, n+1, dim)
    control points per segment (gathered block by block, so memory stays O(block)). ``t`` is (N,).
    ``rate`` (N,), if given, is dt/du of an outer parameter u (1/h for a segment of length h): the k-th
    derivative is then returned with respect to u (multiplied by rate^k).
    Returns ``order + 1`` arrays of shape (N, dim).
    """
    if order not in (0, 1, 2, 3):
        raise InputError(f"derivative order must be 0, 1, 2 or 3, got {order!r}")
    ctrl = np.asarray(ctrl, float)
    t = np.asarray(t, float)
    n_samples, dim = t.shape[0], ctrl.shape[-1]
    # component-major per segment once, so each block's gather is contiguous along samples
    by_component = np.ascontiguousarray(np.transpose(ctrl, (2, 1, 0)))  # (dim, n+1, r)
    # the legs' angles once per segment when segments are shared by several samples
    legs = _legs(by_component) if segment is not None and order < 3 and n_samples > ctrl.shape[0] else None
    # component-major storage, returned as (N, dim) views: callers that take components stay contiguous
    out = [np.empty((dim, n_samples)) for _ in range(order + 1)]
    # blocks of at most _BLOCK; more than one, then as many as a multiple of the threads, so that no thread
    # is left with a last block alone
    blocks = -(-n_samples // _BLOCK)
    if blocks > 1:
        blocks += -blocks % _WORKERS
    size = max(1, -(-n_samples // max(blocks, 1)))

    def run(lo):
        hi = min(lo + size, n_samples)
        idx = np.arange(lo, hi) if segment is None else segment[lo:hi]
        block = np.take(by_component, idx, axis=2)  # (dim, n+1, N), contiguous
        res = evaluate_block(block, t[lo:hi], order, None if legs is None else np.take(legs, idx, axis=2))
        out[0][:, lo:hi] = res[0]
        if order > 0:
            r = 1.0 if rate is None else rate[lo:hi]
            np.multiply(res[1], r, out=out[1][:, lo:hi])
            if order > 1:
                np.multiply(res[2], r * r, out=out[2][:, lo:hi])
            if order > 2:
                np.multiply(res[3], r * r * r, out=out[3][:, lo:hi])

    run_blocks(run, range(0, n_samples, size))
    return [o.T for o in out]


def run_blocks(fn, starts) -> None:
    """``fn(start)`` for every start, on one thread per usable core when there is more than one block: numpy
    releases the GIL inside each ufunc, so the blocks overlap on the cores. The threads are started once and
    kept (starting them costs more than a small evaluation); a call from one of them runs inline, so a block
    never waits on its own pool."""
    if len(starts) > 1 and _WORKERS > 1 and not getattr(_IN_POOL, "active", False):
        list(_pool().map(fn, starts))
    else:
        for lo in starts:
            fn(lo)


_POOL: list[concurrent.futures.ThreadPoolExecutor] = []
_POOL_LOCK = threading.Lock()
_IN_POOL = threading.local()


def _mark_pool_thread() -> None:
    _IN_POOL.active = True


def _pool() -> concurrent.futures.ThreadPoolExecutor:
    with _POOL_LOCK:
        if not _POOL:
            _POOL.append(concurrent.futures.ThreadPoolExecutor(_WORKERS, "trajgen-blocks", _mark_pool_thread))
        return _POOL[0]


# a forked child has none of the parent's threads: it starts its own pool
os.register_at_fork(after_in_child=_POOL.clear)
