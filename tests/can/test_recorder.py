"""The BLF recorder: frame-for-frame round trip through python-can's BLFReader, byte-identical
files from identical runs, and a readable file after SIGKILL; the CSV signal trace."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import can
import pytest

from hil.recorder import VIRTUAL_EPOCH_S, CanRecorder

MS = 1_000_000
CHANNELS = ("vehicle", "plant")


def sample_frames(seed: int, n: int) -> list[tuple[can.Message, str, bool, int]]:
    """Every kind of frame the bench logs, with channel, direction and bench time."""
    rng = random.Random(seed)
    out = []
    t = 0
    for i in range(n):
        t += rng.randrange(0, 400_000)
        kind = i % 10
        if kind == 7:
            msg = can.Message(
                arbitration_id=rng.randrange(1 << 29),
                is_extended_id=True,
                data=rng.randbytes(rng.randrange(9)),
            )
        elif kind == 8:
            length = rng.choice((12, 16, 20, 24, 32, 48, 64))
            msg = can.Message(
                arbitration_id=rng.randrange(0x800),
                is_extended_id=False,
                is_fd=True,
                bitrate_switch=rng.random() < 0.5,
                data=rng.randbytes(length),
            )
        elif kind == 9:
            msg = can.Message(
                arbitration_id=rng.randrange(0x800),
                is_extended_id=False,
                is_remote_frame=True,
                dlc=rng.randrange(9),
            )
        else:
            msg = can.Message(
                arbitration_id=rng.randrange(0x800),
                is_extended_id=False,
                data=rng.randbytes(rng.randrange(9)),
            )
        out.append((msg, rng.choice(CHANNELS), rng.random() < 0.5, t))
    return out


def record(path: Path, frames: list[tuple[can.Message, str, bool, int]], **kw: object) -> None:
    with CanRecorder(path, CHANNELS, start_epoch_s=VIRTUAL_EPOCH_S, **kw) as rec:  # type: ignore[arg-type]
        for msg, channel, is_rx, t in frames:
            rec.log(msg, channel, is_rx, t)
            rec.flush_due(t)
        assert rec.counts["vehicle"]["total"] + rec.counts["plant"]["total"] == len(frames)


def assert_same_frame(got: can.Message, logged: tuple[can.Message, str, bool, int]) -> None:
    msg, channel, is_rx, t = logged
    assert got.arbitration_id == msg.arbitration_id
    assert got.is_extended_id == msg.is_extended_id
    assert got.is_remote_frame == msg.is_remote_frame
    assert got.is_fd == msg.is_fd and got.bitrate_switch == msg.bitrate_switch
    assert got.dlc == msg.dlc
    if not msg.is_remote_frame:  # BLF stores no payload for remote frames: zeros come back
        assert bytes(got.data) == bytes(msg.data)
    assert got.channel == CHANNELS.index(channel)
    assert got.is_rx == is_rx
    # float seconds since 1970 resolve ~0.24 us today; the BLF itself holds integer ns
    assert abs(got.timestamp - (VIRTUAL_EPOCH_S + t / 1e9)) < 1e-6


def test_round_trip_frame_for_frame(tmp_path: Path) -> None:
    frames = sample_frames(1, 5000)
    path = tmp_path / "run.blf"
    record(path, frames)
    with can.BLFReader(path) as reader:
        got = list(reader)
        assert reader.start_timestamp == VIRTUAL_EPOCH_S
    assert len(got) == len(frames)
    for g, logged in zip(got, frames, strict=True):
        assert_same_frame(g, logged)


def test_counts_per_channel_and_direction(tmp_path: Path) -> None:
    frames = sample_frames(2, 300)
    with CanRecorder(tmp_path / "c.blf", CHANNELS, start_epoch_s=VIRTUAL_EPOCH_S) as rec:
        for msg, channel, is_rx, t in frames:
            rec.log(msg, channel, is_rx, t)
        counts = rec.counts
    for name in CHANNELS:
        assert counts[name]["rx"] == sum(1 for _, c, rx, _ in frames if c == name and rx)
        assert counts[name]["tx"] == sum(1 for _, c, rx, _ in frames if c == name and not rx)


def test_identical_runs_give_identical_files(tmp_path: Path) -> None:
    frames = sample_frames(3, 3000)
    record(tmp_path / "a.blf", frames)
    record(tmp_path / "b.blf", frames)
    assert (tmp_path / "a.blf").read_bytes() == (tmp_path / "b.blf").read_bytes()
    record(tmp_path / "c.blf", frames[:-1])
    assert (tmp_path / "a.blf").read_bytes() != (tmp_path / "c.blf").read_bytes()


def test_flush_due_bounds_unwritten_bench_time(tmp_path: Path) -> None:
    path = tmp_path / "f.blf"
    rec = CanRecorder(path, CHANNELS, start_epoch_s=VIRTUAL_EPOCH_S)
    msg = can.Message(arbitration_id=1, data=b"\x01", is_extended_id=False)
    for step in range(0, 1001):
        rec.log(msg, "vehicle", False, step * MS)
        rec.flush_due(step * MS)
        if step in (99, 100, 101, 450, 1000):
            with can.BLFReader(path) as reader:
                on_disk = [round((m.timestamp - VIRTUAL_EPOCH_S) * 1000) for m in reader]
            # everything logged at least 100 ms ago is on disk
            assert on_disk == list(range(len(on_disk)))
            assert len(on_disk) >= step - 100 + 1
    rec.close()
    rec.close()  # idempotent
    with can.BLFReader(path) as reader:
        assert sum(1 for _ in reader) == 1001


def test_rejects_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        CanRecorder(tmp_path / "x.blf", ("a", "a"), start_epoch_s=0)
    with pytest.raises(ValueError):
        CanRecorder(tmp_path / "x.blf", ("a",), start_epoch_s=12345.0)


CHILD = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import can
    from hil.recorder import CanRecorder, VIRTUAL_EPOCH_S

    rec = CanRecorder(Path(sys.argv[1]), ("vehicle", "plant"), start_epoch_s=VIRTUAL_EPOCH_S)
    ready_at = int(sys.argv[2])
    step = 0
    while step < 600_000:
        t = step * 1_000_000
        for k in range(3):
            data = (step * 3 + k).to_bytes(8, "little")
            rec.log(can.Message(arbitration_id=0x100 + k, data=data, is_extended_id=False),
                    ("vehicle", "plant")[k % 2], k == 2, t)
        rec.flush_due(t)
        if step == ready_at:
            print("ready", flush=True)
        step += 1
    sys.stdin.read()  # never reached in the test: it is killed long before
    """
)


