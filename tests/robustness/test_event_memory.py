"""Issue 15 point 4: supervision events in bounded memory, every one of them in events.csv.

A noisy sender makes thousands of validity changes a second.  What is held in memory must not
grow with them (counts, the latest EVENT_WINDOW events, at most 2 x MAX_LISTED_PERIODS invalid
periods per kind) while events.csv still lists every event, in the same rows as before.  Sizes
are checked as object counts and container lengths, never as wall-clock time or RSS.
"""

from __future__ import annotations

import csv
import json
from collections import deque
from pathlib import Path
from typing import Any

import can
import pytest

import hil.can.event_log as event_log_module
import hil.scenario.validity as validity_module
from hil.can.codec import BusDatabase
from hil.can.event_log import EVENT_WINDOW, EventLog
from hil.can.event_spool import EventSpool, read_spool
from hil.can.supervision import BusReceiver
from hil.resources import dbc_dir
from hil.scenario import RunOptions, load_scenario, run_scenario
from hil.scenario.reports import write_events_csv
from hil.scenario.runner import EVENTS_SPOOL, RunResult
from hil.scenario.validity import MAX_LISTED_PERIODS, MessageTiming, PeriodTracker

from .conftest import ROOT

MS = 1_000_000
CHANGES = 200_000
"""Validity changes pushed through the supervision path (2 per good, good, bad-DLC cycle)."""


def _largest_container(*objects: object) -> int:
    """The longest list, deque, dict or set held directly by any of ``objects``."""
    return max(
        len(value)
        for obj in objects
        for value in vars(obj).values()
        if isinstance(value, (list, deque, dict, set, tuple))
    )


