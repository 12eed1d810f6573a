"""Real-time replay: how close to their recorded times ``hil replay`` sends frames, beside
python-can's own player (``can.MessageSync``) replaying the same frames in the same run.

A bench run of SCENARIO is recorded in virtual time (``hil run``, BLF), and the first
``--seconds`` of what the bench sent (``--only tx``) are replayed in real time onto python-can
virtual buses, once by dct-hil's :class:`~hil.replay.Replayer` on a
:class:`~hil.clock.RealTimeClock` and once by ``can.MessageSync``, alternately, ``--repeats``
times.  The virtual bus stamps each frame with the wall clock when it is sent; per replay the
stamps are set against the schedule with a common offset (the median of stamp - schedule), and a
frame is on time when it is within 100 µs of its scheduled instant.  Printed per player: the
median |deviation|, its p99, the share within 100 µs (medians over repeats), and for dct-hil the
lateness its own timing statistics report (p50/p99) with the share of frames that kept within
the reported p99 (+100 µs): the figure that says the reported lateness is honest.

This used to be a unit test asserting wall-clock shares; on a loaded machine it failed most runs,
so the wall-clock figure lives here and the unit test checks the same logic on a scripted clock.

    python benchmarks/bench_replay.py [--scenario scenarios/launch_and_shift.yaml]
                                      [--seconds 3] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import tempfile
from collections.abc import Callable
from pathlib import Path

import can

from hil.can.channels import BusSpec, open_bus
from hil.cli import main as hil_main
from hil.clock import RealTimeClock
from hil.replay import Replayer, ReplayLog, ReplayOptions, read_log

ON_TIME_NS = 100_000
_NS = 1_000_000_000


def record(scenario: Path, tmp: Path) -> Path:
    out = tmp / "run"
    with contextlib.redirect_stdout(io.StringIO()):
        code = hil_main(["run", str(scenario), "--out", str(out), "--no-plots"])
    if code not in (0, 1):
        raise SystemExit(f"recording {scenario} failed with exit code {code}")
    return out / "can.blf"


class _Buses:
    """A sending and a listening python-can virtual bus per bus name; the sender stamps."""

    def __init__(self, names: list[str], tag: str) -> None:
        self.send = {n: open_bus(BusSpec(n, "virtual", f"{tag}-{n}")) for n in names}
        self.listen = {n: open_bus(BusSpec(n, "virtual", f"{tag}-{n}")) for n in names}

    def stamps(self) -> list[tuple[str, float]]:
        """(bus, wall-clock stamp) of every frame seen, per bus in order."""
        seen: list[tuple[str, float]] = []
        for name, bus in self.listen.items():
            while (msg := bus.recv(0)) is not None:
                seen.append((name, msg.timestamp))
        return seen

    def close(self) -> None:
        for bus in (*self.send.values(), *self.listen.values()):
            bus.shutdown()


def deviations_ns(log: ReplayLog, seen: list[tuple[str, float]]) -> list[int]:
    """Per frame: its stamp minus its schedule, less the median offset (a common start)."""
    by_bus: dict[str, list[float]] = {}
    for bus, stamp in seen:
        by_bus.setdefault(bus, []).append(stamp)
    pairs: list[tuple[int, float]] = []
    for bus, stamps in by_bus.items():
        scheduled = [f.time_ns for f in log.frames if f.bus == bus]
        if len(scheduled) != len(stamps):
            raise SystemExit(f"bus {bus}: {len(stamps)} frames seen of {len(scheduled)} sent")
        pairs.extend(zip(scheduled, stamps, strict=True))
    raw = [round(stamp * _NS) - t for t, stamp in pairs]
    offset = statistics.median(raw)
    return [round(d - offset) for d in raw]


def _figures(devs: list[int]) -> dict[str, float]:
    absolute = sorted(abs(d) for d in devs)
    return {
        "median_us": statistics.median(absolute) / 1000,
        "p99_us": absolute[min(len(absolute) - 1, int(0.99 * len(absolute)))] / 1000,
        "within_100us": sum(1 for d in absolute if d <= ON_TIME_NS) / len(absolute),
    }


def replay_hil(log: ReplayLog, tag: str) -> dict[str, float]:
    buses = _Buses(sorted({f.bus for f in log.frames}), tag)
    try:
        result = Replayer(log, buses.send, RealTimeClock()).run()
        devs = deviations_ns(log, buses.stamps())
    finally:
        buses.close()
    p50 = result.timing.percentile_ns(0.5) or 0
    p99 = result.timing.percentile_ns(0.99) or 0
    figures = _figures(devs)
    figures["reported_p50_us"] = p50 / 1000
    figures["reported_p99_us"] = p99 / 1000
    figures["within_reported_p99"] = sum(1 for d in devs if abs(d) <= p99 + ON_TIME_NS) / len(devs)
    return figures


def replay_peer(log: ReplayLog, tag: str) -> dict[str, float]:
    buses = _Buses(sorted({f.bus for f in log.frames}), tag)
    try:
        messages = []
        for frame in log.frames:
            msg = frame.message
            msg.timestamp = frame.time_ns / _NS
            messages.append((frame.bus, msg))
        by_message = {id(m): bus for bus, m in messages}
        for msg in can.MessageSync([m for _, m in messages], timestamps=True):
            buses.send[by_message[id(msg)]].send(msg)
        devs = deviations_ns(log, buses.stamps())
    finally:
        buses.close()
    return _figures(devs)


def _median_of(runs: list[dict[str, float]]) -> dict[str, float]:
    return {key: statistics.median(run[key] for run in runs) for key in runs[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=Path("scenarios/launch_and_shift.yaml"))
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = read_log(record(args.scenario, Path(tmp)), ReplayOptions(only="tx"))
    log.frames[:] = [f for f in log.frames if f.time_ns <= args.seconds * _NS]
    players: dict[str, Callable[[ReplayLog, str], dict[str, float]]] = {
        "hil replay": replay_hil,
        "python-can MessageSync": replay_peer,
    }
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in players}
    for k in range(args.repeats):
        for name, player in players.items():
            runs[name].append(player(log, f"bench-replay-{k}-{len(runs[name])}"))
    table = {name: _median_of(r) for name, r in runs.items()}
    if args.json:
        print(json.dumps({"frames": len(log.frames), "players": table}, indent=2))
        return
    print(f"{len(log.frames)} frames over {args.seconds:g} s, medians of {args.repeats} repeats")
    print(f"{'player':<24} {'median |dev|':>13} {'p99 |dev|':>10} {'within 100 µs':>14}")
    for name, fig in table.items():
        print(
            f"{name:<24} {fig['median_us']:>10.1f} µs {fig['p99_us']:>7.1f} µs "
            f"{fig['within_100us']:>13.1%}"
        )
    hil = table["hil replay"]
    print(
        f"hil replay's own report: lateness p50 {hil['reported_p50_us']:.0f} µs, "
        f"p99 {hil['reported_p99_us']:.0f} µs; frames within reported p99 + 100 µs: "
        f"{hil['within_reported_p99']:.1%}"
    )


if __name__ == "__main__":
    main()
