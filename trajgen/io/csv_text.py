r"""Rows of doubles as CSV text, vectorised, with 17 significant digits: every value reads back exactly.

A double v ≠ 0 has the decimal D × 10^{e−16}, 10¹⁶ ≤ D < 10¹⁷, D = round(|v| · 10^{16−e}). It is written
positionally for −4 ≤ e ≤ 2 (``0.0012345678901234567``, ``-123.45678901234568``) and as d₀.d₁…d₁₆e±XX
otherwise (``2.0000000000000004e-05``), trailing fraction zeros and a bare point dropped (``0``, ``-0``,
``1.5``, ``120``, ``1e+20``). With all 17 digits the positional form is the shorter one in that range, where
unit-quaternion components and most rates fall; files come out about as long as ``savetxt('%.17g')``'s.

Exactness. Seventeen significant digits identify a double when D is within (½ + ε) of |v| · 10^{16−e} for
ε < 0.055: with δ = 10^{e−16} the decimal unit and u the value's ulp, |D δ − |v|| ≤ (½ + ε) δ, and
δ / u ≤ 2⁵³ / 10¹⁶ = 0.9007 (the bound is reached when 10^e is just under a power of two; subnormals have a
larger u), so the decimal is nearer to v than u / 2 once (1 + 2ε) · 0.9007 < 1. D is computed in the x87
80-bit long double (64-bit significand): |v| converts exactly, 10^{16−e} is correctly rounded there (relative
error ≤ 2⁻⁶⁴) and so is the product, so the scaled value is off by less than 10¹⁷ · 2⁻⁶³ < 0.011 before
``rint``: ε < 0.011. The exponent e is first estimated from the binary exponent (it is exact but for the
values next to a power of ten) and then moved until D lies in [10¹⁶, 10¹⁷), so it never rests on that
estimate. Splitting D into the digits before and after the point is integer arithmetic, exact. Where
``numpy.longdouble`` has no 64-bit significand, values go through Python's ``repr`` (shortest round-trip),
which is exact and slower.

Text. Each value becomes 32 bytes, four little-endian uint64 slots from tables — the head (sign, the digits
before the point, the point; right-aligned), the 16 fraction digits as four 4-digit look-ups, the exponent
and separator — with NUL where nothing is written, so a value's text is mostly one run of bytes; one
compress of the non-NUL bytes makes the block's text. Blocks are small enough that their temporaries are
reused from the heap rather than mapped afresh (page faults cost more than the arithmetic). Blocks of rows
are formatted on worker threads while the caller's thread writes the finished ones in order, so at most a
few blocks of text exist at once whatever the length of the rows.
"""

from __future__ import annotations

import collections
import concurrent.futures

import numpy as np

from trajgen.cores import usable_cores


def _table(strings, dtype, right=False):
    """Byte strings, each NUL padded to the size of ``dtype`` (on the left if ``right``), as an array of that dtype."""
    width = np.dtype(dtype).itemsize
    return np.frombuffer(b"".join(text.rjust(width, b"\0") if right else text.ljust(width, b"\0")
                                  for text in strings), dtype=dtype)


#: positional for exponents _LOW … _HIGH; integer parts there are below 10^(_HIGH + 1)
_LOW, _HIGH = -4, 2
_INT = 10 ** (_HIGH + 1)
#: tables by exponent are indexed by e + _EXP_OFFSET (|e| ≤ 324 for doubles)
_EXP_OFFSET = 400
_EXPONENTS = range(-_EXP_OFFSET, _EXP_OFFSET)
#: head slot, index h + _INT (point + 2 neg) + _FORM[e]: sign, integer part h, point if fraction digits follow;
#: for e < 0 positional, in block −e of 4 _INT entries: sign, "0.", −1 − e zeros, leading digit h
_HEAD = _table([b"-" * neg + (str(h).encode() + b"." * point if form == 0 else
                               b"0." + b"0" * (form - 1) + str(h).encode() if h < 10 else b"")
                for form in range(1 - _LOW) for neg in (0, 1) for point in (0, 1) for h in range(_INT)], np.uint64,
               right=True)
_FORM = np.array([4 * _INT * -e if _LOW <= e < 0 else 0 for e in _EXPONENTS], dtype=np.int64)
#: 10^s for the s = e digits moved before the point (1 ≤ e ≤ _HIGH), else 1
_SHIFT = np.array([10**e if 1 <= e <= _HIGH else 1 for e in _EXPONENTS], dtype=np.uint64)
#: fraction quads: 0000 … 9999, then from _TRIM the same with trailing zeros as NUL (the last quad with digits)
_QUADS = _table([f"{i:04d}".encode() for i in range(10_000)] + [f"{i:04d}".rstrip("0").encode() for i in range(10_000)],
                np.uint32)
