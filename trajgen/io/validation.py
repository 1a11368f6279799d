"""Checks of config and input values, one clear line each (shared by the YAML loaders of the core and ``sim``).

Every check returns the value in the form the caller needs or raises :class:`~trajgen.errors.InputError` with
one line: ``where`` (file and key, e.g. ``"wrist.yaml: limits.max_joint_velocity"``), what is wrong, and what to
give instead. ``trajgen.io`` exports them as :func:`~trajgen.io.check_number`, :func:`~trajgen.io.check_keys`,
:func:`~trajgen.io.check_vector`, :func:`~trajgen.io.check_per_joint` and :func:`~trajgen.io.check_flag`.
"""

from __future__ import annotations

import math

import numpy as np

from trajgen.errors import InputError


def number(value, where: str, *, integer: bool = False, positive: bool = False, nonnegative: bool = False):
    """``value`` as a finite number (int when ``integer``: a whole float such as YAML's ``1e6`` is taken as one),
    or an :class:`~trajgen.errors.InputError` naming ``where``."""
    if integer and isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        kind = "an integer" if integer else "a number"
        raise InputError(f"{where} must be {kind}, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{where} must be finite, got {value!r}")
    if positive and value <= 0:
        raise InputError(f"{where} must be positive, got {value:g}")
    if nonnegative and value < 0:
        raise InputError(f"{where} must not be negative, got {value:g}")
    return value


def check_keys(mapping, allowed, where: str, renamed: dict | None = None) -> dict:
    """``mapping`` itself if it is a dict whose keys all lie in ``allowed``; a typo is named, never ignored, and
    a key of ``renamed`` (old name -> new name, see ``docs/vocabulary.md``) is named with its new name."""
    if not isinstance(mapping, dict):
        raise InputError(f"{where} must be a mapping of keys to values, got {type(mapping).__name__}")
    unknown = sorted(set(mapping) - set(allowed), key=str)
    old = [k for k in unknown if k in (renamed or {})]
    if old:
        raise InputError(renamed_key(where, old[0], renamed[old[0]]))
    if unknown:
        raise InputError(f"{where}: unknown key {unknown[0]!r}; allowed keys are {', '.join(sorted(allowed))}")
    return mapping


def renamed_key(where: str, old, new: str) -> str:
    """The one line that refuses a key renamed since an earlier version."""
    return f"{where}: key {old!r} renamed: use {new}"


def check_vector(value, n: int, where: str) -> np.ndarray:
    """``value`` (a list or tuple of ``n`` finite numbers, as YAML gives it) as a float array of shape ``(n,)``."""
    arr = None
    if isinstance(value, (list, tuple)) and not any(isinstance(v, bool) for v in value):  # YAML true is not 1
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            arr = None
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{where} must be a list of {n} finite numbers, got {value!r}")
    return arr


def check_per_joint(value, where: str, joints: int = 3) -> np.ndarray:
    """One number for every joint, or a list of one per joint (base to tool), as a ``(joints,)`` float array."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.full(joints, float(number(value, where)))
    try:
        return check_vector(value, joints, where)
    except InputError:
        raise InputError(f"{where} must be a number or a list of {joints} finite numbers (one per joint), "
                         f"got {value!r}") from None


def check_flag(value, where: str) -> bool:
    """``value`` if it is a YAML boolean (``true``/``false``); ``1``, ``"yes"`` and the like are refused."""
    if not isinstance(value, bool):
        raise InputError(f"{where} must be true or false, got {value!r}")
    return value
