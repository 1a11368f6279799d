"""Validation of point sets on S^m before any spline construction.

:func:`as_points` turns user input into a float array ``(r+1, m+1)`` of unit vectors, or raises
:class:`~trajgen.errors.InputError` (a ``ValueError``) with a one-line message naming the offending point
index and what to do. Thresholds (module constants, all in radians or plain norm units):

* ``NORM_TOL = 1e-6`` — a point whose Euclidean norm differs from 1 by more than this is rejected unless
  ``normalize=True`` (then every point is divided by its norm; a zero or near-zero vector is still rejected).
* ``DUPLICATE_TOL = 1e-12`` — consecutive points closer than this (geodesic distance) are duplicates: a
  segment between them has no direction, the paper's θ_j ≠ 0 requirement (the set C̃ⁿ of §3) fails.
  1e-12 rad is ~10⁴ ulps of the unit sphere, far above rounding noise of a normalised input and far below
  any meaningful waypoint spacing.
* ``ANTIPODAL_TOL = 1e-9`` (from :mod:`trajgen.geometry.sphere`) — consecutive points whose distance is within this of
  π have no unique minimizing geodesic (the set Cⁿ of §2), so no spherical Bézier segment joins them.
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry.sphere import ANTIPODAL_TOL, distance

NORM_TOL = 1e-6
DUPLICATE_TOL = 1e-12


def _ragged_index(points):
    """Index and length of the first entry whose length differs from entry 0 (or None)."""
    try:
        rows = list(points)
    except TypeError:
        return None
    lens = []
    for k, row in enumerate(rows):
        try:
            lens.append(len(row))
        except TypeError:
            return k, None
        if lens[-1] != lens[0]:
            return k, lens[-1]
    return None


def as_points(points, *, normalize=False, name="points"):
    """Validate ``points`` as r+1 ≥ 2 unit vectors of one dimension m+1 ≥ 2; return a new float array.

    Raises :class:`~trajgen.errors.InputError` naming the first bad index for: mixed dimensions / wrong shape, fewer than two
    points, non-finite values, norm off 1 by more than ``NORM_TOL`` (unless ``normalize``), consecutive
    duplicates (distance < ``DUPLICATE_TOL``) and antipodal neighbours (distance within ``ANTIPODAL_TOL`` of π).
    """
    try:
        arr = np.array(points, dtype=float)
    except (ValueError, TypeError):
        bad = _ragged_index(points)
        if bad is not None:
            k, ln = bad
            raise InputError(
                f"{name}[{k}] has {ln if ln is not None else 'no'} coordinates, unlike {name}[0]: "
                "give every point the same dimension m+1") from None
        raise InputError(f"{name} is not a numeric (r+1, m+1) array: give a list of equal-length vectors") from None
    if arr.ndim != 2:
        raise InputError(f"{name} must be a 2-D array (r+1 points, m+1 coordinates), got shape {arr.shape}")
    if arr.shape[1] < 2:
        raise InputError(f"{name} have {arr.shape[1]} coordinate(s): points on S^m need m+1 ≥ 2 coordinates")
    if arr.shape[0] < 2:
        raise InputError(f"{name} has {arr.shape[0]} point(s): interpolation needs at least two")
    finite = np.isfinite(arr).all(axis=1)
    if not finite.all():
        k = int(np.argmin(finite))
        raise InputError(f"{name}[{k}] has a non-finite coordinate ({arr[k].tolist()}): remove or fix it")
    nrm = np.sqrt(np.einsum("ij,ij->i", arr, arr))
    if normalize:
        small = nrm < 1e-12
        if small.any():
            k = int(np.argmax(small))
            raise InputError(f"{name}[{k}] is (nearly) the zero vector (norm {nrm[k]:.3g}): it has no direction")
        arr = arr / nrm[:, None]
    else:
        off = np.abs(nrm - 1.0) > NORM_TOL
        if off.any():
            k = int(np.argmax(off))
            raise InputError(
                f"{name}[{k}] has norm {nrm[k]:.9g}, not 1 (tolerance {NORM_TOL:g}): "
                "pass unit vectors or normalize=True")
    d = distance(arr[:-1], arr[1:])
    dup = d < DUPLICATE_TOL
    if dup.any():
        k = int(np.argmax(dup))
        raise InputError(
            f"{name}[{k + 1}] duplicates {name}[{k}] (distance {d[k]:.3g} rad < {DUPLICATE_TOL:g}): "
            "remove the repeated point")
    anti = np.pi - d < ANTIPODAL_TOL
    if anti.any():
        k = int(np.argmax(anti))
        raise InputError(
            f"{name}[{k}] and {name}[{k + 1}] are antipodal (distance π − {np.pi - d[k]:.3g}): "
            "no unique geodesic joins them; insert an intermediate point")
    return arr
