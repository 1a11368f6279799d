"""CSV text of doubles: every value reads back bit for bit through Python's own float parsing."""

import io
import struct

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trajgen.io import csv_text
from trajgen.io.csv_text import format_rows, write_rows


def parsed(text, shape):
    """The values of CSV text parsed by Python's ``float``, after checking it has ``shape`` rows × columns."""
    lines = text.decode("ascii").split("\n")
    assert lines[-1] == "" and len(lines) == shape[0] + 1  # every row ends with "\n", nothing after
    values = [[float(v) for v in line.split(",")] for line in lines[:-1]]
    assert all(len(row) == shape[1] for row in values)
    return np.array(values, dtype=float).reshape(shape)


def assert_bits_equal(text, x):
    back = parsed(text, x.shape)
    np.testing.assert_array_equal(back.view(np.uint64), x.view(np.uint64))


#: any finite double, drawn from its bit pattern (every binade, subnormals and both zeros equally likely)
any_double = st.integers(0, 2**64 - 1).map(lambda b: struct.unpack("<d", struct.pack("<Q", b))[0]).filter(np.isfinite)
doubles = st.one_of(any_double, st.floats(allow_nan=False, allow_infinity=False),
                    st.integers(-(2**60), 2**60).map(float))


@settings(max_examples=300, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=2, max_side=12), elements=doubles))
def test_every_double_reads_back_bit_for_bit(x):
    assert_bits_equal(format_rows(x), x)


@settings(max_examples=200, deadline=None)
@given(st.integers(-324, 308), st.integers(-3, 3), st.booleans())
def test_values_next_to_powers_of_ten_read_back(k, steps, negative):
    # the decimal exponent from log10 can be one off here; the digits must be renormalised
    v = float(f"1e{k}")
    for _ in range(abs(steps)):
        v = np.nextafter(v, np.inf if steps > 0 else 0.0)
    x = np.array([[-v if negative else v]])
    assert_bits_equal(format_rows(x), x)


def test_edges_of_the_double_range_read_back():
    tiny, big = np.finfo(float).smallest_subnormal, np.finfo(float).max
    edges = [0.0, -0.0, tiny, -tiny, 2 * tiny, np.finfo(float).smallest_normal, np.nextafter(np.finfo(float).smallest_normal, 0),
             big, -big, 2.0**53, 2.0**53 + 2, 2.0**63, 1e16, 1e17, 9.999999999999999e22, 0.30000000000000004, 2.0 - 2**-52]
    x = np.array(edges).reshape(1, -1)
    assert_bits_equal(format_rows(x), x)
    powers = np.concatenate([2.0 ** np.arange(-1074, 1024), 10.0 ** np.arange(-20, 21)])
    near = np.concatenate([powers, np.nextafter(powers, np.inf), np.nextafter(powers, 0)])
    x = near[: len(near) // 7 * 7].reshape(-1, 7)
    assert_bits_equal(format_rows(x), x)


def test_positional_between_1e_4_and_1e3_scientific_outside():
    x = np.array([[0.0, -0.0, 1.0, -2.5, 1e-3, 0.0001, 2.0**-15, 123.0, 120.0, 1234.5, 12345.0, 1e20, -1 / 3, 1e-5]])
    assert format_rows(x).decode() == ("0,-0,1,-2.5,0.001,0.0001,3.0517578125e-05,123,120,1.2345e+03,1.2345e+04,1e+20,"
                                       "-0.33333333333333331,1.0000000000000001e-05\n")


def test_seventeen_significant_digits_at_most():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(500, 6)) * 10.0 ** rng.integers(-8, 8, (500, 6))
    for line in format_rows(x).decode().splitlines():
        for v in line.split(","):
            mantissa = v.split("e")[0].lstrip("-").replace(".", "").lstrip("0")
            assert len(mantissa) <= 17, v


def test_agrees_with_numpy_parsing_across_binades():
    rng = np.random.default_rng(4)
    x = np.ldexp(rng.uniform(1, 2, 40_000), rng.integers(-1074, 1024, 40_000)) * rng.choice([-1, 1], 40_000)
    x = x.reshape(-1, 8)
    np.testing.assert_array_equal(np.loadtxt(io.BytesIO(format_rows(x)), delimiter=","), x)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_values_are_refused(bad):
    x = np.ones((3000, 14))
    x[2500, 3] = bad  # in a later block, formatted on a worker
    with pytest.raises(ValueError, match="finite"):
        format_rows(x)


def test_empty_and_malformed_input():
    assert format_rows(np.zeros((0, 5))) == b""
    with pytest.raises(ValueError, match="2-D"):
        format_rows(np.zeros(5))


def test_column_groups_written_side_by_side_equal_the_joined_rows():
    rng = np.random.default_rng(5)
    n = 3 * csv_text._CHUNK_VALUES // 7 + 11  # several blocks, the last one short
    groups = [rng.normal(size=(n, 1)), rng.normal(size=(n, 4)), rng.normal(size=(n, 2))]
    out = io.BytesIO()
    write_rows(out, [groups, [g[:5] for g in groups]])
    assert out.getvalue() == format_rows(np.hstack(groups)) + format_rows(np.hstack(groups)[:5])


def test_pieces_are_read_only_a_few_blocks_ahead_of_the_writes():
    pulled = []

    def pieces():
        for i in range(40):
            pulled.append(i)
            yield [np.full((csv_text._CHUNK_VALUES // 2, 2), float(i))]  # one block each

    class File:
        def __init__(self):
            self.ahead = []

        def write(self, data):
            self.ahead.append(len(pulled) - (len(self.ahead) + 1))

    fh = File()
    write_rows(fh, pieces())
    assert len(fh.ahead) == 40 and max(fh.ahead) <= 2 * csv_text._WORKERS + 1


def test_repr_path_without_long_double_reads_back(monkeypatch):
    monkeypatch.setattr(csv_text, "_EXACT_LONG", False)
    x = np.array([[0.1, -0.0, 5e-324, 1e300], [1.0, 2.0, 3.0, 4.0]])
    assert_bits_equal(format_rows(x), x)
