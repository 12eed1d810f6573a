"""The receive path survives anything a bus hands it: counted, logged where it can be, never a
crash; a foreign sender of the bench's own ids is in the record, not taken for an echo."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from hil.bench import Bench, BenchConfig
from hil.can.channels import BusSpec
from hil.clock import VirtualClock
from hil.recorder import CanRecorder

MS = 1_000_000


def _bench(tmp_path: Path, tag: str) -> tuple[Bench, CanRecorder]:
    buses = {
        name: BusSpec(name, "virtual", f"robust-{tag}-{name}") for name in ("vehicle", "plant")
    }
    recorder = CanRecorder(tmp_path / "can.blf", ["vehicle", "plant"], start_epoch_s=0)
    bench = Bench(BenchConfig(buses=buses, run_tag=tag), VirtualClock(), recorder=recorder)
    return bench, recorder


@pytest.mark.parametrize(
    "frame",
    [
        pytest.param(dict(arbitration_id=-1, data=bytes(8)), id="negative-id"),
        pytest.param(dict(arbitration_id=1 << 32, data=bytes(8)), id="id-beyond-32-bits"),
        pytest.param(
            dict(arbitration_id=1 << 29, data=bytes(8), is_extended_id=True), id="id-30-bits"
        ),
        pytest.param(dict(arbitration_id=0x100, dlc=99, data=bytes(8)), id="dlc-99"),
        pytest.param(dict(arbitration_id=0x100, data=bytes(65), is_fd=True), id="fd-65-bytes"),
        pytest.param(dict(arbitration_id=0x100, data=bytes(12)), id="classic-12-bytes"),
    ],
)
def test_an_unchecked_frame_is_rejected_not_a_crash(
    frame: dict[str, object], tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    bench, recorder = _bench(tmp_path, request.node.name[-12:])
    sender = can.Bus(interface="virtual", channel=bench.bus_specs["plant"].channel)
    try:
        bench.run(5 * MS)
        sender.send(can.Message(check=False, **frame))  # type: ignore[arg-type]
        sender.send(can.Message(arbitration_id=0x7FF, data=b"\x01"))  # a sane one after it
        bench.run(5 * MS)
    finally:
        sender.shutdown()
        bench.close()
        recorder.close()
    counts = bench.counts["plant"]
    assert counts.rejected >= 1
    assert counts.received == 1  # the sane frame
    assert bench.receivers["plant"].counts["rejected"]["malformed"] == 1
    logged = [m for m in can.BLFReader(tmp_path / "can.blf") if m.is_rx]
    assert [m.arbitration_id for m in logged] == [0x7FF]


def test_a_foreign_sender_of_the_bench_ids_is_logged_and_counted(
    tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    bench, recorder = _bench(tmp_path, "spoof")
    own = next(s.codec for s in bench.map.buses["plant"].send)
    spoofer = can.Bus(interface="virtual", channel=bench.bus_specs["plant"].channel)
    try:
        bench.run(5 * MS)
        spoofer.send(can.Message(arbitration_id=own.frame_id, data=bytes(own.length)))
        bench.run(5 * MS)
    finally:
        spoofer.shutdown()
        bench.close()
        recorder.close()
    counts = bench.counts["plant"]
    assert (counts.foreign, counts.own_echoes) == (1, 0)
    spoofed = [m for m in can.BLFReader(tmp_path / "can.blf") if m.is_rx]
    assert [(m.arbitration_id, m.timestamp) for m in spoofed] == [(own.frame_id, 0.006)]
