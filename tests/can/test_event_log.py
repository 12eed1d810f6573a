"""The bench's event log: exact counts, a bounded window of the latest events, sinks for all."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.event_log import EVENT_WINDOW, EventCount, EventLog
from hil.can.event_spool import EventSpool, read_spool
from hil.can.supervision import SupervisionEvent

MS = 1_000_000


def ev(
    t_ms: int, message: str = "A", valid: bool = False, reason: str = "bad_crc"
) -> SupervisionEvent:
    return SupervisionEvent(t_ms * MS, "plant", message, valid, "ok" if valid else reason)


def test_counts_by_key_with_the_first_time_and_a_bounded_window() -> None:
    seen: list[SupervisionEvent] = []
    log = EventLog(window=4, sinks=[seen.append])
    events = [ev(i, "A" if i % 3 else "B", valid=bool(i % 2)) for i in range(10)]
    log.extend(events)
    assert seen == events  # every event reaches the sinks, in order
    assert list(log.recent) == events[-4:]
    assert log.total == len(log) == 10
    assert log.counts[("plant", "B", False, "bad_crc")] == EventCount(2, 0)
    assert log.counts[("plant", "A", True, "ok")] == EventCount(3, 1 * MS)
    assert sum(c.n for c in log.counts.values()) == 10
    assert log.count(message="A") == 6 and log.count(valid=True, message="B") == 2
    assert log.count(bus="vehicle") == 0
    assert log.ordered


def test_the_default_window_and_an_empty_one() -> None:
    log = EventLog()
    log.extend(ev(i) for i in range(EVENT_WINDOW + 5))
    assert len(log.recent) == EVENT_WINDOW and log.recent[0].time_ns == 5 * MS
    counter = EventLog(window=0)
    counter.extend(ev(i) for i in range(3))
    assert not counter.recent and counter.total == 3
    with pytest.raises(ValueError):
        EventLog(window=-1)


def test_failed_sends_count_and_first_and_order_flag() -> None:
    log = EventLog(window=0)
    assert log.failed_sends() == (0, None)
    log.add(ev(1, "TCU_X", valid=True))
    log.add(ev(2, "0x10", reason="send failed: bus off"))
    log.add(ev(3, "0x20", reason="send failed: queue full"))
    log.add(ev(4, "0x10", reason="send failed: bus off"))
    n, first = log.failed_sends()
    assert n == 3
    assert first == (("plant", "0x10", False, "send failed: bus off"), EventCount(2, 2 * MS))
    assert log.ordered
    log.add(ev(0))
    assert not log.ordered  # an event earlier than the one before


def test_the_spool_round_trips_every_event_and_refuses_writes_once_closed(
    tmp_path: Path,
) -> None:
    events = [ev(1, valid=True), ev(2, "0x7", reason='send failed: "a",\nb\r\nc'), ev(3)]
    with EventSpool(tmp_path / "s") as spool:
        log = EventLog(sinks=[spool])
        log.extend(events)
    assert spool.written == 3
    assert list(read_spool(tmp_path / "s")) == events
    spool.close()  # idempotent
    with pytest.raises(ValueError, match="closed"):
        spool(ev(4))
