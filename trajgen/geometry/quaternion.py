r"""Unit quaternions as points of S³: products, the double cover, and the angular rates of a curve.

Scalar-first ``[w, x, y, z]`` throughout (MuJoCo's convention); inputs in scalar-last order are accepted
with ``scalar_first=False``, as in scipy. A world-frame angular velocity ω satisfies q̇ = ½ ω ⊗ q, so

.. math::  ω = 2\,\operatorname{vec}(q̇ ⊗ q^*),\qquad
           α = \dot ω = 2\,\operatorname{vec}(q̈ ⊗ q^* + q̇ ⊗ \dot q^*) = 2\,\operatorname{vec}(q̈ ⊗ q^*),

the last term dropping because q̇ ⊗ q̇* = |q̇|² is real.
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError


def multiply(p, q):
    """Hamilton product p ⊗ q of scalar-first quaternions, broadcast over leading axes."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def conjugate(q):
    q = np.asarray(q, float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


#: vec(a ⊗ q*)_i = Σ ± a_j q_k over these (sign, j, k), i = x, y, z (scalar-first indices)
_VEC_TERMS = (((1, 1, 0), (-1, 0, 1), (-1, 2, 3), (1, 3, 2)),
              ((1, 2, 0), (-1, 0, 2), (1, 1, 3), (-1, 3, 1)),
              ((1, 3, 0), (-1, 0, 3), (-1, 1, 2), (1, 2, 1)))


def _add_vec_product(out, a, q, scale, first):
    """out (…, 3) = (or +=, unless ``first``) scale · vec(a ⊗ q*), one component at a time through two
    contiguous buffers, so no (…, 4) temporary is formed and each output column is written once."""
    a = [a[..., j] for j in range(4)]
    q = [q[..., k] for k in range(4)]
    acc = np.empty(np.broadcast_shapes(a[0].shape, q[0].shape))
    term = np.empty_like(acc)
    for i, terms in enumerate(_VEC_TERMS):
        (_, j, k), rest = terms[0], terms[1:]
        np.multiply(a[j], q[k], out=acc)
        for sign, j, k in rest:
            np.multiply(a[j], q[k], out=term)
            (np.add if sign > 0 else np.subtract)(acc, term, out=acc)
        if first:
            np.multiply(acc, scale, out=out[..., i])
        else:
            out[..., i] += scale * acc


def _rate_into(out, a, q, b=None, p=None):
    """out = 2 vec(a ⊗ q*) (+ 2 vec(b ⊗ p*)): a world-frame rate from quaternion derivatives."""
    _add_vec_product(out, a, q, 2.0, first=True)
    if b is not None:
        _add_vec_product(out, b, p, 2.0, first=False)
    return out


def _rate(a, q, b=None, p=None):
    """:func:`_rate_into` as a new (…, 3) array."""
    a, q = np.asarray(a, float), np.asarray(q, float)
    if b is not None:
        b, p = np.asarray(b, float), np.asarray(p, float)
    return _rate_into(np.empty(np.broadcast_shapes(a.shape, q.shape)[:-1] + (3,)), a, q, b, p)


def angular_velocity(q, qdot):
    """World-frame ω = 2 vec(q̇ ⊗ q*)."""
    return _rate(qdot, q)


def angular_acceleration(q, qddot):
    """World-frame α = 2 vec(q̈ ⊗ q*)."""
    return _rate(qddot, q)


def angular_jerk(q, qdot, qddot, qdddot):
    """World-frame angular jerk dα/dt = 2 vec(q⃛ ⊗ q* + q̈ ⊗ q̇*) (differentiating α = 2 vec(q̈ ⊗ q*))."""
    return _rate(qdddot, q, qddot, qdot)


def world_rates_into(out, q, qdot, qddot=None, qdddot=None):
    """ω, α and the angular jerk of :func:`angular_velocity`, :func:`angular_acceleration` and
    :func:`angular_jerk`, written into ``out`` (a sequence of (…, 3) arrays, one per derivative given): the
    sampler's form, with no temporaries of the sample arrays' size."""
    _rate_into(out[0], qdot, q)
    if qddot is not None:
        _rate_into(out[1], qddot, q)
    if qdddot is not None:
        _rate_into(out[2], qdddot, q, qddot, qdot)


def rotate_inverse(q, v):
    """``R(q)ᵀ v``: world vectors ``v`` (…, 3) in the frame of ``q`` (…, 4), scalar-first unit quaternions.

    With q = (w, u): Rᵀ v = v − 2w (u × v) + 2 u × (u × v)."""
    q, v = np.asarray(q, float), np.asarray(v, float)
    w, u = q[..., :1], q[..., 1:]
    uv = np.cross(u, v)
    return v - 2.0 * w * uv + 2.0 * np.cross(u, uv)


def body_rates(q, omega, alpha=None, jerk=None):
    r"""Body-frame rates from world-frame ones — what scipy's ``RotationSpline(t, 1)`` and ``(t, 2)`` return.

    With Ṙ = [ω]× R = R [ω_b]×: the body rate :math:`ω_b = Rᵀω` (:math:`q̇ = ½ q ⊗ ω_b`), its derivative
    :math:`α_b = \dot ω_b = Rᵀα` (the term :math:`−ω_b × Rᵀω` vanishes) and
    :math:`\dot α_b = Rᵀ\dot α − ω_b × α_b`. Returns ``[ω_b, α_b, α̇_b]`` for the arguments given."""
    wb = rotate_inverse(q, omega)
    out = [wb]
    if alpha is not None:
        ab = rotate_inverse(q, alpha)
        out.append(ab)
        if jerk is not None:
            out.append(rotate_inverse(q, jerk) - np.cross(wb, ab))
    return out


def derivatives_from_rates(q, omega, alpha):
    """q̇ = ½ ω ⊗ q and q̈ = ½ (α ⊗ q + ω ⊗ q̇), ω and α world-frame (3-vectors)."""
    q = np.asarray(q, float)
    w = np.concatenate([np.zeros(np.shape(omega)[:-1] + (1,)), omega], axis=-1)
    a = np.concatenate([np.zeros(np.shape(alpha)[:-1] + (1,)), alpha], axis=-1)
    qd = 0.5 * multiply(w, q)
    return qd, 0.5 * (multiply(a, q) + multiply(w, qd))


def align_signs(q):
    """Resolve the double cover: flip q_i so that ⟨q_i, q_{i−1}⟩ ≥ 0 along the sequence.

    q and −q are the same rotation; choosing each sign against the previous (already aligned) waypoint makes
    every step the shortest rotation between them, at most 90° on S³ (180° of rotation). The first
    waypoint keeps its sign. A step of exactly 180° of rotation has no shortest direction: both signs give
    90° on S³ and the one given is kept.
    """
    q = np.array(q, float)
    d = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[False], d < 0])
    # sign of each point relative to its input: parity of the flips so far, applied cumulatively
    sign = np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)
    return q * sign[:, None]


