r"""The ambient curve p(t) in R^{m+1} whose normalisation p/|p| the spherical spline follows.

``trajgen.splines.hermite_spline`` builds the spherical spline from a velocity and covariant acceleration
at every knot and refines it toward q = p/|p|. This module builds p: a piecewise quintic in Hermite form,
each piece on [t_i, t_{i+1}] fixed by p, ṗ, p̈ at its two ends, so p is C² everywhere and interpolates.
The knot derivatives come from one of two global constructions, chosen knot by knot.

The two constructions
---------------------
* **Q, the quintic spline** (the minimiser of ∫|p‴|², C⁴): at every interior free knot the third and fourth
  derivatives of the two pieces agree. With Δ_L = z_i − z_{i−1}, Δ_R = z_{i+1} − z_i and the durations
  h_L, h_R of the pieces before and after knot i, these are the two rows

  .. math::  −\tfrac{24}{h_L^2}v_{i−1} − \tfrac{3}{h_L}a_{i−1} + 36(\tfrac{1}{h_R^2} − \tfrac{1}{h_L^2})v_i
             + 9(\tfrac{1}{h_L} + \tfrac{1}{h_R})a_i + \tfrac{24}{h_R^2}v_{i+1} − \tfrac{3}{h_R}a_{i+1}
             = 60(\tfrac{Δ_R}{h_R^3} − \tfrac{Δ_L}{h_L^3}),

  .. math::  −\tfrac{168}{h_L^3}v_{i−1} − \tfrac{24}{h_L^2}a_{i−1} − 192(\tfrac{1}{h_L^3} + \tfrac{1}{h_R^3})v_i
             + 36(\tfrac{1}{h_L^2} − \tfrac{1}{h_R^2})a_i − \tfrac{168}{h_R^3}v_{i+1} + \tfrac{24}{h_R^2}a_{i+1}
             = −360(\tfrac{Δ_L}{h_L^4} + \tfrac{Δ_R}{h_R^4})

  (v = ṗ, a = p̈; from the third and fourth derivatives of the quintic Hermite piece at its ends). A knot
  whose data are given has the rows v_i = given, a_i = given instead; a free end is not-a-knot (p⁽⁵⁾
  continuous across the two knots next to it, as scipy's ``make_interp_spline``; below six points, or
  where those knots are not free, natural: p‴ = p⁗ = 0). One banded solve (bandwidth 3, the not-a-knot ends eliminated first) over the
  unknowns (v₀, a₀, v₁, a₁, …), O(N). On smooth data it is accurate to O(h⁶) (a deviation a tenth of
  RotationSpline's), and on rough data its acceleration is low (peak |α| ≈ 0.75× RotationSpline's).
* **C, the cubic spline** (the minimiser of ∫|p̈|², C²): the tridiagonal system
  v_{i−1}/h_L + 2(1/h_L + 1/h_R) v_i + v_{i+1}/h_R = 3(Δ_L/h_L² + Δ_R/h_R²), natural ends (p̈ = 0) unless
  an end velocity is given; a_i is the cubic piece's p̈ there. A cubic is a quintic, so the quintic Hermite
  piece between two knots with C's data *is* the cubic. It overshoots less where the waypoints turn sharply
  between long steps (the taught poses of a robot program), by about a third at the median.

The local choice
----------------
Each interior knot takes Q's or C's data, l_i ∈ {Q, C}; a piece's shape depends on the labels of its two
ends only. For every piece and each of the four label pairs two things are measured at t = ¼, ½, ¾ of the
piece: the **stray** s_i(l_i, l_{i+1}), the largest chordal distance of p/|p| from the piece's geodesic arc
z_i z_{i+1} (from the arc's nearest point when the projection falls on it, else from the nearer end; chordal
2 sin(d/2), no trigonometry), and the **distance from the cubic**, d_i(l_i, l_{i+1}), the largest chordal
distance of p/|p| from C's own p/|p| at the same instants. The labels minimise

.. math::  \sum_i \max\bigl(0,\ s_i − σ\, s_i(C, C)\bigr) + \max\bigl(0,\ d_i − ρ_i\bigr)
           + κ \sum_i [l_i = C]\, c_i,

with σ = ``STRAY_SLACK`` = 1.4 the stray tolerated beyond the cubic's, ρ_i the room the piece has to leave
the cubic's curve (``cubic_room``) and κ = ``CUBIC_PENALTY`` = 0.003 times the knot's mean chord c_i: the
quintic everywhere its pieces stay within both, and the cubic on as few knots as make them so.

The room is ρ = ``CUBIC_ROOM`` = 1.5° of rotation (chordal 2 sin(ρ/4) on S³) where the piece and the two
pieces each side of it pass their chords at an even pace (chord ÷ duration within ``EVEN_PACE`` = 1.2 of
each other, as taught poses timed by their angles are), and at the two end pieces; it grows as
(r / EVEN_PACE)⁸ with the ratio r of those speeds beyond. Between taught poses the quintic then adds at most
a degree and a half to the cubic's path, which is what keeps a wrist's joints where the cubic (and a
RotationSpline on the same times) keeps them: an angle of the path moves by at most the rotation between two
paths. Where the pace jumps (a recording's bursts between long steps) the quintic's lower acceleration is
what the data need, and only the relative stray bound applies. A chain of two-state costs is minimised
exactly in O(N) (dynamic programming, here as a min-plus prefix scan, :func:`choose_labels`). Smooth data:
Q and C agree to far less than the room and no piece comes near the stray tolerance, so all of p is Q.
Then p is solved once more with the C knots *given* (their data are the cubic's) and the Q knots free:
between cubic knots the quintic is C⁴ again, clamped to the cubic's data, so the change of construction
makes no jerk spike at a Q knot. That solve moves the Q knots' data, so every piece is checked again with
the solved data; one now over its tolerance takes the cubic at both ends and p is solved again
(``RECHECKS`` rounds; the cubic knots only grow). A given knot decouples the system, so that solve takes
only the stretches between given knots that the new cubic knots cut (``QuinticRows.resolve``); the others
keep their solution.

Ends
----
An end with given derivatives is a given knot in both constructions (the whole spline is clamped to it).
An end at rest (none given) takes ṗ = p̈ = 0 at the end knot itself and the free construction beside it,
so the first and last pieces of p start and stop at rest: the curve the spherical spline is refined toward
satisfies the end conditions, and the rest does not bend the interior (a clamped quintic's boundary
effect decays only by ≈ 0.43 per knot). The stray of those pieces takes part in the choice like any
other, so where the free data would brake hard within a short last piece, the cubic's are taken. With three
knots neither end can be free (a free quintic end needs four), so the quintic takes the ends' data there
(rest or given) and the one interior knot is chosen like any other; two knots are the quintic through the
ends' data alone (the geodesic for two at rest).

Shape-preserving alternatives (documented, not used): a centripetal parameterisation (Yuksel, Schaefer &
Keyser, *Parameterization and applications of Catmull–Rom curves*, 2011) needs free times, but the
times here are the user's; tension splines (Renka, TSPACK, ACM TOMS 716, 1993) choose a tension per
interval by a shape test much like the one above, at the cost of exponential pieces.
"""

