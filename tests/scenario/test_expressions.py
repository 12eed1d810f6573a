"""Condition expressions: parsed with ast, whitelisted, bound to getters."""

from __future__ import annotations

import math

import pytest

from hil.scenario.expressions import ExpressionError, parse_expression

KNOWN = {
    "gear",
    "speed_kmh",
    "clutch1_locked",
    "clutch2_locked",
    "tcu_active_dtc",
    "sensors.clutch1_temp_c",
}


def evaluate(text: str, **values: float) -> float:
    expr = parse_expression(text, KNOWN.__contains__)
    getters = {name: (lambda v=values[name]: v) for name in expr.names}
    return expr.bind(getters)()


@pytest.mark.parametrize(
    ("text", "values", "expected"),
    [
        ("gear == 3", {"gear": 3}, 1.0),
        ("gear == 3", {"gear": 2}, 0.0),
        ("2 <= gear <= 4", {"gear": 4}, 1.0),
        ("2 <= gear <= 4", {"gear": 5}, 0.0),
        ("clutch1_locked and clutch2_locked", {"clutch1_locked": 1, "clutch2_locked": 0}, 0.0),
        ("clutch1_locked or clutch2_locked", {"clutch1_locked": 0, "clutch2_locked": 1}, 1.0),
        ("not clutch1_locked", {"clutch1_locked": 0}, 1.0),
        ("abs(speed_kmh) < 0.5", {"speed_kmh": -0.3}, 1.0),
        ("-speed_kmh * 2 + 1", {"speed_kmh": 3.0}, -5.0),
        ("max(gear, 2) - min(gear, 2)", {"gear": 5}, 3.0),
        ("speed_kmh / 0", {"speed_kmh": 1.0}, math.nan),
        ("sensors.clutch1_temp_c > 300", {"sensors.clutch1_temp_c": 301}, 1.0),
        ("tcu_active_dtc == 0x0301", {"tcu_active_dtc": 769}, 1.0),
    ],
)
def test_expressions_evaluate_like_python(
    text: str, values: dict[str, float], expected: float
) -> None:
    result = evaluate(text, **values)
    if math.isnan(expected):
        assert math.isnan(result)
    else:
        assert result == expected


@pytest.mark.parametrize(
    "text",
    [
        "tcu_active_dtc != 0",
        "tcu_active_dtc == 0",
        "gear < 3 < 5",
        "tcu_active_dtc and 1",
        "tcu_active_dtc or 0",
    ],
)
def test_an_unknown_value_satisfies_no_comparison(text: str) -> None:
    assert evaluate(text, tcu_active_dtc=math.nan, gear=math.nan) == 0.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gear = 3", "cannot parse"),
        ("gaer == 3", "unknown signal 'gaer'"),
        ("__import__('os').system('x')", "only the functions"),
        ("gear.__class__", "attribute access"),
        ("truth.nope == 1", "unknown signal 'truth.nope'"),
        ("[gear][0]", "not allowed"),
        ("lambda: 1", "not allowed"),
        ("'text' == gear", "only numbers"),
        ("abs(gear, 2)", "abs\\(\\) takes one argument"),
        ("max(gear)", "two or more"),
        ("abs", "is a function"),
        ("   ", "empty"),
    ],
)
def test_anything_else_is_refused(text: str, message: str) -> None:
    with pytest.raises(ExpressionError, match=message):
        parse_expression(text, KNOWN.__contains__)
