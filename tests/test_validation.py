"""The one-line value checks that the wrist, simulation and servo config loaders share (trajgen.io)."""

from __future__ import annotations

import numpy as np
import pytest

from trajgen.errors import InputError
from trajgen.io import check_flag, check_keys, check_number, check_per_joint, check_vector


@pytest.mark.parametrize("value", [[1, 2], [1, 2, 3, 4], "abc", None, 3.0, [1, float("nan"), 2],
                                   [1, float("inf"), 2], [True, 0, 0], [[1, 2, 3]], ["a", "b", "c"], {"x": 1}])
def test_vector_refuses_what_is_not_n_finite_numbers(value):
    with pytest.raises(InputError, match=r"^w\.yaml: tool_pos must be a list of 3 finite numbers, got ") as exc:
        check_vector(value, 3, "w.yaml: tool_pos")
    assert "\n" not in str(exc.value)


def test_vector_reads_a_yaml_list():
    arr = check_vector([1, 2.5, -3], 3, "here")
    assert arr.dtype == float and arr.tolist() == [1.0, 2.5, -3.0]


@pytest.mark.parametrize("value, expected", [(2, [2.0] * 3), (0.5, [0.5] * 3), ([1, 2, 3], [1.0, 2.0, 3.0])])
def test_per_joint_spreads_a_number_or_takes_one_per_joint(value, expected):
    assert check_per_joint(value, "here").tolist() == expected


@pytest.mark.parametrize("value", [True, float("nan"), [1, 2], "4", None])
def test_per_joint_says_both_forms(value):
    with pytest.raises(InputError, match=r"^limits\.max_joint_velocity must be (a number or a list of 3 finite numbers "
                                         r"\(one per joint\)|finite)"):
        check_per_joint(value, "limits.max_joint_velocity")


def test_keys_names_the_first_unknown_key_and_the_allowed_ones():
    ok = {"a": 1}
    assert check_keys(ok, {"a", "b"}, "f.yaml: servo") is ok
    with pytest.raises(InputError, match=r"^f\.yaml: servo: unknown key 'c'; allowed keys are a, b$"):
        check_keys({"a": 1, "d": 2, "c": 3}, {"a", "b"}, "f.yaml: servo")
    with pytest.raises(InputError, match=r"^f\.yaml: servo must be a mapping of keys to values, got list$"):
        check_keys([1], {"a"}, "f.yaml: servo")


@pytest.mark.parametrize("value", [1, 0, "yes", "true", None])
def test_flag_is_a_yaml_boolean_only(value):
    with pytest.raises(InputError, match=r"^gravity must be true or false, got "):
        check_flag(value, "gravity")
    assert check_flag(True, "gravity") is True and check_flag(False, "gravity") is False


def test_number_bounds():
    assert check_number(3, "n", integer=True, positive=True) == 3
    # a whole float is an integer (YAML reads `baud: 1e6` as a float), given back as an int
    assert type(check_number(1e6, "n", integer=True)) is int and check_number(1e6, "n", integer=True) == 10**6
    for value, kw in [(0, {"positive": True}), (-1e-300, {"nonnegative": True}), (1.5, {"integer": True}),
                      (np.nan, {}), (False, {})]:
        with pytest.raises(InputError, match=r"^n must (not )?be "):
            check_number(value, "n", **kw)


@pytest.mark.parametrize("value", [["1", "2", "3"], [1, "2", 3], [1.0, 2.0, np.True_], [10**400, 0, 0]])
def test_vector_refuses_text_booleans_and_integers_beyond_float64(value):
    """numpy turns the text "1" into 1.0 (and True into 1.0): a config's number must be a YAML number; an integer
    too large for float64 is refused as not finite, not an OverflowError traceback."""
    with pytest.raises(InputError, match=r"^w: x must be a list of 3 finite numbers, got "):
        check_vector(value, 3, "w: x")
    with pytest.raises(InputError, match=r"^w: x must be a number or a list of 3 finite numbers"):
        check_per_joint(value, "w: x")


def test_number_refuses_an_integer_beyond_float64_in_one_short_line():
    """math.isfinite(10**400) is an OverflowError: such an integer is refused as not finite, shown cut short."""
    for value, kw in [(int("1" * 400), {}), (-int("1" * 400), {"positive": True}), (int("1" * 400), {"integer": True})]:
        with pytest.raises(InputError, match=r"^n must be finite, got -?1{17,18}\.\.\.1{18,19}$"):
            check_number(value, "n", **kw)
    with pytest.raises(InputError, match=r"^n must be finite, got <an integer of about 5000 digits>$"):
        check_number(10**5000, "n")


def test_shown_is_repr_for_short_values_and_bounded_for_long_ones():
    from trajgen.io.validation import SHOWN_CHARS, shown

    for value in ["fast", [1, 2, 3], [True, False], {"a": 1}, 1.5, None, [[1, 0, 0], [0, 1, 0], [0, 0, 1]]]:
        assert shown(value) == repr(value)
    loop = []
    loop.append(loop)
    for value in ["x" * 10**6, list(range(10**6)), [[list(range(100))] * 100] * 100, 10**5000, loop, {k: k for k in range(10**4)}]:
        assert len(shown(value)) <= SHOWN_CHARS