from __future__ import annotations

import dataclasses
from math import factorial

import numpy as np
from scipy.interpolate import PPoly
from scipy.linalg import get_lapack_funcs, solve_banded

#: stray of a piece tolerated beyond the cubic's before a knot takes the cubic's data
STRAY_SLACK = 1.4
#: on a piece at an even pace, how far (rotation angle, rad) p/|p| may leave the cubic's curve ...
CUBIC_ROOM = np.radians(1.5)
#: ... where the chord speeds of the piece and of PACE_REACH pieces each side are within EVEN_PACE of each
#: other; beyond, the room grows with the ratio to the power PACE_POWER (the quintic's lower acceleration is
#: what a change of pace needs)
EVEN_PACE = 1.2
PACE_POWER = 8
PACE_REACH = 2
#: rounds of re-checking the pieces after the solve with the cubic knots given
RECHECKS = 1
#: cost of a cubic knot, in units of its mean chord (so the quintic is kept on ties)
CUBIC_PENALTY = 0.003
#: where on each piece the stray is measured (fractions of its duration)
STRAY_SAMPLES = np.array([0.25, 0.5, 0.75])


def _hermite_inverse():
    """M⁻¹: power coefficients c₀ … c₅ in s ∈ [0, 1] of the quintic with value, first and second
    s-derivative (P₀, V₀, A₀) at 0 and (P₁, V₁, A₁) at 1."""
    def row(s, d):
        return [factorial(k) / factorial(k - d) * s ** (k - d) if k >= d else 0.0 for k in range(6)]

    return np.linalg.inv(np.array([row(0, 0), row(0, 1), row(0, 2), row(1, 0), row(1, 1), row(1, 2)]))


HERMITE = _hermite_inverse()


def _basis_bounds(grid=4097):
    """c_j ≥ max over s ∈ [0, 1] of |H_j(s) − ℓ_j(s)|, the Hermite basis functions H_j (weights of P₀, V₀, A₀,
    P₁, V₁, A₁) less the chord's ℓ = (1 − s, 0, 0, s, 0, 0): the largest value on a grid plus half a grid
    step times a bound on the derivative (Σ k |b_k| for power coefficients b_k on [0, 1]), plus a cushion
    for the rounding of this computation."""
    b = HERMITE.copy()
    b[:2, 0] -= [1.0, -1.0]  # H₀ − (1 − s)
    b[1, 3] -= 1.0  # H₃ − s
    s = np.linspace(0.0, 1.0, grid)
    values = np.abs((s[:, None] ** np.arange(6)) @ b).max(axis=0)
    slope = (np.arange(6)[:, None] * np.abs(b)).sum(axis=0)
    return (values + slope / (2 * (grid - 1))) * (1 + 1e-9) + 1e-12


BASIS_BOUNDS = _basis_bounds()


@dataclasses.dataclass
class AmbientCurve:
    """p(t): knot times ``t``, points ``z`` (N, m+1) and ṗ, p̈ there (``velocity``, ``acceleration``), with
    ``cubic`` marking the knots that took the cubic's data. Callable like a scipy spline: ``curve(t, nu)``."""

    t: np.ndarray
    z: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    cubic: np.ndarray
    _ppoly: PPoly | None = dataclasses.field(default=None, repr=False)

    @property
    def ppoly(self) -> PPoly:
        """The pieces as a scipy ``PPoly`` (power basis in t − t_i)."""
        if self._ppoly is None:
            self._ppoly = PPoly(power_coefficients(self.t, self.z, self.velocity, self.acceleration), self.t)
        return self._ppoly

    def __call__(self, t, nu=0):
        return self.ppoly(t, nu)

    def derivative(self, nu=1) -> PPoly:
        return self.ppoly.derivative(nu)

    def jet(self, t, orders=4):
        """[p, ṗ, …] up to ``orders`` at the times t (within the knots), each (len(t), m+1): as :attr:`ppoly`
        and its derivatives evaluate them, the same operations on the same coefficients (so the same to the
        bit), with the coefficients of each time's own piece only (a refinement round asks at the middles of
        the few segments that may split).

        PPoly takes the piece t_i ≤ t < t_{i+1} (the last one closed), sums c_k x^k with x = t − t_i from the
        lowest power up, and differentiates by multiplying each coefficient by its power, one order at a
        time."""
        piece = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2)
        # each piece's coefficients once (a piece holds several of the times), lowest power first
        pieces, which = np.unique(piece, return_inverse=True)
        c = power_coefficients(self.t, self.z, self.velocity, self.acceleration, pieces)[::-1][:, which]
        x = (t - self.t[piece])[:, None]
        out = []
        for order in range(orders):
            if order:
                c = c[1:] * np.arange(1.0, len(c))[:, None, None]
            value, power = c[0].copy(), x.copy()
            for k in range(1, len(c)):
                value += c[k] * power
                if k < len(c) - 1:
                    power *= x
            out.append(value)
        return out

    def radius_floor(self, pieces):
        r"""Per piece of ``pieces`` (indices), a number below |p| everywhere on it.

        With ℓ(s) = (1 − s) z₀ + s z₁, p − ℓ = (H₃ − s)(z₁ − z₀) + H₁ hV₀ + H₂ h²A₀ + H₄ hV₁ + H₅ h²A₁
        (H₀ + H₃ = 1), so |p − ℓ| ≤ c₃|z₁ − z₀| + Σ c_j |·| with the :data:`BASIS_BOUNDS` c_j, and for unit
        z₀, z₁ |ℓ(s)|² = 1 − 2s(1 − s)(1 − z₀·z₁) is smallest at s = ½, |ℓ| ≥ |z₀ + z₁|/2. Hence
        |p| ≥ |z₀ + z₁|/2 − |p − ℓ|'s bound."""
        data, _ = _piece_data(self.t, self.z, self.velocity, self.acceleration, pieces)
        size = np.sqrt(np.einsum("jsd,jsd->js", data, data))
        c = BASIS_BOUNDS
        return (0.5 * np.linalg.norm(data[0] + data[3], axis=1)
                - (c[3] * np.linalg.norm(data[3] - data[0], axis=1)
                   + c[1] * size[1] + c[2] * size[2] + c[4] * size[4] + c[5] * size[5]))

    def third_derivatives(self):
        """p⃛ at the start (right limit) and at the end (left limit) of every piece, (S, m+1) each:
        the rows s = 0 and s = 1 of M⁻¹'s third derivative, over h³."""
        h = np.diff(self.t)[:, None]
        dz = self.z[1:] - self.z[:-1]
        v0, v1, a0, a1 = self.velocity[:-1], self.velocity[1:], self.acceleration[:-1], self.acceleration[1:]
        start = (60 * dz - h * (36 * v0 + 24 * v1) - h * h * (9 * a0 - 3 * a1)) / h**3
        end = (60 * dz - h * (24 * v0 + 36 * v1) - h * h * (3 * a0 - 9 * a1)) / h**3
        return start, end


