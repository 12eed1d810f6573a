"""A recorded bench run to replay (default DBCs, scripted TCU, 300 ms in virtual time), and the
guard that fails a test leaving a virtual bus open."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import can.interfaces.virtual
import pytest

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.recorder import CanRecorder
from tests.bench.fake_tcu import FakeTcu, commands

MS = 1_000_000
EPOCH_S = 1_700_000_000.0

Frame = tuple[int, str, int, bytes]  # (bench time ns, bus, frame id, payload)


@dataclass(frozen=True)
class Recording:
    path: Path
    bench_sent: list[Frame]
    """What the bench sent, as the scripted TCU received it (bench time of sending)."""
    tcu_sent: list[Frame]
    """What the scripted TCU sent (its time of sending)."""


@pytest.fixture(autouse=True)
def _no_virtual_bus_left_open() -> Iterator[None]:
    before = set(can.interfaces.virtual.channels)
    yield
    left = set(can.interfaces.virtual.channels) - before
    assert not left, f"virtual bus channel(s) left open: {sorted(map(str, left))}"


@pytest.fixture(scope="session")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Recording:
    path = tmp_path_factory.mktemp("replay") / "can.blf"
    recorder = CanRecorder(path, ["vehicle", "plant"], start_epoch_s=EPOCH_S)
    with Bench(BenchConfig(run_tag="replay-rec"), VirtualClock(), recorder=recorder) as bench:
        tcu = FakeTcu(bench, commands(clutch1=3.0, rails=(-8.0, 0, 0, 0)))
        bench.add_node(tcu)
        bench.run(300 * MS)
        tcu.close()
        recorder.close()
    return Recording(path, list(tcu.received), list(tcu.sent))
