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