def _piece_data(t, z, v, a, pieces=slice(None)):
    """(6, S, m+1): P₀, hV₀, h²A₀, P₁, hV₁, h²A₁ of every piece (s-derivatives), or of the ``pieces`` listed,
    and the durations h (S,)."""
    lo, hi = (slice(0, -1), slice(1, None)) if isinstance(pieces, slice) else (pieces, pieces + 1)
    duration = t[hi] - t[lo]
    h = duration[:, None]
    hh = h * h
    return np.stack([z[lo], h * v[lo], hh * a[lo], z[hi], h * v[hi], hh * a[hi]]), duration


def power_coefficients(t, z, v, a, pieces=slice(None)):
    """``PPoly`` coefficients (6, S, m+1), highest power first, of the quintic Hermite pieces (all, or the
    ``pieces`` listed; as sums of whole arrays: a matrix product this narrow is not worth the threads BLAS
    would start for it)."""
    data, h = _piece_data(t, z, v, a, pieces)
    c = np.zeros_like(data)
    for k, j in zip(*np.nonzero(HERMITE), strict=True):
        c[k] += HERMITE[k, j] * data[j]
    c /= h[None, :, None] ** np.arange(6)[:, None, None]
    return c[::-1]


# ------------------------------------------------------------------------------------------ the quintic
def _time_scale(t):
    """H_k per knot: the shorter duration beside it (the ends: their own)."""
    h = np.diff(t)
    scale = np.empty(len(t))
    scale[1:-1] = np.minimum(h[:-1], h[1:])
    scale[0], scale[-1] = h[0], h[-1]
    return scale


def _scaled_rows(first, coef, rhs, inv):
    """Rows with coefficients ``coef`` (E, 2w, or its 2w columns) on the (v, a) of the knots first … first + w − 1
    (``first`` an index array or a slice), in the scaled unknowns and divided by their largest coefficient,
    and their right sides."""
    columns = list(coef.T) if isinstance(coef, np.ndarray) else coef
    width = len(columns) // 2
    if isinstance(first, slice):  # consecutive knots: their windows as slices, not gathered
        knots = [slice(first.start + k, first.stop + k) for k in range(width)]
    else:
        knots = [first + k for k in range(width)]
    # a coefficient per row of a component-major buffer: whole contiguous rows, no strided reduction
    scaled = np.empty((len(columns), len(rhs)))
    for row, c, x in zip(scaled, columns, (x[k] for k in knots for x in inv), strict=True):  # per knot: v, a
        np.multiply(c, x, out=row)
    size = np.abs(scaled[0])
    for row in scaled[1:]:
        np.maximum(size, np.abs(row), out=size)
    scaled /= size
    return scaled.T, rhs / size[:, None]


