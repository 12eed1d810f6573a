"""The report's margin charts are coloured by the check they plot, not the variant's verdict."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from hil.campaign.report import _FAIL, _NA, _PASS, _point_colours
from hil.campaign.worker import CheckOutcome, VariantOutcome


def _result() -> Any:
    shift_ok = CheckOutcome("shift time", True, 0.4, 0.1, "<= 0.5")
    shift_bad = CheckOutcome("shift time", False, 0.7, -0.2, "<= 0.5")
    jerk_bad = CheckOutcome("jerk", False, 14.0, -4.0, "<= 10")
    jerk_na = CheckOutcome("jerk", None, None, None, "<= 10")
    outcomes = [
        VariantOutcome(0, 1, "failed", checks=(shift_ok, jerk_bad)),  # shift passed here
        VariantOutcome(1, 2, "failed", checks=(shift_bad, jerk_na)),
        VariantOutcome(2, 3, "passed", checks=(shift_ok, jerk_na)),
    ]
    return SimpleNamespace(outcomes=outcomes)


def test_margin_chart_coloured_by_its_own_check() -> None:
    result = _result()
    assert _point_colours(result, "margin: shift time") == [_PASS, _FAIL, _PASS]
    assert _point_colours(result, "margin: jerk") == [_FAIL, _NA, _NA]


def test_metric_chart_coloured_by_the_variant_verdict() -> None:
    assert _point_colours(_result(), "max_jerk") == [_FAIL, _FAIL, _PASS]
