"""Real-time replay keeps each frame within the lateness the clock reports (on a scripted wall
clock, so the test is deterministic; the figure on a real machine is
``benchmarks/bench_replay.py``'s), and ``hil replay`` end to end on virtual buses."""

from __future__ import annotations

import argparse

import pytest

from hil.clock import RealTimeClock
from hil.commands import replay as replay_command
from hil.errors import BusSpecError, ConfigError
from hil.replay import LogFileError, Replayer, ReplayOptions, read_log
from tests.replay.conftest import MS, Recording
from tests.replay.test_replay import BUSES, Listeners

US = 1_000


class _ScriptedTime:
    """A stand-in for the wall clock: time moves only when the replayer sleeps, and each sleep
    overshoots by the next scripted amount (a loaded machine, deterministically)."""

    def __init__(self, overshoots_ns: list[int]) -> None:
        self.now = 0
        self._overshoots = iter(overshoots_ns)

    def clock_ns(self) -> int:
        self.now += 50  # every reading of the clock costs a little time
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += round(seconds * 1e9)
        if seconds > 0:  # a real sleep (not a yield) may overshoot its deadline
            self.now += next(self._overshoots, 0)


class _StampingBus:
    """Records, per frame, the scripted time at which the replayer handed it over."""

    def __init__(self, time: _ScriptedTime) -> None:
        self.time = time
        self.sent: list[tuple[int, int]] = []

    def send(self, msg: object, timeout: float | None = None) -> None:
        self.sent.append((self.time.now, getattr(msg, "arbitration_id", -1)))


def test_realtime_replay_sends_each_frame_within_the_reported_lateness(
    recording: Recording,
) -> None:
    # Real-time replay on an injected wall clock whose sleeps overshoot by scripted amounts
    # (the wall-clock figure on a real machine is benchmarks/bench_replay.py's): every frame
    # leaves no earlier than its schedule, and exactly as late as the timing statistics say.
    log = read_log(recording.path, ReplayOptions(only="tx"))
    log.frames[:] = [f for f in log.frames if f.time_ns <= 300 * MS]
    overshoots = [(400 + (k * 7919) % 600) * US if k % 5 == 0 else 0 for k in range(300)]
    time = _ScriptedTime(overshoots)
    clock = RealTimeClock(clock_ns=time.clock_ns, sleep=time.sleep, timer_slack_ns=None)
    buses = {bus: _StampingBus(time) for bus in BUSES}
    result = Replayer(log, buses, clock).run()  # type: ignore[arg-type]
    sent = sorted(
        (t, bus, fid) for bus, stamper in buses.items() for t, fid in stamper.sent
    )
    assert sum(result.sent.values()) == len(sent) == len(log.frames) > 150
    assert result.timing.samples == len(log.frames)
    start = clock._t0  # the replay's t = 0 on the scripted clock
    deviations = [
        t - start - frame.time_ns
        for (t, _, _), frame in zip(sent, log.frames, strict=True)
    ]
    assert [fid for _, _, fid in sent] == [f.message.arbitration_id for f in log.frames]
    assert min(deviations) >= 0  # never early
    # the statistics are the deviations themselves (to the clock's 50 ns reading cost)
    assert result.timing.max_ns == pytest.approx(max(deviations), abs=200)
    assert max(deviations) >= 300 * US  # the scripted stalls did happen and were seen
    p99 = result.timing.percentile_ns(0.99)
    assert p99 is not None
    within = sum(1 for d in deviations if d <= p99 + 200) / len(deviations)
    assert within >= 0.99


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
