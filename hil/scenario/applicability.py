"""Which of a scenario's checks apply to the TCU under test, and why the others do not.

A scenario is written in the library's vocabulary; whether a check can judge a given TCU depends
on what that TCU declares (its UDS addressing, its TCU description).  A check whose needs are
not declared is *not applicable*: it is not run, and its result says which declaration is
missing (:meth:`~hil.scenario.measurements.Measurement.not_applicable`), never that it passed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from .measurements import Measurement
from .model import Check, Scenario
from .uds_checks import UdsDidCheck, UdsDtcCheck, UdsResponseCheck

__all__ = ["Applicability", "split_checks", "with_not_applicable"]

UDS_CHECK_TYPES = (UdsDtcCheck, UdsDidCheck, UdsResponseCheck)

NO_DIAGNOSTICS = (
    "the TCU serves no UDS here (diagnostics: none in the signal map or the scenario), so "
    "checks through UDS cannot be made"
)


@dataclass(frozen=True)
class Applicability:
    """The checks to run, in declared order, and the reason of each one left out."""

    checks: tuple[Check, ...]
    not_applicable: Mapping[str, str]
    """Check name -> the missing declaration that keeps it from applying."""
    scenario_reason: str | None = None
    """The whole scenario does not apply (a ``requires:`` the TCU does not declare)."""


def split_checks(scenario: Scenario) -> Applicability:
    """The checks of ``scenario`` that apply to the TCU it runs against."""
    reasons: dict[str, str] = {}
    for check in scenario.checks:
        reason = _reason(scenario, check)
        if reason is not None:
            reasons[check.name] = reason
    kept = tuple(c for c in scenario.checks if c.name not in reasons)
    return Applicability(kept, reasons)


def _reason(scenario: Scenario, check: Check) -> str | None:
    if isinstance(check, UDS_CHECK_TYPES) and scenario.diagnostics is None:
        return NO_DIAGNOSTICS
    return None


def with_not_applicable(
    declared: Sequence[Check], measured: Iterable[Measurement], reasons: Mapping[str, str]
) -> list[Measurement]:
    """Every declared check's result in the declared order: the measured ones, and a
    not-applicable result for each check in ``reasons``."""
    by_name = {m.name: m for m in measured}
    return [
        Measurement.not_applicable(c.name, reasons[c.name])
        if c.name in reasons
        else by_name[c.name]
        for c in declared
    ]
