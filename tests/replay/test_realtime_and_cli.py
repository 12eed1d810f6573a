"""Real-time replay keeps each frame within the lateness the clock reports (asserted on shares
and medians: the machine stalls now and then), and ``hil replay`` end to end on virtual buses."""

from __future__ import annotations

import argparse
import statistics

import pytest

from hil.clock import RealTimeClock
from hil.commands import replay as replay_command
from hil.errors import BusSpecError, ConfigError
from hil.replay import LogFileError, Replayer, ReplayOptions, read_log
from tests.replay.conftest import MS, Recording
from tests.replay.test_replay import BUSES, Listeners

US = 1_000


def test_realtime_replay_sends_each_frame_within_the_reported_lateness(
    recording: Recording,
) -> None:
    # the first 0.3 s of what the bench sent; listeners stamp frames with the wall clock
    log = read_log(recording.path, ReplayOptions(only="tx"))
    log.frames[:] = [f for f in log.frames if f.time_ns <= 300 * MS]
    buses = Listeners("replay-rt", preserve=False)
    try:
        result = Replayer(log, buses.send, RealTimeClock()).run()
        seen = buses.drain()
    finally:
        buses.close()
    assert sum(result.sent.values()) == len(log.frames) > 150
    assert result.timing.samples == len(log.frames)
    scheduled = {bus: [f.time_ns for f in log.frames if f.bus == bus] for bus in BUSES}
    t0 = min(m.timestamp for msgs in seen.values() for m in msgs)
    deviations = [
        round((m.timestamp - t0) * 1e9) - t
        for bus in BUSES
        for m, t in zip(seen[bus], scheduled[bus], strict=True)
    ]
    p50 = result.timing.percentile_ns(0.5)
    p99 = result.timing.percentile_ns(0.99)
    assert p50 is not None and p99 is not None
    assert p50 <= 200 * US  # the clock itself keeps time
    # the frames go out when the clock says: wall-clock stamps agree with the reported lateness
    assert statistics.median(abs(d) for d in deviations) <= p50 + 300 * US
    within = sum(1 for d in deviations if abs(d) <= p99 + 500 * US) / len(deviations)
    assert within >= 0.95


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="hil")
    sub = parser.add_subparsers(dest="command", required=True)
    replay_command.add_subparser(sub)
    return parser.parse_args(["replay", *argv])


def test_hil_replay_only_tx_onto_virtual_buses(
    recording: Recording, capsys: pytest.CaptureFixture[str]
) -> None:
    listen = Listeners("replay-cli-listen")  # only its listening side is used
    try:
        args = _args(
            str(recording.path),
            "--bus",
            "vehicle=virtual:replay-cli-listen-vehicle",
            "--bus",
            "plant=virtual:replay-cli-listen-plant",
            "--only",
            "tx",
        )
        assert replay_command.run(args) == 0
        seen = listen.drain()
    finally:
        listen.close()
    for bus in BUSES:
        expected = [(i, d) for (_, b, i, d) in recording.bench_sent if b == bus]
        assert [(m.arbitration_id, bytes(m.data)) for m in seen[bus]] == expected
    out = capsys.readouterr().out
    total = len(recording.bench_sent)
    assert f"replayed {total} of" in out and str(recording.path) in out


def test_hil_replay_bad_input(recording: Recording, tmp_path: object) -> None:
    with pytest.raises(BusSpecError, match="--bus"):
        replay_command.run(_args(str(recording.path)))
    with pytest.raises(LogFileError, match=r"nope\.blf: CAN log not found"):
        replay_command.run(_args("nope.blf", "--bus", "vehicle=virtual:x"))
    with pytest.raises(ConfigError, match="--channel-map"):
        replay_command.run(
            _args(
                str(recording.path), "--bus", "vehicle=virtual:x", "--channel-map", "zero=vehicle"
            )
        )
    with pytest.raises(BusSpecError, match="no log channel maps to bus 'brakes'"):
        replay_command.run(_args(str(recording.path), "--bus", "brakes=virtual:x"))
