"""Supervision in the verdict: every invalid period of a message the bench receives from the TCU.

The bench's supervision (:mod:`hil.can.supervision`) records each change of a received
message's validity.  This module turns that event list into *invalid periods* (message, start,
end, reason) and decides for each whether the scenario declared it: a CAN fault on that message
(or a bus-wide fault on its bus), or an ``allow:`` entry.  An undeclared period fails the run
(DESIGN.md "verdict"), because while a TCU command is invalid the bench applies the hardware's
safe reaction (open clutches, held forks): a run that only passes because nobody looked is not
a pass.  Pure logic: events and declarations in, periods out.

Rules (documented in scenarios/README.md, "Supervision"):

* a period starts at an invalidating event (timeout, bad CRC, counter error, wrong DLC ...) and
  ends at the next event that makes the message valid again (``end`` None: still invalid when
  the run ended);
* a message never valid by the TCU's start-up timeout is invalid from that timeout to its first
  valid frame (reason ``missing``);
* a CAN fault covers a period that starts inside the fault's window and ends no later than the
  window's end plus the message's *recovery allowance* (its timeout plus three cycles: the
  receiver needs two good frames after the fault, see :mod:`hil.can.supervision`);
* an ``allow:`` entry covers a period that lies inside its window, as written.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from hil.can.supervision import SupervisionEvent
from hil.faults import CanFault, Fault

from .model import Allowance

__all__ = [
    "BUS_WIDE_FAULTS",
    "InvalidPeriod",
    "MessageTiming",
    "declare",
    "invalid_periods",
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


def invalid_periods(
    events: Iterable[SupervisionEvent],
    messages: Sequence[MessageTiming],
    *,
    startup_ns: int,
    end_ns: int,
) -> list[InvalidPeriod]:
    """The invalid periods of ``messages`` in ``events`` (sorted by start, then message)."""
    wanted = {(m.bus, m.message) for m in messages}
    open_since: dict[tuple[str, str], tuple[int, str]] = {}
    first_valid: dict[tuple[str, str], int] = {}
    periods: list[InvalidPeriod] = []
    for e in events:
        key = (e.bus, e.message)
        if key not in wanted:
            continue  # a send failure, or a message the bench does not supervise
        if e.valid:
            first_valid.setdefault(key, e.time_ns)
            started = open_since.pop(key, None)
            if started is not None:
                periods.append(InvalidPeriod(e.bus, e.message, started[0], e.time_ns, started[1]))
        elif key not in open_since:
            open_since[key] = (e.time_ns, str(getattr(e.reason, "value", e.reason)))
    for (bus, message), (start, reason) in open_since.items():
        periods.append(InvalidPeriod(bus, message, start, None, reason))
    if end_ns > startup_ns:
        for m in messages:
            first = first_valid.get((m.bus, m.message))
            if first is None or first > startup_ns:
                periods.append(InvalidPeriod(m.bus, m.message, startup_ns, first, MISSING))
    periods.sort(key=lambda p: (p.start_ns, p.bus, p.message))
    return periods


def declare(
    periods: Iterable[InvalidPeriod],
    messages: Sequence[MessageTiming],
    faults: Sequence[Fault],
    allow: Sequence[Allowance],
    end_ns: int,
) -> list[InvalidPeriod]:
    """``periods`` with ``expected_by`` filled in where a fault or an allow entry covers them."""
    timing: Mapping[tuple[str, str], MessageTiming] = {(m.bus, m.message): m for m in messages}
    out = []
    for p in periods:
        by = _covering(p, timing[(p.bus, p.message)], faults, allow, end_ns)
        out.append(p if not by else InvalidPeriod(**{**p.__dict__, "expected_by": by}))
    return out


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