def test_200000_validity_changes_keep_memory_bounded_and_events_csv_complete(
    tmp_path: Path,
) -> None:
    db = BusDatabase.load(dbc_dir() / "vehicle.dbc")
    codec = db.by_name("TCU_DISPLAY")  # no E2E: a frame of the wrong length is the bad one
    receiver = BusReceiver("vehicle", db, [codec.key])
    tracker = PeriodTracker(
        [MessageTiming("vehicle", codec.name, receiver.supervisor(codec.key).timeout_ns, None)],
        (),
        (),
        startup_ns=0,
    )
    spool = EventSpool(tmp_path / EVENTS_SPOOL)
    log = EventLog(sinks=(spool, tracker))
    good = can.Message(
        arbitration_id=codec.frame_id, data=codec.encode({}, 0), is_extended_id=False
    )
    short = can.Message(arbitration_id=codec.frame_id, data=good.data[:-1], is_extended_id=False)
    t = 0
    for _ in range(CHANGES // 2):
        for msg in (good, good, short):  # valid (after 2 good frames), then invalid
            receiver.accept(msg, t)
            for event in receiver.poll(t):  # what the bench does every step
                log.add(event)
            t += MS
    spool.close()

    # in memory: counts and a window, nothing that grew with the events
    assert log.total == CHANGES == receiver.event_count
    assert len(log.recent) == EVENT_WINDOW
    assert log.recent[-1].time_ns == t - MS and not log.recent[-1].valid
    assert receiver.pending_events() == []
    assert len(log.counts) == 2
    assert _largest_container(receiver, receiver.supervisor(codec.key), log) <= EVENT_WINDOW
    assert _largest_container(tracker) <= 2
    assert all(len(kept) <= 2 * MAX_LISTED_PERIODS for kept in tracker._kept.values())
    assert log.count(valid=True) == CHANGES // 2
    assert log.count(valid=False, reason=lambda r: r == "bad_dlc") == CHANGES // 2
    summary = tracker.finish(t)
    assert summary.total == summary.unexpected == CHANGES // 2  # the last one still open
    assert len(summary.periods) == MAX_LISTED_PERIODS
    assert summary.periods[0].start_ns == 2 * MS and summary.periods[0].end_ns == 4 * MS
    assert summary.periods[-1].start_ns == (3 * MAX_LISTED_PERIODS - 1) * MS

    # on disk: every event, in order, in events.csv's rows
    out = tmp_path / "events.csv"
    write_events_csv(out, read_spool(spool.path), (), "", ordered=log.ordered)
    with out.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert header[:5] == ["time_s", "bus", "message", "valid", "reason"] and len(header) == 9
    assert len(body) == CHANGES
    assert body[0] == ["0.000000", "vehicle", codec.name, "1", "ok", "", "", "", ""]
    assert body[1] == ["0.002000", "vehicle", codec.name, "0", "bad_dlc", "", "", "", ""]
    assert body[-1][:5] == [f"{(t - MS) / 1e9:.6f}", "vehicle", codec.name, "0", "bad_dlc"]
    assert sum(1 for r in body if r[3] == "1") == CHANGES // 2
    assert [r[:5] for r in body[-EVENT_WINDOW:]] == [
        [f"{e.time_ns / 1e9:.6f}", e.bus, e.message, str(int(e.valid)), e.reason]
        for e in log.recent
    ]


def test_events_out_of_time_order_are_sorted_as_before(tmp_path: Path) -> None:
    from hil.can.supervision import SupervisionEvent

    events = [
        SupervisionEvent(5 * MS, "plant", "B", False, "send failed: a, b\nc"),
        SupervisionEvent(1 * MS, "plant", "A", True, "ok"),
        SupervisionEvent(5 * MS, "plant", "A", False, "timeout"),
    ]
    log = EventLog()
    log.extend(events)
    assert not log.ordered
    spool = EventSpool(tmp_path / "spool")
    for e in events:
        spool(e)
    spool.close()
    assert list(read_spool(spool.path)) == events  # any text survives the spool
    out = tmp_path / "events.csv"
    write_events_csv(out, read_spool(spool.path), (), "", ordered=log.ordered)
    with out.open(newline="", encoding="utf-8") as f:
        body = list(csv.reader(f))[1:]
    assert [(r[0], r[2], r[4]) for r in body] == [
        ("0.001000", "A", "ok"),
        ("0.005000", "B", "send failed: a, b\nc"),
        ("0.005000", "A", "timeout"),
    ]


def _run(out: Path) -> tuple[RunResult, list[list[str]], dict[str, Any]]:
    scenario = load_scenario(ROOT / "scenarios" / "faults" / "vehicle_bus_silence.yaml")
    result = run_scenario(scenario, out, RunOptions(plots=False))
    with (out / "events.csv").open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f)][1:]
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return result, [r for r in rows if not r[2].startswith(("UDS", "FAULT"))], summary


def test_a_run_keeps_only_the_latest_events_and_writes_them_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    full, full_rows, full_summary = _run(tmp_path / "full")
    monkeypatch.setattr(event_log_module, "EVENT_WINDOW", 3)
    monkeypatch.setattr(validity_module, "MAX_LISTED_PERIODS", 1)
    small, rows, summary = _run(tmp_path / "small")

    assert (tmp_path / "small" / "events.csv").read_bytes() == (
        tmp_path / "full" / "events.csv"
    ).read_bytes()
    assert full.event_log is not None and small.event_log is not None
    assert len(rows) == len(full_rows) == small.event_log.total == full.event_log.total > 3
    assert len(small.events) == 3 and len(full.events) == len(full_rows)
    assert [r[2] for r in rows[-3:]] == [e.message for e in small.events]
    assert not (tmp_path / "small" / EVENTS_SPOOL).exists()
    assert not (tmp_path / "full" / EVENTS_SPOOL).exists()

    full_periods = full_summary["supervision"]["invalid_periods"]
    assert len(full_periods) == 3
    assert "invalid_periods_not_listed" not in full_summary["supervision"]
    # the earliest declared period, and how many are left out
    assert summary["supervision"] == {
        "passed": True,
        "invalid_periods": full_periods[:1],
        "invalid_periods_not_listed": 2,
    }
    assert summary["passed"] is full_summary["passed"] is True
    junit = (tmp_path / "small" / "junit.xml").read_text(encoding="utf-8")
    assert "(+2 more invalid periods, not listed)" in junit
