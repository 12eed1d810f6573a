"""In real time the bench takes per step at most what the bus could carry in it
(``BenchConfig.rx_at_bus_pace``): a burst is spread over the next steps, and nothing is lost."""

from __future__ import annotations

from collections.abc import Iterator

import can
import pytest

from hil.bench import Bench, BenchConfig, frames_per_step
from hil.clock import VirtualClock

MS = 1_000_000


def test_frames_per_step_is_the_bus_capacity() -> None:
    assert frames_per_step(500_000, MS) == 11  # 500 bits per ms / 47 bits
    assert frames_per_step(1_000_000, MS) == 22
    assert frames_per_step(None, MS) == 22  # no Baudrate in the DBC: 1 Mbit/s
    assert frames_per_step(125_000, 100_000) == 1  # never less than one


def _burst(bench: Bench, n: int) -> None:
    sender = can.Bus(interface="virtual", channel=bench.bus_specs["plant"].channel)
    try:
        for i in range(n):
            sender.send(can.Message(arbitration_id=0x7F0, data=bytes([i % 256])))
    finally:
        sender.shutdown()


@pytest.fixture
def paced(request: pytest.FixtureRequest) -> Iterator[Bench]:
    config = BenchConfig(run_tag=request.node.name, rx_at_bus_pace=True)
    with Bench(config, VirtualClock()) as b:
        yield b


def test_a_burst_is_taken_at_the_bus_pace(paced: Bench) -> None:
    _burst(paced, 50)
    taken = []
    for step in range(1, 5):
        paced.step_to(step * MS)
        taken.append(paced.counts["plant"].received)
    assert taken == [22, 44, 50, 50]  # 1 Mbit/s plant bus: 22 per 1 ms step, then the rest
    assert paced.receivers["plant"].counts["received"] == 50  # every one supervised


def test_without_it_every_waiting_frame_is_taken_at_once(request: pytest.FixtureRequest) -> None:
    with Bench(BenchConfig(run_tag=request.node.name), VirtualClock()) as bench:
        _burst(bench, 50)
        bench.step_to(MS)
        assert bench.counts["plant"].received == 50