def test_killed_process_leaves_a_readable_file(tmp_path: Path) -> None:
    path = tmp_path / "killed.blf"
    ready_step = 500  # the parent kills the child at once after bench time 500 ms
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(ready_step)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    with can.BLFReader(path) as reader:
        got = list(reader)
    # frames come back in order, exactly as logged, with absolute times
    for i, msg in enumerate(got):
        step, k = divmod(i, 3)
        assert int.from_bytes(msg.data, "little") == i
        assert msg.arbitration_id == 0x100 + k and msg.channel == k % 2 and msg.is_rx == (k == 2)
        assert abs(msg.timestamp - (VIRTUAL_EPOCH_S + step / 1000)) < 1e-6
    # and nothing older than 100 ms of bench time at the kill is missing
    assert len(got) >= 3 * (ready_step - 100 + 1)


def test_fast_path_writes_what_blfwriter_itself_writes(tmp_path: Path) -> None:
    """The recorder packs classic frames itself; the bytes must equal python-can's own."""
    frames = sample_frames(4, 2000)
    frames[0] = (frames[0][0], frames[0][1], frames[0][2], 0)  # BLFWriter starts at frame 1
    ours = tmp_path / "ours.blf"
    record(ours, frames, flush_interval_ns=10**18)
    theirs = tmp_path / "theirs.blf"
    with can.BLFWriter(theirs, compression_level=1) as writer:
        for msg, channel, is_rx, t in frames:
            copy = can.Message(
                timestamp=VIRTUAL_EPOCH_S + t / 1e9,
                arbitration_id=msg.arbitration_id,
                is_extended_id=msg.is_extended_id,
                is_remote_frame=msg.is_remote_frame,
                is_fd=msg.is_fd,
                bitrate_switch=msg.bitrate_switch,
                dlc=msg.dlc,
                data=msg.data,
                channel=CHANNELS.index(channel),
                is_rx=is_rx,
                check=False,
            )
            writer.on_message_received(copy)
    assert ours.read_bytes() == theirs.read_bytes()
