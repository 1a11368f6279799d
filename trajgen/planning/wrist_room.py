r"""Room around a wrist singularity: bending a blended path out of the singularity margin, within a bound.

A spherical wrist is singular where its first and third axes line up (:mod:`trajgen.robot.families`). With
M = Bᵀ R_baseᵀ R R_toolᵀ B the wrist's rotation in its canonical frame, the middle joint's distance from its
singular values is the angle of a unit vector d from the poles ±p:

* proper Euler (x–y–x): d = M e_x, p = e_x (cos b = d·p), singular at b = 0, π;
* Tait–Bryan (x–y–z): d = Mᵀ e_x, p = e_z (sin b = d·p), singular at b = ±π/2;

so the distance is arccos|d·p|. A rotation by ε about ã = (p′ × d)/|p′ × d| (p′ = the nearer pole) moves d
straight away from it by ε: applied on the left of M for proper Euler (R ↦ E R, E = R_base B Rot(ã, ε) Bᵀ
R_baseᵀ, a world-frame rotation), on the right for Tait–Bryan (R ↦ R F, F = R_toolᵀ B Rot(ã, −ε) Bᵀ R_tool,
a tool-frame one, since d′ = F̃ᵀ d there). Either way the orientation moves by exactly ε.

The blended path is a chain of degree-6 spherical Bézier segments (:mod:`trajgen.splines.blended`). Each
joint j of the chain gets one correction ρ_j = ε_j ã_j (a canonical rotation vector), applied to the six
control points around it — the joint and the two on either side, which alone carry the C² joining
conditions — and the middle control point of each segment, which no joining condition involves, gets its
own. One isometry applied to all the points a joining condition involves keeps it, so the bent path is still
C²; a Bézier curve moves with its control points, so it moves by about ε (measured, and reported exactly).

The corrections: the path's distance from the poles is sampled (:data:`SAMPLES` points per segment, at most
:data:`STEP` apart); every
sample closer than the margin (plus :data:`SAFETY`) wants its deficit, spread to the joints and middle
points around it by the bump (1 − (Δu/W)²)³ over :data:`WIDTH` of arc or its segment's length if longer (a
smooth bend, not a kink), in the direction away from the pole at that sample. That profile is scaled by the least factor s whose bent path clears the margin (plus the
safety), found by regula falsi on s (the least bend that does it: the displacement is what the room costs). The first
and last waypoints never move (ε = 0 there).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.geometry import quaternion as quat
from trajgen.geometry import sphere
from trajgen.robot.families import PROPER_EULER, basis

#: samples per Bézier segment where the distance from the singularity is checked
SAMPLES = 24
#: the largest gap between those samples (S³ rad: 0.5° of rotation)
STEP = np.radians(0.25)
#: kept beyond the margin: relative, and absolute (rad)
SAFETY = (0.02, 1e-4)
#: the half-width (S³ rad along the path) over which a correction fades to zero
WIDTH = np.radians(12.0)
#: steps of the search for the bend's scale, and the largest scale tried (the joints sit between the samples,
#: and the curve follows its joints' corrections in part, so a scale above 1 can be needed)
ROUNDS = 30
MAX_SCALE = 8.0


def _mat(q):
    from trajgen.robot.kinematics import _quat_to_mat

    return _quat_to_mat(q)


@dataclasses.dataclass(frozen=True)
class _Frame:
    """What the correction needs of a wrist: canonical basis, base and tool rotations, family."""

    B: np.ndarray
    base: np.ndarray
    tool: np.ndarray
    left: bool
    pole: np.ndarray

    @classmethod
    def of(cls, wrist):
        B, _ = basis(wrist.axes, wrist.family)
        left = wrist.family == PROPER_EULER
        return cls(B, _mat(wrist.base_quat), _mat(wrist.tool_quat), left,
                   np.array([1.0, 0.0, 0.0]) if left else np.array([0.0, 0.0, 1.0]))

    def direction(self, q):
        """d (N, 3) of orientations q (see the module docstring)."""
        M = self.B.T @ self.base.T @ _mat(q) @ self.tool.T @ self.B
        return M[:, :, 0] if self.left else M[:, 0, :]

    def apply(self, x, rho):
        """Control points x (N, 4) moved by the canonical rotation vectors rho (N, 3)."""
        angle = np.linalg.norm(rho, axis=1)
        if self.left:
            axis, frame = rho, self.base @ self.B
        else:
            axis, frame = -rho, self.tool.T @ self.B
        world = axis @ frame.T
        half = 0.5 * angle
        e = np.column_stack([np.cos(half), np.sinc(half / np.pi)[:, None] * 0.5 * world])
        return quat.multiply(e, x) if self.left else quat.multiply(x, e)


def distance_from_singularity(frame, q):
    """arccos|d·p| (N,), rad, and the unit push axes ã (N, 3) away from the nearer pole."""
    d = frame.direction(q)
    c = d @ frame.pole
    nearer = np.where(c >= 0, 1.0, -1.0)[:, None] * frame.pole
    axis = np.cross(nearer, d)
    size = np.linalg.norm(axis, axis=1)
    dist = np.arctan2(size, np.abs(c))
    axis = np.where(size[:, None] > 1e-12, axis / np.where(size > 0, size, 1.0)[:, None], 0.0)
    return dist, axis


def _sample_u(knots):
    """Sample parameters: :data:`SAMPLES` per segment, more on long ones (no gap above :data:`STEP`), and the
    segment of each."""
    h = np.diff(knots)
    counts = np.maximum(SAMPLES, np.ceil(h / STEP).astype(int))
    seg = np.repeat(np.arange(len(h)), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    frac = (np.arange(len(seg)) - start[seg] + 0.5) / counts[seg]
    return knots[seg] + h[seg] * frac, seg


def _bent(spline, rho, rho_mid, frame):
    """The chain with joint corrections rho (r + 1, 3) and middle-point corrections rho_mid (r, 3) applied as
    in the module docstring."""
    ctrl = spline.control_points.copy()
    r = len(ctrl)
    per_point = np.empty((r, 7, 3))
    per_point[:, :3] = rho[:-1, None]
    per_point[:, 4:] = rho[1:, None]
    per_point[:, 3] = rho_mid
    moved = frame.apply(ctrl.reshape(-1, 4), per_point.reshape(-1, 3)).reshape(ctrl.shape)
    moved *= np.sign(np.sum(moved * ctrl, axis=2))[..., None]  # the same sheet as before
    return dataclasses.replace(spline, control_points=moved)


def make_room(spline, wrist):
    """The blended chain ``spline`` bent out of ``wrist``'s singularity margin; returns the bent spline, the
    largest displacement of the path (rad, rotation angle, measured on the samples), the parameters u where
    the path moved, and None — or the spline itself, 0, none and None when the path keeps out of the
    margin; where no bend clears it, an infinite displacement, the u where the path is too close, and the
    reason as one line."""
    frame = _Frame.of(wrist)
    u, seg = _sample_u(spline.knots)
    target = wrist.singularity_margin * (1 + SAFETY[0]) + SAFETY[1]
    dist, axis = distance_from_singularity(frame, spline.evaluate(u))
    if dist.min() >= target:
        return spline, 0.0, np.zeros(0), None
    # the bend wanted at each sample: its deficit times one scale s, the least s that clears the margin
    shape = np.maximum(target - dist, 0.0)
    (profile, axes), (profile_mid, axes_mid) = _bend_profile(spline.knots, u, seg, shape, axis)

    def bend(scale):
        """The chain bent by ``scale`` times the profile, and its clearance of the target."""
        bent = _bent(spline, (scale * profile)[:, None] * axes, (scale * profile_mid)[:, None] * axes_mid, frame)
        return bent, distance_from_singularity(frame, bent.evaluate(u))[0].min() - target

    bent = _least_clearing(bend, float(dist.min() - target))
    dist = distance_from_singularity(frame, bent.evaluate(u))[0]
    if dist.min() < wrist.singularity_margin:
        return bent, np.inf, u[shape > 0], _no_room(wrist, spline.knots, u, dist)
    grid = np.union1d(u, spline.knots)
    shift = 2.0 * sphere.distance(bent.evaluate(grid), spline.evaluate(grid))
    return bent, float(shift.max()), grid[shift > 1e-12], None


def _bend_profile(knots, u, seg, shape, axis):
    """Per joint, then per middle control point: the strongest wish ``shape`` of the samples at ``u`` within
    reach of it (the bump (1 − (Δu/W)²)³, W the larger of :data:`WIDTH` and the sample's segment: a long
    blend bends as a whole) and that sample's push axis; the first and last joints never move."""
    width = np.maximum(WIDTH, np.diff(knots)[seg])

    def spread(at):
        gap = (at[:, None] - u[None, :]) / width[None, :]
        reach = np.where(np.abs(gap) < 1, (1 - gap**2) ** 3, 0.0) * shape[None, :]
        k = np.argmax(reach, axis=1)
        return reach[np.arange(len(at)), k], axis[k]

    joints = spread(knots)
    joints[0][[0, -1]] = 0.0
    return joints, spread(0.5 * (knots[:-1] + knots[1:]))


