r"""The paper's piecewise spherical Bézier interpolants on any S^m (Luo & Wang, §§3–5).

Notation (0-based here, the paper counts from 1): points z_0 … z_r; segment i (i = 0 … r−1) runs from
z_i to z_{i+1} with control points x^i = (x^i_0, …, x^i_n), x^i_0 = z_i, x^i_n = z_{i+1} (eq. 4); the
joint j (j = 1 … r−1) is the point z_j where segment j−1 meets segment j, and ``tau1[j−1]``, ``tau2[j−1]``
are the shape parameters used there. θ_k(x) = d(x_k, x_{k+1}) are the control legs.

Stitching at joint j, from the previous segment x = x^{j−1} to the new one y = x^j:

* G¹, eq. (3): y_1 = cos τ₁ z_j + sin τ₁/θ_{n−1}(x) · β̇₁(1, x_{n−1}, x_n), τ₁ ∈ (0, π); then θ_0(y) = τ₁.
* G², eqs. (8)–(10): x̃ = I_{z_j}(y_1),
  σ = −τ₁ sin τ₁/(θ_{n−1} sin θ_{n−1}) r_n(x) + τ₂ β̇₁(0, x̃, z_j) (tangent at x̃),
  condition (9) |σ| < π, and y_2 = I_{z_j}(exp_{x̃} σ). Because r_n ⊥ span(x_{n−1}, x_n) ∋ β̇₁(0, x̃, z_j),
  |σ|² = A² + τ₂²τ₁² with A = τ₁ sin τ₁ |r_n|/(θ_{n−1} sin θ_{n−1}) (eq. 13), and |σ| = θ_1(y).

Shape parameters (§4), closed forms, ``eps`` = the paper's ε:

* (14): minimise the convex quadratic E₁ (optimum τ* = (θ_0(x) + θ_{n−1}(x))/2) over
  {τ : τ sin τ · c ≤ A_max, ε ≤ τ ≤ π − ε}, c = |r_n|/(θ_{n−1} sin θ_{n−1}), A_max = π − ε.
  τ sin τ rises on (0, τ_peak = 2.02876) to 1.81971 and falls to 0 at π, so the feasible set is
  [ε, a₁] ∪ [a₂, π − ε] with a₁ < τ_peak < a₂ the two roots of τ sin τ = A_max/c (either may be empty);
  the minimiser is the feasible point nearest τ*. The roots are found by bracketed root finding on each
  monotone branch (to machine precision).
* (15): E₂ ∝ (τ₂ + 1)² + const, so τ₂ = −1 clipped to |τ₂| ≤ sqrt(π² − ε − A²)/τ₁.
  The right side is negative only if A² > π² − ε; the τ₁ set above uses A_max = min(π − ε, sqrt(π² − ε)),
  i.e. it already shrinks τ₁ until (15) is feasible. For 0 < ε < 2π − 1 (always, since ``eps`` ≤ π/2 is
  required) (π − ε)² < π² − ε, so the (14) bound is the binding one and τ₂ = 0 is always feasible; whenever
  (14) is active, (15) is active too (|τ₂| ≤ sqrt(2πε − ε² − ε)/τ₁ ≈ 0.073/τ₁ for ε = 1e-3).

Degree. The paper's algorithm (§5) is cubic. For n > 3 the stitching fixes y_1, y_2 (G²) or y_1 (G¹), and
the remaining inner points are placed on a geodesic (documented per function). G¹ works for n ≥ 2; G² and
C² need n ≥ 3.

Stability. The recursion feeds each segment's end (x_{n−2}, x_{n−1}) into the next segment's start, and it
is unstable over many segments: the control legs roughly double per segment (measured on 30 points of a
small circle: largest leg/chord 0.33 → 2.6 → 6.4 → 12). The constructions therefore fail loudly with
:class:`~trajgen.errors.InfeasibleSplineError`, naming the segment or joint, when a control leg exceeds
sqrt(π² − ε) (the margin of (15), ≈ π − ε/2π: the middle leg |σ| sits exactly there when (15) is
active), when (9) cannot be met, or when a non-finite value would appear. They never return NaN or a curve
through an (almost) antipodal leg.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from trajgen.curves.bezier import mu, r_end
from trajgen.curves.piecewise import BezierSpline
from trajgen.errors import InfeasibleSplineError, InputError
from trajgen.geometry import sphere
from trajgen.geometry.points import as_points

#: argmax of τ sin τ on (0, π): the root of tan τ = −τ.
TAU_PEAK = 2.0287578381104345
#: max of τ sin τ on (0, π).
TSIN_PEAK = TAU_PEAK * np.sin(TAU_PEAK)
#: rounding allowance on the leg limit (a constrained optimum of (15) sits exactly on it).
_ROUND = 1e-9


def leg_limit(eps):
    """Largest control leg accepted: sqrt(π² − ε), the margin of (15) (≈ π − ε/2π), so that |σ| = θ₁ of the
    new segment at the (15) bound passes and every leg stays a well-defined, non-antipodal geodesic."""
    return float(np.sqrt(np.pi**2 - eps))


#: an end leg shorter than this has no usable tangent direction (Theorem 2 divides by θ).
DEGENERATE_LEG = 1e-9


# --------------------------------------------------------------------------- shape parameters
def _tsin_root(b, lo, hi):
    """The τ in [lo, hi] with τ sin τ = b on a monotone branch of τ sin τ."""
    def f(t):
        return t * np.sin(t) - b

    flo, fhi = f(lo), f(hi)
    if flo == 0:
        return lo
    if fhi == 0:
        return hi
    return brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)


def tau1_feasible_intervals(c, eps, a_max=None):
    """The feasible set of (14) as a list of closed intervals [lo, hi] (possibly empty).

    ``c = |r_n|/(θ_{n−1} sin θ_{n−1})``; the constraint is τ sin τ · c ≤ a_max with
    ``a_max = min(π − ε, sqrt(π² − ε))`` by default, together with ε ≤ τ ≤ π − ε.
    """
    if a_max is None:
        a_max = min(np.pi - eps, np.sqrt(np.pi**2 - eps))
    lo, hi = eps, np.pi - eps
    if c * TSIN_PEAK <= a_max:
        return [(lo, hi)]
    b = a_max / c
    a1 = _tsin_root(b, 0.0, TAU_PEAK)
    a2 = _tsin_root(b, TAU_PEAK, np.pi)
    out = []
    if a1 >= lo:
        out.append((lo, min(a1, hi)))
    if a2 <= hi:
        out.append((max(a2, lo), hi))
    return out


def solve_tau1(theta0, theta_last, rn_norm, eps):
    """Problem (14) in closed form. Returns (τ₁, τ*, active) or raises if the feasible set is empty.

    ``theta0``, ``theta_last`` are θ_0, θ_{n−1} of the previous segment and ``rn_norm`` = |r_n| of it.
    """
    target = 0.5 * (theta0 + theta_last)
    c = rn_norm / (theta_last * np.sin(theta_last))
    intervals = tau1_feasible_intervals(c, eps)
    if not intervals:
        return None, target, True
    best, best_d = None, np.inf
    for lo, hi in intervals:
        cand = min(max(target, lo), hi)
        d = abs(cand - target)
        if d < best_d:
            best, best_d = cand, d
    return best, target, best_d > 0


def solve_tau2(tau1, a, eps):
    """Problem (15) in closed form: τ₂ = −1 clipped to |τ₂| ≤ sqrt(π² − ε − A²)/τ₁. Returns (τ₂, bound)."""
    room = np.pi**2 - eps - a * a
    bound = np.sqrt(max(room, 0.0)) / tau1
    return float(np.clip(-1.0, -bound, bound)), bound


# --------------------------------------------------------------------------- stitching, eqs. (3), (8)-(10)
def g1_next_x1(prev, tau1):
    """Eq. (3): the new segment's x₁ from the previous segment's last leg and τ₁."""
    z = prev[-1]
    v = sphere.geodesic_velocity(1.0, prev[-2], z)
    th = sphere.distance(prev[-2], z)
    return np.cos(tau1) * z + (np.sin(tau1) / th) * v


def g2_sigma(prev, x1_new, tau1, tau2):
    """σ of eq. (8) (tangent at x̃ = I_{x_n}(x₁^{new})) and x̃."""
    z = prev[-1]
    th = sphere.distance(prev[-2], z)
    xt = sphere.reflect(z, x1_new)
    sigma = (-(tau1 * np.sin(tau1)) / (th * np.sin(th)) * r_end(prev)
             + tau2 * sphere.geodesic_velocity(0.0, xt, z))
    return sphere.project_tangent(xt, sigma), xt


def g2_next_x2(prev, x1_new, tau1, tau2):
    """Eq. (10): x₂ = I_{x_n}(exp_{x̃}(σ)). Returns (x₂, |σ|)."""
    sigma, xt = g2_sigma(prev, x1_new, tau1, tau2)
    return sphere.reflect(prev[-1], sphere.exp_map(xt, sigma)), float(sphere.norm(sigma))


def _mirror(x, a, b):
    """Reflection of x in the perpendicular bisector hyperplane of a, b (swaps the unit vectors a and b)."""
    u = a - b
    u = u / sphere.norm(u)
    return x - 2.0 * sphere.dot(x, u) * u


def _fill(p, q, count):
    """``count`` points evenly spaced strictly inside the geodesic p → q."""
    if count <= 0:
        return np.empty((0, p.shape[-1]))
    t = np.arange(1, count + 1) / (count + 1)
    return sphere.geodesic(t, p[None, :], q[None, :])


# --------------------------------------------------------------------------- first segment
def geodesic_start(z0, z1, degree=3):
    """The default first segment's inner control points: x_k = ς(k/n, z₀, z₁), k = 1 … n−1.

    The segment is then the geodesic z₀ → z₁ at constant speed d(z₀, z₁) (one unit of parameter) with
    zero covariant acceleration: the natural choice when no initial velocity/acceleration is prescribed
    (no rest at z₀, no made-up turning), and it is the only choice that is invariant under reversing the
    segment and rotating the data.
    """
    return _fill(np.asarray(z0, float), np.asarray(z1, float), degree - 1)


def _first_segment(z, start, degree, normalize, method):
    n = degree
    if start is None:
        inner = geodesic_start(z[0], z[1], n)
        kind = "geodesic"
    else:
        s = np.asarray(start, float)
        if s.ndim == 1:
            s = s[None, :]
        k_expect = min(2, n - 1)
        if s.ndim != 2 or s.shape[1] != z.shape[1] or s.shape[0] not in (k_expect, n - 1):
            raise InputError(
                f"{method}: start must hold the first segment's inner control points (x₁¹, x₂¹) "
                f"({k_expect} or {n - 1} points of dimension {z.shape[1]}), got shape {np.shape(start)}")
        # validate start together with the segment's end points: names the bad point, catches x₁ = z₀
        # (no tangent) and antipodal legs
        full = as_points(np.vstack([z[0][None], s, z[1][None]]), normalize=normalize,
                         name="first segment [z_0, *start, z_1]")
        s = full[1:-1]
        if s.shape[0] == 2 and n > 3:
            s = np.vstack([s, _fill(s[1], z[1], n - 3)])
        inner = s
        kind = "given"
    seg = np.vstack([z[0][None], inner, z[1][None]])
    return seg, kind


# --------------------------------------------------------------------------- checks
def _check_segment(seg, i, eps, method, needs_end_tangent):
    if not np.all(np.isfinite(seg)):
        raise InfeasibleSplineError(
            f"{method}: segment {i} (z_{i} → z_{i + 1}) would have non-finite control points: "
            "the recursion broke down; split the path or use fewer points per spline")
    legs = sphere.distance(seg[:-1], seg[1:])
    k = int(np.argmax(legs))
    if legs[k] > leg_limit(eps) + _ROUND:
        raise InfeasibleSplineError(
            f"{method}: segment {i} (z_{i} → z_{i + 1}) has control leg {k} of {legs[k]:.6f} rad > "
            f"sqrt(π² − ε) = {leg_limit(eps):.6f} (nearly antipodal control points): the paper's recursion is "
            "unstable over many segments; split the path into shorter splines or choose another start")
    if legs[0] < DEGENERATE_LEG:
        raise InfeasibleSplineError(
            f"{method}: segment {i} (z_{i} → z_{i + 1}) starts with a degenerate leg "
            f"(θ₀ = {legs[0]:.3g}): the curve has no tangent at z_{i}; give x₁ ≠ x₀")
    if needs_end_tangent and legs[-1] < DEGENERATE_LEG:
        raise InfeasibleSplineError(
            f"{method}: segment {i} (z_{i} → z_{i + 1}) ends with a degenerate leg "
            f"(θ_(n−1) = {legs[-1]:.3g}): no tangent at z_{i + 1} to stitch the next segment to")
    return legs


def _check_common(degree, eps, minimum, method):
    if int(degree) != degree or degree < minimum:
        raise InputError(f"{method}: degree must be an integer ≥ {minimum}, got {degree}")
    if not (0.0 < eps < np.pi / 2):
        raise InputError(f"{method}: eps must lie in (0, π/2), got {eps}")
    return int(degree)


# --------------------------------------------------------------------------- the constructions
def _construct(points, start, *, mode, normalize, eps, degree, tau1=None):
    """The forward recursion of §5 for ``mode`` "g1", "g2" or "c2": the first segment from ``start`` (or the
    geodesic start), then segment by segment the stitching at joint j of the previous segment to the new
    one (:func:`_g1_joint`, :func:`_g2_joint`), each segment checked before the next is built on it."""
    method = f"{mode}_spline"
    n = _check_common(degree, eps, 2 if mode == "g1" else 3, method)
    z = as_points(points, normalize=normalize)
    r = z.shape[0] - 1
    given = _checked_tau1(tau1, r, eps, method) if mode == "g1" else None
    seg, kind = _first_segment(z, start, n, normalize, method)
    _check_segment(seg, 0, eps, method, needs_end_tangent=r > 1)
    segs, joints = [seg], []
    for j in range(1, r):
        if mode == "g1":
            new, joint = _g1_joint(segs[-1], z[j], z[j + 1], n, eps, None if given is None else float(given[j - 1]))
        else:
            new, joint = _g2_joint(segs[-1], z[j], z[j + 1], n, eps, j, mode, method)
        _check_segment(new, j, eps, method, needs_end_tangent=j < r - 1)
        segs.append(new)
        joints.append(joint)
    cps = np.stack(segs)
    column = {key: np.array([joint[key] for joint in joints], dtype=bool if key.startswith("active") else float)
              for key in ("tau1", "tau2", "tau1_unconstrained", "active_14", "active_15", "sigma_norm")}
    info = {
        "method": mode,
        "degree": n,
        "start": kind,
        "eps": eps,
        "tau1_unconstrained": column["tau1_unconstrained"],
        "active_14": column["active_14"],
        "active_15": column["active_15"],
        "sigma_norm": column["sigma_norm"],
        "peak_leg": sphere.distance(cps[:, :-1], cps[:, 1:]).max(axis=1),
        "joints": [{"joint": j, "tau1": float(joint["tau1"]), "tau2": float(joint["tau2"]),
                    "active_14": bool(joint["active_14"]), "active_15": bool(joint["active_15"]),
                    "sigma_norm": float(joint["sigma_norm"])} for j, joint in enumerate(joints, start=1)],
    }
    return BezierSpline(cps, tau1=column["tau1"], tau2=column["tau2"], info=info)


def _checked_tau1(tau1, r, eps, method):
    """The G¹ shape parameters given per joint (broadcast to the r − 1 joints), each in [ε, π − ε]; None if
    not given."""
    if tau1 is None:
        return None
    given = np.broadcast_to(np.asarray(tau1, float), (r - 1,))
    bad = ~((given >= eps) & (given <= np.pi - eps))
    if bad.any():
        j = int(np.argmax(bad)) + 1
        raise InputError(f"{method}: tau1 at joint {j} is {given[j - 1]!r}; it must lie in [ε, π − ε]")
    return given


def _joint(tau1, tau1_unconstrained, tau2=np.nan, active_14=False, active_15=False, sigma_norm=np.nan):
    """What the recursion chose at one joint (the columns of the spline's ``info``)."""
    return {"tau1": tau1, "tau2": tau2, "tau1_unconstrained": tau1_unconstrained, "active_14": active_14,
            "active_15": active_15, "sigma_norm": sigma_norm}


def _g1_joint(prev, zj, znext, n, eps, tau1=None):
    """The segment zj → znext stitched G¹ to ``prev`` (eq. 3) with τ₁ = ``tau1``, or the optimum of (14)'s
    E₁, τ* = (θ₀ + θ_{n−1})/2 of ``prev``, clipped to [ε, π − ε]; for n ≥ 3 its last inner point mirrors
    the first across the chord, the others on the geodesic between them."""
    tau_free = 0.5 * (float(sphere.distance(prev[0], prev[1])) + float(sphere.distance(prev[-2], prev[-1])))
    tj = tau1 if tau1 is not None else float(np.clip(tau_free, eps, np.pi - eps))
    x1 = g1_next_x1(prev, tj)
    if n >= 3:
        xl = _mirror(x1, zj, znext)
        new = np.vstack([zj[None], x1[None], _fill(x1, xl, n - 3), xl[None], znext[None]])
    else:
        new = np.vstack([zj[None], x1[None], znext[None]])
    return new, _joint(tj, tau_free)


def _g2_joint(prev, zj, znext, n, eps, j, mode, method):
    """The segment zj → znext stitched G² to ``prev`` (eqs. 8–10) at joint ``j``: τ₁ by (14) and τ₂ by (15)
    ("g2"), or Popiel–Noakes C² ("c2": equal speed and tangential acceleration at the joint, τ₁ = θ_{n−1},
    τ₂ = μ/(θ_{n−1} sin θ_{n−1}) − 2); its remaining inner points on the geodesic from y₂ to znext.
    InfeasibleSplineError where (14) has no feasible τ₁ or (9) fails."""
    th0, thl = float(sphere.distance(prev[0], prev[1])), float(sphere.distance(prev[-2], prev[-1]))
    rn_norm = float(sphere.norm(r_end(prev)))
    active_14 = active_15 = False
    if mode == "g2":
        tj, _, active_14 = solve_tau1(th0, thl, rn_norm, eps)
        if tj is None:
            raise InfeasibleSplineError(
                f"{method}: joint {j} (z_{j}): constraint (14) has no feasible τ₁ "
                f"(|r_n| = {rn_norm:.4g}, θ_(n−1) = {thl:.4g}): the previous segment bends too hard; "
                "split the path or choose another start")
        a = tj * np.sin(tj) * rn_norm / (thl * np.sin(thl))
        tk, bound = solve_tau2(tj, a, eps)
        active_15 = bound < 1.0
    else:
        tj = thl
        tk = float(mu(prev)) / (thl * np.sin(thl)) - 2.0
    x1 = g1_next_x1(prev, tj)
    x2, sn = g2_next_x2(prev, x1, tj, tk)
    if not np.isfinite(sn) or sn > leg_limit(eps) + _ROUND:
        raise InfeasibleSplineError(
            f"{method}: joint {j} (z_{j}): condition (9) fails, |σ| = {sn:.6f} > sqrt(π² − ε) = "
            f"{leg_limit(eps):.6f} (π = {np.pi:.6f}); "
            + ("the C² spline does not exist for this data and start; use g2_spline"
               if mode == "c2" else "split the path or choose another start"))
    new = np.vstack([zj[None], x1[None], x2[None], _fill(x2, znext, n - 3), znext[None]])
    return new, _joint(tj, 0.5 * (th0 + thl), tk, active_14, active_15, sn)


def g2_spline(points, start=None, *, normalize=False, eps=1e-3, degree=3) -> BezierSpline:
    r"""The paper's G² piecewise spherical Bézier interpolant (§5 algorithm, eqs. 3, 8–10, 14, 15).

    Parameters
    ----------
    points : (r+1, m+1) points z_0 … z_r on S^m (validated by :func:`trajgen.geometry.points.as_points`).
    start : the first segment's inner control points (x₁¹, x₂¹), i.e. its initial velocity and covariant
        acceleration (build them with :func:`trajgen.curves.bezier.controls_from_derivatives`). ``None`` (default)
        uses the *geodesic start* x₁¹, x₂¹ = ς(1/3), ς(2/3) of z₀ → z₁ (for degree n: ς(k/n)): speed equal
        to the chord d(z₀, z₁), zero covariant acceleration — the rest-free choice that invents no turning.
        For n > 3 either 2 points (the rest are filled on the geodesic x₂¹ → z₁) or all n−1 inner points.
    normalize : divide the points (and ``start``) by their norms instead of rejecting non-unit input.
    eps : the paper's ε in (14), (15); every control leg must stay ≤ sqrt(π² − eps); 0 < eps < π/2.
    degree : n ≥ 3. For n > 3, x₁, x₂ of each segment come from the stitching and x₃ … x_{n−1} are evenly
        spaced on the geodesic x₂ → z_{i+1} (so every later joint has zero geodesic curvature).

    Returns
    -------
    BezierSpline with control_points (r, n+1, m+1), knots 0 … r (uniform parameter, segment i on
    [i, i+1]), tau1/tau2 of shape (r−1,), and ``info`` with, per joint, whether (14) / (15) were active
    (``active_14``, ``active_15``), the unconstrained τ₁ optimum, |σ| and the largest leg per segment.

    Raises
    ------
    InputError for invalid points/start/eps/degree. InfeasibleSplineError naming the segment or joint when a
    control leg exceeds sqrt(π² − eps) (:func:`~trajgen.splines.paper_spline.leg_limit`), when (14)/(9) cannot be met, or a non-finite value would appear.

    Notes
    -----
    The recursion is unstable over many segments: the control legs roughly double per segment (30 points of
    a small circle: largest leg/chord 0.33 → 2.6 → 6.4 → 12). Constraints (14) and (15) then become active
    and hold every leg at or below sqrt(π² − ε), so the result stays finite and G², but such a curve swings
    far from the data (on a smooth 40-point path it strays up to 180° from it; see ``info["peak_leg"]``);
    where no feasible shape parameter remains, or a leg would pass the limit, this raises naming the segment.
    It suits a handful of segments; for long paths use :func:`trajgen.spherical_spline`, whose segments are
    local and cannot grow.

    Examples
    --------
    >>> import numpy as np
    >>> spline = g2_spline(np.eye(3))  # one unit of parameter per segment
    >>> spline.knots
    array([0., 1., 2.])
    >>> spline(1.0)
    array([0., 1., 0.])
    """
    return _construct(points, start, mode="g2", normalize=normalize, eps=eps, degree=degree)


def g1_spline(points, start=None, *, tau1=None, normalize=False, eps=1e-3, degree=3) -> BezierSpline:
    r"""The paper's G¹ piecewise spherical Bézier interpolant (§3.1, eqs. 2–4), degree n ≥ 2.

    Eq. (3) fixes x₁ of each segment after the first from τ₁. The paper leaves the other inner points free;
    here (n ≥ 3) x_{n−1}^i is the mirror image of x₁^i in the perpendicular bisector of z_i, z_{i+1} (so each
    segment is symmetric under reversal, like the geodesic start), and x₂ … x_{n−2} are evenly spaced on
    the geodesic x₁ → x_{n−1}. ``tau1`` is a scalar or an (r−1,) array in [ε, π − ε]; ``None`` uses the
    minimiser of the paper's E₁, (θ₀ + θ_{n−1})/2 of the previous segment (with the mirror rule this keeps
    every leg θ₀ = θ_{n−1} equal to the first segment's). ``start`` as in :func:`g2_spline` (for n = 2 the
    single point x₁¹). ``tau2`` of the result is NaN (unused).
    """
    return _construct(points, start, mode="g1", normalize=normalize, eps=eps, degree=degree, tau1=tau1)


def c2_spline(points, start=None, *, normalize=False, eps=1e-3, degree=3) -> BezierSpline:
    r"""The Popiel–Noakes C² spherical Bézier spline (reference [20]) as a special case of the stitching.

    τ₁ = θ_{n−1}(x^i) (equal speed at the joint) and τ₂ = μ(x^i)/(θ_{n−1} sin θ_{n−1}) − 2 (equal tangential
    acceleration, Lemma 2 and Lemma 4(i)); with G² this is C² in the uniform parameter (one unit per
    segment). ``start`` = (x₁¹, x₂¹) fixes the initial velocity and acceleration; ``None`` uses the
    geodesic start of :func:`g2_spline`. There are no free parameters, so where (9) fails
    (|σ| > sqrt(π² − eps)) it raises InfeasibleSplineError naming the joint and the |σ| value — e.g. on the
    paper's Example 2.
    """
    return _construct(points, start, mode="c2", normalize=normalize, eps=eps, degree=degree)
