"""Events: peak memory of N supervision validity changes, streamed (this tree) vs. held in a list.

A noisy sender makes thousands of validity changes a second (issue 15 point 4).  Both sides push
the same frames through the same supervision path (``BusReceiver.accept`` / ``poll``, what the
bench does every step: a message with no E2E receiving good, good, short frames, 2 validity
changes per 3 frames) and end with the same events.csv:

* **this tree**: the bench's :class:`~hil.can.event_log.EventLog` (counts, the latest
  ``EVENT_WINDOW`` events) with the run's sinks, the spool file and the verdict's
  :class:`~hil.scenario.validity.PeriodTracker`; events.csv is streamed from the spool;
* **peer (the former behaviour)**: every event appended to a plain list in memory (as the bench's
  ``events`` list did; the supervisors' own history lists are not even counted), events.csv
  written from it by sorting in memory.

Printed per N: the tracemalloc peak of each side (frames, supervision, events and events.csv
included; the DBC loaded before the measurement), events.csv's rows, and the ratio.

    python benchmarks/bench_events.py [--changes 20000 200000]

Target: this tree's peak flat in N (the window and the counts), the peer's linear.
"""

from __future__ import annotations

import argparse
import gc
import tempfile
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import can

from hil.can.codec import BusDatabase, MessageCodec
from hil.can.event_log import EventLog
from hil.can.event_spool import EventSpool, read_spool
from hil.can.supervision import BusReceiver, SupervisionEvent
from hil.resources import dbc_dir
from hil.scenario.reports import write_events_csv
from hil.scenario.validity import MessageTiming, PeriodTracker

MS = 1_000_000


def push(receiver: BusReceiver, codec: MessageCodec, changes: int, log: EventLog) -> None:
    """``changes`` validity changes through ``receiver``, each handed to ``log``."""
    good = can.Message(
        arbitration_id=codec.frame_id, data=codec.encode({}, 0), is_extended_id=False
    )
    short = can.Message(arbitration_id=codec.frame_id, data=good.data[:-1], is_extended_id=False)
    t = 0
    for _ in range(changes // 2):
        for msg in (good, good, short):
            receiver.accept(msg, t)
            for event in receiver.poll(t):
                log.add(event)
            t += MS


def streamed(db: BusDatabase, codec: MessageCodec, changes: int, folder: Path) -> int:
    """This tree: counts + window in memory, every event to the spool; events.csv's rows."""
    receiver = BusReceiver("vehicle", db, [codec.key])
    timing = MessageTiming("vehicle", codec.name, receiver.supervisor(codec.key).timeout_ns, None)
    tracker = PeriodTracker([timing], (), (), startup_ns=0)
    with EventSpool(folder / ".events.spool") as spool:
        log = EventLog(sinks=(spool, tracker))
        push(receiver, codec, changes, log)
    tracker.finish(changes * 2 * MS)
    write_events_csv(folder / "events.csv", read_spool(spool.path), (), "", ordered=log.ordered)
    return _rows(folder / "events.csv")


def listed(db: BusDatabase, codec: MessageCodec, changes: int, folder: Path) -> int:
    """The peer: every event held in a list, events.csv sorted from it in memory."""
    receiver = BusReceiver("vehicle", db, [codec.key])
    events: list[SupervisionEvent] = []
    log = EventLog(window=0, sinks=(events.append,))
    push(receiver, codec, changes, log)
    write_events_csv(folder / "events.csv", events, (), "", ordered=False)
    return _rows(folder / "events.csv")


def _rows(path: Path) -> int:
    with path.open(encoding="utf-8") as f:
        return sum(1 for _ in f) - 1


def peak(
    fn: Callable[[BusDatabase, MessageCodec, int, Path], int],
    db: BusDatabase,
    codec: MessageCodec,
    changes: int,
) -> tuple[int, int]:
    """(tracemalloc peak in bytes, events.csv rows) of one side."""
    with tempfile.TemporaryDirectory(prefix="bench-events-") as tmp:
        gc.collect()
        tracemalloc.start()
        try:
            rows = fn(db, codec, changes, Path(tmp))
            _, top = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
    return top, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, nargs="+", default=[20_000, 200_000])
    args = parser.parse_args()
    db = BusDatabase.load(dbc_dir() / "vehicle.dbc")
    codec = db.by_name("TCU_DISPLAY")
    print(f"{'changes':>9} {'this tree':>12} {'peer (list)':>12} {'ratio':>7} {'rows':>9}")
    for n in args.changes:
        ours, rows_ours = peak(streamed, db, codec, n)
        theirs, rows_theirs = peak(listed, db, codec, n)
        assert rows_ours == rows_theirs == n, (rows_ours, rows_theirs, n)
        print(
            f"{n:>9,} {ours / 2**20:>9.2f} MiB {theirs / 2**20:>9.2f} MiB "
            f"{theirs / ours:>6.1f}x {rows_ours:>9,}"
        )


if __name__ == "__main__":
    main()
