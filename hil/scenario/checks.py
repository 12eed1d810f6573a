"""Evaluate a scenario's checks into measurements: conditions online, metrics at the end.

Condition and statistic checks are sampled every bench step while their window is open and keep
only counters (samples, true samples, first true/false instant, running min/max/sum), so memory
does not grow with run length.  Metric checks read :class:`~hil.scenario.metrics.RunMetrics`
once the run is over.  The result is a list of plain
:class:`~hil.scenario.measurements.Measurement` records in the order the scenario declared them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from .expressions import Getter
from .measurements import Measurement, format_number
from .metrics import RunMetrics
from .model import Check, ConditionCheck, MeasureCheck, MetricCheck

__all__ = ["CheckMonitor", "signals_read", "window_text"]

_NS = 1_000_000_000


def window_text(start_ns: int, end_ns: int) -> str:
    return f"[{format_number(round(start_ns / _NS, 6))}, {format_number(round(end_ns / _NS, 6))}] s"


def signals_read(checks: Sequence[Check]) -> set[str]:
    """Every signal name the checks' expressions and triggers read."""
    names: set[str] = set()
    for c in checks:
        if not isinstance(c, (ConditionCheck, MeasureCheck)):
            continue
        names.update(c.expression.names)
        if c.trigger is not None:
            names.update(c.trigger.expression.names)
    return names


@dataclass
class _Tally:
    """Counters of one windowed check; the window is moved when its trigger fires."""

    check: ConditionCheck | MeasureCheck
    fn: Callable[[], float]
    start_ns: int
    end_ns: int
    trigger: Callable[[], float] | None = None
    triggered_ns: int | None = None
    trigger_false_seen: bool = False
    """The trigger fires on becoming true: it must be false at some sample of its window first."""
    trigger_early_ns: int | None = None
    """The trigger was already true when its search window opened (then it never fires)."""
    first_sample_ns: int | None = None
    condition: bool = False
    """Whether the bound expression is a condition whose value is exactly 0.0 or 1.0."""
    samples: int = 0
    true_samples: int = 0
    nan_samples: int = 0
    first_true_ns: int | None = None
    first_false_ns: int | None = None
    minimum: float = math.inf
    maximum: float = -math.inf
    total: float = 0.0
    first: float | None = None
    last: float | None = None


class CheckMonitor:
    """Samples the windowed checks; :meth:`results` gives every check's measurement."""

    def __init__(self, checks: Sequence[Check], getters: Mapping[str, Getter]) -> None:
        self.checks = tuple(checks)
        self._tallies: dict[str, _Tally] = {}
        self._conditions: list[_Tally] = []
        self._measures: list[_Tally] = []
        for c in self.checks:
            if not isinstance(c, (ConditionCheck, MeasureCheck)):
                continue  # metrics are read at the end; UDS checks (uds_checks.py) go by UDS
            tally = _Tally(c, c.expression.bind(getters), c.start_ns, c.end_ns)
            tally.condition = isinstance(c, ConditionCheck) and c.expression.is_boolean
            if c.trigger is not None:
                tally.trigger = c.trigger.expression.bind(getters)
            (self._conditions if isinstance(c, ConditionCheck) else self._measures).append(tally)
            self._tallies[c.name] = tally
        self._open = [*self._conditions, *self._measures]

    def sample(self, t_ns: int) -> None:
        """Evaluate every check whose window contains ``t_ns`` (call once per step)."""
        for tally in self._open:
            if tally.start_ns <= t_ns <= tally.end_ns:
                if tally.trigger is not None and not self._armed(tally, t_ns):
                    continue
                if tally.first_sample_ns is None:
                    tally.first_sample_ns = t_ns
                if tally.condition:  # the common case, inline: a condition sample
                    if tally.fn() == 1.0:
                        tally.true_samples += 1
                        if tally.first_true_ns is None:
                            tally.first_true_ns = t_ns
                    elif tally.first_false_ns is None:
                        tally.first_false_ns = t_ns
                    tally.samples += 1
                else:
                    self._sample_one(tally, t_ns)

    def _armed(self, tally: _Tally, t_ns: int) -> bool:
        """Whether a triggered check's window is open at ``t_ns`` (fires the trigger)."""
        if tally.triggered_ns is None:
            if tally.trigger is None or tally.trigger_early_ns is not None:
                return False
            if not tally.trigger():
                tally.trigger_false_seen = True
                return False
            if not tally.trigger_false_seen:
                # true from the first sample on: the event happened before the window, so the
                # check would time nothing (kickdown's request came before its pedal trigger)
                tally.trigger_early_ns = t_ns
                return False
            trigger = tally.check.trigger
            assert trigger is not None
            tally.triggered_ns = t_ns
            tally.start_ns = t_ns + trigger.skip_ns
            if trigger.within_ns is not None:
                tally.end_ns = min(tally.end_ns, t_ns + trigger.within_ns)
        return t_ns >= tally.start_ns

    def _sample_one(self, tally: _Tally, t_ns: int) -> None:
        value = tally.fn()
        if value != value:  # NaN: an observed signal not valid yet
            tally.nan_samples += 1
            if isinstance(tally.check, MeasureCheck):
                return
            value = 0.0
        tally.samples += 1
        if isinstance(tally.check, ConditionCheck):
            if value:
                tally.true_samples += 1
                if tally.first_true_ns is None:
                    tally.first_true_ns = t_ns
            elif tally.first_false_ns is None:
                tally.first_false_ns = t_ns
            return
        if value < tally.minimum:
            tally.minimum = value
        if value > tally.maximum:
            tally.maximum = value
        tally.total += value
        if tally.first is None:
            tally.first = value
        tally.last = value

    # ------------------------------------------------------------------ results
    def results(
        self, metrics: RunMetrics, uds: Mapping[str, Measurement] | None = None
    ) -> list[Measurement]:
        """Every check's measurement in the declared order; ``uds`` holds the UDS checks'."""
        out: list[Measurement] = []
        for c in self.checks:
            if isinstance(c, MetricCheck):
                out.append(_metric_result(c, metrics))
            elif isinstance(c, ConditionCheck):
                out.append(_condition_result(c, self._tallies[c.name]))
            elif isinstance(c, MeasureCheck):
                out.append(_measure_result(c, self._tallies[c.name]))
            else:
                out.append((uds or {})[c.name])
        return out


