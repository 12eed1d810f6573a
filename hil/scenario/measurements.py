"""Declared measurements and their validators, after OpenHTF's ``measurements`` and ``validators``.

A check is a *measurement*: a name, a unit, a validator that states the limit, and (after the
run) a value.  Validators are frozen data, so a scenario's limits can be printed, compared and
written to reports without running anything; :meth:`Validator.accepts` is the only logic.
A missing value (a metric the run never reached, e.g. 100 km/h) never passes.

A check that needs what the TCU under test does not declare (a DTC class its description lacks,
UDS on a TCU without diagnostics) is *not applicable*: ``passed`` is None and ``detail`` names
the missing declaration.  It is never counted as passed, and it does not fail the run unless
the run requires every check (``--require-all-checks``, :meth:`Measurement.required`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

__all__ = [
    "AtLeast",
    "AtMost",
    "Equals",
    "InRange",
    "Measurement",
    "Status",
    "Validator",
    "WithinPercent",
    "WithinTolerance",
    "format_number",
]


def format_number(x: float) -> str:
    """Short, stable text for a limit or value (``7.6``, ``15.07``, ``0.0001``)."""
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return f"{x:.6g}"


def _slack(target: float) -> float:
    """Float rounding allowance, so 15.07 ± 0.4 accepts 14.67 as written."""
    return 1e-9 * max(1.0, abs(target))


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


class Validator:
    """Base of the validators: ``accepts(value)`` and a human-readable ``describe(unit)``."""

    def accepts(self, value: float) -> bool:
        raise NotImplementedError

    def describe(self, unit: str = "") -> str:
        raise NotImplementedError

    def check(self, value: float | None) -> bool:
        """False for a missing or NaN value, else :meth:`accepts`."""
        if value is None or math.isnan(value):
            return False
        return self.accepts(value)


@dataclass(frozen=True)
class InRange(Validator):
    minimum: float
    maximum: float

    def accepts(self, value: float) -> bool:
        return self.minimum <= value <= self.maximum

    def describe(self, unit: str = "") -> str:
        lo, hi = format_number(self.minimum), format_number(self.maximum)
        return _with_unit(f"in [{lo}, {hi}]", unit)


@dataclass(frozen=True)
class AtMost(Validator):
    limit: float

    def accepts(self, value: float) -> bool:
        return value <= self.limit

    def describe(self, unit: str = "") -> str:
        return _with_unit(f"<= {format_number(self.limit)}", unit)


@dataclass(frozen=True)
class AtLeast(Validator):
    limit: float

    def accepts(self, value: float) -> bool:
        return value >= self.limit

    def describe(self, unit: str = "") -> str:
        return _with_unit(f">= {format_number(self.limit)}", unit)


@dataclass(frozen=True)
class Equals(Validator):
    expected: float

    def accepts(self, value: float) -> bool:
        return value == self.expected

    def describe(self, unit: str = "") -> str:
        return _with_unit(f"== {format_number(self.expected)}", unit)


@dataclass(frozen=True)
class WithinTolerance(Validator):
    """``target ± tolerance`` (absolute), the way the paper's bands are stated."""

    target: float
    tolerance: float

    def accepts(self, value: float) -> bool:
        return abs(value - self.target) <= self.tolerance + _slack(self.target)

    def describe(self, unit: str = "") -> str:
        return _with_unit(f"{format_number(self.target)} ± {format_number(self.tolerance)}", unit)


@dataclass(frozen=True)
class WithinPercent(Validator):
    """Within ``percent`` % of ``target`` (OpenHTF's ``within_percent``)."""

    target: float
    percent: float

    def accepts(self, value: float) -> bool:
        return abs(value - self.target) <= abs(self.target) * self.percent / 100.0 + _slack(
            self.target
        )

    def describe(self, unit: str = "") -> str:
        return _with_unit(f"{format_number(self.target)} ± {format_number(self.percent)} %", unit)


Status = Literal["passed", "failed", "not_applicable"]

NOT_APPLICABLE_LIMIT = "not applicable"


@dataclass(frozen=True)
class Measurement:
    """A declared measurement's result: what was measured against which limit."""

    name: str
    unit: str
    value: float | None
    limit: str
    passed: bool | None
    """True or False; None: the check does not apply to the TCU under test (``detail`` says
    which declaration is missing)."""
    detail: str = ""
    """Why it failed, what was seen, or why it does not apply (for reports)."""
    required_reason: str = ""
    """A not-applicable check turned into a failure by ``--require-all-checks``: its reason."""

    @classmethod
    def not_applicable(
        cls, name: str, reason: str, limit: str = NOT_APPLICABLE_LIMIT
    ) -> Measurement:
        """The result of a check that was not run because ``reason`` (a missing declaration)."""
        return cls(name, "", None, limit, None, reason)

    @property
    def status(self) -> Status:
        if self.passed is None:
            return "not_applicable"
        return "passed" if self.passed else "failed"

    @property
    def failed(self) -> bool:
        """Counts against the verdict (a not-applicable check does not)."""
        return self.passed is False

    @property
    def reason(self) -> str | None:
        """Why the check did not apply (also when ``--require-all-checks`` made that a
        failure); None for a check that ran."""
        if self.passed is None:
            return self.detail
        return self.required_reason or None

    def required(self) -> Measurement:
        """This result when every check must apply: a not-applicable check fails."""
        if self.passed is not None:
            return self
        return replace(
            self,
            passed=False,
            detail=f"not applicable, and every check is required: {self.detail}",
            required_reason=self.detail,
        )

    def as_record(self) -> dict[str, object]:
        """The summary.json check entry: ``name``, ``passed`` (null when not applicable),
        ``value``, ``limit``, ``status`` and ``reason`` (why it did not apply, else null)."""
        value: float | None = self.value
        if value is not None and math.isnan(value):
            value = None
        return {
            "name": self.name,
            "passed": self.passed,
            "value": None if value is None else round(value, 6),
            "limit": self.limit,
            "status": self.status,
            "reason": self.reason,
        }
