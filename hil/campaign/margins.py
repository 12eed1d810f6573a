"""A check's margin: the signed distance of its value to its limit, positive = passing.

Defined per limit (docs/campaign-format.md, "Margins"), in the check's own unit:

=====================  =========================================================
``at_most L``          ``L - value``
``at_least L``         ``value - L``
``in_range [A, B]``    ``min(value - A, B - value)``
``within T ± D``       ``D - |value - T|``
``within_percent``     ``|T|·P/100 - |value - T|``
``equals E``           ``-|value - E|`` (0 when it passes: an equality has no slack)
``always`` condition   ``share - 1`` (value = share of samples where it held; 0 passes)
``never`` condition    ``-share``
``eventually`` within  ``window - latency`` in ms (how much sooner than the limit)
``eventually``         ``window end - first true instant`` in s
=====================  =========================================================

A check without a value (the run never reached it) has no margin (``None``): it failed.
"""

from __future__ import annotations

from hil.scenario.measurements import (
    AtLeast,
    AtMost,
    Equals,
    InRange,
    Measurement,
    Validator,
    WithinPercent,
    WithinTolerance,
)
from hil.scenario.model import Check, ConditionCheck

__all__ = ["check_margin", "validator_margin"]

_NS = 1_000_000_000


def validator_margin(validator: Validator, value: float) -> float | None:
    """The margin of ``value`` against a metric or statistic limit (None: unknown limit)."""
    if isinstance(validator, AtMost):
        return validator.limit - value
    if isinstance(validator, AtLeast):
        return value - validator.limit
    if isinstance(validator, InRange):
        return min(value - validator.minimum, validator.maximum - value)
    if isinstance(validator, WithinTolerance):
        return validator.tolerance - abs(value - validator.target)
    if isinstance(validator, WithinPercent):
        return abs(validator.target) * validator.percent / 100.0 - abs(value - validator.target)
    if isinstance(validator, Equals):
        return -abs(value - validator.expected) or 0.0  # not -0.0: "-0" in every report
    return None


def check_margin(check: Check, measurement: Measurement) -> float | None:
    """The margin of one check's measurement (see the module docstring).

    A margin of zero is returned as ``0.0``, never ``-0.0``: ``-|value - E|`` of a passing
    ``equals`` (and ``-share`` of a ``never`` that held) is IEEE negative zero, which every
    writer (console, results.csv, report.html) would otherwise print as "-0".
    """
    margin = _margin(check, measurement)
    return 0.0 if margin == 0 else margin


def _margin(check: Check, measurement: Measurement) -> float | None:
    value = measurement.value
    if value is None or value != value:
        return None
    if not isinstance(check, ConditionCheck):
        validator = getattr(check, "validator", None)  # UDS DTC/response checks have none
        return validator_margin(validator, value) if validator is not None else None
    if check.mode == "always":
        return value - 1.0
    if check.mode == "never":
        return -value
    if check.latency:
        if check.trigger is not None and check.trigger.within_ns is not None:
            window_ms = check.trigger.within_ns / 1e6
        else:
            window_ms = (check.end_ns - check.start_ns) / 1e6
        return window_ms - value
    return check.end_ns / _NS - value
