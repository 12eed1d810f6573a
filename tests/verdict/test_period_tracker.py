"""The verdict's invalid periods folded one event at a time (issue 15 point 4).

The oracle is the former whole-list computation (collect every event, pair invalid/valid,
sort, declare); the online tracker must give the same periods in the same order when they all
fit its listing, and exact counts with the earliest of each kind listed when they do not.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from hil.can.event_log import EventLog
from hil.can.supervision import SupervisionEvent
from hil.scenario.model import Allowance
from hil.scenario.validity import MISSING, InvalidPeriod, MessageTiming, PeriodTracker

MS = 1_000_000
MESSAGES = [
    MessageTiming("plant", "A", 30 * MS, 10 * MS),
    MessageTiming("vehicle", "B", None, None),
]
ALLOW = [Allowance("A", 100 * MS, 400 * MS), Allowance("B", 0, None, bus="vehicle")]
STARTUP_NS = 50 * MS


def oracle(events: list[SupervisionEvent], end_ns: int) -> list[InvalidPeriod]:
    """Every period, computed from the whole event list as before the tracker."""
    wanted = {(m.bus, m.message) for m in MESSAGES}
    open_since: dict[tuple[str, str], tuple[int, str]] = {}
    first_valid: dict[tuple[str, str], int] = {}
    periods: list[InvalidPeriod] = []
    for e in events:
        key = (e.bus, e.message)
        if key not in wanted:
            continue
        if e.valid:
            first_valid.setdefault(key, e.time_ns)
            started = open_since.pop(key, None)
            if started is not None:
                periods.append(InvalidPeriod(e.bus, e.message, started[0], e.time_ns, started[1]))
        elif key not in open_since:
            open_since[key] = (e.time_ns, e.reason)
    for (bus, message), (start, reason) in open_since.items():
        periods.append(InvalidPeriod(bus, message, start, None, reason))
    if end_ns > STARTUP_NS:
        for m in MESSAGES:
            first = first_valid.get((m.bus, m.message))
            if first is None or first > STARTUP_NS:
                periods.append(InvalidPeriod(m.bus, m.message, STARTUP_NS, first, MISSING))
    periods.sort(key=lambda p: (p.start_ns, p.bus, p.message))
    out = []
    for p in periods:
        end = end_ns if p.end_ns is None else p.end_ns
        by = ""
        for a in ALLOW:
            ours = a.message == p.message and (a.bus is None or a.bus == p.bus)
            if ours and p.start_ns >= a.start_ns and (a.end_ns is None or end <= a.end_ns):
                by = a.describe()
                break
        out.append(InvalidPeriod(**{**p.__dict__, "expected_by": by}))
    return out


event_lists = st.lists(
    st.tuples(
        st.integers(0, 20),  # time step (10 ms each), sorted below
        st.sampled_from([("plant", "A"), ("vehicle", "B"), ("plant", "0x10")]),
        st.booleans(),
        st.sampled_from(["timeout", "bad_crc", "send failed: x"]),
    ),
    max_size=60,
)


def _events(raw: list[tuple[int, tuple[str, str], bool, str]]) -> list[SupervisionEvent]:
    events = []
    for step, (bus, message), valid, reason in sorted(raw, key=lambda r: r[0]):
        events.append(
            SupervisionEvent(step * 10 * MS, bus, message, valid, "ok" if valid else reason)
        )
    return events


@settings(max_examples=200, deadline=None)
@given(event_lists, st.integers(0, 300))
def test_the_tracker_gives_the_periods_of_the_whole_list(
    raw: list[tuple[int, tuple[str, str], bool, str]], end_step: int
) -> None:
    events = _events(raw)
    end_ns = max([end_step * MS, *(e.time_ns for e in events)])
    tracker = PeriodTracker(MESSAGES, (), ALLOW, startup_ns=STARTUP_NS)
    EventLog(sinks=[tracker]).extend(events)
    summary = tracker.finish(end_ns)
    expected = oracle(events, end_ns)
    assert summary.periods == expected
    assert summary.total == len(expected) and summary.not_listed == 0
    assert summary.unexpected == sum(1 for p in expected if not p.expected)


@settings(max_examples=100, deadline=None)
@given(event_lists, st.integers(1, 3))
def test_beyond_the_listing_the_earliest_of_each_kind_are_kept_and_counts_stay_exact(
    raw: list[tuple[int, tuple[str, str], bool, str]], listed: int
) -> None:
    events = _events(raw)
    end_ns = max([0, *(e.time_ns for e in events)])
    tracker = PeriodTracker(MESSAGES, (), ALLOW, startup_ns=STARTUP_NS, listed=listed)
    for e in events:
        tracker(e)
    summary = tracker.finish(end_ns)
    every = oracle(events, end_ns)
    declared = [p for p in every if p.expected][:listed]
    undeclared = [p for p in every if not p.expected][:listed]
    assert summary.periods == sorted(declared + undeclared, key=lambda p: every.index(p))
    assert [(p.start_ns, p.bus, p.message) for p in summary.periods] == sorted(
        (p.start_ns, p.bus, p.message) for p in summary.periods
    )
    assert summary.total == len(every)
    assert summary.unexpected == sum(1 for p in every if not p.expected)
    assert (summary.unexpected == 0) == all(p.expected for p in summary.periods)


def test_many_periods_list_the_earliest_and_count_them_all() -> None:
    tracker = PeriodTracker(MESSAGES, (), (), startup_ns=0, listed=10)
    for i in range(10_000):
        tracker(SupervisionEvent((2 * i) * MS, "plant", "A", False, "bad_crc"))
        tracker(SupervisionEvent((2 * i + 1) * MS, "plant", "A", True, "ok"))
        assert all(len(kept) <= 20 for kept in tracker._kept.values())
    summary = tracker.finish(20_000 * MS)
    # + A valid only after the start-up time (0), B never: two "missing" periods from 0
    assert summary.total == summary.unexpected == 10_000 + 2
    assert summary.not_listed == 10_000 + 2 - 10
    assert [(p.start_ns, p.message, p.reason) for p in summary.periods] == [
        (0, "A", "bad_crc"),
        (0, "A", MISSING),
        (0, "B", MISSING),
    ] + [(2 * i * MS, "A", "bad_crc") for i in range(1, 8)]
