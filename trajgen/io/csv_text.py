r"""Rows of doubles as CSV text, vectorised, with 17 significant digits: every value reads back exactly.

A double v ≠ 0 has the decimal D × 10^{e−16}, 10¹⁶ ≤ D < 10¹⁷, D = round(|v| · 10^{16−e}). It is written
positionally for −4 ≤ e ≤ 3 (``0.0012345678901234567``, ``-123.45678901234568``) and as d₀.d₁…d₁₆e±XX
otherwise (``2.0000000000000004e-05``), trailing fraction zeros and a bare point dropped (``0``, ``1.5``,
``120``, ``1e+20``); positional is never longer there, and ``t`` and the unit-quaternion components all fall in
that range.

Exactness. Seventeen significant digits identify a double when D is within (½ + ε) of |v| · 10^{16−e} for
ε < 0.055: with δ = 10^{e−16} the decimal unit and u the value's ulp, |D δ − |v|| ≤ (½ + ε) δ, and
δ / u ≤ 2⁵³ / 10¹⁶ = 0.9007 (the bound is reached when 10^e is just under a power of two; subnormals have a
larger u), so the decimal is nearer to v than u / 2 once (1 + 2ε) · 0.9007 < 1. D is computed in the x87
80-bit long double (64-bit significand): |v| converts exactly, 10^{16−e} is correctly rounded there (relative
error ≤ 2⁻⁶⁴) and so is the product, so the scaled value is off by less than 10¹⁷ · 2⁻⁶³ < 0.011 before
``rint``: ε < 0.011. Splitting D into the digits before and after the point is integer arithmetic, exact.
Where ``numpy.longdouble`` has no 64-bit significand, values go through Python's ``repr`` (shortest
round-trip), which is exact and slower.

Text. Each value becomes 32 bytes, four little-endian uint64 slots from tables — the head (sign, the digits
before the point, the point), the 16 fraction digits as four 4-digit look-ups, the exponent and separator —
with NUL where nothing is written; one compress of the non-NUL bytes makes the block's text. Blocks of rows
are formatted on two threads while the caller's thread writes the finished ones in order, so at most a few
blocks of text exist at once whatever the length of the rows.
"""

from __future__ import annotations

import collections
import concurrent.futures
import os

import numpy as np


def _table(strings, dtype):
    """Byte strings, each NUL padded to the size of ``dtype``, as an array of that dtype."""
    width = np.dtype(dtype).itemsize
    return np.frombuffer(b"".join(text.ljust(width, b"\0") for text in strings), dtype=dtype)


#: positional for exponents _LOW … _HIGH; integer parts there are below 10^(_HIGH + 1)
_LOW, _HIGH = -4, 3
_INT = 10 ** (_HIGH + 1)
_SIGN = (b"", b"-")
#: head slot: sign, integer part h ≥ 1, point if fraction digits follow — index h + _INT (point + 2 neg);
#: then from 4 _INT, positional below one: sign, "0.", zeros, leading digit — index d + 10 (zeros + 5 neg)
_HEAD = _table([_SIGN[neg] + str(h).encode() + b"." * point for neg in (0, 1) for point in (0, 1) for h in range(_INT)]
               + [_SIGN[neg] + b"0." + b"0" * zeros + str(d).encode() for neg in (0, 1) for zeros in range(-_LOW)
                  for d in range(10)], np.uint64)
_SMALL = 4 * _INT
#: fraction quads: 0000 … 9999, then the same with trailing zeros as NUL (for the last quad with digits)
_QUADS = _table([f"{i:04d}".encode() for i in range(10_000)] + [f"{i:04d}".rstrip("0").encode() for i in range(10_000)],
                np.uint32)
#: tail slot: exponent text (none for 0) and separator, index 2 (e + _EXP_OFFSET) + (1 at the end of a row)
_EXP_OFFSET = 400
_TAIL = _table([(f"e{e:+03d}".encode() if e else b"") + sep for e in range(-_EXP_OFFSET, _EXP_OFFSET)
                for sep in (b",", b"\n")], np.uint64)
_CHUNK_VALUES = 1 << 14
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
    return b"".join(_texts([[rows]]))


def write_rows(fh, pieces) -> None:
    """Write the CSV text of ``pieces`` to the binary file ``fh``, in order.

    Each piece is a sequence of 2-D float arrays of equal length, side by side (column groups: row i is the
    concatenation of their rows i). Pieces are formatted in blocks of rows on worker threads; memory holds a
    few blocks, not the text of a piece.
    """
    for text in _texts(pieces):
        fh.write(text)