def rotation_angle(p, q):
    """Angle of the rotation taking p to q, in [0, π]: twice the S³ distance from q to the nearer of ±p."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    sgn = np.where(np.einsum("...i,...i->...", p, q) >= 0, 1.0, -1.0)[..., None]
    return 4.0 * np.arctan2(np.linalg.norm(q - sgn * p, axis=-1), np.linalg.norm(q + sgn * p, axis=-1))


def as_quaternions(data, *, scalar_first=True, normalize=False, name="waypoint"):
    """Scalar-first unit quaternions (N, 4) from quaternions, scipy ``Rotation`` objects or rotation matrices.

    ``data`` may be an (N, 4) array or nested list (scalar-first ``[w, x, y, z]`` unless
    ``scalar_first=False``), an (N, 3, 3) array of rotation matrices, a ``scipy.spatial.transform.Rotation``
    (single or stacked), or a list or tuple of ``Rotation`` objects (each single or stacked, concatenated in
    order). Quaternions whose norm is off 1 by more than 1e-6 are rejected with the norm shown, unless
    ``normalize=True``. Anything else — another shape, ragged rows, values that are not numbers, NaN or
    infinity, a zero quaternion — is an :class:`~trajgen.errors.InputError` naming the shape or the entry and
    what is expected. The number of entries is the caller's to check (N may be 0 or 1 here).
    """
    from scipy.spatial.transform import Rotation

    if isinstance(data, Rotation):
        return _rotation_quaternions(data)
    if isinstance(data, (list, tuple)) and any(isinstance(r, Rotation) for r in data):
        other = next(i for i, r in enumerate(data) if not isinstance(r, Rotation)) \
            if not all(isinstance(r, Rotation) for r in data) else None
        if other is not None:
            raise InputError(f"{name} {other} is a {type(data[other]).__name__} among scipy Rotations: give all "
                             "waypoints as Rotations (or one stacked Rotation) or all as quaternions")
        return np.concatenate([_rotation_quaternions(r) for r in data])
    arr = _numbers(data, name)
    if arr.ndim == 3 and arr.shape[1:] == (3, 3):
        return rotations_from_matrices(arr, name=name)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise InputError(f"{name}s must be an (N, 4) array of quaternions {_ORDER[scalar_first]}, (N, 3, 3) "
                         f"rotation matrices or a scipy Rotation; got shape {arr.shape}{_shape_hint(arr.shape)}")
    bad = ~np.all(np.isfinite(arr), axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{name} {i}: quaternion has a non-finite value {arr[i].tolist()}")
    if not scalar_first:
        arr = np.roll(arr, 1, axis=1)
    norms = np.linalg.norm(arr, axis=1)
    if np.any(norms < 1e-12):
        i = int(np.argmax(norms < 1e-12))
        raise InputError(f"{name} {i}: quaternion is zero; give a unit quaternion {_ORDER[scalar_first]}")
    off = np.abs(norms - 1.0) > 1e-6
    if off.any() and not normalize:
        i = int(np.argmax(off))
        raise InputError(f"{name} {i}: quaternion norm is {norms[i]:.9g}, not 1; normalise it "
                         "(or pass normalize=True / `normalize: true`)")
    return arr / norms[:, None]


_ORDER = {True: "[w, x, y, z]", False: "[x, y, z, w]"}


def _rotation_quaternions(rot):
    """A ``Rotation``'s quaternions as (N, 4) rows, scalar-first (a single rotation is one row)."""
    return np.asarray(rot.as_quat(scalar_first=True), float).reshape(-1, 4)


