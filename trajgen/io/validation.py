"""Checks of scalar config and input values, one clear line each (shared by the YAML loaders)."""

from __future__ import annotations

import math

from trajgen.errors import InputError


def number(value, where: str, *, integer: bool = False, positive: bool = False, nonnegative: bool = False):
    """``value`` as a finite number (int when ``integer``), or an :class:`InputError` naming ``where``."""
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
