"""The bench skips the reference TCU's idle polls (``next_poll_ns``): the frames on both buses
are the same, bit for bit and in the same order among the bench's own frames (so at the same
steps), as when it is polled after every step."""

from __future__ import annotations

import can

from hil.tcu.calibration import TcuCalibration
from hil.tcu.node import TcuNode
from tests.tcu.conftest import TcuOnBench

MS = 1_000_000


class _EveryStep:
    """The node without its schedule: the bench polls it after every step."""

    def __init__(self, node: TcuNode) -> None:
        self.node = node
        self.polls = 0

    def poll(self, now_ns: int) -> None:
        self.polls += 1
        self.node.poll(now_ns)


def _frames(tag: str, cal: TcuCalibration, *, every_step: bool) -> list[tuple[str, int, bytes]]:
    run = TcuOnBench(tag, cal, add_node=not every_step)
    taps = [
        can.Bus(interface="virtual", channel=run.bench.bus_specs[name].channel)
        for name in ("vehicle", "plant")
    ]
    try:
        wrapper = _EveryStep(run.node)
        if every_step:
            run.bench.add_node(wrapper)
        run.bench.run(1500 * MS)
        if every_step:
            assert wrapper.polls == 1500
        frames = []
        for name, tap in zip(("vehicle", "plant"), taps, strict=True):
            while (msg := tap.recv(0)) is not None:  # in the order they were sent
                frames.append((name, msg.arbitration_id, bytes(msg.data)))
        return frames
    finally:
        for tap in taps:
            tap.shutdown()
        run.close()


def test_skipping_idle_polls_changes_no_frame(cal: TcuCalibration) -> None:
    scheduled = _frames("sched-a", cal, every_step=False)
    polled = _frames("sched-b", cal, every_step=True)
    assert len(scheduled) > 1000
    assert scheduled == polled


def test_the_reference_tcu_is_polled_only_when_something_is_due(cal: TcuCalibration) -> None:
    run = TcuOnBench("sched-c", cal)
    polls: list[int] = []
    original = run.node.poll

    def poll(now_ns: int) -> None:
        polls.append(now_ns)
        original(now_ns)

    run.node.poll = poll  # type: ignore[method-assign]
    try:
        run.bench.run(200 * MS)
    finally:
        run.close()
    assert 20 <= len(polls) < 200  # every cycle and every send, not every step
    assert run.node.next_poll_ns > 190 * MS


def test_every_useful_poll_falls_on_the_poll_grid(cal: TcuCalibration) -> None:
    """What lets ``hil tcu --sil`` ask for ``poll_grid_ns`` as its lock-step tick: scheduled by
    ``next_poll_ns``, the node is never polled between two grid points."""
    run = TcuOnBench("sched-d", cal)
    polls: list[int] = []
    original = run.node.poll

    def poll(now_ns: int) -> None:
        polls.append(now_ns)
        original(now_ns)

    run.node.poll = poll  # type: ignore[method-assign]
    try:
        run.bench.run(500 * MS)
    finally:
        run.close()
    grid = run.node.poll_grid_ns
    assert grid == 10 * MS  # the shipped map: 10 ms cycle, sends every 10, 20, 100 ms ...
    assert len(polls) >= 49
    assert all((t - polls[0]) % grid == 0 for t in polls), polls