class QuinticRows:
    """The rows of the quintic's banded system over the unknowns (v₀, a₀, v₁, a₁, …) for knots ``z`` at ``t``.

    Unknown 2k is v_k and 2k+1 is a_k, scaled by the knot's time scale H_k (solved for H_k v_k, H_k² a_k),
    and every row is divided by its largest coefficient, so durations from milliseconds to minutes give a
    well-scaled system. The interior rows (C³ and C⁴ at every interior knot) are formed once; each
    :meth:`solve` takes those of its free knots."""

    def __init__(self, z, t):
        self.z, self.t = np.asarray(z, float), np.asarray(t, float)
        self.h = np.diff(self.t)
        self.scale = _time_scale(self.t)
        self.inv = (1.0 / self.scale, 1.0 / self.scale**2)
        self._templates, self._ends = {}, {}  # the interior bands and eliminated ends, formed once
        self._work = {}  # the bands the solves overwrite
        z, h, n = self.z, self.h, len(self.t)
        hl, hr = h[:-1], h[1:]
        dl, dr = z[1:-1] - z[:-2], z[2:] - z[1:-1]
        e3 = [-24 / hl**2, -3 / hl, 36 * (1 / hr**2 - 1 / hl**2), 9 * (1 / hl + 1 / hr), 24 / hr**2, -3 / hr]
        e4 = [-168 / hl**3, -24 / hl**2, -192 * (1 / hl**3 + 1 / hr**3), 36 * (1 / hl**2 - 1 / hr**2),
              -168 / hr**3, 24 / hr**2]
        # p⁗'s row on v_i and p‴'s on a_i: each has its largest entry there (192, 9), so the banded
        # elimination needs few row exchanges
        first = slice(0, n - 2)  # the knots before the interior ones
        self.fourth = _scaled_rows(first, e4, -360 * (dl / hl[:, None] ** 4 + dr / hr[:, None] ** 4), self.inv)
        self.third = _scaled_rows(first, e3, 60 * (dr / hr[:, None] ** 3 - dl / hl[:, None] ** 3), self.inv)

    def _end_rows(self, side, kind):
        """The two rows of an end that is "natural" (p‴ = p⁗ = 0 there: rows of M⁻¹'s derivatives at s = 0
        or 1) or "not-a-knot" (p⁽⁵⁾ = 120 c₅/h⁵ continuous at the two knots next to it): (first knots,
        coefficients, right sides), scaled."""
        z, h, n = self.z, self.h, len(self.t)
        if kind == "natural":
            hh, d = (h[0], z[1] - z[0]) if side == 0 else (h[-1], z[-1] - z[-2])
            if side == 0:
                coef = [[-36 / hh**2, -9 / hh, -24 / hh**2, 3 / hh], [192 / hh**3, 36 / hh**2, 168 / hh**3, -24 / hh**2]]
                rhs = [-60 * d / hh**3, 360 * d / hh**4]
            else:
                coef = [[-24 / hh**2, -3 / hh, -36 / hh**2, 9 / hh], [-168 / hh**3, -24 / hh**2, -192 / hh**3, 36 / hh**2]]
                rhs = [-60 * d / hh**3, -360 * d / hh**4]
            first = np.full(2, 0 if side == 0 else n - 2)
            return (first, *_scaled_rows(first, np.array(coef), np.array(rhs), self.inv))
        at = np.array([1, 2]) if side == 0 else np.array([n - 3, n - 2])
        hl, hr = h[at - 1], h[at]
        dl, dr = z[at] - z[at - 1], z[at + 1] - z[at]
        coef = np.stack([-3 / hl**4, -0.5 / hl**3, 3 * (1 / hr**4 - 1 / hl**4), 0.5 * (1 / hl**3 + 1 / hr**3),
                         3 / hr**4, -0.5 / hr**3], 1)
        return (at - 1, *_scaled_rows(at - 1, coef, 6 * (dr / hr[:, None] ** 5 - dl / hl[:, None] ** 5), self.inv))

    def _end_block(self, side):
        """The six rows of a not-a-knot end (its two end rows and the C³, C⁴ rows of the two knots next to
        it) over the four knots nearest that end, as a dense (6, 8) matrix (columns: (v, a) of those knots
        in time order) and right sides (6, m+1)."""
        n = len(self.t)
        base = 0 if side == 0 else n - 4
        first, coef, rhs = self._end_rows(side, "not-a-knot")
        i = np.array([0, 1]) if side == 0 else np.array([n - 4, n - 3])  # into the interior rows
        rows = np.zeros((6, 8))
        for r, (f, c) in enumerate(zip(np.concatenate([first, i, i]),
                                       np.concatenate([coef, self.fourth[0][i], self.third[0][i]]), strict=True)):
            rows[r, 2 * (f - base): 2 * (f - base) + 6] = c
        return rows, np.concatenate([rhs, self.fourth[1][i], self.third[1][i]])

    def _kinds(self, given, ends):
        """The free knots and the kind of each end, after the fallbacks of :meth:`solve`."""
        n = len(self.t)
        free = ~np.asarray(given, bool)
        kinds = list(ends)
        for side, near in ((0, [1, 2]), (1, [-2, -3])):
            if kinds[side] == "not-a-knot" and (n < 6 or not free[near].all()):
                kinds[side] = "natural"
            if kinds[side] == "natural" and n < 4:
                raise ValueError("a free quintic end needs at least four knots")
        free[0], free[-1] = kinds[0] != "given", kinds[1] != "given"
        return free, kinds

    def _template(self, upper):
        """A band in LAPACK's layout (``upper`` diagonals above and below, room for the pivots) and right
        sides holding every interior knot's rows, each coefficient of them along one diagonal: formed once
        per bandwidth, and only read (:meth:`_interior` gives a solve its copy)."""
        if upper not in self._templates:
            n, dim = self.z.shape
            diagonal = 2 * upper  # A[r, c] at band[2 upper + r − c, c]
            band = np.zeros((3 * upper + 1, 2 * n), order="F")
            rhs = np.zeros((2 * n, dim), order="F")
            for j in range(6 if n > 2 else 0):
                band[diagonal + 2 - j, j: 2 * n - 5 + j: 2] = self.fourth[0][:, j]
                band[diagonal + 3 - j, j: 2 * n - 5 + j: 2] = self.third[0][:, j]
            rhs[2:-2:2], rhs[3:-2:2] = self.fourth[1], self.third[1]
            self._templates[upper] = band, rhs
        return self._templates[upper]

    def _interior(self, upper):
        """:meth:`_template` copied into a work band and right sides for a solve to overwrite (the rows of
        its knots with other rows, then LAPACK's factors), kept between solves: memory mapped afresh for
        every copy costs more than the copy."""
        band, rhs = self._template(upper)
        if upper not in self._work:
            self._work[upper] = np.empty_like(band, order="F"), np.empty_like(rhs, order="F")
        work_band, work_rhs = self._work[upper]
        np.copyto(work_band, band)
        np.copyto(work_rhs, rhs)
        return work_band, work_rhs

    def _eliminated_end(self, side):
        """A not-a-knot end's three knots as an affine function of the fourth, own = shift + slope @ next in
        the scaled unknowns (the 6×6 solve of :meth:`_end_block`), and the fourth knot's C⁴, C³ rows with
        that substituted: (shift, slope, coefficients, right sides); formed once per side."""
        if side not in self._ends:
            dim = self.z.shape[1]
            rows, right = self._end_block(side)
            own, nxt = (slice(0, 6), slice(6, 8)) if side == 0 else (slice(2, 8), slice(0, 2))
            x = np.linalg.solve(rows[:, own], np.concatenate([right, rows[:, nxt]], axis=1))
            shift, slope = x[:, :dim], -x[:, dim:]
            k = 2 if side == 0 else len(self.t) - 5  # the interior rows' index of the fourth knot
            near = slice(4, 6) if side == 0 else slice(0, 2)  # own's rows nearest the neighbour
            at = slice(0, 2) if side == 0 else slice(4, 6)  # the columns of that knot in its rows
            coef = np.stack([self.fourth[0][k], self.third[0][k]])
            rhs = np.stack([self.fourth[1][k], self.third[1][k]]) - coef[:, at] @ shift[near]
            coef[:, 2:4] += coef[:, at] @ slope[near]
            coef[:, at] = 0.0
            self._ends[side] = shift, slope, coef, rhs
        return self._ends[side]

    def solve(self, given, velocity, acceleration, ends=("given", "given")):
        """:func:`quintic_knot_derivatives` on these knots.

        A not-a-knot end's rows reach three knots past the end; from eight knots on they are eliminated
        before the banded solve: p⁽⁵⁾ continuous at the two knots next to the end makes the three end
        pieces one quintic, so the (v, a) of the three end knots are an affine function of those of the
        fourth knot (a 6×6 solve of the end's rows), which is substituted into the fourth knot's rows. The
        banded system keeps the interior's bandwidth 3, a quarter of the work of bandwidth 6."""
        n = len(self.t)
        free, kinds = self._kinds(given, ends)
        eliminate = n >= 8  # the two ends' blocks and the knots they are substituted into are apart
        upper = 6 if "not-a-knot" in kinds and not eliminate else 3  # its rows reach three knots past the end
        band, rhs = self._interior(upper)

        def put(rows, first, coef, right):
            cols = 2 * first
            for j in range(coef.shape[1]):
                band[2 * upper + rows - cols - j, cols + j] = coef[:, j]
            rhs[rows] = right

        blocks = []  # per eliminated end: its knots, the affine map from the next knot, that knot
        for side, kind in enumerate(kinds):
            if kind != "not-a-knot" or not eliminate:
                continue
            shift, slope, coef, right = self._eliminated_end(side)
            knots, neighbour = (np.arange(3), 3) if side == 0 else (np.arange(n - 3, n), n - 4)
            blocks.append((knots, shift, slope, neighbour))
            if free[neighbour]:  # its rows on the nearest own knot become rows on itself
                put(2 * neighbour + np.arange(2), np.full(2, neighbour - 1), coef, right)
        for side, kind in enumerate(kinds):
            if kind != "given" and not (kind == "not-a-knot" and eliminate):
                k = 0 if side == 0 else n - 1
                put(np.array([2 * k, 2 * k + 1]), *self._end_rows(side, kind))
        # the eliminated ends' knots: placeholders, solved from their neighbour below
        j = np.flatnonzero(~free)
        held = np.concatenate([j] + [knots for knots, *_ in blocks])
        _hold(band, rhs, upper, held)
        self._given_rows(rhs, j, j, velocity, acceleration)
        x = _solve_band(upper, band, rhs)  # in the work buffer: read out before the next solve
        for knots, shift, slope, neighbour in blocks:
            x[2 * knots[0]: 2 * knots[-1] + 2] = shift + slope @ x[2 * neighbour: 2 * neighbour + 2]
        v = np.multiply(x[0::2], self.inv[0][:, None], out=np.empty((n, x.shape[1])))  # C order, as callers want
        a = np.multiply(x[1::2], self.inv[1][:, None], out=np.empty((n, x.shape[1])))
        v[j], a[j] = velocity[j], acceleration[j]  # given data exactly
        return v, a

    def _given_rows(self, rhs, rows, knots, velocity, acceleration):
        """The right sides of the given knots' rows (v_k = given, a_k = given in the scaled unknowns):
        ``rows`` their knots' places in the system, ``knots`` their indices."""
        rhs[2 * rows] = velocity[knots] * self.scale[knots, None]
        rhs[2 * rows + 1] = acceleration[knots] * self.scale[knots, None] ** 2

    def resolve(self, given, velocity, acceleration, ends, before, solved):
        """:meth:`solve` with more knots ``given`` than in an earlier solve with ``before`` given, whose
        result (v, a) is ``solved``: only the stretches the new given knots cut change.

        A given knot decouples the system: the rows of the free knots between two consecutive given knots
        reach no knot beyond them. The stretches of the new given set that end at a newly given knot are
        solved as one banded system of their knots (the stretches placed end to end: the rows at a junction
        are given, so none reaches across it); every other stretch has the same rows and data as before,
        and so the same solution. Where such a stretch reaches an end that is not given, or an end's kind
        changes with the given knots, the whole system is solved."""
        n = len(self.t)
        free, kinds = self._kinds(given, ends)
        old_free, old_kinds = self._kinds(before, ends)
        fixed = np.flatnonzero(~free)
        new = np.flatnonzero(~free & old_free)
        at = np.searchsorted(fixed, new)
        if n < 8 or kinds != old_kinds or (free[0] and at.min(initial=1) == 0) \
                or (free[-1] and at.max(initial=0) == len(fixed) - 1):
            return self.solve(given, velocity, acceleration, ends)
        v, a = solved[0].copy(), solved[1].copy()
        if not len(new):
            return v, a
        lo, hi = fixed[at - 1], fixed[at + 1]  # the stretches before and after each new given knot
        inside = np.zeros(n + 1, dtype=int)  # the union of the stretches [lo, hi], by a difference array
        np.add.at(inside, lo, 1)
        np.add.at(inside, hi + 1, -1)
        knots = np.flatnonzero(np.cumsum(inside[:-1]) > 0)
        cols = np.stack([2 * knots, 2 * knots + 1], axis=1).ravel()
        band, rhs = self._template(3)
        band, rhs = np.asfortranarray(band[:, cols]), np.asfortranarray(rhs[cols])
        held = np.flatnonzero(~free[knots])
        _hold(band, rhs, 3, held)
        self._given_rows(rhs, held, knots[held], velocity, acceleration)
        x = _solve_band(3, band, rhs)
        out = knots[free[knots]]
        v[out] = x[0::2][free[knots]] * self.inv[0][out, None]
        a[out] = x[1::2][free[knots]] * self.inv[1][out, None]
        v[fixed], a[fixed] = velocity[fixed], acceleration[fixed]  # given data exactly
        return v, a