def _metric_result(c: MetricCheck, metrics: RunMetrics) -> Measurement:
    value = metrics.value(c.metric, c.shifts)
    passed = c.validator.check(value)
    detail = "" if value is not None else "the run did not produce this metric"
    return Measurement(c.name, c.unit, value, c.validator.describe(c.unit), passed, detail)


def _untriggered(c: ConditionCheck | MeasureCheck, t: _Tally) -> str | None:
    """Why a triggered check has no window: its trigger never fired, or was true already."""
    if c.trigger is not None and t.trigger_early_ns is not None:
        return (
            f"the trigger '{c.trigger.expression.text}' was already true when its search window "
            f"opened ({_s(t.trigger_early_ns)}): it must become true inside the window"
        )
    if c.trigger is not None and t.triggered_ns is None:
        return f"the trigger '{c.trigger.expression.text}' never became true"
    return None


def _window_of(c: ConditionCheck | MeasureCheck, t: _Tally) -> str:
    if c.trigger is not None:
        start_ms = c.trigger.skip_ns / 1e6
        skip = f" + {format_number(round(start_ms, 3))} ms" if start_ms else ""
        if c.trigger.within_ns is not None:
            end = f"{format_number(round(c.trigger.within_ns / 1e6, 3))} ms"
            return f"after '{c.trigger.expression.text}'{skip}, for {end}"
        return f"after '{c.trigger.expression.text}'{skip}"
    return window_text(t.start_ns, t.end_ns)


def _condition_result(c: ConditionCheck, t: _Tally) -> Measurement:
    window = _window_of(c, t)
    if t.samples == 0:
        limit = f"{c.mode} {c.expression.text} in {window}"
        why = _untriggered(c, t) or "the run never reached the window"
        return Measurement(c.name, "", None, limit, False, why)
    share = t.true_samples / t.samples
    if c.mode == "always":
        passed = t.true_samples == t.samples
        detail = "" if passed else f"false at {_s(t.first_false_ns)}"
        return Measurement(
            c.name, "", share, f"always {c.expression.text} in {window}", passed, detail
        )
    if c.mode == "never":
        passed = t.true_samples == 0
        detail = "" if passed else f"true at {_s(t.first_true_ns)}"
        return Measurement(
            c.name, "", share, f"never {c.expression.text} in {window}", passed, detail
        )
    passed = t.first_true_ns is not None
    if c.latency:
        origin = t.triggered_ns if t.triggered_ns is not None else c.start_ns
        within_ms = (t.end_ns - origin) / 1e6
        if c.trigger is not None and c.trigger.within_ns is not None:
            within_ms = c.trigger.within_ns / 1e6
        value = None if t.first_true_ns is None else (t.first_true_ns - origin) / 1e6
        limit = f"{c.expression.text} within {format_number(round(within_ms, 3))} ms"
        if c.trigger is not None:
            limit += f" of '{c.trigger.expression.text}'"
        detail = "" if passed else "never became true in the window"
        if passed and t.first_true_ns == t.first_sample_ns:
            # a reaction timed from an event must come after it: true from the window's first
            # sample on, the latency is 0 and proves nothing
            passed = False
            detail = (
                f"already true when the window opened ({_s(t.first_sample_ns)}): the reaction "
                "came before what it is timed from"
            )
        return Measurement(c.name, "ms", value, limit, passed, detail)
    value = None if t.first_true_ns is None else t.first_true_ns / _NS
    detail = "" if passed else "never became true in the window"
    return Measurement(
        c.name, "s", value, f"eventually {c.expression.text} in {window}", passed, detail
    )


def _measure_result(c: MeasureCheck, t: _Tally) -> Measurement:
    limit = c.validator.describe(c.unit)
    if t.samples == 0:
        detail = _untriggered(c, t) or "no valid sample in the window " + _window_of(c, t)
        return Measurement(c.name, c.unit, None, limit, False, detail)
    value = {
        "min": t.minimum,
        "max": t.maximum,
        "mean": t.total / t.samples,
        "first": t.first,
        "last": t.last,
        "range": t.maximum - t.minimum,
    }[c.stat]
    detail = f"{c.stat} of {c.expression.text} over {_window_of(c, t)}"
    return Measurement(c.name, c.unit, value, limit, c.validator.check(value), detail)


def _s(t_ns: int | None) -> str:
    return "?" if t_ns is None else f"{t_ns / _NS:.3f} s"