def _least_clearing(bend, f_lo):
    """The bend of the least scale that clears the target (``bend(scale)`` gives the bent chain and its
    clearance; ``f_lo`` the clearance unbent): scales grown by 1.6 from 1 to :data:`MAX_SCALE` until one
    clears, then regula falsi between the last two, keeping the clearing end; the largest tried if none
    clears."""
    lo, hi = 0.0, 1.0
    bent, f_hi = bend(hi)
    while f_hi < 0 and hi < MAX_SCALE:
        lo, f_lo = hi, f_hi
        hi *= 1.6
        bent, f_hi = bend(hi)
    if f_hi < 0:
        return bent
    for _ in range(ROUNDS):
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        mid = min(max(mid, lo + 0.05 * (hi - lo)), hi - 0.05 * (hi - lo))
        trial, f_mid = bend(mid)
        if f_mid >= 0:
            hi, f_hi, bent = mid, f_mid, trial
        else:
            lo, f_lo = mid, f_mid
        if hi - lo < 1e-3 * hi:
            break
    return bent


def _no_room(wrist, knots, u, dist):
    """The one line saying why no bend clears the margin: near an end, the end waypoint is in the way."""
    k = int(np.argmin(dist))
    near_end = min(u[k] - knots[0], knots[-1] - u[k]) < WIDTH
    return (f"the path cannot be bent out of the wrist's singularity margin "
            f"({np.degrees(wrist.singularity_margin):.1f} deg; it stays {np.degrees(dist[k]):.2f} deg from the "
            "singularity) " + ("without moving its first or last waypoint: move that waypoint away from the "
                               "singularity" if near_end else "within max_deviation: raise it or move the "
                               "waypoints away from the singularity"))