def _hold(band, rhs, upper, knots):
    """Rows v_k = ·, a_k = · (ones on the diagonal, zero right sides) for the ``knots`` (places in the
    system) in a band of LAPACK's layout (A[r, c] at band[2 upper + r − c, c], Fortran order)."""
    size = 2 * upper
    rows = np.concatenate([2 * knots, 2 * knots + 1])
    off = np.arange(-upper, upper + 1)
    cols = rows[:, None] + off
    inside = (cols >= 0) & (cols < band.shape[1])
    flat = band.T.reshape(-1)  # a view: band is in Fortran order
    flat[(cols * band.shape[0] + size - off)[inside]] = 0.0
    band[size, rows] = 1.0
    rhs[rows] = 0.0


def _solve_band(width, band, rhs):
    """x of A x = rhs for A with ``width`` diagonals above and below the main one, in LAPACK's layout with
    room for the pivots (``band`` (3 width + 1, n), Fortran order; both are overwritten): ``gbsv``
    directly, as ``scipy.linalg.solve_banded`` calls it but without its copies."""
    gbsv, = get_lapack_funcs(("gbsv",), (band, rhs))
    _, _, x, info = gbsv(width, width, band, rhs, overwrite_ab=True, overwrite_b=True)
    if info > 0:
        raise np.linalg.LinAlgError("singular matrix")
    return x


def quintic_knot_derivatives(z, t, given, velocity, acceleration, ends=("given", "given")):
    """ṗ, p̈ (N, m+1) at the knots of the piecewise quintic through ``z`` at ``t`` that is C⁴ at every
    interior knot not ``given`` and takes ``velocity``, ``acceleration`` at those that are. ``ends`` says per
    end "given", "not-a-knot" or "natural" (see the module docstring; not-a-knot falls back to natural
    below six knots or where the two knots next to the end are given)."""
    return QuinticRows(z, t).solve(given, velocity, acceleration, ends)