_TRIM = np.uint32(10_000)
#: tail slot, index 2 (e + _EXP_OFFSET) + (1 at the end of a row): exponent when scientific, separator
_TAIL = _table([(b"" if _LOW <= e <= _HIGH else f"e{e:+03d}".encode()) + sep for e in _EXPONENTS
                for sep in (b",", b"\n")], np.uint64)
_CHUNK_VALUES = 1 << 13
#: threads formatting blocks while the caller writes: one per core this process may use
_WORKERS = usable_cores()
_EXACT_LONG = np.finfo(np.longdouble).nmant >= 63
#: 10^k, k = −_POW10_OFFSET …, each the correctly rounded long double (parsed from its decimal string)
_POW10_OFFSET = 340
_POW10 = np.array([np.longdouble(f"1e{k}") for k in range(-_POW10_OFFSET, 360)], dtype=np.longdouble)
#: the same as correctly rounded doubles (0 and inf beyond the double range)
_POW10_DOUBLE = np.array([float(f"1e{k}") for k in range(-_POW10_OFFSET, 360)])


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
    e += _EXP_OFFSET
    lead, rest = _divmod(digits.view(np.uint64), 10**16)
    # positional 1 ≤ e ≤ _HIGH: e digits move before the point (rest · 10^e < 10¹⁹ fits uint64)
    shift = _SHIFT[e]
    carry, frac = _divmod(rest * shift, 10**16)
    head = (lead * shift + carry).view(np.int64)
    slots = np.empty((x.size, 4), dtype=np.uint64)
    slots[:, 0] = _HEAD[head + _INT * (frac != 0) + (2 * _INT) * np.signbit(x) + _FORM[e]]
    hi, lo = _divmod(frac, 10**8)
    (q1, q2), (q3, q4) = _divmod(hi.astype(np.uint32), 10_000), _divmod(lo.astype(np.uint32), 10_000)
    # each quad with only zeros after it comes from the second half of _QUADS (its trailing zeros dropped)
    last_half = lo == 0
    quads = slots[:, 1:3].view(np.uint32)
    quads[:, 0] = _QUADS[q1 + _TRIM * (last_half & (q2 == 0))]
    quads[:, 1] = _QUADS[q2 + _TRIM * last_half]
    quads[:, 2] = _QUADS[q3 + _TRIM * (q4 == 0)]
    quads[:, 3] = _QUADS[q4 + _TRIM]
    tail = (2 * e).reshape(rows.shape)
    tail[:, -1] += 1  # the last value of a row ends the line
    slots[:, 3] = _TAIL[tail.reshape(-1)]
    text = slots.view(np.uint8).reshape(-1)
    return text[text != 0]


def _divmod(a, c):
    """(a // c, a % c) for unsigned a: numpy's divmod does not divide by a constant as fast as ``//`` does."""
    q = a // c
    return q, a - q * c


def _decimal(a):
    """(D, e) with 10¹⁶ ≤ D < 10¹⁷ and a ≈ D · 10^{e−16} as in the module docstring (D = e = 0 for a = 0)."""
    zero = np.flatnonzero(a == 0)
    safe = a.copy()
    safe[zero] = 1.0
    # a = m 2^E with ½ ≤ m < 1 puts log10 a in [(E − 1) log10 2, E log10 2), an interval shorter than one:
    # e is the floor of its start or one more, decided by the correctly rounded 10^{e+1}
    e = np.floor((np.frexp(safe)[1] - 1) * np.log10(2)).astype(np.int64)
    e += safe >= _POW10_DOUBLE[e + (1 + _POW10_OFFSET)]
    digits = _scaled(safe, 16 - e)
    # e is still one too big when a is the double just under a power of ten; and D rounds up to 10¹⁷ for a
    # within 5 · 10⁻¹⁸ of the next power: each step moves e towards the range, two steps at most
    while len(off := np.flatnonzero((digits >= 10**17) | (digits < 10**16))):
        e[off] += np.where(digits[off] >= 10**17, 1, -1)
        digits[off] = _scaled(safe[off], 16 - e[off])
    digits[zero] = 0
    e[zero] = 0
    return digits, e


def _scaled(a, k):
    """round(a · 10^k) as int64, the product in long double (10^k from the correctly rounded table)."""
    return np.rint(a.astype(np.longdouble) * _POW10[k + _POW10_OFFSET]).astype(np.int64)
