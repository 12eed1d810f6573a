"""Validators and measurement records."""

from __future__ import annotations

import math

import pytest

from hil.scenario.measurements import (
    AtLeast,
    AtMost,
    Equals,
    InRange,
    Measurement,
    WithinPercent,
    WithinTolerance,
)


@pytest.mark.parametrize(
    ("validator", "inside", "outside", "text"),
    [
        (InRange(6.6, 8.1), [6.6, 7.0, 8.1], [6.59, 8.11], "in [6.6, 8.1] s"),
        (AtMost(0.8), [0.8, -1.0], [0.81], "<= 0.8 s"),
        (AtLeast(300), [300, 301], [299.9], ">= 300 s"),
        (Equals(5), [5.0], [4.0, 6.0], "== 5 s"),
        (WithinTolerance(15.07, 0.4), [14.67, 15.47], [14.66, 15.48], "15.07 ± 0.4 s"),
        (WithinPercent(0.423, 10), [0.3807, 0.4653], [0.38, 0.466], "0.423 ± 10 % s"),
    ],
)
def test_validators(validator, inside, outside, text) -> None:
    assert all(validator.check(v) for v in inside)
    assert not any(validator.check(v) for v in outside)
    assert not validator.check(None)
    assert not validator.check(math.nan)
    assert validator.describe("s") == text


def test_record_has_exactly_the_contract_keys_and_no_nan() -> None:
    rec = Measurement("x", "s", math.nan, "<= 1 s", False).as_record()
    assert rec == {
        "name": "x",
        "passed": False,
        "value": None,
        "limit": "<= 1 s",
        "status": "failed",
        "reason": None,
    }
    assert Measurement("y", "", 1.23456789, "", True).as_record()["value"] == 1.234568