# ------------------------------------------------------------------------------------------ the cubic
def cubic_knot_derivatives(z, t, v_start=None, v_end=None):
    """ṗ, p̈ (N, m+1) at the knots of the C² cubic spline through ``z`` at ``t``, with the given end
    velocities (None: a natural end, p̈ = 0, from 2v₀ + v₁ = 3Δ/h)."""
    n, dim = z.shape
    h = np.diff(t)
    d = np.diff(z, axis=0)
    band = np.zeros((3, n))  # rows: upper, diagonal, lower
    rhs = np.empty((n, dim))
    hl, hr = h[:-1], h[1:]
    band[1, 1:-1] = 2 * (1 / hl + 1 / hr)
    band[0, 2:] = 1 / hr
    band[2, :-2] = 1 / hl
    rhs[1:-1] = 3 * (d[:-1] / hl[:, None] ** 2 + d[1:] / hr[:, None] ** 2)
    for k, nb, v, dd, hh in ((0, (0, 1), v_start, d[0], h[0]), (n - 1, (2, n - 2), v_end, d[-1], h[-1])):
        if v is None:
            band[1, k], band[nb] = 2.0, 1.0
            rhs[k] = 3 * dd / hh
        else:
            band[1, k] = 1.0
            rhs[k] = v
    v = solve_banded((1, 1), band, rhs, overwrite_ab=True, overwrite_b=True, check_finite=False)
    a = np.empty_like(v)
    a[:-1] = (6 * d / h[:, None] - 4 * v[:-1] - 2 * v[1:]) / h[:, None]
    a[-1] = (-6 * d[-1] / h[-1] + 2 * v[-2] + 4 * v[-1]) / h[-1]
    return v, a


# ------------------------------------------------------------------------------------------ the choice
def _sample_weights(s):
    """Weights (M, 6) of P₀, V₀, A₀, P₁, V₁, A₁ in the quintic Hermite piece at the fractions s."""
    return (np.asarray(s, float)[:, None] ** np.arange(6)) @ HERMITE


WEIGHTS = _sample_weights(STRAY_SAMPLES)


class PieceArcs:
    """The geodesic arcs z_i z_{i+1} of all pieces, formed once for every stray measured on them
    (:func:`piece_stray`), component-major: ``z0``, ``z1`` and the unit tangent ``e`` at z₀ (m+1, S), cos ϑ
    and sin ϑ (S,)."""

    def __init__(self, z0, z1):
        self.z0, self.z1 = np.ascontiguousarray(z0.T), np.ascontiguousarray(z1.T)
        self.cos = np.einsum("ds,ds->s", self.z0, self.z1)
        e = self.z1 - self.cos * self.z0
        self.sin = np.sqrt(np.einsum("ds,ds->s", e, e))
        self.e = e / np.where(self.sin > 0, self.sin, 1.0)

    def taken(self, pieces):
        """The arcs of the ``pieces`` (indices) alone, each array gathered once and contiguous."""
        out = object.__new__(type(self))
        for name in ("z0", "z1", "e", "cos", "sin"):
            setattr(out, name, np.take(getattr(self, name), pieces, axis=-1))
        return out

    @staticmethod
    def block_ends(h, v, a, pieces):
        """The parts of the samples of the ``pieces`` (a slice or indices) from the knot data ṗ = v, p̈ = a,
        component-major (m+1, N), at their starts and at their ends, (M, m+1, len(pieces)) each:
        w₁ hV₀ + w₂ h²A₀ and w₄ hV₁ + w₅ h²A₁."""
        w, hb = WEIGHTS, h[pieces]
        if isinstance(pieces, slice):
            lo, hi = pieces, slice(pieces.start + 1, pieces.stop + 1)
        else:
            lo, hi = pieces, pieces + 1
        hv0, hha0, hv1, hha1 = hb * v[:, lo], (hb * hb) * a[:, lo], hb * v[:, hi], (hb * hb) * a[:, hi]
        start = w[:, 1, None, None] * hv0
        start += w[:, 2, None, None] * hha0
        end = w[:, 4, None, None] * hv1
        end += w[:, 5, None, None] * hha1
        return start, end

    def unit_samples(self, start, end, pieces=slice(None)):
        """p/|p| at the samples of the ``pieces``, (M, m+1, S), from the :meth:`block_ends` parts (taken there)."""
        w = WEIGHTS  # the part w₀ z₀ + w₃ z₁ that does not depend on ṗ, p̈, formed where asked (no stored copy)
        x = w[:, 0, None, None] * self.z0[:, pieces] + w[:, 3, None, None] * self.z1[:, pieces]
        x += start
        x += end
        return x / np.sqrt(np.einsum("mds,mds->ms", x, x))[:, None, :]

    def stray(self, start, end, pieces=slice(None)):
        """:func:`piece_stray` of the ``pieces`` (indices or a slice), with the :meth:`block_ends` parts of the
        samples at their starts and ends (already taken at those pieces)."""
        return self.stray_of(self.unit_samples(start, end, pieces), pieces)

    def stray_of(self, x, pieces=slice(None)):
        """:func:`piece_stray` of the ``pieces`` from their unit samples ``x`` (M, m+1, S)."""
        z0, e, cos, sin = self.z0[:, pieces], self.e[:, pieces], self.cos[pieces], self.sin[pieces]
        ca = np.einsum("mds,ds->ms", x, z0)
        ce = np.einsum("mds,ds->ms", x, e)
        inside = (ce >= 0) & (ca * sin >= ce * cos)
        near = np.where(inside, np.sqrt(ca * ca + ce * ce), np.maximum(ca, ca * cos + ce * sin))
        return np.sqrt(np.maximum(0.0, 2.0 - 2.0 * near.min(axis=0)))


def piece_stray(z0, z1, start, end):
    """Per piece, the largest chordal distance 2 sin(d/2) of p/|p| at ``STRAY_SAMPLES`` from its geodesic arc.

    ``start``, ``end`` are each piece's (hV, h²A) pairs at its ends, (S, 2, m+1). With e the unit tangent
    of the arc at z₀ (sin ϑ e = z₁ − cos ϑ z₀) and x a unit sample, (x·z₀, x·e) are its coordinates in the
    arc's plane, r their norm; the sample projects inside the arc when x·e ≥ 0 and (x·z₀) sin ϑ ≥ (x·e) cos ϑ,
    and its nearest point is then the projection's direction, at chordal distance √(2 − 2r); otherwise
    the nearer end, at √(2 − 2 max(x·z₀, x·z₁)). (:class:`PieceArcs` measures many on the same arcs.)
    """
    w = WEIGHTS
    s0, s1, e0, e1 = (np.asarray(x).T for x in (start[:, 0], start[:, 1], end[:, 0], end[:, 1]))
    return PieceArcs(z0, z1).stray(w[:, 1, None, None] * s0 + w[:, 2, None, None] * s1,
                                   w[:, 4, None, None] * e0 + w[:, 5, None, None] * e1)


