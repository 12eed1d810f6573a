"""Nodes on the bench's clock: a node with ``next_poll_ns`` is polled only from then on, a node
without one after every step (the reference TCU: tests/tcu/test_node_schedule.py)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock

MS = 1_000_000


class _Recorder:
    def __init__(self) -> None:
        self.polls: list[int] = []

    def poll(self, now_ns: int) -> None:
        self.polls.append(now_ns)


class _Scheduled(_Recorder):
    """Asks to be polled every 7 ms only."""

    def __init__(self) -> None:
        super().__init__()
        self.next_poll_ns = 0

    def poll(self, now_ns: int) -> None:
        super().poll(now_ns)
        self.next_poll_ns = now_ns + 7 * MS


@pytest.fixture
def bench(request: pytest.FixtureRequest) -> Iterator[Bench]:
    with Bench(BenchConfig(run_tag=request.node.name), VirtualClock()) as b:
        yield b


def test_a_node_without_a_schedule_is_polled_every_step(bench: Bench) -> None:
    node = _Recorder()
    bench.add_node(node)
    bench.run(20 * MS)
    assert node.polls == [t * MS for t in range(1, 21)]


def test_a_node_with_next_poll_ns_is_polled_only_from_then_on(bench: Bench) -> None:
    node = _Scheduled()
    bench.add_node(node)
    bench.run(30 * MS)
    assert node.polls == [1 * MS, 8 * MS, 15 * MS, 22 * MS, 29 * MS]
