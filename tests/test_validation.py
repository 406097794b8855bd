"""The shared argument checks: one message form, NAME=VALUE must be EXPECTED."""

from functools import partial

import numpy as np
import pytest

from lyapest.validation import check_int, check_option, check_real, validate_params


@pytest.mark.parametrize(
    "value, kwargs, expected",
    [(3, {}, 3), (np.int64(4), {"low": 1}, 4), (None, {"allow_none": True}, None)],
)
def test_check_int_accepts(value, kwargs, expected):
    out = check_int(value, "k", **kwargs)
    assert out == expected and (out is None or type(out) is int)


def test_check_int_takes_integral_floats_only_when_asked():
    assert check_int(1e5, "total_steps", 1, integral_float=True) == 100000
    with pytest.raises(ValueError, match=r"total_steps=100000.0 must be a whole number >= 1$"):
        check_int(1e5, "total_steps", 1)
    with pytest.raises(ValueError, match=r"batch_size=2.5 must be a whole number >= 1$"):
        check_int(2.5, "batch_size", 1, integral_float=True)


@pytest.mark.parametrize(
    "value, kwargs, match",
    [
        (0, {"low": 1}, r"k=0 must be a whole number >= 1$"),
        (True, {"low": 0}, r"k=True must be a whole number >= 0$"),
        ("3", {}, r"k='3' must be a whole number$"),
        (11, {"low": 1, "high": 10}, r"k=11 must be a whole number >= 1 <= 10$"),
        (2.5, {"low": 1, "allow_none": True}, r"k=2.5 must be a whole number >= 1 or None$"),
        (float("inf"), {"integral_float": True}, r"k=inf must be a whole number$"),
    ],
)
def test_check_int_refuses_naming_the_value_and_the_limit(value, kwargs, match):
    with pytest.raises(ValueError, match=match):
        check_int(value, "k", **kwargs)


@pytest.mark.parametrize(
    "value, kwargs, match",
    [
        (0.0, {"low": 0.0, "low_inclusive": False}, r"c=0.0 must be > 0.0$"),
        (-1, {"low": 0}, r"c=-1 must be >= 0$"),
        (
            1.0,
            {"low": 0, "high": 1, "low_inclusive": False, "high_inclusive": False},
            r"in \(0, 1\)$",
        ),
        (2.0, {"low": 0, "high": 1, "low_inclusive": False}, r"c=2.0 must be in \(0, 1\]$"),
        (2.0, {"high": 1}, r"c=2.0 must be <= 1$"),
        (float("nan"), {}, r"c=nan must be a finite number$"),
        ("x", {"low": 1.0, "allow_none": True}, r"c='x' must be >= 1.0 or None$"),
        (True, {}, r"c=True must be a finite number$"),
    ],
)
def test_check_real_refuses_naming_the_value_and_the_interval(value, kwargs, match):
    with pytest.raises(ValueError, match=match):
        check_real(value, "c", **kwargs)


def test_check_real_returns_a_float():
    assert check_real(np.float32(0.5), "c", 0, 1) == 0.5
    assert type(check_real(1, "c")) is float
    assert check_real(None, "c", allow_none=True) is None


def test_check_option():
    assert check_option("b", "kernel", ("a", "b")) == "b"
    assert check_option(None, "order", (None, 1)) is None
    with pytest.raises(ValueError, match=r"order=4 must be one of \[1, 2, 3\]"):
        check_option(4, "order", (1, 2, 3))
    with pytest.raises(ValueError, match=r"order=True must be one of \[1, 2\]"):
        check_option(True, "order", (1, 2))  # True == 1, but a bool is no order
    with pytest.raises(ValueError, match="must be one of"):
        check_option(np.array([1, 2]), "order", (1, 2))


def test_validate_params_runs_the_checks_it_has():
    checks = {"k": partial(check_int, low=1), "kernel": partial(check_option, options=("a",))}
    validate_params({"k": 2, "kernel": "a", "other": object()}, checks)
    with pytest.raises(ValueError, match="kernel='b' must be one of"):
        validate_params({"k": 2, "kernel": "b"}, checks)