def _min_plus(a, b):
    """Min-plus products of stacks of 2×2 matrices, matrix axes first ((2, 2, S): each entry one contiguous
    row): (a ⊗ b)[i, k] = min_j a[i, j] + b[j, k]."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    for i in (0, 1):
        for k in (0, 1):
            np.minimum(a[i, 0] + b[0, k], a[i, 1] + b[1, k], out=out[i, k])
    return out


def _scan(m, reverse=False):
    """Inclusive min-plus prefix products m₀ ⊗ … ⊗ m_i (or suffix products m_i ⊗ … ⊗ m_last) of the
    matrices ``m`` (2, 2, S), by doubling: ⌈log₂ S⌉ vectorised rounds."""
    out = m.copy()
    step = 1
    while step < out.shape[-1]:
        if reverse:
            out[..., :-step] = _min_plus(out[..., :-step], out[..., step:])
        else:
            out[..., step:] = _min_plus(out[..., :-step], out[..., step:])
        step *= 2
    return out


def choose_labels(cost, penalty):
    """Labels l (K,) in {0, 1} minimising Σ_i cost[i, l_i, l_{i+1}] + Σ_i penalty[i, l_i].

    ``cost`` (K−1, 2, 2), ``penalty`` (K, 2) (inf forbids a label). With m_i = cost_i + penalty_{i+1} (on the
    second label), the cheapest prefix ending in label l at knot i is F_i = penalty₀ ⊗ m₀ ⊗ … ⊗ m_{i−1}
    and the cheapest suffix from it B_i = m_i ⊗ … ⊗ m_last ⊗ 0; each knot takes the label of smaller
    F_i + B_i (the cheapest whole labelling through it), label 0 on ties.
    """
    m = np.moveaxis(cost + penalty[1:, None, :], 0, -1).copy()  # (2, 2, K − 1) for the scans
    forward, backward = np.empty_like(penalty), np.zeros_like(penalty)
    forward[0] = penalty[0]
    if m.shape[-1]:
        prefix = _scan(m)
        forward[1:] = np.minimum(penalty[0, 0] + prefix[0], penalty[0, 1] + prefix[1]).T
        backward[:-1] = _scan(m, reverse=True).min(axis=1).T
    total = forward + backward
    scale = np.abs(total[np.isfinite(total)]).max(initial=1.0)
    return (total[:, 1] < total[:, 0] - 1e-12 * scale).astype(int)


@dataclasses.dataclass
class Tolerance:
    """What a piece's labels may cost: its stray beyond ``allowed`` (σ s(C, C), chordal) and its distance from
    the cubic's curve (``reference``, the unit samples of C's pieces) beyond ``room`` (chordal), per piece."""

    arcs: PieceArcs
    allowed: np.ndarray
    reference: np.ndarray
    room: np.ndarray

    def excess(self, start, end, pieces):
        """Per piece of ``pieces``, the stray beyond its allowance plus the distance beyond its room."""
        x = self.arcs.unit_samples(start, end, pieces)
        stray = self.arcs.stray_of(x, pieces) - self.allowed[pieces]
        x -= self.reference[..., pieces]
        apart = np.sqrt(np.einsum("mds,mds->ms", x, x)).max(axis=0) - self.room[pieces]
        return np.maximum(stray, 0.0) + np.maximum(apart, 0.0)

    def over(self, t, v, a):
        """The pieces of the curve with knot data v, a over either tolerance (in blocks of ``CHOICE_BLOCK``
        pieces, whose samples stay in cache)."""
        h, ((v, a),) = np.diff(t), _component_major((v, a))
        excess = np.empty(len(h))
        for block in _blocks(len(h)):
            excess[block] = self.excess(*self.arcs.block_ends(h, v, a, block), block)
        return np.flatnonzero(excess > 1e-9 * self.allowed.max(initial=0.0))

    def taken(self, pieces):
        """The tolerance of the ``pieces`` (indices) alone, its arrays gathered once and contiguous."""
        return Tolerance(self.arcs.taken(pieces), *(np.take(x, pieces, axis=-1)
                                                    for x in (self.allowed, self.reference, self.room)))


#: pieces per block of the choice's measures: their samples stay in cache, and no block's temporaries
#: are mapped afresh from the system
CHOICE_BLOCK = 1024


def _blocks(count):
    return [slice(lo, min(lo + CHOICE_BLOCK, count)) for lo in range(0, count, CHOICE_BLOCK)]


def _component_major(*data):
    return [(np.ascontiguousarray(v.T), np.ascontiguousarray(a.T)) for v, a in data]


def _tolerance(h, quintic, cubic, arcs, room):
    """The :class:`Tolerance` of every piece (durations ``h``) and the excess over it of the quintic's (both
    ends Q), measured block by block; the knot data (v, a) of both come component-major."""
    (vq, aq), (vc, ac) = quintic, cubic
    tolerance = Tolerance(arcs, np.empty(len(h)), np.empty((len(WEIGHTS), arcs.z0.shape[0], len(h))), room)
    both_q = np.empty(len(h))
    for block in _blocks(len(h)):
        reference = tolerance.reference[..., block]
        reference[...] = arcs.unit_samples(*arcs.block_ends(h, vc, ac, block), block)
        tolerance.allowed[block] = STRAY_SLACK * arcs.stray_of(reference, block)
        both_q[block] = tolerance.excess(*arcs.block_ends(h, vq, aq, block), block)
    return tolerance, both_q


def _mixed_costs(h, quintic, cubic, tolerance, pieces):
    """The excess of the ``pieces`` (indices) with the quintic's data at the start and the cubic's at the
    end, and the other way round, (len(pieces), 2), measured block by block (each piece's measures depend
    on its own data only, so they are the values a measure of all pieces would give); ``h`` and the
    component-major knot data as :func:`_tolerance` takes them."""
    (vq, aq), (vc, ac) = quintic, cubic
    cost = np.empty((len(pieces), 2))
    for block in _blocks(len(pieces)):
        at = pieces[block]
        taken = tolerance.taken(at)
        (start_q, end_q), (start_c, end_c) = (taken.arcs.block_ends(h, v, a, at) for v, a in ((vq, aq), (vc, ac)))
        cost[block, 0] = taken.excess(start_q, end_c, slice(None))
        cost[block, 1] = taken.excess(start_c, end_q, slice(None))
    return cost


def cubic_room(t, chord):
    """Per piece, how far (chordal on S³) p/|p| may leave the cubic's curve: 2 sin(ρ/4) for ρ = CUBIC_ROOM
    where the piece and PACE_REACH pieces each side pass their ``chord`` (rad) at an even pace (speeds within
    EVEN_PACE of each other, as taught poses timed by their angles are) and at the two end pieces (which
    rest, unlike a free spline's, and so bulge most); times (r / EVEN_PACE)^PACE_POWER where the speeds
    differ by a ratio r > EVEN_PACE."""
    speed = chord / np.diff(t)
    padded = np.concatenate([np.repeat(speed[:1], PACE_REACH), speed, np.repeat(speed[-1:], PACE_REACH)])
    # the window's extremes as shifted whole-array extremes (a strided reduction per window is slower)
    width = 2 * PACE_REACH + 1
    fast, slow = padded[: len(speed)].copy(), padded[: len(speed)].copy()
    for k in range(1, width):
        np.maximum(fast, padded[k: k + len(speed)], out=fast)
        np.minimum(slow, padded[k: k + len(speed)], out=slow)
    ratio = fast / np.maximum(slow, np.finfo(float).tiny)
    ratio[[0, -1]] = 1.0
    return 2.0 * np.sin(CUBIC_ROOM / 4) * np.maximum(1.0, ratio / EVEN_PACE) ** PACE_POWER


def _cubic_knots(t, z, quintic, cubic, arcs):
    """The knots that take the cubic's data (the module docstring's minimisation), and the :class:`Tolerance`
    of every piece, measured on the pieces' :class:`PieceArcs` ``arcs``.

    Only the knots of the pieces whose quintic exceeds its tolerance and their neighbours take part,
    with the pieces touching them; every other knot keeps the quintic, whose pieces there cost nothing (a
    piece between a neighbour taking the cubic and such a knot is not costed here: the check after the
    solve catches it). The knots taking part form runs; consecutive runs are joined by a zero cost, which
    cuts the chain, so the runs placed end to end are labelled in one pass."""
    n, h = len(t), np.diff(t)
    chord = _chords(z)
    quintic, cubic = _component_major(quintic, cubic)  # once, for every measure below
    tolerance, both_q = _tolerance(h, quintic, cubic, arcs, cubic_room(t, chord))
    over = both_q > 0.0
    if not over.any():
        return np.zeros(n, dtype=bool), tolerance
    # the knots of the pieces over the tolerance, and their neighbours' pieces (which their labels change)
    near = np.zeros(n, dtype=bool)
    near[:-1] |= over
    near[1:] |= over
    pieces = np.flatnonzero(near[:-1] | near[1:])
    # the knots these pieces join, in order; consecutive pieces share a knot, others are cut apart by a
    # piece of zero cost (whatever its labels)
    joins = np.zeros(n, dtype=bool)
    joins[pieces] = joins[pieces + 1] = True
    knots = np.flatnonzero(joins)  # sorted, as a union of the index arrays, without sorting
    cost = np.zeros((len(pieces), 2, 2))  # [i, l_i, l_{i+1}], 0 = Q, 1 = C; C, C costs nothing (within both)
    cost[:, 0, 0] = both_q[pieces]
    cost[:, [0, 1], [1, 0]] = _mixed_costs(h, quintic, cubic, tolerance, pieces)
    m = np.zeros((len(knots) - 1, 2, 2))
    m[np.searchsorted(knots, pieces)] = cost
    mean_chord = np.concatenate([chord[:1], 0.5 * (chord[:-1] + chord[1:]), chord[-1:]])
    penalty = np.stack([np.zeros(len(knots)), CUBIC_PENALTY * mean_chord[knots]], axis=1)
    penalty[(knots == 0) | (knots == n - 1), 1] = np.inf  # the ends keep their own data
    out = np.zeros(n, dtype=bool)
    out[knots] = choose_labels(m, penalty).astype(bool)
    return out, tolerance


def _chords(z):
    return 2.0 * np.arctan2(np.linalg.norm(z[1:] - z[:-1], axis=1), np.linalg.norm(z[1:] + z[:-1], axis=1))


def ambient_curve(points, times, start=(None, None), end=(None, None)):
    """The ambient curve p of the module docstring through ``points`` (N, m+1) at ``times``: an
    ``AmbientCurve`` (knot times, points, ṗ and p̈ there, the cubic knots), callable as ``p(t, nu)``.

    ``start`` and ``end`` are (velocity, covariant acceleration) at the ends, tangent there, or both None
    (rest: ṗ = p̈ = 0 at that end knot). A given end clamps both constructions; a missing half of it is zero.
    """
    z = np.asarray(points, float)
    t = np.asarray(times, float)
    n, dim = z.shape
    data, rest = [], []
    for point, (vel, acc) in ((z[0], start), (z[-1], end)):
        rest.append(vel is None and acc is None)
        vel = np.zeros(dim) if vel is None else np.asarray(vel, float)
        acc = np.zeros(dim) if acc is None else np.asarray(acc, float)
        # the ambient second derivative of a curve on the sphere: covariant part minus |v|² z
        data.append((vel, acc - np.dot(vel, vel) * point))
    (v0, a0), (v1, a1) = data
    given = np.zeros(n, dtype=bool)
    given[[0, -1]] = True
    if n == 2:  # the quintic through the ends' data (the geodesic for two at rest)
        v, a = np.zeros((n, dim)), np.zeros((n, dim))
        v[0], a[0], v[-1], a[-1] = v0, a0, v1, a1
        return AmbientCurve(t, z, v, a, np.zeros(n, dtype=bool))
    # a free quintic end needs four knots: three take the ends' data (rest or given) in the quintic
    ends = tuple("not-a-knot" if r and n >= 4 else "given" for r in rest)
    vc, ac = cubic_knot_derivatives(z, t, None if rest[0] else v0, None if rest[1] else v1)
    vc[0], ac[0], vc[-1], ac[-1] = v0, a0, v1, a1
    quintic = QuinticRows(z, t)
    vq, aq = quintic.solve(given, vc, ac, ends)
    vq[0], aq[0], vq[-1], aq[-1] = v0, a0, v1, a1
    arcs = PieceArcs(z[:-1], z[1:])
    cubic, tolerance = _cubic_knots(t, z, (vq, aq), (vc, ac), arcs)
    v, a, solved = vq, aq, None
    for check in range(RECHECKS + 1):
        if not cubic.any():
            break
        data = np.where(cubic[:, None], vc, vq), np.where(cubic[:, None], ac, aq)
        if solved is None:
            v, a = quintic.solve(cubic | given, *data, ends)
        else:  # the stretches the grown knots cut, the rest as solved
            v, a = quintic.resolve(cubic | given, *data, ends, solved | given, (v, a))
        v[0], a[0], v[-1], a[-1] = v0, a0, v1, a1
        solved = cubic
        if check == RECHECKS:  # no solve would follow to take the knots a check adds
            break
        cubic = _grown_cubic_knots(v, a, cubic, t, tolerance)
        if np.array_equal(cubic, solved):
            break
    return AmbientCurve(t, z, v, a, cubic)


def _grown_cubic_knots(v, a, cubic, t, tolerance):
    """The cubic knots after a solve with the ``cubic`` knots given: the quintic knots moved with it, so a
    piece now over its ``tolerance`` takes the cubic at both ends."""
    over = tolerance.over(t, v, a)
    grown = cubic.copy()
    grown[over], grown[over + 1] = True, True
    grown[[0, -1]] = False
    return grown
