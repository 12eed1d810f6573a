"""MF4 logs (``--log-format mf4``): the same frames, flags and timestamps as the BLF of the same
run, read back by asammdf itself, byte-identical on a rerun, and replayed as a BLF is."""

from __future__ import annotations

import hashlib
from pathlib import Path

import asammdf
import can
import numpy as np
import pytest

from hil.bench import Bench, BenchConfig
from hil.can.frame import Frame
from hil.clock import VirtualClock
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.replay import Replayer, ReplayOptions, read_log
from tests.bench.fake_tcu import FakeTcu, commands
from tests.replay.conftest import EPOCH_S, MS, Recording
from tests.replay.test_replay import BUSES, Listeners, _by_bus, _seen


def _record(path: Path, recorder: CanRecorder | Mf4Recorder) -> Recording:
    with Bench(
        BenchConfig(run_tag=f"mf4-{path.suffix[1:]}"), VirtualClock(), recorder=recorder
    ) as bench:
        tcu = FakeTcu(bench, commands(clutch1=3.0, rails=(-8.0, 0, 0, 0)))
        bench.add_node(tcu)
        bench.run(300 * MS)
        tcu.close()
        recorder.close()
    return Recording(path, list(tcu.received), list(tcu.sent))


@pytest.fixture(scope="module")
def both(tmp_path_factory: pytest.TempPathFactory) -> tuple[Recording, Recording]:
    folder = tmp_path_factory.mktemp("mf4")
    channels = ["vehicle", "plant"]
    blf = _record(
        folder / "can.blf", CanRecorder(folder / "can.blf", channels, start_epoch_s=EPOCH_S)
    )
    mf4 = _record(
        folder / "can.mf4", Mf4Recorder(folder / "can.mf4", channels, start_epoch_s=EPOCH_S)
    )
    return blf, mf4


def _frames(reader: can.io.generic.MessageReader) -> list[tuple[object, ...]]:
    return [
        (
            round(m.timestamp * 1e6),
            m.channel,
            m.arbitration_id,
            m.is_extended_id,
            m.is_rx,
            m.is_fd,
            m.bitrate_switch,
            bytes(m.data),
        )
        for m in reader
    ]


def test_the_mf4_holds_what_the_blf_of_the_same_run_holds(
    both: tuple[Recording, Recording],
) -> None:
    blf, mf4 = both
    assert blf.bench_sent == mf4.bench_sent and blf.tcu_sent == mf4.tcu_sent  # the same run
    from_blf = _frames(can.BLFReader(blf.path))
    from_mf4 = _frames(can.MF4Reader(mf4.path))
    assert len(from_mf4) > 300 and from_mf4 == from_blf


def test_asammdf_reads_every_frame_and_timestamp(both: tuple[Recording, Recording]) -> None:
    blf, mf4 = both
    expected = list(can.BLFReader(blf.path))
    with asammdf.MDF(mf4.path) as mdf:
        assert mdf.header.start_time.timestamp() == EPOCH_S
        frames = mdf.get("CAN_DataFrame")
        assert len(frames.timestamps) == len(expected)
        ids = mdf.get("CAN_DataFrame.ID").samples
        dirs = mdf.get("CAN_DataFrame.Dir").samples
        stamps = frames.timestamps + EPOCH_S
    assert np.allclose(stamps, [m.timestamp for m in expected], atol=1e-6, rtol=0)
    assert [int(i) & 0x1FFFFFFF for i in ids] == [m.arbitration_id for m in expected]
    assert [int(d) == 0 for d in dirs] == [m.is_rx for m in expected]


def test_fd_frames_keep_edl_brs_and_64_bytes(tmp_path: Path) -> None:
    path = tmp_path / "fd.mf4"
    sent = [
        Frame.data_frame(0x100, bytes(range(9)), is_fd=True, bitrate_switch=True),
        Frame.data_frame(0x101, bytes(range(64)), is_fd=True),
        Frame.data_frame(0x18FF0001, bytes(8), is_extended_id=True),
    ]
    with Mf4Recorder(path, ["vehicle"], start_epoch_s=EPOCH_S) as rec:
        for i, msg in enumerate(sent):
            rec.log(msg, "vehicle", i == 1, i * MS)
    with asammdf.MDF(path) as mdf:
        edl = [int(v) for v in mdf.get("CAN_DataFrame.EDL").samples]
        brs = [int(v) for v in mdf.get("CAN_DataFrame.BRS").samples]
        length = [int(v) for v in mdf.get("CAN_DataFrame.DataLength").samples]
        dlc = [int(v) for v in mdf.get("CAN_DataFrame.DLC").samples]
    assert edl == [1, 1, 0] and brs == [1, 0, 0] and length == [12, 64, 8] and dlc == [9, 15, 8]
    back = list(can.MF4Reader(path))
    assert [(m.is_fd, m.bitrate_switch, m.is_extended_id, bytes(m.data)) for m in back] == [
        (True, True, False, bytes(range(9)) + bytes(3)),
        (True, False, False, bytes(range(64))),
        (False, False, True, bytes(8)),
    ]


def test_a_rerun_writes_the_same_bytes(tmp_path: Path) -> None:
    digests = []
    for run in range(2):
        path = tmp_path / f"run{run}.mf4"
        with Mf4Recorder(path, ["vehicle", "plant"], start_epoch_s=EPOCH_S) as rec:
            for i in range(200):
                frame = Frame.data_frame(0x100 + i % 7, bytes([i % 256]) * 8)
                rec.log(frame, ("vehicle", "plant")[i % 2], i % 3 == 0, i * MS)
        digests.append(hashlib.sha256(path.read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_virtual_replay_of_an_mf4_reproduces_what_the_bench_sent(
    both: tuple[Recording, Recording], request: pytest.FixtureRequest
) -> None:
    _, recording = both
    buses = Listeners("replay-mf4-" + request.node.name)
    try:
        log = read_log(recording.path, ReplayOptions(only="tx"))
        first_ns = min(t for t, *_ in recording.bench_sent)
        result = Replayer(log, buses.send, VirtualClock()).run()
        seen = _seen(buses.drain())
    finally:
        buses.close()
    assert seen == _by_bus(recording.bench_sent, shift_ns=-first_ns)
    assert all(seen[bus] for bus in BUSES)
    assert result.sent == {bus: len(seen[bus]) for bus in BUSES}
