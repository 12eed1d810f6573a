"""``hil replay`` reports the wall time it took, not the log's length (issue 13, point 7).

In virtual time the replay clock covers the log's span in no time at all, yet the report said
"in 0.300 s" for a 300 ms log however long the replay really took.  The wall time comes from an
injected wall clock, so the test needs no real waiting.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import can

from hil.clock import VirtualClock
from hil.commands.replay import _report
from hil.replay import Replayer, read_log
from tests.replay.conftest import MS, Recording
from tests.replay.test_replay import BUSES


def test_the_report_gives_the_wall_time_and_the_log_span(recording: Recording) -> None:
    log = read_log(recording.path)
    ticks = itertools.count(0, 7 * MS)  # each reading of the wall clock: 7 ms later
    buses = {name: can.Bus(interface="virtual", channel=f"wall-{name}") for name in BUSES}
    try:
        result = Replayer(log, buses, VirtualClock(), wall_ns=lambda: next(ticks)).run()
    finally:
        for bus in buses.values():
            bus.shutdown()
    span_ns = log.frames[-1].time_ns - log.frames[0].time_ns
    assert result.wall_ns == 7 * MS
    assert result.duration_ns >= span_ns > 200 * MS
    text = _report(Path("can.blf"), log.read, result, realtime=False)
    assert text.endswith(f"({result.duration_ns / 1e9:.3f} s of log) in 0.007 s"), text
    assert result.as_dict()["wall_time_s"] == 0.007