def _texts(pieces):
    """Text of each block of rows of the pieces (uint8 arrays), in order, formatted ahead on the workers."""
    blocks = _blocks(pieces)
    if _WORKERS < 2:
        yield from map(_format_block, blocks)
        return
    with concurrent.futures.ThreadPoolExecutor(_WORKERS) as pool:
        pending = collections.deque()
        try:
            for block in blocks:
                pending.append(pool.submit(_format_block, block))
                # numpy releases the GIL inside each operation: the workers run while the caller writes
                if len(pending) > 2 * _WORKERS:
                    yield pending.popleft().result()
            while pending:
                yield pending.popleft().result()
        finally:
            for job in pending:
                job.cancel()


def _blocks(pieces):
    """Blocks of about _CHUNK_VALUES values: the column groups of each piece side by side, as float arrays."""
    for groups in pieces:
        groups = [np.asarray(g, dtype=float) for g in groups]
        n, cols = len(groups[0]), sum(g.shape[1] for g in groups)
        step = max(1, _CHUNK_VALUES // max(cols, 1))  # temporaries stay in cache
        for lo in range(0, n, step):
            yield np.hstack([g[lo:lo + step] for g in groups])


def _format_block(rows):
    """The text of a block of rows as a uint8 array."""
    if rows.size == 0:
        return np.zeros(0, dtype=np.uint8)
    x = rows.reshape(-1)
    if not np.all(np.isfinite(x)):
        raise ValueError("format_rows writes finite values only")
    if not _EXACT_LONG:  # platforms without the x87 long double
        return np.frombuffer("".join(",".join(map(repr, r)) + "\n" for r in rows.tolist()).encode(), np.uint8)
    digits, e = _decimal(np.abs(x))
    head, rest = _split(digits, e)
    hi, lo = np.divmod(rest, 10**8)
    (q1, q2), (q3, q4) = np.divmod(hi.astype(np.int32), 10_000), np.divmod(lo.astype(np.int32), 10_000)
    slots = np.empty((x.size, 4), dtype=np.uint64)
    slots[:, 0] = _HEAD[_head_index(head, e, rest != 0, np.signbit(x))]
    # each quad with only zeros after it comes from the second half of _QUADS (its trailing zeros dropped)
    last_half = lo == 0
    quads = slots[:, 1:3].view(np.uint32)
    quads[:, 0] = _QUADS[q1 + 10_000 * (last_half & (q2 == 0))]
    quads[:, 1] = _QUADS[q2 + 10_000 * last_half]
    quads[:, 2] = _QUADS[q3 + 10_000 * (q4 == 0)]
    quads[:, 3] = _QUADS[q4 + 10_000]
    tail = 2 * (np.where((e >= _LOW) & (e <= _HIGH), 0, e) + _EXP_OFFSET).reshape(rows.shape)
    tail[:, -1] += 1  # the last value of a row ends the line
    slots[:, 3] = _TAIL[tail.reshape(-1)]
    text = slots.view(np.uint8).reshape(-1)
    return np.compress(text != 0, text)


def _split(digits, e):
    """(h, f): D = h · 10^{16−s} + f / 10^s with s = e digits before the point for 1 ≤ e ≤ _HIGH, else s = 0."""
    head, rest = np.divmod(digits, 10**16)
    for s in range(1, _HIGH + 1):
        at = np.flatnonzero(e == s)
        if len(at):
            head[at], tail = np.divmod(digits[at], 10 ** (16 - s))
            rest[at] = tail * 10**s
    return head, rest


def _head_index(head, e, point, neg):
    """Index into _HEAD: the integer part (with the point if fraction digits follow), or the 0.00d form."""
    index = head + _INT * (point + 2 * neg)
    small = np.flatnonzero((e < 0) & (e >= _LOW))
    index[small] = _SMALL + head[small] + 10 * (-1 - e[small] - _LOW * neg[small])
    return index


def _decimal(a):
    """(D, e) with 10¹⁶ ≤ D < 10¹⁷ and a ≈ D · 10^{e−16} as in the module docstring (D = e = 0 for a = 0)."""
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
    return digits, e


def _scaled(a, k):
    """round(a · 10^k) as int64, the product in long double (10^k from the correctly rounded table)."""
    return np.rint(a.astype(np.longdouble) * _POW10[k + _POW10_OFFSET]).astype(np.int64)
