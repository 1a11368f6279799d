"""Checks of config and input values, one clear line each (shared by the YAML loaders of the core and ``sim``).

Every check returns the value in the form the caller needs or raises :class:`~trajgen.errors.InputError` with
one line: ``where`` (file and key, e.g. ``"wrist.yaml: limits.max_joint_velocity"``), what is wrong, and what to
give instead. ``trajgen.io`` exports them as :func:`~trajgen.io.check_number`, :func:`~trajgen.io.check_keys`,
:func:`~trajgen.io.check_vector`, :func:`~trajgen.io.check_per_joint` and :func:`~trajgen.io.check_flag`. A value a
message shows is shown by ``shown``: its ``repr``, cut short when it is long (a message stays one short line
whatever the file holds).
"""

from __future__ import annotations

import math
import numbers
import reprlib

import numpy as np

from trajgen.errors import InputError


class _Shown(reprlib.Repr):
    """``reprlib``'s bounded repr, also for an integer too long for ``repr`` itself (ValueError beyond 4300
    digits)."""

    def repr_int(self, x, level):
        try:
            return super().repr_int(x, level)
        except ValueError:  # beyond the digits Python converts to text (sys.int_info.default_max_str_digits)
            return f"<an integer of about {x.bit_length() * 0.30103:.0f} digits>"


#: how a message shows a value: as ``repr`` does for short ones, long strings, numbers and lists cut short
#: with "..." and nesting beyond three levels elided
_SHOWN = _Shown()
_SHOWN.maxlevel, _SHOWN.maxstring, _SHOWN.maxlong, _SHOWN.maxother = 3, 60, 40, 60
_SHOWN.maxlist = _SHOWN.maxtuple = _SHOWN.maxset = _SHOWN.maxfrozenset = _SHOWN.maxdeque = _SHOWN.maxarray = 9
_SHOWN.maxdict = 6
#: the longest a value's text may be in a message
SHOWN_CHARS = 160


def shown(value) -> str:
    """``repr(value)`` for a message, bounded: ``'fast'``, ``[1, 2, 3]`` as ``repr`` writes them, but a long
    string, a huge integer or a long or deeply nested list cut short (``[[1, 2, 3], [...], ...]``, and at
    ``SHOWN_CHARS`` characters in all), so that a message never grows with the value it reports."""
    text = _SHOWN.repr(value)
    if "\n" in text:  # an array or an object that prints on several lines: its type, for a one-line message
        return f"a value of type {type(value).__name__}"
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 3] + "..."


def is_real(value) -> bool:
    """Whether ``value`` is a real number (int, float, a numpy scalar), booleans and text not being numbers."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _finite(value) -> bool:
    """``math.isfinite`` for any real number, an integer too large for a float64 counting as not finite."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def number(value, where: str, *, integer: bool = False, positive: bool = False, nonnegative: bool = False):
    """``value`` as a finite number (int when ``integer``: a whole float such as YAML's ``1e6`` is taken as one),
    or an :class:`~trajgen.errors.InputError` naming ``where``."""
    if integer and isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        kind = "an integer" if integer else "a number"
        raise InputError(f"{where} must be {kind}, got {shown(value)}")
    if not _finite(value):
        raise InputError(f"{where} must be finite, got {shown(value)}")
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
        raise InputError(f"{where}: unknown key {shown(unknown[0])}; allowed keys are {', '.join(sorted(allowed))}")
    return mapping


def renamed_key(where: str, old, new: str) -> str:
    """The one line that refuses a key renamed since an earlier version."""
    return f"{where}: key {shown(old)} renamed: use {new}"


def check_vector(value, n: int, where: str) -> np.ndarray:
    """``value`` (a list or tuple of ``n`` finite numbers, as YAML gives it) as a float array of shape ``(n,)``."""
    arr = None
    # numbers only: YAML's true is not 1, nor is the text "1" (which numpy would convert)
    if isinstance(value, (list, tuple)) and all(is_real(v) for v in value):
        arr = np.array([float(v) if _finite(v) else math.inf for v in value])
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{where} must be a list of {n} finite numbers, got {shown(value)}")
    return arr


def check_per_joint(value, where: str, joints: int = 3) -> np.ndarray:
    """One number for every joint, or a list of one per joint (base to tool), as a ``(joints,)`` float array."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.full(joints, float(number(value, where)))
    try:
        return check_vector(value, joints, where)
    except InputError:
        raise InputError(f"{where} must be a number or a list of {joints} finite numbers (one per joint), "
                         f"got {shown(value)}") from None


def check_flag(value, where: str) -> bool:
    """``value`` if it is a YAML boolean (``true``/``false``); ``1``, ``"yes"`` and the like are refused."""
    if not isinstance(value, bool):
        raise InputError(f"{where} must be true or false, got {shown(value)}")
    return value
