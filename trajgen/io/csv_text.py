r"""Rows of doubles as CSV text, vectorised, with 17 significant digits: every value reads back exactly.

A double v ≠ 0 is written as the decimal d₀.d₁…d₁₆ × 10^e with D = d₀d₁…d₁₆ = round(|v| · 10^{16−e}),
trailing zeros dropped (``1.5``, ``-2.0000000000000004e-05``, ``0``). Seventeen significant digits
identify a double uniquely when D is the correctly rounded value. D is computed in the x87 80-bit long
double (64-bit significand), with 10^{16−e} correctly rounded there: the product then has a relative error
below 2⁻⁶³, less than 0.02 in D, and a decimal that far from correct rounding is still nearer to v than half
its ulp (the worst ratio of half a decimal unit to half an ulp at 17 digits is 0.90 < 1/(1 + 0.04)). Where ``numpy.longdouble``
has no 64-bit significand, values go through Python's ``repr`` (shortest round-trip), which is exact and slower.

The digits come from D in groups of four (table look-ups of whole 4-byte words), and each block of rows is
one byte array that a mask compresses; blocks are formatted on two threads.
"""

from __future__ import annotations

import concurrent.futures
import os

import numpy as np


def _words(strings, width):
    """Byte strings as rows of ``width`` bytes (zero padded), viewed as uint32 words."""
    out = np.zeros((len(strings), width), dtype=np.uint8)
    for i, text in enumerate(strings):
        out[i, :len(text)] = np.frombuffer(text, dtype=np.uint8)
    return out.view(np.uint32)


def _masks(lengths, width):
    """Keep-masks: the first ``length`` bytes of each row of ``width``, as uint32 words of 0/1 bytes."""
    return (np.arange(width)[None, :] < np.asarray(lengths)[:, None]).astype(np.uint8).view(np.uint32)


# A value is 32 bytes, 8 words, before the keep-mask compresses it:
#   word 0: pad, sign, leading digit, point | words 1–4: 16 fraction digits | words 5–6: exponent | word 7: separator
_WORD_BYTES = 32
#: (sign, leading digit) → word 0; the pad byte is never kept
_HEAD = _words([b"\0" + (b"-" if neg else b"\0") + str(d).encode() + b"." for neg in (0, 1) for d in range(10)], 4)
_QUADS = _words([f"{i:04d}".encode() for i in range(10_000)], 4)[:, 0]
_TRAILING_ZEROS = np.array([4 - len(f"{i:04d}".rstrip("0")) for i in range(10_000)], dtype=np.int64)
#: fraction digits kept (0 … 16) → words 1–4 of the mask
_FRAC_KEEP = _masks(np.arange(17), 16)
#: exponents −_EXP_OFFSET … : "e-5" style text and mask (none for 0)
_EXP_OFFSET = 400
_EXP_TEXT = [b"" if e == 0 else f"e{e:+03d}".encode() for e in range(-_EXP_OFFSET, _EXP_OFFSET)]
#: words 5–7, exponent then separator: index 2 (e + offset) + (1 at the end of a row)
_TAIL_TEXT = [t.ljust(8, b"\0") + sep + b"\0\0\0" for t in _EXP_TEXT for sep in (b",", b"\n")]
_TAIL = _words(_TAIL_TEXT, 12)
_TAIL_KEEP = np.concatenate([_masks([len(t) for t in _EXP_TEXT for _ in (0, 1)], 8), _masks([1] * len(_TAIL_TEXT), 4)], axis=1)
#: (negative, has fraction digits) → mask of word 0 (pad, sign, digit, point)
_HEAD_KEEP = np.array([[0, 0, 1, 0], [0, 0, 1, 1], [0, 1, 1, 0], [0, 1, 1, 1]], dtype=np.uint8).view(np.uint32)[:, 0]
_CHUNK_VALUES = 1 << 15
_WORKERS = min(2, os.cpu_count() or 1)
_EXACT_LONG = np.finfo(np.longdouble).nmant >= 63
#: 10^k, k = −_POW10_OFFSET …, each the correctly rounded long double (parsed from its decimal string)
_POW10_OFFSET = 340
_POW10 = np.array([np.longdouble(f"1e{k}") for k in range(-_POW10_OFFSET, 360)], dtype=np.longdouble)


