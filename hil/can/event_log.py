"""The bench's supervision events in bounded memory: counts, a recent window, sinks for the rest.

A noisy sender makes thousands of validity changes a second, so a run must not hold its event
history in memory (issue 15).  :class:`EventLog` keeps per-(bus, message, valid, reason) counts
with the time of the first such event, and the most recent :data:`EVENT_WINDOW` events (for
reports and plots that want the latest ones); every event is also handed to each *sink*, the
place where the full list goes (the run folder's spool, :mod:`hil.can.event_spool`, and the
verdict's period tracker, :class:`hil.scenario.validity.PeriodTracker`).  Memory is therefore
bounded by the window and by the number of distinct keys (received messages x reasons, plus
one per refused send's message and error text), never by the number of events.

Pure logic: events in, counts out; what a sink does with an event is the sink's business.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from hil.can.supervision import EventSink, SupervisionEvent

__all__ = ["EVENT_WINDOW", "SEND_FAILED", "EventCount", "EventKey", "EventLog"]

EVENT_WINDOW = 1000
"""How many of the most recent events :attr:`EventLog.recent` holds."""

SEND_FAILED = "send failed"
"""The reason prefix of the bench's events for frames the channel refused."""

EventKey = tuple[str, str, bool, str]
"""(bus, message, valid, reason) of an event."""


@dataclass
class EventCount:
    """How many events had one key, and when the first of them happened."""

    n: int
    first_ns: int


class EventLog:
    """Every supervision event counted and handed on; only the latest ``window`` kept.

    ``recent`` is oldest first; ``total`` counts every event ever added; ``ordered`` stays True
    while events arrive in non-decreasing time (the bench's do: a consumer that merges the full
    list by time, like events.csv, may then stream it instead of sorting it).
    """

    def __init__(self, *, window: int | None = None, sinks: Iterable[EventSink] = ()) -> None:
        window = EVENT_WINDOW if window is None else window  # None: the documented default
        if window < 0:
            raise ValueError("window must not be negative")
        self.window = window
        self.recent: deque[SupervisionEvent] = deque(maxlen=window)
        self.counts: dict[EventKey, EventCount] = {}
        self.total = 0
        self.ordered = True
        self._last_ns: int | None = None
        self._sinks: list[EventSink] = list(sinks)

    def __repr__(self) -> str:
        return f"EventLog({self.total} events, {len(self.counts)} keys)"

    def __len__(self) -> int:
        return self.total

    def add_sink(self, sink: EventSink) -> None:
        """Hand every event added from now on to ``sink`` too."""
        self._sinks.append(sink)

    def add(self, event: SupervisionEvent) -> None:
        """Count ``event``, keep it in the window and hand it to every sink."""
        self.total += 1
        t = event.time_ns
        if self._last_ns is not None and t < self._last_ns:
            self.ordered = False
        self._last_ns = t
        reason = str(getattr(event.reason, "value", event.reason))
        key = (event.bus, event.message, event.valid, reason)
        count = self.counts.get(key)
        if count is None:
            self.counts[key] = EventCount(1, t)
        else:
            count.n += 1
        self.recent.append(event)
        for sink in self._sinks:
            sink(event)

    def extend(self, events: Iterable[SupervisionEvent]) -> None:
        """:meth:`add` each of ``events`` in order."""
        for event in events:
            self.add(event)

    def count(
        self,
        *,
        bus: str | None = None,
        message: str | None = None,
        valid: bool | None = None,
        reason: Callable[[str], bool] | None = None,
    ) -> int:
        """How many events match every criterion given (``reason``: a test on the reason)."""
        return sum(c.n for _, c in self._matching(bus, message, valid, reason))

    def first(
        self,
        *,
        bus: str | None = None,
        message: str | None = None,
        valid: bool | None = None,
        reason: Callable[[str], bool] | None = None,
    ) -> tuple[EventKey, EventCount] | None:
        """The key and count of the earliest matching event (None: none matched).

        Keys are kept in the order they first occurred, so the first matching key holds the
        first matching event."""
        return next(self._matching(bus, message, valid, reason), None)

    def failed_sends(self) -> tuple[int, tuple[EventKey, EventCount] | None]:
        """How many frames the channels refused, and the first refusal's key and count."""

        def refused(r: str) -> bool:
            return r.startswith(SEND_FAILED)

        return self.count(valid=False, reason=refused), self.first(valid=False, reason=refused)

    def _matching(
        self,
        bus: str | None,
        message: str | None,
        valid: bool | None,
        reason: Callable[[str], bool] | None,
    ) -> Iterator[tuple[EventKey, EventCount]]:
        for key, count in self.counts.items():
            b, m, v, r = key
            if bus is not None and b != bus:
                continue
            if message is not None and m != message:
                continue
            if valid is not None and v != valid:
                continue
            if reason is not None and not reason(r):
                continue
            yield key, count
