"""Unit quaternions and rotation vectors as plain float tuples, for one control cycle at a time.

numpy's per-call overhead (≈ 1 µs) dwarfs the arithmetic of a 3-vector, so the online generator's hot path
uses the ``math`` module on tuples. Conventions as everywhere in trajgen: scalar-first ``(w, x, y, z)``, world
frame, ``q(t) = exp(½ θ) ⊗ q_0`` for a rotation vector θ applied in the world.

``exp_rotvec(θ) = (cos(|θ|/2), sin(|θ|/2) θ/|θ|)`` uses ``sin(x)/x`` as its series below 1e-4 (exact to
rounding); ``log_short(q)`` returns the rotation vector of angle in [0, π] (the short way: ``q`` and ``−q`` give
the same vector), via ``atan2`` of the vector norm and ``|w|`` — exact at 0, explicit at π, where the axis of a
half-turn is the vector part itself and the two signs coincide up to the sign of that axis.
"""

from __future__ import annotations

import math


def multiply(a, b):
    """Hamilton product ``a ⊗ b`` of two quaternion tuples."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def exp_rotvec(x, y, z):
    """The unit quaternion of rotation vector ``(x, y, z)`` (rad)."""
    n2 = x * x + y * y + z * z
    if n2 < 1e-8:                       # |θ| < 1e-4: sin(|θ|/2)/|θ| = ½ − |θ|²/48 + |θ|⁴/3840, error < 1e-19
        s = 0.5 - n2 / 48.0 + n2 * n2 / 3840.0
        return (1.0 - n2 / 8.0 + n2 * n2 / 384.0, s * x, s * y, s * z)
    n = math.sqrt(n2)
    s = math.sin(0.5 * n) / n
    return (math.cos(0.5 * n), s * x, s * y, s * z)


def log_short(q):
    """Rotation vector (angle in [0, π]) of the unit quaternion ``q``, the same for ``q`` and ``−q``."""
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-8:                        # 2 atan2(n, w) / n = 2/w (1 − n²/(3w²)), exact to rounding here
        s = 2.0 / w * (1.0 - n * n / (3.0 * w * w))
    else:
        s = 2.0 * math.atan2(n, w) / n
    return (s * x, s * y, s * z)


def conjugate(q):
    return (q[0], -q[1], -q[2], -q[3])


def normalized(q):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def norm(x, y, z):
    return math.sqrt(x * x + y * y + z * z)
