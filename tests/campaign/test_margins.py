"""A margin of zero is 0, never IEEE -0.0 (which every writer printed as "-0")."""

from __future__ import annotations

import math

from hil.campaign.margins import check_margin, validator_margin
from hil.campaign.report import _n
from hil.scenario.expressions import parse_expression
from hil.scenario.measurements import Equals, Measurement
from hil.scenario.model import ConditionCheck, MetricCheck


def _positive_zero(x: float | None) -> bool:
    return x == 0 and x is not None and math.copysign(1.0, x) > 0


def test_equals_margin_of_a_pass_is_positive_zero() -> None:
    check = MetricCheck("gear", "final_gear", "", Equals(3.0))
    margin = check_margin(check, Measurement("gear", "", 3.0, "== 3", True))
    assert _positive_zero(margin)
    assert f"{margin}" == "0.0" and _n(margin) == "0"
    assert _positive_zero(validator_margin(Equals(3.0), 3.0))
    assert check_margin(check, Measurement("gear", "", 4.0, "== 3", False)) == -1.0


def test_never_margin_of_a_pass_is_positive_zero() -> None:
    expression = parse_expression("1 > 2", lambda _name: True)
    check = ConditionCheck("no slip", "never", expression, 0, 10**9)
    margin = check_margin(check, Measurement("no slip", "", 0.0, "never", True))
    assert _positive_zero(margin)


def test_report_number_of_negative_zero_is_zero() -> None:
    assert _n(-0.0) == "0"
