"""Replaying a recorded bench run: in virtual time the frames come out identical, in order and
at exactly their recorded times; directions, channel maps, offset and scale select and move
them; broken logs give one line naming the file."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from hil.can.channels import BusSpec, open_bus
from hil.clock import VirtualClock
from hil.errors import ConfigError
from hil.replay import (
    LogFileError,
    Replayer,
    ReplayOptions,
    parse_channel_map,
    read_log,
)
from tests.replay.conftest import MS, Frame, Recording

BUSES = ("vehicle", "plant")


class Listeners:
    """A sending and a listening virtual bus per bus name (timestamps preserved)."""

    def __init__(self, tag: str, *, preserve: bool = True) -> None:
        opts: tuple[tuple[str, object], ...] = (("preserve_timestamps", preserve),)
        self.send = {n: open_bus(BusSpec(n, "virtual", f"{tag}-{n}", opts)) for n in BUSES}
        self.listen = {n: open_bus(BusSpec(n, "virtual", f"{tag}-{n}")) for n in BUSES}

    def drain(self) -> dict[str, list[can.Message]]:
        out: dict[str, list[can.Message]] = {n: [] for n in BUSES}
        for name, bus in self.listen.items():
            while (msg := bus.recv(0)) is not None:
                out[name].append(msg)
        return out

    def close(self) -> None:
        for bus in (*self.send.values(), *self.listen.values()):
            bus.shutdown()


@pytest.fixture
def buses(request: pytest.FixtureRequest) -> Iterator[Listeners]:
    b = Listeners("replay-" + request.node.name)
    yield b
    b.close()


def _seen(messages: dict[str, list[can.Message]]) -> dict[str, list[Frame]]:
    return {
        bus: [(round(m.timestamp * 1e9), bus, m.arbitration_id, bytes(m.data)) for m in msgs]
        for bus, msgs in messages.items()
    }


def _by_bus(frames: list[Frame], shift_ns: int = 0, scale: int = 1) -> dict[str, list[Frame]]:
    return {
        bus: [(t * scale + shift_ns, b, i, d) for (t, b, i, d) in frames if b == bus]
        for bus in BUSES
    }


def test_virtual_replay_of_tx_reproduces_what_the_bench_sent(
    recording: Recording, buses: Listeners
) -> None:
    log = read_log(recording.path, ReplayOptions(only="tx"))
    first_ns = min(t for t, *_ in recording.bench_sent)  # the log's first frame
    clock = VirtualClock()
    result = Replayer(log, buses.send, clock).run()
    seen = _seen(buses.drain())
    assert seen == _by_bus(recording.bench_sent, shift_ns=-first_ns)  # identical, ordered, exact
    assert all(seen[bus] for bus in BUSES)
    assert result.sent == {bus: len(seen[bus]) for bus in BUSES}
    assert result.failed == {"vehicle": 0, "plant": 0} and result.unrouted == 0
    assert log.skipped == {"direction": len(recording.tcu_sent)}
    assert clock.now_ns() == max(t for t, *_ in recording.bench_sent) - first_ns


def test_virtual_replay_of_rx_reproduces_what_the_tcu_sent(
    recording: Recording, buses: Listeners
) -> None:
    Replayer(read_log(recording.path, ReplayOptions(only="rx")), buses.send, VirtualClock()).run()
    seen = _seen(buses.drain())
    for bus in BUSES:
        expected = [(i, d) for (_, b, i, d) in recording.tcu_sent if b == bus]
        # the bench logs a frame at the step after the TCU sent it: all but the last arrived
        got = [(i, d) for (_, _, i, d) in seen[bus]]
        assert got == expected[: len(got)] and len(expected) - len(got) <= 2
    stamps = [t for frames in seen.values() for t, *_ in frames]
    assert all(t % MS == 0 for t in stamps)


def test_all_frames_in_log_order_with_offset_and_scale(
    recording: Recording, buses: Listeners
) -> None:
    options = ReplayOptions(offset_s=0.5, time_scale=2.0)
    log = read_log(recording.path, options)
    plain = read_log(recording.path)
    assert len(log.frames) == len(plain.frames) == log.read
    assert [f.time_ns for f in log.frames] == [2 * f.time_ns + 500 * MS for f in plain.frames]
    Replayer(log, buses.send, VirtualClock()).run()
    seen = _seen(buses.drain())
    first_ns = min(t for t, *_ in recording.bench_sent)
    expected = _by_bus(recording.bench_sent, shift_ns=500 * MS - 2 * first_ns, scale=2)
    for bus in BUSES:
        tx = [f for f in seen[bus] if f[2] in {i for _, _, i, _ in expected[bus]}]
        assert tx and tx == expected[bus]


def test_a_negative_offset_starts_part_way_into_the_log(recording: Recording) -> None:
    log = read_log(recording.path, ReplayOptions(only="tx", offset_s=-0.1))
    first_ns = min(t for t, *_ in recording.bench_sent)
    early = sum(1 for t, *_ in recording.bench_sent if t - first_ns < 100 * MS)
    assert log.skipped["before_start"] == early
    assert log.frames[0].time_ns == 0


def test_the_channel_map_routes_and_filters(recording: Recording, buses: Listeners) -> None:
    swapped = read_log(recording.path, ReplayOptions(channel_map={0: "plant", 1: "vehicle"}))
    plain = read_log(recording.path)
    assert [(f.bus, f.message.arbitration_id) for f in swapped.frames] == [
        ({"vehicle": "plant", "plant": "vehicle"}[f.bus], f.message.arbitration_id)
        for f in plain.frames
    ]
    only_vehicle = read_log(recording.path, ReplayOptions(channel_map={0: "vehicle"}))
    assert {f.bus for f in only_vehicle.frames} == {"vehicle"}
    assert only_vehicle.skipped["channel"] == sum(1 for f in plain.frames if f.bus == "plant")
    result = Replayer(plain, {"vehicle": buses.send["vehicle"]}, VirtualClock()).run()
    assert result.unrouted == sum(1 for f in plain.frames if f.bus == "plant")
    assert buses.drain()["plant"] == []


def test_an_asc_copy_replays_the_same(recording: Recording, tmp_path: Path) -> None:
    asc = tmp_path / "copy.asc"
    with can.ASCWriter(asc) as writer:
        for msg in can.BLFReader(recording.path):
            writer.on_message_received(msg)
    a, b = read_log(asc), read_log(recording.path)
    assert [
        (f.time_ns, f.bus, f.message.arbitration_id, bytes(f.message.data)) for f in a.frames
    ] == [(f.time_ns, f.bus, f.message.arbitration_id, bytes(f.message.data)) for f in b.frames]


@pytest.mark.parametrize(
    ("name", "content", "problem"),
    [
        ("missing.blf", None, "not found"),
        ("garbage.blf", b"this is no BLF file" * 10, "cannot read the CAN log"),
        ("notes.txt", b"hello", "not a CAN log python-can reads"),
        ("empty.asc", b"date Mon Jan 1 00:00:00 2024\nbase hex timestamps absolute\n", "no frames"),
    ],
)
def test_a_bad_log_is_one_line_naming_the_file(
    tmp_path: Path, name: str, content: bytes | None, problem: str
) -> None:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(LogFileError) as info:
        read_log(path)
    text = str(info.value)
    assert isinstance(info.value, ConfigError)
    assert text.startswith(f"{path}: ") and problem in text and "\n" not in text


def test_nothing_left_to_replay_is_an_error(recording: Recording) -> None:
    with pytest.raises(LogFileError, match="no frame to replay"):
        read_log(recording.path, ReplayOptions(channel_map={5: "vehicle"}))


def test_options_and_channel_map_validation() -> None:
    assert parse_channel_map("0=vehicle, 1=plant") == {0: "vehicle", 1: "plant"}
    for bad in ("0:vehicle", "x=vehicle", "0=vehicle,0=plant", "0=no bus"):
        with pytest.raises(ValueError):
            parse_channel_map(bad)
    with pytest.raises(ValueError):
        ReplayOptions(time_scale=0)
    with pytest.raises(ValueError):
        ReplayOptions(only="both")  # type: ignore[arg-type]
