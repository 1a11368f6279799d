"""Exact resampling of a sampled joint path: a quintic Hermite per interval through angles, velocities and
accelerations.

On interval :math:`[t_i, t_{i+1}]`, :math:`h = t_{i+1} - t_i`, :math:`u = (\\tau - t_i)/h`, the quintic

.. math:: p(u) = c_0 + c_1 u + c_2 u^2 + c_3 u^3 + c_4 u^4 + c_5 u^5

matches :math:`p, \\dot p, \\ddot p` at both ends: :math:`c_0 = p_0`, :math:`c_1 = h v_0`,
:math:`c_2 = h^2 a_0 / 2` and, with :math:`\\Delta = p_1 - p_0`,

.. math::
    c_3 &= 10\\Delta - 6 h v_0 - 4 h v_1 - \\tfrac32 h^2 a_0 + \\tfrac12 h^2 a_1 \\\\
    c_4 &= -15\\Delta + 8 h v_0 + 7 h v_1 + \\tfrac32 h^2 a_0 - h^2 a_1 \\\\
    c_5 &= 6\\Delta - 3 h v_0 - 3 h v_1 - \\tfrac12 h^2 a_0 + \\tfrac12 h^2 a_1 .

Consecutive pieces share position, velocity and acceleration at the samples, so the resampled path is C²,
equal to the samples at the sample times and exact for any quintic path; for a smooth path its error is
:math:`O(h^6)`. Derivatives are the polynomial's own (``d/dτ = h^{-1} d/du``), never finite differences.
"""

from __future__ import annotations

import numpy as np


def _coefficients(p0, p1, v0, v1, a0, a1, h):
    """(6, n, k) coefficients of the per-interval quintics in u."""
    d = p1 - p0
    hv0, hv1, ha0, ha1 = h * v0, h * v1, h * h * a0, h * h * a1
    return np.stack([
        p0,
        hv0,
        0.5 * ha0,
        10 * d - 6 * hv0 - 4 * hv1 - 1.5 * ha0 + 0.5 * ha1,
        -15 * d + 8 * hv0 + 7 * hv1 + 1.5 * ha0 - ha1,
        6 * d - 3 * hv0 - 3 * hv1 - 0.5 * ha0 + 0.5 * ha1,
    ])


def quintic_hermite(t, q, qd, qdd, tau):
    """Angles, velocities, accelerations and jerks (each (M, k)) at times ``tau`` (M,) of the C² quintic
    Hermite path through samples ``q, qd, qdd`` (N, k) at increasing times ``t`` (N,). ``tau`` must lie in
    ``[t[0], t[-1]]``."""
    t = np.asarray(t, dtype=float)
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    tau = np.asarray(tau, dtype=float)
    i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, len(t) - 2)
    h = (t[i + 1] - t[i])[:, None]
    c = _coefficients(q[i], q[i + 1], qd[i], qd[i + 1], qdd[i], qdd[i + 1], h)
    u = ((tau - t[i]) / h[:, 0])[:, None]
    pos = c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))))
    d1 = c[1] + u * (2 * c[2] + u * (3 * c[3] + u * (4 * c[4] + u * 5 * c[5])))
    d2 = 2 * c[2] + u * (6 * c[3] + u * (12 * c[4] + u * 20 * c[5]))
    d3 = 6 * c[3] + u * (24 * c[4] + u * 60 * c[5])
    return pos, d1 / h, d2 / h ** 2, d3 / h ** 3
