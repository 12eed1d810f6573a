"""Evaluate a scenario's checks into measurements: conditions online, metrics at the end.

Condition and statistic checks are sampled every bench step while their window is open and keep
only counters (samples, true samples, first true/false instant, running min/max/sum), so memory
does not grow with run length.  Metric checks read :class:`~hil.scenario.metrics.RunMetrics`
once the run is over.  The result is a list of plain
:class:`~hil.scenario.measurements.Measurement` records in the order the scenario declared them.
"""

from __future__ import annotations

import math
from bisect import insort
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
    """Counters of one windowed check; the window is moved when its trigger fires.  A kind of
    check (the subclasses) says what :meth:`sample` counts."""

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
    samples: int = 0
    true_samples: int = 0
    first_true_ns: int | None = None
    first_false_ns: int | None = None
    minimum: float = math.inf
    maximum: float = -math.inf
    total: float = 0.0
    first: float | None = None
    last: float | None = None

    def sample(self, t_ns: int) -> None:
        """One sample at ``t_ns`` (inside the window)."""
        raise NotImplementedError


class _BooleanCondition(_Tally):
    """A condition whose bound expression gives exactly 0.0 or 1.0 (a comparison, and/or/not):
    the common case."""

    def sample(self, t_ns: int) -> None:
        if self.fn() == 1.0:
            self.true_samples += 1
            if self.first_true_ns is None:
                self.first_true_ns = t_ns
        elif self.first_false_ns is None:
            self.first_false_ns = t_ns
        self.samples += 1


class _Condition(_Tally):
    """A condition on a bare value (``tcu_limp_home``): true when non-zero; NaN (an observed
    signal not valid yet) counts as false."""

    def sample(self, t_ns: int) -> None:
        value = self.fn()
        if value != value:
            value = 0.0
        self.samples += 1
        if value:
            self.true_samples += 1
            if self.first_true_ns is None:
                self.first_true_ns = t_ns
        elif self.first_false_ns is None:
            self.first_false_ns = t_ns


class _Measure(_Tally):
    """A statistic of a value over the window; NaN samples are left out."""

    def sample(self, t_ns: int) -> None:
        value = self.fn()
        if value != value:
            return
        self.samples += 1
        if value < self.minimum:
            self.minimum = value
        if value > self.maximum:
            self.maximum = value
        self.total += value
        if self.first is None:
            self.first = value
        self.last = value


def _tally(c: ConditionCheck | MeasureCheck, getters: Mapping[str, Getter]) -> _Tally:
    kind: type[_Tally] = _Measure
    if isinstance(c, ConditionCheck):
        kind = _BooleanCondition if c.expression.is_boolean else _Condition
    trigger = c.trigger.expression.bind(getters) if c.trigger is not None else None
    return kind(c, c.expression.bind(getters), c.start_ns, c.end_ns, trigger)


class CheckMonitor:
    """Samples the windowed checks; :meth:`results` gives every check's measurement.

    A step costs only the checks whose window is open: windows are opened at their start and
    closed after their end by a schedule (between two such instants a step compares one
    number), and a triggered check only looks for its trigger while its search window is open,
    then is scheduled like any other window once the trigger fires.
    """

    def __init__(self, checks: Sequence[Check], getters: Mapping[str, Getter]) -> None:
        self.checks = tuple(checks)
        self._tallies: dict[str, _Tally] = {}
        for c in self.checks:
            if isinstance(c, (ConditionCheck, MeasureCheck)):
                # metrics are read at the end; UDS checks (uds_checks.py) go by UDS
                self._tallies[c.name] = _tally(c, getters)
        tallies = self._tallies.values()
        self._searching = [t for t in tallies if t.trigger is not None]
        """Triggered checks whose trigger has not fired (yet)."""
        self._waiting = sorted(
            (t for t in tallies if t.trigger is None), key=_start, reverse=True
        )
        """Windows not open yet, the earliest last."""
        self._open: list[_Tally] = []
        self._next_change_ns: float = self._waiting[-1].start_ns if self._waiting else math.inf
        """When a window opens or closes next."""

    def sample(self, t_ns: int) -> None:
        """Evaluate every check whose window contains ``t_ns`` (call once per step)."""
        if self._searching:
            self._search(t_ns)
        if t_ns >= self._next_change_ns:
            self._move_windows(t_ns)
        for tally in self._open:
            tally.sample(t_ns)

    def _move_windows(self, t_ns: int) -> None:
        """Close the windows that ended before ``t_ns``, open those that start by then."""
        still_open = [t for t in self._open if t_ns <= t.end_ns]
        waiting = self._waiting
        while waiting and waiting[-1].start_ns <= t_ns:
            tally = waiting.pop()
            if t_ns <= tally.end_ns:  # else it started and ended between two samples
                tally.first_sample_ns = t_ns
                still_open.append(tally)
        self._open = still_open
        self._next_change_ns = min(
            [t.end_ns + 1 for t in still_open] + [w.start_ns for w in waiting[-1:]],
            default=math.inf,
        )

    def _search(self, t_ns: int) -> None:
        """Look for the triggers whose search window contains ``t_ns``; a trigger that fires
        schedules its check's window."""
        for tally in list(self._searching):
            if t_ns < tally.start_ns:
                continue  # its search window has not opened
            if t_ns > tally.end_ns:
                self._searching.remove(tally)  # the search window is over: it never fired
            elif self._fires(tally, t_ns):
                self._searching.remove(tally)
                insort(self._waiting, tally, key=_later_first)
                self._next_change_ns = min(self._next_change_ns, tally.start_ns)
            elif tally.trigger_early_ns is not None:
                self._searching.remove(tally)  # true when its search opened: it never fires

    def _fires(self, tally: _Tally, t_ns: int) -> bool:
        """Whether the trigger of ``tally`` fires at ``t_ns`` (then it moves the window)."""
        assert tally.trigger is not None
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
        return True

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


def _start(tally: _Tally) -> int:
    return tally.start_ns


def _later_first(tally: _Tally) -> int:
    return -tally.start_ns


def _s(t_ns: int | None) -> str:
    return "?" if t_ns is None else f"{t_ns / _NS:.3f} s"