def _numbers(data, name):
    """``data`` as a float array, or an InputError for ragged rows and values that are not real numbers."""
    try:
        raw = np.asarray(data)
    except ValueError:  # numpy refuses ragged nesting
        raw = None
    if raw is None or raw.dtype == object:
        rows = _row_lengths(data)
        if rows is not None:
            k = next((i for i, n in enumerate(rows) if n != rows[0]), None)
            if k is not None:
                raise InputError(f"{name}s are ragged: {name} {k} has {rows[k]} values, {name} 0 has {rows[0]}; "
                                 "give every waypoint as 4 numbers [w, x, y, z] (or a 3×3 matrix)")
    if raw is None or raw.dtype.kind not in "iuf":
        kind = "nested sequences of different depths" if raw is None else kind_of(raw)
        raise InputError(f"{name}s must be real numbers (an (N, 4) array of quaternions, (N, 3, 3) matrices or "
                         f"a scipy Rotation), got {kind}")
    return raw.astype(float)


def kind_of(arr) -> str:
    """What an array that is not real numbers holds, for a message."""
    return {"U": "text", "S": "text", "c": "complex numbers", "b": "booleans", "M": "dates",
            "m": "time spans"}.get(arr.dtype.kind, "values that are not numbers (None or other objects)")


def _row_lengths(data):
    """The length of each entry of ``data`` (None when it is not a sequence of sequences)."""
    try:
        return [len(row) for row in data]
    except TypeError:
        return None


def _shape_hint(shape):
    """What an array of this shape probably is, and how to pass it."""
    if len(shape) == 1 and shape[0] == 4:
        return " (one quaternion: give at least two waypoints, as rows of an (N, 4) array)"
    if len(shape) >= 1 and 0 in shape:
        return " (no waypoints)"
    if shape == (3, 3):
        return " (one rotation matrix: give at least two as an (N, 3, 3) array)"
    if len(shape) == 2 and shape[1] == 3:
        return " (rotation vectors? pass scipy's Rotation.from_rotvec(...))"
    return ""


def rotations_from_matrices(mats, *, name="waypoint", label=None):
    """Quaternions from (N, 3, 3) rotation matrices, rejecting non-rotations; ``label(i)`` names entry i."""
    label = label or (lambda i: f"{name} {i}")
    mats = np.asarray(mats, float)
    if not len(mats):
        return np.empty((0, 4))
    if not np.all(np.isfinite(mats)):
        i = int(np.argmax(~np.all(np.isfinite(mats.reshape(len(mats), -1)), axis=1)))
        raise InputError(f"{label(i)}: rotation matrix has a non-finite value")
    eye = np.eye(3)
    err = np.abs(np.einsum("nji,njk->nik", mats, mats) - eye).max(axis=(1, 2))
    det = np.linalg.det(mats)
    bad = (err > 1e-6) | (det < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{label(i)}: not a rotation matrix (|RᵀR − I| = {err[i]:.3g}, det = {det[i]:.6g})")
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(mats).as_quat(scalar_first=True)