def format_rows(rows: np.ndarray) -> bytes:
    """CSV text of a 2-D float array, one line per row (``\\n``-terminated), values as in the module docstring."""
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 2:
        raise ValueError(f"format_rows needs a 2-D array, got shape {rows.shape}")
    if rows.size == 0:
        return b""
    if not _EXACT_LONG:  # pragma: no cover - platforms without the x87 long double
        return "".join(",".join(map(repr, r)) + "\n" for r in rows.tolist()).encode()
    if not np.all(np.isfinite(rows)):
        raise ValueError("format_rows writes finite values only")
    step = max(1, _CHUNK_VALUES // rows.shape[1])  # temporaries stay in cache
    blocks = [rows[lo:lo + step] for lo in range(0, len(rows), step)]
    if len(blocks) > 1 and _WORKERS > 1:
        # numpy releases the GIL inside each operation, so blocks overlap on the machine's cores
        with concurrent.futures.ThreadPoolExecutor(_WORKERS) as pool:
            return b"".join(pool.map(_format_block, blocks))
    return b"".join(map(_format_block, blocks))


def _format_block(rows):
    n, cols = rows.shape
    x = rows.reshape(-1)
    digits, exp10, zero = _decimal(np.abs(x))
    lead, rest = np.divmod(digits, 10**16)
    neg = np.signbit(x) & ~zero
    text = np.empty((x.size, 8), dtype=np.uint32)
    keep = np.empty((x.size, 8), dtype=np.uint32)
    text[:, 0] = _HEAD[10 * neg + lead, 0]
    frac = np.zeros(x.size, dtype=np.int64)
    for i in range(4, 0, -1):  # least significant quad first
        rest, q = np.divmod(rest, 10_000)
        text[:, i] = _QUADS[q]
        frac = np.where((q != 0) & (frac == 0), 4 * i - _TRAILING_ZEROS[q], frac)
    # keep: sign if negative, the leading digit, the point only before kept fraction digits
    keep[:, 0] = _HEAD_KEEP[2 * neg + (frac > 0)]
    keep[:, 1:5] = _FRAC_KEEP[frac]
    tail = 2 * (exp10 + _EXP_OFFSET).reshape(n, cols)
    tail[:, -1] += 1  # the last value of a row ends the line
    text[:, 5:8] = _TAIL[tail.ravel()]
    keep[:, 5:8] = _TAIL_KEEP[tail.ravel()]
    return text.view(np.uint8)[keep.view(bool)].tobytes()


def _decimal(a):
    """(D, e, zero) with 10¹⁶ ≤ D < 10¹⁷ and a ≈ D · 10^{e−16} correctly rounded (D = e = 0 for a = 0)."""
    zero = a == 0
    safe = np.where(zero, 1.0, a)
    e = np.floor(np.log10(safe)).astype(np.int64)
    digits = _scaled(safe, 16 - e)
    # log10 can be one off next to a power of ten: renormalise once either way
    off = np.flatnonzero((digits >= 10**17) | (digits < 10**16))
    if len(off):
        e[off] += np.where(digits[off] >= 10**17, 1, -1)
        digits[off] = _scaled(safe[off], 16 - e[off])
    digits[zero] = 0
    e[zero] = 0
    return digits, e, zero


def _scaled(a, k):
    """round(a · 10^k) as int64, the product in long double (10^k from the correctly rounded table)."""
    return np.rint(a.astype(np.longdouble) * _POW10[k + _POW10_OFFSET]).astype(np.int64)
