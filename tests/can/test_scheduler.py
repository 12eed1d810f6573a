"""The periodic scheduler: exact due times, order, offsets, late ticks and cycle overrides."""

from __future__ import annotations

import pytest

from hil.can.codec import BusDatabase
from hil.can.scheduler import PeriodicMessage, PeriodicScheduler, spread_offsets, zero_offsets

MS = 1_000_000


def sent_times(sched: PeriodicScheduler, ticks: range) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {fid: [] for fid in sched.frame_ids}
    for t in ticks:
        for fid in sched.due(t):
            out[fid].append(t)
    return out


def test_due_times_are_exact_for_the_default_message_set(vehicle_db: BusDatabase) -> None:
    messages = zero_offsets(vehicle_db.codecs.values())
    assert {m.frame_id for m in messages} == {
        c.frame_id for c in vehicle_db.codecs.values() if c.cycle_time_ms
    }
    sched = PeriodicScheduler(messages)
    end = 1000 * MS
    times = sent_times(sched, range(0, end + 1, MS))
    for m in messages:
        assert times[m.frame_id] == list(range(0, end + 1, m.cycle_ns)), hex(m.frame_id)


def test_order_by_due_time_then_frame_id() -> None:
    sched = PeriodicScheduler(
        [
            PeriodicMessage(0x300, 10 * MS, 0),
            PeriodicMessage(0x100, 10 * MS, 2 * MS),
            PeriodicMessage(0x200, 10 * MS, 0),
            PeriodicMessage(0x050, 10 * MS, 1 * MS),
        ]
    )
    assert list(sched.due(5 * MS)) == [0x200, 0x300, 0x050, 0x100]
    assert list(sched.due(5 * MS)) == []
    assert sched.next_due_ns() == 10 * MS


def test_spread_offsets() -> None:
    messages = [PeriodicMessage(fid, cyc) for fid, cyc in ((1, 10 * MS), (2, 10 * MS), (3, 5 * MS))]

    class FakeCodec:
        def __init__(self, m: PeriodicMessage) -> None:
            self.frame_id = m.frame_id
            self.cycle_time_ms = m.cycle_ns // MS

    spread = spread_offsets([FakeCodec(m) for m in reversed(messages)], MS)  # type: ignore[misc]
    assert [(m.frame_id, m.offset_ns) for m in spread] == [(1, 0), (2, MS), (3, 2 * MS)]
    sched = PeriodicScheduler(spread)
    times = sent_times(sched, range(0, 30 * MS, MS))
    assert times[2] == [MS, 11 * MS, 21 * MS]
    assert times[3] == [2 * MS, 7 * MS, 12 * MS, 17 * MS, 22 * MS, 27 * MS]


def test_late_tick_sends_once_and_keeps_the_phase() -> None:
    sched = PeriodicScheduler([PeriodicMessage(1, 10 * MS, 3 * MS)])
    assert list(sched.due(3 * MS)) == [1]
    assert list(sched.due(47 * MS)) == [1]  # 13, 23, 33, 43 were missed: one frame, no burst
    assert sched.next_due_ns(1) == 53 * MS


def test_cycle_override_counts_from_the_last_frame() -> None:
    sched = PeriodicScheduler([PeriodicMessage(1, 10 * MS)])
    times = []
    for t in range(0, 100 * MS, MS):
        if t == 25 * MS:
            sched.set_cycle(1, 3 * MS, now_ns=t)  # 20 + 3 is past: the new grid starts now
        if t == 50 * MS:
            sched.set_cycle(1, None, now_ns=t)  # back to 10 ms, one cycle after the frame at 49
        times.extend([t] * len(sched.due(t)))
    expected_ms = [0, 10, 20, *range(25, 50, 3), *range(59, 100, 10)]
    assert times == [t * MS for t in expected_ms]
    assert sched.cycle_ns(1) == 10 * MS
    late = PeriodicScheduler([PeriodicMessage(1, 10 * MS)])
    late.due(0)
    late.set_cycle(1, 20 * MS)  # without now_ns: exactly one new cycle after the last frame
    assert late.next_due_ns(1) == 20 * MS


def test_invalid_input() -> None:
    with pytest.raises(ValueError):
        PeriodicMessage(1, 0)
    with pytest.raises(ValueError):
        PeriodicScheduler([PeriodicMessage(1, MS), PeriodicMessage(1, 2 * MS)])
    assert list(PeriodicScheduler([]).due(10**9)) == []
