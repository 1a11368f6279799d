"""The two wrist families and their Euler angles: which family three axes form, and the angles of a rotation.

A spherical wrist of three hinges whose axes :math:`w_1, w_2, w_3` (base frame, zero configuration) are

* **Tait–Bryan** (``"tait_bryan"``): mutually orthogonal, e.g. yaw–pitch–roll z, y, x. With
  :math:`s = \\operatorname{sign}\\det[w_1\\,w_2\\,w_3]` the basis :math:`B = [w_1\\;w_2\\;s w_3]` is a rotation, and
  :math:`\\operatorname{Rot}(Be, \\theta) = B \\operatorname{Rot}(e, \\theta) B^T` turns the wrist into intrinsic
  x–y–z Euler angles :math:`B^T R_w B = R_x(a) R_y(b) R_z(c)`, :math:`(a, b, c) = (q_1, q_2, s q_3)`.
  Singular where :math:`\\cos b = 0` (middle joint at ±90°, first and third axes aligned).
* **Proper Euler** (``"proper_euler"``): first and third parallel (:math:`w_3 = s w_1`, :math:`s = \\pm 1`), the
  middle orthogonal to them, e.g. roll–pitch–roll x, y, x or z, y, z. With :math:`B = [w_1\\;w_2\\;w_1 \\times w_2]`,
  :math:`B^T R_w B = R_x(a) R_y(b) R_x(c)`, :math:`(a, b, c) = (q_1, q_2, s q_3)`. Singular where
  :math:`\\sin b = 0` (middle joint at 0 or ±180°, first and third axes aligned) — the zero pose itself.

Here :math:`R_w = R_\\text{base}^T R R_\\text{tool}^T` is the wrist's own rotation. Angles read exactly
(``atan2`` of matrix entries, never ``arccos``). Tait–Bryan, :math:`M = R_x(a)R_y(b)R_z(c)`:
:math:`b = \\operatorname{atan2}(M_{02}, \\sqrt{M_{00}^2 + M_{01}^2})`, :math:`a = \\operatorname{atan2}(-M_{12},
M_{22})`, :math:`c = \\operatorname{atan2}(-M_{01}, M_{00})`, second branch :math:`(a + \\pi, \\pi - b, c + \\pi)`.
Proper Euler, :math:`M = R_x(a)R_y(b)R_x(c)` with :math:`M_{00} = \\cos b`, :math:`(M_{01}, M_{02}) = \\sin b
(\\sin c, \\cos c)`, :math:`(M_{10}, M_{20}) = \\sin b (\\sin a, -\\cos a)`: :math:`b = \\operatorname{atan2}(\\sqrt{M_{01}^2
+ M_{02}^2}, M_{00})`, :math:`a = \\operatorname{atan2}(M_{10}, -M_{20})`, :math:`c = \\operatorname{atan2}(M_{01},
M_{02})`, second branch :math:`(a + \\pi, -b, c + \\pi)`.

At the singularity only one combination :math:`\\sigma = a + \\kappa c` is determined, with :math:`\\kappa =
\\operatorname{sign}\\sin b` (Tait–Bryan) or :math:`\\operatorname{sign}\\cos b` (proper Euler), the same on both
branches. It is read exactly everywhere from entries whose common factor is at least 1: Tait–Bryan
:math:`(M_{10} + \\kappa M_{21}, M_{11} - \\kappa M_{20}) = (1 + |\\sin b|)(\\kappa\\sin\\sigma, \\cos\\sigma)`, proper
Euler :math:`(M_{21} - \\kappa M_{12}, M_{11} + \\kappa M_{22}) = (1 + |\\cos b|)(\\sin\\sigma, \\cos\\sigma)`. Near the
singularity :math:`a` and :math:`c` separately are ill-conditioned like :math:`\\varepsilon / |\\det J|`; they are
moved along :math:`(1, \\kappa)` onto the exact :math:`\\sigma`, so the orientation they give stays exact to
rounding however close the singularity.
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError

TAIT_BRYAN = "tait_bryan"
PROPER_EULER = "proper_euler"
FAMILIES = (TAIT_BRYAN, PROPER_EULER)
#: how far (rad) from orthogonal / parallel the axes may be, e.g. a model's body quaternions written with
#: 6–7 digits; the closed-form angles are then polished on the exact kinematics (see :mod:`trajgen.robot.kinematics`)
AXIS_TOLERANCE = 1e-6
#: the middle joint's singular values, for messages
SINGULAR_TEXT = {TAIT_BRYAN: "±90 deg", PROPER_EULER: "0 or ±180 deg"}


def defect(axes: np.ndarray, family: str) -> float:
    """How far (rad, to first order) unit axes are from the exact arrangement of ``family``: the largest
    |cosine| of a pair that should be orthogonal, or |sine| of the pair that should be parallel."""
    c12, c23, c13 = (abs(float(axes[i] @ axes[j])) for i, j in ((0, 1), (1, 2), (0, 2)))
    if family == TAIT_BRYAN:
        return max(c12, c23, c13)
    return max(c12, c23, float(np.linalg.norm(np.cross(axes[0], axes[2]))))


def classify(axes: np.ndarray, where: str) -> str:
    """The family of three unit axes (3, 3), one per row; :class:`InputError` when they fit neither."""
    for family in FAMILIES:
        if defect(axes, family) <= AXIS_TOLERANCE:
            return family
    c12, c23, c13 = (abs(float(axes[i] @ axes[j])) for i, j in ((0, 1), (1, 2), (0, 2)))
    raise InputError(
        f"{where}: the joint axes fit neither wrist family (|w1·w2| = {c12:.3g}, |w2·w3| = {c23:.3g}, "
        f"|w1·w3| = {c13:.3g}): give three mutually orthogonal axes (Tait-Bryan, e.g. z, y, x) or first and "
        "third parallel with the middle orthogonal (proper Euler, e.g. x, y, x)")


def basis(axes: np.ndarray, family: str) -> tuple[np.ndarray, float]:
    """``(B, s)``: the rotation whose columns are the canonical axes, and the sign with ``c = s q3``."""
    w1, w2, w3 = axes
    if family == TAIT_BRYAN:
        s = float(np.sign(np.linalg.det(axes.T)))
        return np.column_stack([w1, w2, s * w3]), s
    return np.column_stack([w1, w2, np.cross(w1, w2)]), float(np.sign(w1 @ w3))


def euler_angles(M: np.ndarray, family: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both branches of the canonical angles of rotations ``M`` (N, 3, 3): ``(C, cond, sigma, kappa)`` with
    ``C`` (N, 2, 3) in (−π, π], ``cond`` = |cos b| (Tait–Bryan) or |sin b| (proper Euler), 0 at the
    singularity, and ``sigma = a + kappa c``, the combination that stays determined there."""
    if family == TAIT_BRYAN:
        cond = np.hypot(M[:, 0, 0], M[:, 0, 1])
        a = np.arctan2(-M[:, 1, 2], M[:, 2, 2])
        b = np.arctan2(M[:, 0, 2], cond)
        c = np.arctan2(-M[:, 0, 1], M[:, 0, 0])
        kappa = np.where(M[:, 0, 2] < 0, -1.0, 1.0)
        # (M10 ± M21, M11 ∓ M20) = (1 ± sin b)(sin(a ± c), cos(a ± c)): the sign of sin b is the large factor
        sigma = kappa * np.arctan2(M[:, 1, 0] + kappa * M[:, 2, 1], M[:, 1, 1] - kappa * M[:, 2, 0])
        second_b = np.pi - b
    else:
        cond = np.hypot(M[:, 0, 1], M[:, 0, 2])
        a = np.arctan2(M[:, 1, 0], -M[:, 2, 0])
        b = np.arctan2(cond, M[:, 0, 0])
        c = np.arctan2(M[:, 0, 1], M[:, 0, 2])
        kappa = np.where(M[:, 0, 0] < 0, -1.0, 1.0)
        # (M21 ∓ M12, M11 ± M22) = (1 ± cos b)(sin(a ± c), cos(a ± c))
        sigma = np.arctan2(M[:, 2, 1] - kappa * M[:, 1, 2], M[:, 1, 1] + kappa * M[:, 2, 2])
        second_b = -b
    # a and c alone are ill-conditioned like eps / cond; move them along (1, kappa) onto the exact sigma, so
    # the orientation stays exact to rounding however close the singularity (far from it the shift is ~eps)
    r = wrap(sigma - a - kappa * c)
    a, c = a + 0.5 * r, c + kappa * 0.5 * r
    first = np.stack([a, b, c], axis=-1)
    second = np.stack([a + np.pi, second_b, c + np.pi], axis=-1)
    return np.stack([wrap(first), wrap(second)], axis=1), cond, sigma, kappa


def singularity_distance(middle: np.ndarray, family: str) -> np.ndarray:
    """Angle (rad, ≥ 0) of the middle joint from its nearest singular value: ±90° + k·180° (Tait–Bryan),
    k·180° (proper Euler). Equals :math:`\\arcsin|\\det J|`, computed from the angle so it stays exact."""
    r = np.mod(np.asarray(middle, dtype=float), np.pi)          # [0, π)
    if family == TAIT_BRYAN:
        return np.abs(r - 0.5 * np.pi)
    return np.minimum(r, np.pi - r)


def wrap(x: np.ndarray) -> np.ndarray:
    """Angles into [−π, π)."""
    return (x + np.pi) % (2.0 * np.pi) - np.pi
