"""Supervision in the verdict: every invalid period of a message the bench receives from the TCU.

The bench's supervision (:mod:`hil.can.supervision`) records each change of a received
message's validity.  This module turns those events into *invalid periods* (message, start,
end, reason) and decides for each whether the scenario declared it: a CAN fault on that message
(or a bus-wide fault on its bus), or an ``allow:`` entry.  An undeclared period fails the run
(DESIGN.md "verdict"), because while a TCU command is invalid the bench applies the hardware's
safe reaction (open clutches, held forks): a run that only passes because nobody looked is not
a pass.  Pure logic: events and declarations in, periods out, one event at a time (the run's
events are never all in memory: see :mod:`hil.can.event_log`).

Rules (documented in scenarios/README.md, "Supervision"):

* a period starts at an invalidating event (timeout, bad CRC, counter error, wrong DLC ...) and
  ends at the next event that makes the message valid again (``end`` None: still invalid when
  the run ended);
* a message never valid by the TCU's start-up timeout is invalid from that timeout to its first
  valid frame (reason ``missing``);
* a CAN fault covers a period that starts inside the fault's window and ends no later than the
  window's end plus the message's *recovery allowance* (its timeout plus three cycles: the
  receiver needs two good frames after the fault, see :mod:`hil.can.supervision`);
* an ``allow:`` entry covers a period that lies inside its window, as written;
* every period counts in the verdict; summary.json lists the earliest
  :data:`MAX_LISTED_PERIODS` declared and as many undeclared ones (all of them unless a run has
  more) and says how many it left out (``invalid_periods_not_listed``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from hil.can.supervision import SupervisionEvent
from hil.faults import CanFault, Fault

from .model import Allowance

__all__ = [
    "BUS_WIDE_FAULTS",
    "MAX_LISTED_PERIODS",
    "InvalidPeriod",
    "MessageTiming",
    "PeriodSummary",
    "PeriodTracker",
]

_NS = 1_000_000_000
#: CAN fault kinds that act on a whole bus (every message on it may go invalid).
BUS_WIDE_FAULTS = ("silence", "flood")
RECOVERY_CYCLES = 3
MISSING = "missing"


@dataclass(frozen=True)
class MessageTiming:
    """What the verdict needs to know of one received message."""

    bus: str
    message: str
    timeout_ns: int | None
    cycle_ns: int | None

    @property
    def recovery_allowance_ns(self) -> int:
        """How long after a fault ends the message may still be invalid."""
        return (self.timeout_ns or 0) + RECOVERY_CYCLES * (self.cycle_ns or 0)


@dataclass(frozen=True)
class InvalidPeriod:
    """One stretch of time during which a received message was not valid at the bench."""

    bus: str
    message: str
    start_ns: int
    end_ns: int | None
    """None: still invalid when the run ended."""
    reason: str
    expected_by: str = ""
    """The declaration that covers it (``fault LABEL``, ``allow FROM-TO s``); empty: none."""

    @property
    def expected(self) -> bool:
        return bool(self.expected_by)

    def text(self) -> str:
        end = "end" if self.end_ns is None else f"{self.end_ns / _NS:.3f}"
        return f"{self.message} invalid {self.start_ns / _NS:.3f}-{end} s ({self.reason})"

    def as_record(self) -> dict[str, object]:
        return {
            "bus": self.bus,
            "message": self.message,
            "start_s": round(self.start_ns / _NS, 6),
            "end_s": None if self.end_ns is None else round(self.end_ns / _NS, 6),
            "reason": self.reason,
            "expected": self.expected,
            "expected_by": self.expected_by or None,
        }


MAX_LISTED_PERIODS = 500
"""Invalid periods listed per kind (declared, not declared): the earliest ones by start."""


@dataclass(frozen=True)
class PeriodSummary:
    """The verdict's view of a run's supervision: the periods listed and how many there were."""

    periods: list[InvalidPeriod]
    """The earliest :data:`MAX_LISTED_PERIODS` declared and the earliest as many undeclared
    periods (all of them, in most runs), sorted by start, then bus, then message."""
    total: int
    unexpected: int
    """Periods no declaration covers (each fails the run)."""

    @property
    def not_listed(self) -> int:
        return self.total - len(self.periods)


class PeriodTracker:
    """Invalid periods folded from the events as they happen, declared as they close.

    An event sink (:class:`~hil.can.event_log.EventLog`): memory holds one open period per
    message and at most ``2 x listed`` finished ones per kind, whatever the number of events; a
    period is declared when it closes (a closed period's cover depends on nothing later), an
    open one at :meth:`finish`.  With fewer than ``listed`` periods of each kind the list is
    exactly every period; beyond, the counts stay exact.
    """

    def __init__(
        self,
        messages: Sequence[MessageTiming],
        faults: Sequence[Fault],
        allow: Sequence[Allowance],
        *,
        startup_ns: int,
        listed: int | None = None,
    ) -> None:
        listed = MAX_LISTED_PERIODS if listed is None else listed  # None: the documented default
        if listed < 1:
            raise ValueError("listed must be at least 1")
        self.messages = tuple(messages)
        self.faults = tuple(faults)
        self.allow = tuple(allow)
        self.startup_ns = startup_ns
        self.listed = listed
        self._timing: Mapping[tuple[str, str], MessageTiming] = {
            (m.bus, m.message): m for m in self.messages
        }
        self._open_since: dict[tuple[str, str], tuple[int, str]] = {}
        self._first_valid: dict[tuple[str, str], int] = {}
        self._kept: dict[bool, list[tuple[tuple[int, str, str, int], InvalidPeriod]]] = {
            True: [],
            False: [],
        }
        self._seq = 0
        self._total = 0
        self._unexpected = 0
        self._finished = False

    def __call__(self, event: SupervisionEvent) -> None:
        """Take one event (the sink interface): open or close its message's period."""
        key = (event.bus, event.message)
        if key not in self._timing:
            return  # a send failure, or a message the bench does not supervise
        if event.valid:
            self._first_valid.setdefault(key, event.time_ns)
            started = self._open_since.pop(key, None)
            if started is not None:
                self._keep(
                    InvalidPeriod(event.bus, event.message, started[0], event.time_ns, started[1]),
                    event.time_ns,
                )
        elif key not in self._open_since:
            reason = str(getattr(event.reason, "value", event.reason))
            self._open_since[key] = (event.time_ns, reason)

    def finish(self, end_ns: int) -> PeriodSummary:
        """Close the run at ``end_ns``: the periods still open and the start-up ``missing``
        ones are added; the summary of them all."""
        if self._finished:
            raise ValueError("the period tracker is already finished")
        self._finished = True
        for (bus, message), (start, reason) in self._open_since.items():
            self._keep(InvalidPeriod(bus, message, start, None, reason), end_ns)
        self._open_since = {}
        if end_ns > self.startup_ns:
            for m in self.messages:
                first = self._first_valid.get((m.bus, m.message))
                if first is None or first > self.startup_ns:
                    period = InvalidPeriod(m.bus, m.message, self.startup_ns, first, MISSING)
                    self._keep(period, end_ns)
        listed = []
        for kept in self._kept.values():
            kept.sort(key=lambda item: item[0])
            listed += kept[: self.listed]
        listed.sort(key=lambda item: item[0])
        return PeriodSummary([p for _, p in listed], self._total, self._unexpected)

    def _keep(self, period: InvalidPeriod, end_ns: int) -> None:
        timing = self._timing[(period.bus, period.message)]
        by = _covering(period, timing, self.faults, self.allow, end_ns)
        if by:
            period = InvalidPeriod(**{**period.__dict__, "expected_by": by})
        else:
            self._unexpected += 1
        self._total += 1
        kept = self._kept[bool(by)]
        kept.append(((period.start_ns, period.bus, period.message, self._seq), period))
        self._seq += 1
        if len(kept) > 2 * self.listed:  # keep the earliest: amortised, bounded
            kept.sort(key=lambda item: item[0])
            del kept[self.listed :]


def _covering(
    p: InvalidPeriod,
    timing: MessageTiming,
    faults: Sequence[Fault],
    allow: Sequence[Allowance],
    end_ns: int,
) -> str:
    p_end = end_ns if p.end_ns is None else p.end_ns
    for f in faults:
        if not isinstance(f, CanFault) or f.bus != p.bus:
            continue
        if f.message != p.message and f.kind not in BUS_WIDE_FAULTS:
            continue
        w = f.window
        late_ns = None if w.end_ns is None else w.end_ns + timing.recovery_allowance_ns
        if p.start_ns >= w.start_ns and (late_ns is None or p_end <= late_ns):
            return f"fault {f.label}" if f.label else f"fault {f.kind} {f.message or f.bus}"
    for a in allow:
        if a.message != p.message or (a.bus is not None and a.bus != p.bus):
            continue
        if p.start_ns >= a.start_ns and (a.end_ns is None or p_end <= a.end_ns):
            return a.describe()
    return ""
